// DroneCAN wire, codec and transport: golden vectors from shared/DRONECAN.md, round trips, and the
// reassembler's checks.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "tape/fi/dronecan/candump.h"
#include "tape/fi/dronecan/codec.h"
#include "tape/fi/dronecan/transport.h"
#include "tape/hal/sim/can_bus.h"
#include "tape/rt/alloc_guard.h"

using namespace tape;
using namespace tape::fi::dronecan;

namespace {
std::vector<hal::CanFrame> frames_of(const DataType& t, std::uint8_t src, std::uint8_t tid, const std::uint8_t* p,
                                     std::size_t len, std::uint8_t prio = 16) {
  std::vector<hal::CanFrame> v(Transmitter::frames_for(len));
  const std::size_t n = Transmitter::make_frames(message_id(prio, t.id, src), t.signature, tid, p, len, v);
  v.resize(n);
  return v;
}
std::vector<hal::CanFrame> esc_status_frames(std::uint8_t src, std::uint8_t tid, const EscStatus& m) {
  std::uint8_t buf[16];
  std::size_t len = 0;
  EXPECT_TRUE(encode(m, buf, sizeof buf, len));
  return frames_of(kEscStatusType, src, tid, buf, len);
}
std::string line_of(const hal::CanFrame& f) {
  LogFrame lf;
  std::snprintf(lf.iface, sizeof lf.iface, "vcan0");
  lf.frame = f;
  char buf[80];
  format_candump_line(lf, buf, sizeof buf);
  const std::string s = buf;
  return s.substr(s.find("vcan0 ") + 6);
}
}  // namespace

// ---- golden vectors ------------------------------------------------------------------------------

TEST(DroneCanWire, CrcCheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(crc_add(kCrcInit, reinterpret_cast<const std::uint8_t*>(s), 9), 0x29B1);
}

TEST(DroneCanWire, CrcSeedsAfterTheSignature) {
  EXPECT_EQ(crc_seed(kEscRawCommandType.signature), 0xE4B8);
  EXPECT_EQ(crc_seed(kEscStatusType.signature), 0x1591);
  EXPECT_EQ(crc_seed(kActuatorArrayCommandType.signature), 0x5E37);
  EXPECT_EQ(crc_seed(kActuatorStatusType.signature), 0x9A63);
  static_assert(crc_seed(0x217F5C87D7EC951Dull) == 0xE4B8, "constexpr");
}

TEST(DroneCanWire, RawCommandFrameFromTheSpec) {
  EscRawCommand cmd;
  cmd.count = 4;
  std::uint8_t buf[40];
  std::size_t len = 0;
  ASSERT_TRUE(encode(cmd, buf, sizeof buf, len));
  EXPECT_EQ(len, 7u);
  const auto f = frames_of(kEscRawCommandType, 10, 0, buf, len, 8);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].id, 0x0804060Au);
  EXPECT_EQ(line_of(f[0]), "0804060A#00000000000000C0");
}

TEST(DroneCanWire, CanIdLayouts) {
  const CanId m = parse_id(0x0804060A);
  EXPECT_EQ(m.kind, FrameKind::Message);
  EXPECT_EQ(m.priority, 8);
  EXPECT_EQ(m.type_id, 1030);
  EXPECT_EQ(m.source, 10);
  const std::uint32_t s = service_id(24, 55, true, 42, 100);
  const CanId sv = parse_id(s);
  EXPECT_EQ(sv.kind, FrameKind::Service);
  EXPECT_EQ(sv.priority, 24);
  EXPECT_EQ(sv.type_id, 55);
  EXPECT_TRUE(sv.request);
  EXPECT_EQ(sv.destination, 42);
  EXPECT_EQ(sv.source, 100);
  EXPECT_FALSE(parse_id(service_id(24, 55, false, 42, 100)).request);
  const CanId an = parse_id(anonymous_id(30, 0x1ABC, 1));
  EXPECT_EQ(an.kind, FrameKind::Anonymous);
  EXPECT_EQ(an.priority, 30);
  EXPECT_EQ(an.discriminator, 0x1ABC);
  EXPECT_EQ(an.type_id, 1);
  EXPECT_EQ(an.source, 0);
  const Tail t = parse_tail(make_tail(true, false, true, 29));
  EXPECT_TRUE(t.start);
  EXPECT_FALSE(t.end);
  EXPECT_TRUE(t.toggle);
  EXPECT_EQ(t.transfer_id, 29);
  EXPECT_EQ(make_tail(true, true, false, 0), 0xC0);
}

