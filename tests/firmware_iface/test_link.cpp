// The vehicle link's wire format (VEHICLE_LINK.md): golden bytes, round trips, and every check a
// decoder makes; the socket transport on a Unix datagram pair and over UDP on loopback.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "tape/fi/link/protocol.h"
#include "tape/fi/link/socket.h"
#include "tape/rt/alloc_guard.h"

namespace lk = tape::fi::link;
using tape::planner::Occupancy;
using tape::planner::VoxelChange;

namespace {

std::uint8_t buf[lk::kMaxDatagram];

lk::DecodeError header_of(const std::uint8_t* d, std::size_t n, lk::Header* h) { return lk::decode_header(d, n, h); }

}  // namespace

TEST(LinkProtocol, PoseGoldenBytes) {
  lk::Pose p;
  p.time_ns = 0x0102030405060708;
  p.position[0] = 1.0;   // 0x3FF0000000000000
  p.position[1] = -2.0;  // 0xC000000000000000
  p.position[2] = 0.5;   // 0x3FE0000000000000
  p.step = lk::Step::kLocal;
  p.step_seq = 7;
  p.changes_total = 300;
  const std::size_t n = lk::encode(p, 0x11223344, buf, sizeof buf);
  ASSERT_EQ(n, 64u);
  const std::uint8_t head[16] = {'T', 'A', 'P', 'E', 7, 3, 0, 0, 0x44, 0x33, 0x22, 0x11, 48, 0, 0, 0};
  EXPECT_EQ(std::memcmp(buf, head, 16), 0);
  const std::uint8_t body[48] = {8, 7, 6, 5, 4, 3, 2, 1,                    // time
                                 0, 0, 0, 0, 0, 0, 0xF0, 0x3F,              // x
                                 0, 0, 0, 0, 0, 0, 0, 0xC0,                 // y
                                 0, 0, 0, 0, 0, 0, 0xE0, 0x3F,              // z
                                 2, 0, 0, 0, 7, 0, 0, 0,                    // step, reserved, seq
                                 0x2C, 1, 0, 0, 0, 0, 0, 0};                // changes_total
  EXPECT_EQ(std::memcmp(buf + 16, body, 48), 0);
  lk::Header h;
  ASSERT_EQ(header_of(buf, n, &h), lk::DecodeError::kOk);
  EXPECT_EQ(h.type, lk::MsgType::kPose);
  EXPECT_EQ(h.seq, 0x11223344u);
  lk::Pose q;
  ASSERT_EQ(lk::decode(buf + 16, h.payload, &q), lk::DecodeError::kOk);
  EXPECT_EQ(q.time_ns, p.time_ns);
  EXPECT_EQ(q.position[1], -2.0);
  EXPECT_EQ(q.step, lk::Step::kLocal);
  EXPECT_EQ(q.changes_total, 300u);
}

TEST(LinkProtocol, HeaderChecks) {
  lk::Bye b;
  const std::size_t n = lk::encode(b, 1, buf, sizeof buf);
  lk::Header h;
  EXPECT_EQ(header_of(buf, 15, &h), lk::DecodeError::kShort);
  EXPECT_EQ(header_of(buf, n + 1, &h), lk::DecodeError::kBadLength);  // a byte more than the header says
  EXPECT_EQ(header_of(buf, n - 1, &h), lk::DecodeError::kBadLength);
  std::uint8_t c[64];
  std::memcpy(c, buf, n);
  c[0] = 'X';
  EXPECT_EQ(header_of(c, n, &h), lk::DecodeError::kBadMagic);
  std::memcpy(c, buf, n);
  c[4] = 6;  // version 6's Output was 8 bytes shorter
  EXPECT_EQ(header_of(c, n, &h), lk::DecodeError::kBadVersion);
  c[4] = 8;
  EXPECT_EQ(header_of(c, n, &h), lk::DecodeError::kBadVersion);
  std::memcpy(c, buf, n);
  c[5] = 0;
  EXPECT_EQ(header_of(c, n, &h), lk::DecodeError::kBadType);
  c[5] = 10;
  EXPECT_EQ(header_of(c, n, &h), lk::DecodeError::kBadType);
  std::memcpy(c, buf, n);
  c[6] = 1;  // flags are reserved
  EXPECT_EQ(header_of(c, n, &h), lk::DecodeError::kBadValue);
  std::memcpy(c, buf, n);
  c[12] = 200;  // payload length lies
  EXPECT_EQ(header_of(c, n, &h), lk::DecodeError::kBadLength);
}

