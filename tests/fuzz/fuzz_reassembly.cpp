// libFuzzer target: the transfer reassembly fed with arbitrary frames, biased towards our data
// types and a few sources so that sessions collide, interleave, time out and run out. Interleaved
// with the garbage, clean transfers (made by the Transmitter from the input's bytes) are sent from
// a node the garbage never uses; each must come through intact, or be refused in a defined way
// (every session busy with a transfer in progress).
// Invariants: frame_outcomes() == frames; pending transfers ≤ sessions in use ≤ kMaxSessions;
// completed transfers within their limits; clean transfers complete with their exact payload.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "tape/fi/dronecan/codec.h"
#include "tape/fi/dronecan/transport.h"

using namespace tape;
using namespace tape::fi::dronecan;

namespace {
#define CHECK(c)                                                                           \
  do {                                                                                     \
    if (!(c)) {                                                                            \
      __builtin_printf("invariant failed: %s (%s:%d)\n", #c, __FILE__, __LINE__);          \
      std::abort();                                                                        \
    }                                                                                      \
  } while (0)

constexpr std::uint8_t kCleanSource = 127;

struct In {
  const std::uint8_t* p;
  std::size_t n;
  std::uint8_t byte() {
    if (n == 0) return 0;
    --n;
    return *p++;
  }
};

void check(const Reassembler& rx) {
  const RxStats& s = rx.stats();
  CHECK(s.frame_outcomes() == s.frames);
  std::size_t pending = 0;
  rx.for_each_pending([&](const Reassembler::Pending& p) {
    ++pending;
    CHECK(p.bytes <= Reassembler::kMaxPayload);
    CHECK(p.source != 0);
  });
  CHECK(pending <= rx.sessions_in_use());
  CHECK(rx.sessions_in_use() <= Reassembler::kMaxSessions);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reassembler rx;
  In in{data, size};
  rt::Nanos now = 0;
  std::uint8_t clean_tid[5] = {};  // a node keeps one transfer ID per data type
  while (in.n > 0) {
    const std::uint8_t op = in.byte();
    now += static_cast<rt::Nanos>(in.byte()) * 10 * rt::kMillisecond;  // up to 2.55 s between frames
    if (op < 40) {  // a clean transfer of a known type, payload from the input
      const DataType& t = *kKnownTypes[op % 5];
      std::uint8_t& tid = clean_tid[op % 5];
      std::uint8_t payload[64];
      const std::size_t len = in.byte() % (t.max_bytes + 1u);
      for (std::size_t i = 0; i < len; ++i) payload[i] = in.byte();
      hal::CanFrame frames[16];
      const std::size_t nf = Transmitter::make_frames(message_id(in.byte() & 31, t.id, kCleanSource), t.signature,
                                                      tid, payload, len, frames);
      CHECK(nf == Transmitter::frames_for(len));
      tid = static_cast<std::uint8_t>((tid + 1) & 31);
      for (std::size_t k = 0; k < nf; ++k) {
        frames[k].timestamp = now;
        RxTransfer tr;
        RxError e = RxError::None;
        const RxStatus st = rx.accept(frames[k], tr, &e);
        if (k == 0 && st == RxStatus::Rejected) {
          CHECK(e == RxError::NoSession);  // the only acceptable refusal of a clean transfer
          break;
        }
        if (k + 1 < nf) {
          CHECK(st == RxStatus::Pending);
        } else {
          CHECK(st == RxStatus::Complete);
          CHECK(tr.type == &t && tr.source == kCleanSource && tr.len == len);
          CHECK(len == 0 || std::memcmp(tr.payload, payload, len) == 0);
        }
      }
    } else {  // garbage: mostly our types and sources 1..6, sometimes anything
      hal::CanFrame f;
      if (op < 200) {
        const std::uint16_t type = op % 7 < 5 ? kKnownTypes[op % 7]->id : static_cast<std::uint16_t>(in.byte());
        f.id = message_id(in.byte() & 31, type, static_cast<std::uint8_t>(1 + in.byte() % 6));
      } else {
        f.id = (static_cast<std::uint32_t>(in.byte()) << 24 | static_cast<std::uint32_t>(in.byte()) << 16 |
                static_cast<std::uint32_t>(in.byte()) << 8 | in.byte()) & hal::kCanExtIdMask;
        if ((f.id & 0x7F) == kCleanSource) f.id &= ~1u;
      }
      f.dlc = static_cast<std::uint8_t>(in.byte() % 9);
      for (std::uint8_t i = 0; i < f.dlc; ++i) f.data[i] = in.byte();
      f.timestamp = now;
      RxTransfer tr;
      if (rx.accept(f, tr) == RxStatus::Complete) {
        CHECK(tr.len <= tr.type->max_bytes && tr.len <= Reassembler::kMaxPayload);
        CHECK(tr.source != kCleanSource);
      }
    }
    if (op % 16 == 0) rx.expire(now);
    check(rx);
  }
  return 0;
}