// ---- serialization -------------------------------------------------------------------------------

TEST(DroneCanCodec, BitOrderOfPartialBytes) {
  EscRawCommand c;
  c.count = 2;
  c.cmd[0] = 1;
  c.cmd[1] = -1;
  std::uint8_t b[8];
  std::size_t len;
  ASSERT_TRUE(encode(c, b, sizeof b, len));
  ASSERT_EQ(len, 4u);  // 28 bits
  // 1 → 00000001 000000; -1 → 11111111 111111 (low byte first, then the top 6 bits)
  EXPECT_EQ(b[0], 0x01);
  EXPECT_EQ(b[1], 0x03);
  EXPECT_EQ(b[2], 0xFF);
  EXPECT_EQ(b[3], 0xF0);
  NodeStatus ns;
  ns.uptime_sec = 0x01020304;
  ns.health = 2;
  ns.mode = 7;
  ns.sub_mode = 5;
  ns.vendor_specific_status_code = 0xBEEF;
  ASSERT_TRUE(encode(ns, b, sizeof b, len));
  const std::uint8_t want[7] = {0x04, 0x03, 0x02, 0x01, 0xBD, 0xEF, 0xBE};  // 10 111 101
  EXPECT_EQ(std::memcmp(b, want, 7), 0);
}

TEST(DroneCanCodec, Float16EdgeCases) {
  struct Case {
    float in;
    std::uint16_t half;
  };
  const Case cases[] = {
      {0.0f, 0x0000},        {-0.0f, 0x8000},       {1.0f, 0x3C00},        {-2.0f, 0xC000},
      {65504.0f, 0x7BFF},    {65519.0f, 0x7BFF},    {65520.0f, 0x7C00},    {0.5f, 0x3800},
      {5.9604645e-8f, 0x0001} /* 2^-24 */,            {2.9802322e-8f, 0x0000} /* 2^-25: tie to even */,
      {4.4703484e-8f, 0x0001} /* 1.5·2^-25 */,        {6.1035156e-5f, 0x0400} /* smallest normal */,
      {0.1f, 0x2E66},        {1.0009765625f, 0x3C01}, {1.00048828125f, 0x3C00} /* tie → even */,
      {1.00146484375f, 0x3C02} /* tie → even (up) */,
  };
  for (const Case& c : cases) EXPECT_EQ(float_to_half(c.in), c.half) << c.in;
  EXPECT_EQ(float_to_half(std::numeric_limits<float>::infinity()), 0x7C00);
  EXPECT_EQ(float_to_half(-std::numeric_limits<float>::infinity()), 0xFC00);
  EXPECT_EQ(float_to_half(std::nanf("")) & 0x7C00, 0x7C00);
  EXPECT_NE(float_to_half(std::nanf("")) & 0x03FF, 0);
  EXPECT_EQ(float_to_half_saturated(1e9f), 0x7BFF);
  EXPECT_EQ(float_to_half_saturated(-1e9f), 0xFBFF);
  EXPECT_EQ(float_to_half_saturated(std::numeric_limits<float>::infinity()), 0x7C00);
  // Every half survives half → float → half.
  for (std::uint32_t h = 0; h < 0x10000; ++h) {
    const float f = half_to_float(static_cast<std::uint16_t>(h));
    if (std::isnan(f)) continue;
    ASSERT_EQ(float_to_half(f), h) << h;
  }
  EXPECT_TRUE(std::isnan(half_to_float(0x7E00)));
  EXPECT_EQ(half_to_float(0x7BFF), 65504.0f);
  EXPECT_TRUE(std::signbit(half_to_float(0x8000)));
}