TEST(LinkProtocol, PayloadChecks) {
  lk::Pose p;
  std::size_t n = lk::encode(p, 1, buf, sizeof buf);
  lk::Pose q;
  EXPECT_EQ(lk::decode(buf + 16, n - 17, &q), lk::DecodeError::kBadLength);
  buf[16 + 32] = 3;  // step out of range
  EXPECT_EQ(lk::decode(buf + 16, n - 16, &q), lk::DecodeError::kBadValue);
  buf[16 + 32] = 0;
  buf[16 + 33] = 1;  // reserved byte
  EXPECT_EQ(lk::decode(buf + 16, n - 16, &q), lk::DecodeError::kBadValue);
  p.position[2] = std::numeric_limits<double>::quiet_NaN();
  n = lk::encode(p, 1, buf, sizeof buf);
  EXPECT_EQ(lk::decode(buf + 16, n - 16, &q), lk::DecodeError::kBadValue);
  p.position[2] = std::numeric_limits<double>::infinity();
  n = lk::encode(p, 1, buf, sizeof buf);
  EXPECT_EQ(lk::decode(buf + 16, n - 16, &q), lk::DecodeError::kBadValue);
  p.position[2] = 0;
  p.time_ns = -1;
  n = lk::encode(p, 1, buf, sizeof buf);
  EXPECT_EQ(lk::decode(buf + 16, n - 16, &q), lk::DecodeError::kBadValue);

  lk::Hello hello;
  hello.mode = 0x80;
  n = lk::encode(hello, 1, buf, sizeof buf);
  lk::Hello hq;
  EXPECT_EQ(lk::decode(buf + 16, n - 16, &hq), lk::DecodeError::kBadValue);
  hello.mode = lk::kModeLockstep;
  hello.mission.planner_kind = 7;
  n = lk::encode(hello, 1, buf, sizeof buf);
  EXPECT_EQ(lk::decode(buf + 16, n - 16, &hq), lk::DecodeError::kBadValue);
  hello.mission.planner_kind = 1;
  hello.mission.tether_reserve = 0.125;
  hello.mission.max_sorties = 2;
  n = lk::encode(hello, 1, buf, sizeof buf);
  ASSERT_EQ(n, 16 + lk::kHelloPayload);
  ASSERT_EQ(lk::decode(buf + 16, n - 16, &hq), lk::DecodeError::kOk);
  EXPECT_EQ(hq.mission.tether_reserve, 0.125);
  EXPECT_EQ(hq.mission.max_sorties, 2u);
  double reserve_at_144 = 0;  // the offsets of VEHICLE_LINK.md
  std::uint32_t sorties_at_152 = 0;
  std::memcpy(&reserve_at_144, buf + 16 + 144, 8);
  std::memcpy(&sorties_at_152, buf + 16 + 152, 4);
  EXPECT_EQ(reserve_at_144, 0.125);
  EXPECT_EQ(sorties_at_152, 2u);
  buf[16 + 156] = 1;  // the reserved bytes after the sorties
  EXPECT_EQ(lk::decode(buf + 16, n - 16, &hq), lk::DecodeError::kBadValue);
  hello.mission.tether_reserve = std::numeric_limits<double>::quiet_NaN();
  n = lk::encode(hello, 1, buf, sizeof buf);
  EXPECT_EQ(lk::decode(buf + 16, n - 16, &hq), lk::DecodeError::kBadValue);

  lk::HistRequest hr;
  hr.what = 0;
  n = lk::encode(hr, 1, buf, sizeof buf);
  lk::HistRequest hrq;
  EXPECT_EQ(lk::decode(buf + 16, n - 16, &hrq), lk::DecodeError::kBadValue);
}

