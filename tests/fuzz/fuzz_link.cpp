// libFuzzer target: the vehicle link as tape-fc receives it. The input is split into datagrams
// (a length byte pair, then the bytes; with a bias towards valid headers so that the payload
// decoders are reached), each goes through FlightCore's link row (a lock-step core without CAN,
// on a small map), after one valid Hello so that the session's paths run too. Invariants: no
// crash or sanitizer report; every datagram is counted once (taken, or dropped by kind); every
// answer tape-fc sends decodes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "tape/fi/fc/core.h"
#include "tape/fi/link/protocol.h"

using namespace tape;
namespace lk = tape::fi::link;

namespace {
#define CHECK(c)                                                                  \
  do {                                                                            \
    if (!(c)) {                                                                   \
      __builtin_printf("invariant failed: %s (%s:%d)\n", #c, __FILE__, __LINE__); \
      std::abort();                                                               \
    }                                                                             \
  } while (0)

class OneShot final : public lk::LinkIo {
 public:
  const std::uint8_t* d = nullptr;
  std::size_t n = 0;
  bool pending = false;
  std::uint64_t sent = 0;
  bool receive(std::uint8_t* buf, std::size_t cap, std::size_t* len, lk::PeerAddr* from) override {
    if (!pending) return false;
    pending = false;
    std::memcpy(buf, d, n < cap ? n : cap);
    *len = n;
    from->len = 1;
    from->bytes[0] = 'V';
    return true;
  }
  bool send(const std::uint8_t* buf, std::size_t len, const lk::PeerAddr&) override {
    lk::Header h;
    CHECK(lk::decode_header(buf, len, &h) == lk::DecodeError::kOk);
    ++sent;
    return true;
  }
};

std::uint8_t buf[lk::kMaxDatagram + 1];

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static OneShot io;
  static std::unique_ptr<fi::fc::FlightCore> c;
  if (!c) {
    fi::fc::FcConfig cfg;
    cfg.link_mode = fi::fc::LinkMode::kLockstep;
    cfg.can_backend = fi::fc::CanBackend::kNone;
    cfg.volume.lo = planner::Vec3(-2, -2, -1);
    cfg.volume.hi = planner::Vec3(4, 2, 2);
    cfg.home = planner::Vec3(0, 0, 0.5);
    cfg.l_max = 10;
    cfg.histograms = "/tmp/tape-fuzz-link-histograms.json";
    c = std::make_unique<fi::fc::FlightCore>();
    std::string err;
    CHECK(c->init(cfg, nullptr, &err));
    c->set_link(&io);
  }
  auto deliver = [&](const std::uint8_t* d, std::size_t n) {
    const std::uint64_t rx = c->link_stats().rx;
    io.d = d;
    io.n = n;
    io.pending = true;
    c->run(fi::fc::kRowLink, rt::Tick{0, 0, 0});
    CHECK(c->link_stats().rx == rx + 1);
  };
  // A session first (a Hello starts a fresh mission each time).
  lk::Hello h;
  h.mode = lk::kModeLockstep;
  deliver(buf, lk::encode(h, 1, buf, sizeof buf));
  std::size_t i = 0;
  while (i + 2 <= size) {
    std::size_t n = (std::size_t{data[i]} | std::size_t{data[i + 1]} << 8) % 1024;
    i += 2;
    if (n > size - i) n = size - i;
    // Half the datagrams get a valid header for their length and a type from the first byte.
    if (n >= lk::kHeaderSize + 1 && (data[i] & 1)) {
      std::memcpy(buf, data + i, n);
      const std::uint32_t magic = lk::kMagic, payload = static_cast<std::uint32_t>(n - lk::kHeaderSize);
      std::memcpy(buf, &magic, 4);
      buf[4] = lk::kVersion;
      buf[5] = static_cast<std::uint8_t>(1 + (data[i] >> 1) % lk::kMaxMsgType);
      buf[6] = buf[7] = 0;
      std::memcpy(buf + 12, &payload, 4);
      deliver(buf, n);
    } else {
      deliver(data + i, n);
    }
    i += n;
  }
  const fi::fc::LinkStats& s = c->link_stats();
  CHECK(s.dropped() <= s.rx);
  return 0;
}