TEST(DroneCanCodec, RoundTripsOfEveryMessage) {
  std::uint8_t b[64];
  std::size_t len;
  NodeStatus ns{123456, 1, 2, 3, 4567}, ns2;
  ASSERT_TRUE(encode(ns, b, sizeof b, len));
  ASSERT_TRUE(decode(b, len, ns2));
  EXPECT_EQ(ns2.uptime_sec, 123456u);
  EXPECT_EQ(ns2.health, 1);
  EXPECT_EQ(ns2.mode, 2);
  EXPECT_EQ(ns2.sub_mode, 3);
  EXPECT_EQ(ns2.vendor_specific_status_code, 4567);

  for (std::uint8_t n = 0; n <= EscRawCommand::kMax; ++n) {
    EscRawCommand c, d;
    c.count = n;
    for (std::uint8_t i = 0; i < n; ++i) c.cmd[i] = static_cast<std::int16_t>(i * 821 - 8192);
    ASSERT_TRUE(encode(c, b, sizeof b, len));
    EXPECT_EQ(len, (n * 14u + 7) / 8);
    ASSERT_TRUE(decode(b, len, d)) << int(n);
    ASSERT_EQ(d.count, n);
    for (std::uint8_t i = 0; i < n; ++i) EXPECT_EQ(d.cmd[i], c.cmd[i]);
  }
  EscRawCommand big;
  big.count = 1;
  big.cmd[0] = 20000;  // saturated to int14
  ASSERT_TRUE(encode(big, b, sizeof b, len));
  EscRawCommand back;
  ASSERT_TRUE(decode(b, len, back));
  EXPECT_EQ(back.cmd[0], 8191);

  EscStatus es{0xDEADBEEF, 22.5f, -3.25f, 310.0f, -131072, 99, 31}, es2;
  ASSERT_TRUE(encode(es, b, sizeof b, len));
  EXPECT_EQ(len, 14u);
  ASSERT_TRUE(decode(b, len, es2));
  EXPECT_EQ(es2.error_count, 0xDEADBEEFu);
  EXPECT_EQ(es2.voltage, 22.5f);
  EXPECT_EQ(es2.current, -3.25f);
  EXPECT_EQ(es2.temperature, 310.0f);
  EXPECT_EQ(es2.rpm, -131072);
  EXPECT_EQ(es2.power_rating_pct, 99);
  EXPECT_EQ(es2.esc_index, 31);
  es.rpm = 200000;  // saturated to int18
  es.power_rating_pct = 200;
  encode(es, b, sizeof b, len);
  decode(b, len, es2);
  EXPECT_EQ(es2.rpm, 131071);
  EXPECT_EQ(es2.power_rating_pct, 127);

  ActuatorArrayCommand ac, ac2;
  ac.count = 15;
  for (std::uint8_t i = 0; i < 15; ++i) ac.commands[i] = {i, static_cast<std::uint8_t>(i % 5), 0.25f * i - 1.0f};
  ASSERT_TRUE(encode(ac, b, sizeof b, len));
  EXPECT_EQ(len, 60u);
  ASSERT_TRUE(decode(b, len, ac2));
  ASSERT_EQ(ac2.count, 15);
  for (std::uint8_t i = 0; i < 15; ++i) {
    EXPECT_EQ(ac2.commands[i].actuator_id, i);
    EXPECT_EQ(ac2.commands[i].command_type, i % 5);
    EXPECT_EQ(ac2.commands[i].command_value, 0.25f * i - 1.0f);
  }
  ac.count = 16;
  EXPECT_FALSE(encode(ac, b, sizeof b, len));

  ActuatorStatus as{7, 12.5f, 4.75f, -0.5f, 127}, as2;
  ASSERT_TRUE(encode(as, b, sizeof b, len));
  EXPECT_EQ(len, 8u);
  ASSERT_TRUE(decode(b, len, as2));
  EXPECT_EQ(as2.actuator_id, 7);
  EXPECT_EQ(as2.position, 12.5f);
  EXPECT_EQ(as2.force, 4.75f);
  EXPECT_EQ(as2.speed, -0.5f);
  EXPECT_EQ(as2.power_rating_pct, 127);
}