TEST(LinkProtocol, MapChangesBoundsAndRoundTrip) {
  static VoxelChange in[lk::kMaxChangesPerBatch], out[lk::kMaxChangesPerBatch];
  for (std::size_t i = 0; i < lk::kMaxChangesPerBatch; ++i)
    in[i] = VoxelChange{static_cast<std::int32_t>(i), -static_cast<std::int32_t>(i), 7, static_cast<Occupancy>(i % 3)};
  lk::MapChanges m;
  m.first_index = 1234567890123ull;
  m.count = lk::kMaxChangesPerBatch;
  const std::size_t n = lk::encode(m, in, 5, buf, sizeof buf);
  ASSERT_EQ(n, lk::map_changes_size(lk::kMaxChangesPerBatch));
  lk::Header h;
  ASSERT_EQ(header_of(buf, n, &h), lk::DecodeError::kOk);
  lk::MapChanges q;
  ASSERT_EQ(lk::decode(buf + 16, h.payload, &q, out, lk::kMaxChangesPerBatch), lk::DecodeError::kOk);
  EXPECT_EQ(q.first_index, m.first_index);
  ASSERT_EQ(q.count, m.count);
  for (std::size_t i = 0; i < q.count; ++i) {
    ASSERT_EQ(out[i].x, in[i].x);
    ASSERT_EQ(out[i].y, in[i].y);
    ASSERT_EQ(out[i].state, in[i].state);
  }
  // One more than the bound is refused by the encoder; a forged count by the decoder.
  m.count = lk::kMaxChangesPerBatch + 1;
  EXPECT_EQ(lk::encode(m, in, 5, buf, sizeof buf), 0u);
  m.count = 2;
  std::size_t n2 = lk::encode(m, in, 5, buf, sizeof buf);
  buf[16 + 8] = 0xFF;  // count 0x10FF (little-endian low byte)
  buf[16 + 9] = 0x10;
  EXPECT_EQ(lk::decode(buf + 16, n2 - 16, &q, out, lk::kMaxChangesPerBatch), lk::DecodeError::kBadCount);
  buf[16 + 8] = 3;  // count 3 but two changes follow
  buf[16 + 9] = 0;
  EXPECT_EQ(lk::decode(buf + 16, n2 - 16, &q, out, lk::kMaxChangesPerBatch), lk::DecodeError::kBadLength);
  n2 = lk::encode(m, in, 5, buf, sizeof buf);
  buf[16 + 16 + 12] = 3;  // occupancy 3 does not exist
  EXPECT_EQ(lk::decode(buf + 16, n2 - 16, &q, out, lk::kMaxChangesPerBatch), lk::DecodeError::kBadValue);
}

TEST(LinkProtocol, OutputRoundTripAndBounds) {
  static lk::Output o, q;
  o.step_seq = 9;
  o.cycle = lk::Step::kGlobal;
  o.state = 1;
  o.reason = 4;
  o.chosen = 2;
  o.replanned = true;
  o.device = 1;
  o.changes_received = 100;
  o.changes_consumed = 90;
  o.tether_length = 12.25;
  o.diag.option_chosen[4] = 77;
  o.diag.contacts_max = 3;
  o.diag.sorties = 2;
  o.diag.predictions_pruned = 5;
  o.diag.goals_unreachable = 6;
  o.diag.tight_retraces = 7;
  o.diag.margin_starts = 11;  // a value no other field holds
  o.diag.stand_ins = 12;      // … nor this one
  o.diag.frontier_capped_cycles = 8;
  o.diag.clusters_dropped_max = 9;
  o.diag.frontier_overflow_max = 10;
  o.setpoint_count = lk::kMaxSetpoints;
  for (std::size_t i = 0; i < lk::kMaxSetpoints; ++i) o.setpoints[i][0] = 0.1 * static_cast<double>(i);
  const std::size_t n = lk::encode(o, 3, buf, sizeof buf);
  ASSERT_EQ(n, lk::output_size(lk::kMaxSetpoints));
  lk::Header h;
  ASSERT_EQ(header_of(buf, n, &h), lk::DecodeError::kOk);
  ASSERT_EQ(lk::decode(buf + 16, h.payload, &q), lk::DecodeError::kOk);
  EXPECT_EQ(q.step_seq, 9u);
  EXPECT_EQ(q.reason, 4);
  EXPECT_TRUE(q.replanned);
  EXPECT_FALSE(q.have_goal);
  EXPECT_EQ(q.diag.option_chosen[4], 77u);
  EXPECT_EQ(q.diag.sorties, 2u);
  EXPECT_EQ(q.diag.predictions_pruned, 5u);
  EXPECT_EQ(q.diag.goals_unreachable, 6u);
  EXPECT_EQ(q.diag.tight_retraces, 7u);
  EXPECT_EQ(q.diag.margin_starts, 11u);
  EXPECT_EQ(q.diag.stand_ins, 12u);
  EXPECT_EQ(q.diag.frontier_capped_cycles, 8u);
  EXPECT_EQ(q.diag.clusters_dropped_max, 9u);
  EXPECT_EQ(q.diag.frontier_overflow_max, 10u);
  std::uint64_t capped_at_288 = 0;  // the offsets of VEHICLE_LINK.md
  std::uint32_t dropped_at_296 = 0, overflow_at_300 = 0, contacts_at_304 = 0;
  std::uint64_t margin_at_308 = 0, stand_ins_at_316 = 0;
  std::memcpy(&capped_at_288, buf + 16 + 288, 8);
  std::memcpy(&dropped_at_296, buf + 16 + 296, 4);
  std::memcpy(&overflow_at_300, buf + 16 + 300, 4);
  std::memcpy(&contacts_at_304, buf + 16 + 304, 4);
  std::memcpy(&margin_at_308, buf + 16 + 308, 8);
  std::memcpy(&stand_ins_at_316, buf + 16 + 316, 8);
  EXPECT_EQ(capped_at_288, 8u);
  EXPECT_EQ(dropped_at_296, 9u);
  EXPECT_EQ(overflow_at_300, 10u);
  EXPECT_EQ(contacts_at_304, 3u);
  EXPECT_EQ(margin_at_308, 11u);
  EXPECT_EQ(stand_ins_at_316, 12u);
  EXPECT_EQ(q.diag.contacts_max, 3u);
  EXPECT_EQ(q.setpoints[255][0], o.setpoints[255][0]);  // bit for bit
  o.changes_consumed = 101;  // more taken than received: impossible
  const std::size_t n2 = lk::encode(o, 3, buf, sizeof buf);
  EXPECT_EQ(lk::decode(buf + 16, n2 - 16, &q), lk::DecodeError::kBadValue);
  o.setpoint_count = lk::kMaxSetpoints + 1;
  EXPECT_EQ(lk::encode(o, 3, buf, sizeof buf), 0u);
}

