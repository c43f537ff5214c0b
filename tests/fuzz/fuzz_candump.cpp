// libFuzzer target: candump -L log lines → frames → reassembly → payload decoders.
// Invariants checked (abort on violation, besides ASan/UBSan's own checks):
//  - a parsed line formats back and re-parses to the same frame;
//  - every frame lands in exactly one reassembler outcome (RxStats::frame_outcomes() == frames);
//  - a completed transfer is no longer than its type's maximum and the session buffer;
//  - decoding is idempotent: encode(decode(encode(decode(p)))) == encode(decode(p)).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "tape/fi/dronecan/candump.h"
#include "tape/fi/dronecan/codec.h"
#include "tape/fi/dronecan/transport.h"

using namespace tape::fi::dronecan;

namespace {
#define CHECK(c)                                                                           \
  do {                                                                                     \
    if (!(c)) {                                                                            \
      __builtin_printf("invariant failed: %s (%s:%d)\n", #c, __FILE__, __LINE__);          \
      std::abort();                                                                        \
    }                                                                                      \
  } while (0)

template <typename M>
void idempotent(const std::uint8_t* p, std::size_t n) {
  M m;
  if (!decode(p, n, m)) return;
  std::uint8_t e1[64], e2[64];
  std::size_t l1 = 0, l2 = 0;
  CHECK(encode(m, e1, sizeof e1, l1));
  M m2;
  CHECK(decode(e1, l1, m2));
  CHECK(encode(m2, e2, sizeof e2, l2));
  CHECK(l1 == l2 && std::memcmp(e1, e2, l1) == 0);
  CHECK(l1 == n);
}

void decode_payload(const RxTransfer& t) {
  CHECK(t.len <= t.type->max_bytes && t.len <= Reassembler::kMaxPayload);
  if (t.type == &kNodeStatusType) idempotent<NodeStatus>(t.payload, t.len);
  if (t.type == &kEscRawCommandType) idempotent<EscRawCommand>(t.payload, t.len);
  if (t.type == &kEscStatusType) idempotent<EscStatus>(t.payload, t.len);
  if (t.type == &kActuatorArrayCommandType) idempotent<ActuatorArrayCommand>(t.payload, t.len);
  if (t.type == &kActuatorStatusType) idempotent<ActuatorStatus>(t.payload, t.len);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Reassembler* rx = new Reassembler();  // state carries across inputs, as on a long log
  std::string_view in(reinterpret_cast<const char*>(data), size);
  while (!in.empty()) {
    const std::size_t nl = in.find('\n');
    const std::string_view line = in.substr(0, nl);
    in = nl == std::string_view::npos ? std::string_view{} : in.substr(nl + 1);
    LogFrame f;
    const char* why = nullptr;
    if (!parse_candump_line(line, f, &why)) {
      CHECK(why != nullptr);
      continue;
    }
    CHECK(tape::hal::is_valid(f.frame));
    char buf[96];
    const std::size_t n = format_candump_line(f, buf, sizeof buf);
    CHECK(n > 0);
    LogFrame g;
    CHECK(parse_candump_line(std::string_view(buf, n), g, &why));
    CHECK(g.frame.id == f.frame.id && g.frame.dlc == f.frame.dlc &&
          std::memcmp(g.frame.data, f.frame.data, f.frame.dlc) == 0);
    CHECK(g.timestamp / 1000 == f.timestamp / 1000);  // the log keeps microseconds
    RxTransfer t;
    const RxStatus st = rx->accept(f.frame, t);
    if (st == RxStatus::Complete) decode_payload(t);
    rx->expire(f.timestamp);
    CHECK(rx->stats().frame_outcomes() == rx->stats().frames);
    CHECK(rx->sessions_in_use() <= Reassembler::kMaxSessions);
  }
  return 0;
}