TEST(DroneCanCodec, DecodeRefusesLengthsThatDoNotFit) {
  const std::uint8_t z[64] = {};
  NodeStatus ns;
  EXPECT_FALSE(decode(z, 6, ns));
  EXPECT_FALSE(decode(z, 8, ns));
  EscStatus es;
  EXPECT_FALSE(decode(z, 13, es));
  ActuatorStatus as;
  EXPECT_FALSE(decode(z, 7, as));
  ActuatorArrayCommand ac;
  EXPECT_FALSE(decode(z, 5, ac));
  EXPECT_FALSE(decode(z, 64, ac));
  EXPECT_TRUE(decode(z, 0, ac));
  EscRawCommand rc;
  EXPECT_FALSE(decode(z, 36, rc));  // 20 items max
  EXPECT_FALSE(decode(z, 3, rc));   // 24 bits: one item would be 2 bytes, two 4 bytes
}

TEST(DroneCanCodec, TypeLookup) {
  EXPECT_EQ(find_message_type(1034), &kEscStatusType);
  EXPECT_EQ(find_message_type(999), nullptr);
  EXPECT_EQ(find_message_type("uavcan.protocol.NodeStatus"), &kNodeStatusType);
  EXPECT_EQ(find_message_type("NodeStatus"), &kNodeStatusType);
  EXPECT_EQ(find_message_type("esc.Status"), &kEscStatusType);
  EXPECT_EQ(find_message_type("actuator.Status"), &kActuatorStatusType);
  EXPECT_EQ(find_message_type("Status"), nullptr);
  EXPECT_EQ(find_message_type("tatus"), nullptr);
}

// ---- transport -----------------------------------------------------------------------------------

TEST(DroneCanTransport, MultiFrameEscStatus) {
  EscStatus m{5, 24.0f, 10.5f, 300.0f, 5000, 50, 2};
  auto f = esc_status_frames(20, 7, m);
  ASSERT_EQ(f.size(), 3u);  // 2 CRC + 14 payload = 16 bytes: 7 + 7 + 2
  EXPECT_EQ(f[0].dlc, 8);
  EXPECT_EQ(f[2].dlc, 3);
  EXPECT_EQ(f[0].data[7], make_tail(true, false, false, 7));
  EXPECT_EQ(f[1].data[7], make_tail(false, false, true, 7));
  EXPECT_EQ(f[2].data[2], make_tail(false, true, false, 7));
  Reassembler r;
  RxTransfer t;
  EXPECT_EQ(r.accept(f[0], t), RxStatus::Pending);
  EXPECT_EQ(r.accept(f[1], t), RxStatus::Pending);
  ASSERT_EQ(r.accept(f[2], t), RxStatus::Complete);
  EXPECT_EQ(t.type, &kEscStatusType);
  EXPECT_EQ(t.source, 20);
  EXPECT_EQ(t.transfer_id, 7);
  EXPECT_EQ(t.priority, 16);
  EscStatus back;
  ASSERT_TRUE(decode(t.payload, t.len, back));
  EXPECT_EQ(back.rpm, 5000);
  EXPECT_EQ(back.esc_index, 2);
  EXPECT_EQ(r.stats().frame_outcomes(), r.stats().frames);
}

