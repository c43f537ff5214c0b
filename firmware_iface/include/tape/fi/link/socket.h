// The vehicle link's transport: one datagram socket, UDP over IPv4 or a Unix datagram socket,
// non-blocking. Addresses are written "udp:HOST:PORT" (HOST a dotted IPv4 address or
// "localhost"; no name lookup, so nothing allocates or blocks) or "unix:PATH".
//  - server (tape-fc): binds the address; a Unix socket file left by an earlier run is replaced
//    (only if it is a socket), and removed again at close();
//  - client (`tape sim --fc`): a socket bound to an ephemeral port (UDP) or an autobound abstract
//    name (Unix), connected to the server's address (a Unix client fails at once when no server
//    socket exists).
// Time: one system call per operation. Memory: inline. open_* may fail with one line in `err`.
#pragma once

#include <cstddef>
#include <cstdint>

#include "tape/fi/link/io.h"

namespace tape::fi::link {

enum class Transport : std::uint8_t { kUdp, kUnix };

struct LinkAddress {
  Transport transport = Transport::kUdp;
  char host[64] = {};   // udp: dotted IPv4
  std::uint16_t port = 0;
  char path[108] = {};  // unix
};

// "udp:127.0.0.1:14650", "udp:localhost:14650", "unix:/run/tape/link.sock". False and one line in
// err (naming what is wrong) otherwise.
bool parse_address(const char* text, LinkAddress* out, char* err, std::size_t err_len);

class LinkSocket final : public LinkIo {
 public:
  LinkSocket() = default;
  ~LinkSocket() override { close(); }
  LinkSocket(const LinkSocket&) = delete;
  LinkSocket& operator=(const LinkSocket&) = delete;

  bool open_server(const LinkAddress& a, char* err, std::size_t err_len);
  bool open_client(const LinkAddress& a, char* err, std::size_t err_len);
  void close();
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  // Client: the server's address (send() there).
  const PeerAddr& server() const { return server_; }

  bool receive(std::uint8_t* buf, std::size_t cap, std::size_t* len, PeerAddr* from) override;
  bool send(const std::uint8_t* buf, std::size_t len, const PeerAddr& to) override;
  // Waits up to timeout_ms for a datagram; true if one is waiting.
  bool wait_readable(int timeout_ms) const;
  // Waits up to timeout_ms until a send may succeed (a Unix peer's queue has room).
  bool wait_writable(int timeout_ms) const;

 private:
  bool make(const LinkAddress& a, char* err, std::size_t err_len);
  int fd_ = -1;
  LinkAddress addr_{};
  bool unlink_on_close_ = false;
  bool connected_ = false;
  PeerAddr server_{};
};

}  // namespace tape::fi::link
