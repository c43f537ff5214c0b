// Datagram I/O as the flight core sees it: the daemon's socket (link/socket.h), or an in-memory
// link in tests. A peer is an opaque, fixed-size address (a sockaddr for sockets).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace tape::fi::link {

struct PeerAddr {
  static constexpr std::size_t kMax = 112;  // sockaddr_un and sockaddr_in6 fit
  std::uint8_t bytes[kMax] = {};
  std::uint32_t len = 0;                    // 0: nobody

  bool empty() const { return len == 0; }
  bool operator==(const PeerAddr& o) const { return len == o.len && std::memcmp(bytes, o.bytes, len) == 0; }
};

class LinkIo {
 public:
  virtual ~LinkIo() = default;
  // The next waiting datagram into buf; false when none waits. Never blocks. *len is the
  // datagram's real size: more than cap means it was cut, and the caller drops it.
  virtual bool receive(std::uint8_t* buf, std::size_t cap, std::size_t* len, PeerAddr* from) = 0;
  // False if the datagram could not be handed to the transport (counted by the caller).
  virtual bool send(const std::uint8_t* buf, std::size_t len, const PeerAddr& to) = 0;
};

}  // namespace tape::fi::link