TEST(DroneCanTransport, CorruptionIsCaughtByCrcOrToggle) {
  EscStatus m{5, 24.0f, 10.5f, 300.0f, 5000, 50, 2};
  for (int byte = 0; byte < 7; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      auto f = esc_status_frames(20, 1, m);
      f[1].data[byte] ^= static_cast<std::uint8_t>(1 << bit);
      Reassembler r;
      RxTransfer t;
      RxError e = RxError::None;
      r.accept(f[0], t, &e);
      r.accept(f[1], t, &e);
      EXPECT_EQ(r.accept(f[2], t, &e), RxStatus::Rejected);
      EXPECT_EQ(e, RxError::BadCrc);
    }
  }
  auto f = esc_status_frames(20, 1, m);
  Reassembler r;
  RxTransfer t;
  RxError e;
  r.accept(f[0], t, &e);
  EXPECT_EQ(r.accept(f[2], t, &e), RxStatus::Rejected) << "a lost middle frame breaks the toggle";
  EXPECT_EQ(e, RxError::BadToggle);
  EXPECT_EQ(r.accept(f[1], t, &e), RxStatus::Rejected);
  EXPECT_EQ(e, RxError::MissedStart);
  EXPECT_EQ(r.stats().bad_toggle, 1u);
  EXPECT_EQ(r.stats().missed_start, 1u);
}

TEST(DroneCanTransport, TransferIdChecks) {
  EscStatus m{};
  auto a = esc_status_frames(20, 3, m);
  auto b = esc_status_frames(20, 4, m);
  Reassembler r;
  RxTransfer t;
  RxError e;
  r.accept(a[0], t, &e);
  EXPECT_EQ(r.accept(b[1], t, &e), RxStatus::Rejected);
  EXPECT_EQ(e, RxError::UnexpectedTid);
  r.accept(a[1], t, &e);
  EXPECT_EQ(r.accept(a[2], t, &e), RxStatus::Complete) << "the wrong-TID frame did not spoil it";
  // The same transfer again: a duplicate.
  EXPECT_EQ(r.accept(a[0], t, &e), RxStatus::Rejected);
  EXPECT_EQ(e, RxError::UnexpectedTid);
  // After the transfer-ID timeout it is a new transfer.
  for (auto& f : a) f.timestamp = 3 * rt::kSecond;
  EXPECT_EQ(r.accept(a[0], t, &e), RxStatus::Pending);
}

TEST(DroneCanTransport, TimeoutsAndInterruptions) {
  EscStatus m{};
  auto a = esc_status_frames(20, 3, m);
  Reassembler r;
  RxTransfer t;
  RxError e;
  r.accept(a[0], t, &e);
  a[1].timestamp = 2 * rt::kSecond;
  EXPECT_EQ(r.accept(a[1], t, &e), RxStatus::Rejected);
  EXPECT_EQ(e, RxError::MissedStart);
  EXPECT_EQ(r.stats().timeouts, 1u);
  // A new start interrupts one in progress.
  auto b = esc_status_frames(20, 5, m);
  auto c = esc_status_frames(20, 6, m);
  r.accept(b[0], t, &e);
  r.accept(c[0], t, &e);
  r.accept(c[1], t, &e);
  EXPECT_EQ(r.accept(c[2], t, &e), RxStatus::Complete);
  EXPECT_EQ(r.stats().interrupted, 1u);
  // expire() abandons a stalled transfer and forgets idle sessions.
  auto d = esc_status_frames(21, 0, m);
  r.accept(d[0], t, &e);
  EXPECT_EQ(r.sessions_in_use(), 2u);
  r.expire(10 * rt::kSecond);
  EXPECT_EQ(r.stats().timeouts, 2u);
  EXPECT_EQ(r.sessions_in_use(), 0u);
}