TEST(LinkProtocol, HelloAckStringsMustBeTerminated) {
  lk::HelloAck a;
  std::snprintf(a.reason, sizeof a.reason, "map.resolution: fc 0.25, vehicle 0.2");
  const std::size_t n = lk::encode(a, 1, buf, sizeof buf);
  lk::HelloAck q;
  ASSERT_EQ(lk::decode(buf + 16, n - 16, &q), lk::DecodeError::kOk);
  EXPECT_STREQ(q.reason, a.reason);
  std::memset(buf + 16 + 8, 'x', lk::kReasonLen);  // no NUL inside the field
  EXPECT_EQ(lk::decode(buf + 16, n - 16, &q), lk::DecodeError::kBadValue);
}

TEST(LinkProtocol, CodecDoesNotAllocate) {
  static lk::Output o, q;
  static VoxelChange ch[64];
  tape::rt::AllocGuard g;
  for (int i = 0; i < 1000; ++i) {
    lk::Header h;
    std::size_t n = lk::encode(o, static_cast<std::uint32_t>(i), buf, sizeof buf);
    lk::decode_header(buf, n, &h);
    lk::decode(buf + 16, h.payload, &q);
    lk::MapChanges m;
    m.count = 64;
    n = lk::encode(m, ch, 1, buf, sizeof buf);
    lk::decode(buf + 16, n - 16, &m, ch, 64);
  }
  EXPECT_EQ(g.allocations(), 0u);
}