TEST(DroneCanTransport, TooLongAndUnknownAndServices) {
  Reassembler r;
  RxTransfer t;
  RxError e;
  std::uint8_t p[70] = {};
  auto f = frames_of(kActuatorArrayCommandType, 30, 0, p, 64);  // 64 > 60 bytes max
  RxStatus s = RxStatus::Pending;
  for (auto& x : f) s = r.accept(x, t, &e);
  EXPECT_EQ(s, RxStatus::Rejected);
  EXPECT_EQ(r.stats().too_long, 1u);
  auto g = frames_of(kNodeStatusType, 30, 0, p, 7);
  g[0].id = message_id(16, 999, 30);
  EXPECT_EQ(r.accept(g[0], t, &e), RxStatus::Rejected);
  EXPECT_EQ(e, RxError::UnknownType);
  g[0].id = service_id(16, 1, true, 10, 30);
  EXPECT_EQ(r.accept(g[0], t, &e), RxStatus::Rejected);
  EXPECT_EQ(e, RxError::ServiceFrame);
  g[0].id = anonymous_id(16, 5, 1);
  EXPECT_EQ(r.accept(g[0], t, &e), RxStatus::Rejected);
  hal::CanFrame empty;
  empty.id = message_id(16, 341, 30);
  EXPECT_EQ(r.accept(empty, t, &e), RxStatus::Rejected);
  EXPECT_EQ(e, RxError::EmptyFrame);
  auto single_toggled = frames_of(kNodeStatusType, 31, 0, p, 7);
  single_toggled[0].data[7] |= 0x20;
  EXPECT_EQ(r.accept(single_toggled[0], t, &e), RxStatus::Rejected);
  EXPECT_EQ(e, RxError::BadToggle);
  EXPECT_EQ(r.stats().frame_outcomes(), r.stats().frames);
}

TEST(DroneCanTransport, InterleavedTransfersFromSeveralNodes) {
  Reassembler r;
  std::vector<std::vector<hal::CanFrame>> per_node;
  for (std::uint8_t n = 0; n < 6; ++n) {
    EscStatus m{n, 20.0f + n, 1.0f, 300.0f, 1000 * n, 10, n};
    per_node.push_back(esc_status_frames(static_cast<std::uint8_t>(40 + n), n, m));
    std::uint8_t as[8];
    std::size_t len;
    ActuatorStatus a{n, 1.0f * n, 2.0f, 0.0f, 127};
    encode(a, as, 8, len);
    for (auto& f : frames_of(kActuatorStatusType, static_cast<std::uint8_t>(40 + n), n, as, len)) per_node.back().push_back(f);
  }
  int esc = 0, act = 0;
  for (std::size_t k = 0; k < 5; ++k) {
    for (std::size_t n = 0; n < per_node.size(); ++n) {
      RxTransfer t;
      if (r.accept(per_node[n][k], t) != RxStatus::Complete) continue;
      if (t.type == &kEscStatusType) {
        EscStatus m;
        ASSERT_TRUE(decode(t.payload, t.len, m));
        EXPECT_EQ(m.esc_index, t.source - 40);
        ++esc;
      } else {
        ActuatorStatus m;
        ASSERT_TRUE(decode(t.payload, t.len, m));
        EXPECT_EQ(m.actuator_id, t.source - 40);
        ++act;
      }
    }
  }
  EXPECT_EQ(esc, 6);
  EXPECT_EQ(act, 6);
  EXPECT_EQ(r.stats().frame_errors(), 0u);
}

TEST(DroneCanTransport, SessionsRunOutInADefinedWay) {
  Reassembler r;
  RxTransfer t;
  RxError e = RxError::None;
  EscStatus m{};
  for (std::uint8_t n = 1; n <= Reassembler::kMaxSessions; ++n) EXPECT_EQ(r.accept(esc_status_frames(n, 0, m)[0], t, &e), RxStatus::Pending);
  EXPECT_EQ(r.accept(esc_status_frames(100, 0, m)[0], t, &e), RxStatus::Rejected);
  EXPECT_EQ(e, RxError::NoSession);
  // single-frame transfers still get through
  std::uint8_t p[7] = {};
  EXPECT_EQ(r.accept(frames_of(kNodeStatusType, 100, 0, p, 7)[0], t, &e), RxStatus::Complete);
  EXPECT_EQ(r.stats().frame_outcomes(), r.stats().frames);
}

TEST(DroneCanTransport, TransmitterOverTheSimBus) {
  auto bus = std::make_unique<hal::SimBus>();
  auto* a = bus->add_node("a");
  auto* b = bus->add_node("b");
  Transmitter tx(42);
  Reassembler r;
  int got = 0;
  rt::AllocGuard guard;
  for (int i = 0; i < 100; ++i) {
    const rt::Nanos now = i * rt::kMillisecond;
    EscStatus m{static_cast<std::uint32_t>(i), 24.0f, 1.0f, 300.0f, i, 10, 0};
    std::uint8_t buf[16];
    std::size_t len;
    encode(m, buf, sizeof buf, len);
    ASSERT_TRUE(tx.publish(*a, kEscStatusType, 16, buf, len, now, now + 100 * rt::kMillisecond));
    bus->advance(now + 900 * rt::kMicrosecond);
    hal::CanFrame f;
    while (b->receive(f)) {
      RxTransfer t;
      if (r.accept(f, t) == RxStatus::Complete) {
        EscStatus back;
        ASSERT_TRUE(decode(t.payload, t.len, back));
        EXPECT_EQ(back.error_count, static_cast<std::uint32_t>(i));
        EXPECT_EQ(t.transfer_id, i % 32);
        ++got;
      }
    }
  }
  EXPECT_EQ(guard.allocations(), 0u) << guard.describe();
  EXPECT_EQ(got, 100);
  EXPECT_EQ(tx.next_transfer_id(kEscStatusType.id), 100 % 32);
  EXPECT_EQ(tx.stats().frames, 300u);
}

// ---- candump lines ---------------------------------------------------------------------------------

TEST(Candump, ParsesAndFormats) {
  LogFrame f;
  const char* why = nullptr;
  ASSERT_TRUE(parse_candump_line("(1700000000.123456) vcan0 0804060A#00000000000000C0\r\n", f, &why)) << why;
  EXPECT_EQ(f.timestamp, 1700000000LL * rt::kSecond + 123456000);
  EXPECT_STREQ(f.iface, "vcan0");
  EXPECT_EQ(f.frame.id, 0x0804060Au);
  EXPECT_EQ(f.frame.dlc, 8);
  EXPECT_EQ(f.frame.data[7], 0xC0);
  char buf[80];
  ASSERT_GT(format_candump_line(f, buf, sizeof buf), 0u);
  EXPECT_STREQ(buf, "(1700000000.123456) vcan0 0804060A#00000000000000C0");
  ASSERT_TRUE(parse_candump_line("(0.5) can1 1F000001#", f, &why));
  EXPECT_EQ(f.frame.dlc, 0);
  EXPECT_EQ(f.timestamp, rt::kSecond / 2);
}

TEST(Candump, RefusesWhatIsNotAClassicExtendedDataFrame) {
  const char* bad[] = {
      "",
      "vcan0 0804060A#00",
      "(1.0 vcan0 0804060A#00",
      "(x.5) vcan0 0804060A#00",
      "(1.5) vcan0",
      "(1.5) vcan0 123#00",
      "(1.5) vcan0 0804060A#0",
      "(1.5) vcan0 0804060A#000000000000000000",
      "(1.5) vcan0 0804060A##100",
      "(1.5) vcan0 0804060A#R",
      "(1.5) vcan0 2000000A#0000",
      "(1.5) vcan0 4804060A#00",
      "(1.5) vcan0 0804060G#00",
      "(1.5) vcan0 0804060A#0G",
      "(1.5) vcan0 0804060A#00 trailing",
      "(1.5) a_very_long_interface 0804060A#00",
      "(99999999999.5) vcan0 0804060A#00",
  };
  {  // found by fuzz_candump: a NUL in the interface name cut the name when written back
    LogFrame f;
    const char* why = nullptr;
    const char nul[] = "(1.5) vc\0an0 0804060A#00";
    EXPECT_FALSE(parse_candump_line(std::string_view(nul, sizeof nul - 1), f, &why));
    EXPECT_STREQ(why, "interface name has a non-printable character");
  }
  for (const char* s : bad) {
    LogFrame f;
    const char* why = nullptr;
    EXPECT_FALSE(parse_candump_line(s, f, &why)) << s;
    EXPECT_NE(why, nullptr) << s;
  }
}