TEST(LinkSocket, AddressesParseOrSayWhy) {
  lk::LinkAddress a;
  char err[200];
  EXPECT_TRUE(lk::parse_address("udp:127.0.0.1:14650", &a, err, sizeof err));
  EXPECT_EQ(a.port, 14650);
  EXPECT_TRUE(lk::parse_address("udp:localhost:1", &a, err, sizeof err));
  EXPECT_STREQ(a.host, "127.0.0.1");
  EXPECT_TRUE(lk::parse_address("unix:/tmp/x.sock", &a, err, sizeof err));
  EXPECT_EQ(a.transport, lk::Transport::kUnix);
  EXPECT_FALSE(lk::parse_address("udp:host.example:5", &a, err, sizeof err));
  EXPECT_NE(std::strstr(err, "not a dotted IPv4 address"), nullptr) << err;
  EXPECT_FALSE(lk::parse_address("udp:127.0.0.1:0", &a, err, sizeof err));
  EXPECT_NE(std::strstr(err, "port must be 1..65535"), nullptr) << err;
  EXPECT_FALSE(lk::parse_address("udp:127.0.0.1:99999", &a, err, sizeof err));
  EXPECT_FALSE(lk::parse_address("udp:127.0.0.1", &a, err, sizeof err));
  EXPECT_FALSE(lk::parse_address("tcp:1.2.3.4:5", &a, err, sizeof err));
  EXPECT_NE(std::strstr(err, "expected udp:HOST:PORT or unix:PATH"), nullptr) << err;
  EXPECT_FALSE(lk::parse_address("unix:", &a, err, sizeof err));
  EXPECT_FALSE(lk::parse_address(("unix:/" + std::string(120, 'a')).c_str(), &a, err, sizeof err));
}

namespace {

void exchange(const char* address) {
  lk::LinkAddress a;
  char err[200];
  ASSERT_TRUE(lk::parse_address(address, &a, err, sizeof err)) << err;
  lk::LinkSocket server, client;
  ASSERT_TRUE(server.open_server(a, err, sizeof err)) << err;
  ASSERT_TRUE(client.open_client(a, err, sizeof err)) << err;
  lk::Bye b;
  const std::size_t n = lk::encode(b, 42, buf, sizeof buf);
  ASSERT_TRUE(client.send(buf, n, client.server()));
  ASSERT_TRUE(server.wait_readable(2000));
  std::uint8_t in[lk::kMaxDatagram + 1];
  std::size_t got = 0;
  lk::PeerAddr from;
  ASSERT_TRUE(server.receive(in, sizeof in, &got, &from));
  ASSERT_EQ(got, n);
  lk::Header h;
  ASSERT_EQ(lk::decode_header(in, got, &h), lk::DecodeError::kOk);
  EXPECT_EQ(h.seq, 42u);
  // The answer goes back to whoever asked.
  ASSERT_TRUE(server.send(buf, n, from));
  ASSERT_TRUE(client.wait_readable(2000));
  ASSERT_TRUE(client.receive(in, sizeof in, &got, nullptr));
  EXPECT_EQ(got, n);
  EXPECT_FALSE(client.receive(in, sizeof in, &got, nullptr));  // never blocks
  // A datagram bigger than the buffer reports its real size, so it can be dropped.
  static std::uint8_t big[lk::kMaxDatagram + 100];
  ASSERT_TRUE(client.send(big, sizeof big, client.server()));
  ASSERT_TRUE(server.wait_readable(2000));
  ASSERT_TRUE(server.receive(in, sizeof in, &got, &from));
  EXPECT_EQ(got, sizeof big);
}

}  // namespace

TEST(LinkSocket, UnixDatagrams) {
  const std::string path = "/tmp/tape-test-link-" + std::to_string(getpid()) + ".sock";
  exchange(("unix:" + path).c_str());
  EXPECT_NE(access(path.c_str(), F_OK), 0) << "the server removes its socket file";
}

TEST(LinkSocket, UdpLoopback) {
  const std::string a = "udp:127.0.0.1:" + std::to_string(40000 + getpid() % 20000);  // apart from parallel runs
  exchange(a.c_str());
}

TEST(LinkSocket, UnixClientWithoutServerSaysSo) {
  lk::LinkAddress a;
  char err[200];
  ASSERT_TRUE(lk::parse_address("unix:/tmp/tape-test-no-such-server.sock", &a, err, sizeof err));
  lk::LinkSocket client;
  EXPECT_FALSE(client.open_client(a, err, sizeof err));
  EXPECT_NE(std::strstr(err, "no tape-fc there"), nullptr) << err;
}

TEST(LinkSocket, ServerRefusesToReplaceAFile) {
  const std::string path = "/tmp/tape-test-plain-" + std::to_string(getpid());
  FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_TRUE(f);
  std::fclose(f);
  lk::LinkAddress a;
  char err[200];
  ASSERT_TRUE(lk::parse_address(("unix:" + path).c_str(), &a, err, sizeof err));
  lk::LinkSocket server;
  EXPECT_FALSE(server.open_server(a, err, sizeof err));
  EXPECT_NE(std::strstr(err, "exists and is not a socket"), nullptr) << err;
  std::remove(path.c_str());
}
