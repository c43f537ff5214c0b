// tape-fc's loop in-process: the FlightCore's rows driven on a simulated clock, the spool and ESC
// emulators on a SimBus, the vehicle link in memory, a synthetic room revealed around the drone.
// The allocation guard is held around whole missions (lock-step and free-running), including bad
// datagrams, histogram requests (by signal and by link), the end of the session and the shutdown.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include "tape/fi/fc/core.h"
#include "tape/fi/fc/executive.h"
#include "tape/fi/link/socket.h"
#include "tape/hal/sim/can_bus.h"
#include "tape/hil/can_emulators.h"
#include "tape/rt/alloc_guard.h"

namespace lk = tape::fi::link;
using namespace tape;
using namespace tape::fi::fc;
using planner::Vec3;

namespace {

// Datagrams in memory, one ring per direction (fixed slots: nothing allocates after set-up).
class MemLink {
 public:
  static constexpr std::size_t kSlots = 64;
  struct Ring {
    struct Slot {
      std::uint8_t data[lk::kMaxDatagram];
      std::size_t len;
      lk::PeerAddr from;
    };
    Slot slot[kSlots];
    std::size_t head = 0, tail = 0;
    bool push(const std::uint8_t* d, std::size_t n, const lk::PeerAddr& from) {
      if (tail - head == kSlots || n > lk::kMaxDatagram) return false;
      Slot& s = slot[tail++ % kSlots];
      std::memcpy(s.data, d, n);
      s.len = n;
      s.from = from;
      return true;
    }
    bool pop(std::uint8_t* d, std::size_t cap, std::size_t* n, lk::PeerAddr* from) {
      if (head == tail) return false;
      Slot& s = slot[head++ % kSlots];
      std::memcpy(d, s.data, s.len < cap ? s.len : cap);
      *n = s.len;
      if (from) *from = s.from;
      return true;
    }
  };
  // The fc's side of it.
  class FcSide final : public lk::LinkIo {
   public:
    explicit FcSide(MemLink& m) : m_(m) {}
    bool receive(std::uint8_t* buf, std::size_t cap, std::size_t* len, lk::PeerAddr* from) override {
      return m_.to_fc.pop(buf, cap, len, from);
    }
    bool send(const std::uint8_t* buf, std::size_t len, const lk::PeerAddr& to) override {
      return (to == m_.vehicle || to == m_.intruder) && m_.to_vehicle.push(buf, len, m_.fc);
    }

   private:
    MemLink& m_;
  };
  MemLink() {
    vehicle.len = 1;
    vehicle.bytes[0] = 'V';
    intruder.len = 1;
    intruder.bytes[0] = 'I';
    fc.len = 1;
    fc.bytes[0] = 'F';
  }
  Ring to_fc, to_vehicle;
  lk::PeerAddr vehicle, intruder, fc;
};

// A 11 × 5 × 3 m room with a pillar; everything else in V is rock.
constexpr double kRes = 0.25;
bool solid(const Vec3& p) {
  const bool inside = p.x() > -1.5 && p.x() < 9.5 && std::abs(p.y()) < 2.5 && p.z() > -0.5 && p.z() < 2.5;
  const bool pillar = p.x() > 4 && p.x() < 5 && std::abs(p.y() - 0.5) < 0.5;
  return !inside || pillar;
}

FcConfig room_config(LinkMode mode) {
  FcConfig c;
  c.link_mode = mode;
  c.link_address = "unix:/unused";
  c.volume.lo = Vec3(-2, -3, -1);
  c.volume.hi = Vec3(10, 3, 3);
  c.resolution = kRes;
  c.robot_radius = 0.5;
  c.home = Vec3(0, 0, 1);
  c.l_max = 40;
  c.seed = 5;
  c.histograms = "/tmp/tape-test-fc-core-" + std::to_string(getpid()) + ".json";
  c.status_period_s = 5;
  return c;
}

// The vehicle: a holonomic point following the setpoints; a sensor that reveals the voxels
// within 3.5 m (no occlusion) once each.
struct Vehicle {
  Vec3 pos{0, 0, 1};
  std::vector<Vec3> setpoints;
  std::vector<std::uint8_t> seen;
  planner::GridGeometry grid;
  std::vector<planner::VoxelChange> pending;
  std::uint64_t sent = 0;
  double distance = 0;

  void init(const planner::GridGeometry& g) {
    grid = g;
    seen.assign(g.voxel_count(), 0);
    pending.reserve(g.voxel_count());
    setpoints.reserve(lk::kMaxSetpoints);
  }
  void sense() {
    const int r = static_cast<int>(3.5 / kRes);
    int cx, cy, cz;
    grid.voxel_of(pos, &cx, &cy, &cz);
    for (int z = cz - r; z <= cz + r; ++z)
      for (int y = cy - r; y <= cy + r; ++y)
        for (int x = cx - r; x <= cx + r; ++x) {
          if (!grid.in_bounds(x, y, z) || (x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz) > r * r) continue;
          const std::uint32_t i = grid.index(x, y, z);
          if (seen[i]) continue;
          seen[i] = 1;
          pending.push_back({x, y, z, solid(grid.center(x, y, z)) ? planner::Occupancy::kOccupied : planner::Occupancy::kFree});
        }
  }
  void fly(double dt) {
    double left = 1.0 * dt;
    std::size_t i = 1;
    while (left > 0 && i < setpoints.size()) {
      const Vec3 d = setpoints[i] - pos;
      const double n = d.norm();
      if (n <= left) {
        distance += n;
        pos = setpoints[i++];
        left -= n;
      } else {
        pos += d * (left / n);
        distance += left;
        left = 0;
      }
    }
  }
};

struct Rig {
  hal::SimBus bus{11};
  hal::SimCanBus* ours = nullptr;
  std::unique_ptr<hil::SpoolEmulator> spool;
  std::vector<std::unique_ptr<hil::EscEmulator>> escs;
  std::unique_ptr<MemLink> link = std::make_unique<MemLink>();
  MemLink::FcSide fc_side{*link};
  std::unique_ptr<FlightCore> core = std::make_unique<FlightCore>();
  Vehicle v;
  std::uint8_t tx[lk::kMaxDatagram];
  std::uint8_t rx[lk::kMaxDatagram + 1];
  lk::Output out;
  std::uint32_t seq = 1;
  std::uint64_t hist_replies = 0;
  std::string hist_json;  // reserved before the guard

  bool init(LinkMode mode, std::string* err) {
    ours = bus.add_node("fc");
    spool = std::make_unique<hil::SpoolEmulator>(*bus.add_node("spool"), hil::SpoolEmuConfig{});
    for (std::uint8_t i = 0; i < 4; ++i) {
      hil::EscEmuConfig ec;
      ec.node_id = static_cast<std::uint8_t>(30 + i);
      ec.esc_index = i;
      escs.push_back(std::make_unique<hil::EscEmulator>(*bus.add_node("esc"), ec));
    }
    if (!core->init(room_config(mode), ours, err)) return false;
    core->set_link(&fc_side);
    v.init(core->explorer().map().grid());
    hist_json.reserve(lk::kMaxHistJson);
    return true;
  }
  void send(std::size_t n, const lk::PeerAddr& from) { ASSERT_TRUE(link->to_fc.push(tx, n, from)); }
  void devices(rt::Nanos t) {
    bus.advance(t);
    spool->step(t, 0.0);  // a slack tether: the spool follows the planner's model
    for (auto& e : escs) e->step(t);
  }
  void row(FcRow r, rt::Nanos t, std::uint64_t cycle = 0) { core->run(r, rt::Tick{cycle, t, t}); }
  // Everything waiting for the vehicle; the last Output (if any) in `out`.
  int drain() {
    int outputs = 0;
    std::size_t n = 0;
    while (link->to_vehicle.pop(rx, sizeof rx, &n, nullptr)) {
      lk::Header h;
      EXPECT_EQ(lk::decode_header(rx, n, &h), lk::DecodeError::kOk);
      if (h.type == lk::MsgType::kOutput) {
        EXPECT_EQ(lk::decode(rx + lk::kHeaderSize, h.payload, &out), lk::DecodeError::kOk);
        ++outputs;
      } else if (h.type == lk::MsgType::kHist) {
        lk::Hist m;
        const char* json = nullptr;
        EXPECT_EQ(lk::decode(rx + lk::kHeaderSize, h.payload, &m, &json), lk::DecodeError::kOk);
        hist_json.assign(json, m.length);  // fits the reserved capacity
        ++hist_replies;
      }
    }
    return outputs;
  }
  void adopt_setpoints() {
    v.setpoints.clear();
    for (std::size_t i = 0; i < out.setpoint_count; ++i)
      v.setpoints.push_back(Vec3(out.setpoints[i][0], out.setpoints[i][1], out.setpoints[i][2]));
  }
  // Sends the changes not yet sent, in batches.
  void send_changes() {
    while (v.sent < v.pending.size()) {
      const std::size_t k = std::min<std::size_t>(lk::kMaxChangesPerBatch, v.pending.size() - v.sent);
      lk::MapChanges m;
      m.first_index = v.sent;
      m.count = static_cast<std::uint16_t>(k);
      send(lk::encode(m, v.pending.data() + v.sent, seq++, tx, sizeof tx), link->vehicle);
      v.sent += k;
    }
  }
};

std::string read_file(const std::string& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST(FcCore, LockstepMissionWithDevicesNoHeap) {
  ASSERT_TRUE(rt::alloc_hooks_linked());
  auto rig = std::make_unique<Rig>();
  std::string err;
  ASSERT_TRUE(rig->init(LinkMode::kLockstep, &err)) << err;
  Rig& r = *rig;

  lk::Hello hello;
  hello.mode = lk::kModeLockstep | lk::kModeCheckMission;
  hello.mission = mission_digest(room_config(LinkMode::kLockstep));
  rt::AllocGuard guard;
  r.send(lk::encode(hello, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
  r.row(kRowLink, 0);
  EXPECT_TRUE(r.core->session_open());

  const rt::Nanos ms = rt::kMillisecond;
  const rt::Nanos local_period = kTasks[kRowLocal].period;
  rt::Nanos next_global = 0, next_local = 0;
  std::uint32_t step = 0;
  bool done = false;
  rt::Nanos t = 0;
  for (; t < 150 * rt::kSecond && !done; t += ms) {
    r.devices(t);
    if (t % (2 * ms) == 0) r.row(kRowCan, t);
    if (t % (100 * ms) == 0) r.row(kRowTelemetry, t);
    if (t == 2 * rt::kSecond) r.core->request_histograms();  // SIGUSR1
    if (t == 3 * rt::kSecond) {
      lk::HistRequest hr;
      r.send(lk::encode(hr, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
    }
    if (t == 4 * rt::kSecond) {
      // Bad datagrams: garbage, a stranger's step, a forged count. Each is counted and dropped.
      const std::uint8_t junk[20] = {'n', 'o', 'p', 'e'};
      ASSERT_TRUE(r.link->to_fc.push(junk, sizeof junk, r.link->vehicle));
      lk::Pose p;
      p.step = lk::Step::kLocal;
      p.step_seq = 99999;
      ASSERT_TRUE(r.link->to_fc.push(r.tx, lk::encode(p, r.seq++, r.tx, sizeof r.tx), r.link->intruder));
      lk::MapChanges m;
      m.count = 1;
      const std::size_t n = lk::encode(m, r.v.pending.data(), r.seq++, r.tx, sizeof r.tx);
      r.tx[lk::kHeaderSize + 8] = 0xFF;
      r.tx[lk::kHeaderSize + 9] = 0xFF;
      ASSERT_TRUE(r.link->to_fc.push(r.tx, n, r.link->vehicle));
    }
    if (t % (20 * ms) == 0) r.v.fly(0.020);
    for (int which = 0; which < 2; ++which) {
      const bool global = which == 0;
      rt::Nanos& next = global ? next_global : next_local;
      if (t < next) continue;
      next += global ? 100 * ms : local_period;
      if (global) {
        r.v.sense();
        r.send_changes();
      }
      lk::Pose p;
      p.time_ns = t;
      for (int k = 0; k < 3; ++k) p.position[k] = r.v.pos[k];
      p.step = global ? lk::Step::kGlobal : lk::Step::kLocal;
      p.step_seq = ++step;
      p.changes_total = r.v.sent;
      r.send(lk::encode(p, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
      r.row(kRowLink, t);
      ASSERT_GE(r.drain(), 1) << "t=" << t;
      ASSERT_EQ(r.out.status, lk::OutputStatus::kOk);
      ASSERT_EQ(r.out.step_seq, step);
      if (!global) r.adopt_setpoints();
      done = r.out.state == static_cast<std::uint8_t>(planner::MissionState::kDone);
    }
    r.row(kRowLink, t);
    r.drain();
  }
  lk::Bye bye;
  r.send(lk::encode(bye, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
  r.row(kRowLink, t);
  for (int i = 0; i < 3; ++i) {  // the Bye's histogram file: every thread's snapshot, then the file
    r.row(kRowLink, t + i * 100 * ms);
    r.row(kRowCan, t + i * 100 * ms);
    r.row(kRowTelemetry, t + i * 100 * ms);
  }
  r.drain();
  r.core->shutdown(t + 300 * ms, 20 * ms, false);  // after the rows above
  const std::uint64_t allocations = guard.allocations();
  EXPECT_EQ(allocations, 0u) << guard.describe();

  // The mission.
  EXPECT_TRUE(done) << "not done after " << rt::to_seconds(t) << " s";
  EXPECT_EQ(r.out.reason, static_cast<std::uint8_t>(planner::ReturnReason::kExplored));
  EXPECT_GT(r.v.distance, 8.0);
  EXPECT_EQ(r.out.device, 0) << "healthy devices ask for nothing";
  // The link: everything arrived, the three bad datagrams were dropped, the stranger told off.
  const LinkStats& ls = r.core->link_stats();
  EXPECT_EQ(ls.bad[static_cast<int>(lk::DecodeError::kBadMagic)], 1u);
  EXPECT_EQ(ls.bad[static_cast<int>(lk::DecodeError::kBadCount)], 1u);
  EXPECT_EQ(ls.no_session, 1u);
  EXPECT_EQ(ls.dropped(), 3u);
  EXPECT_EQ(ls.changes, r.v.sent);
  EXPECT_EQ(ls.change_gaps + ls.queue_full + ls.need_changes, 0u);
  EXPECT_EQ(ls.byes, 1u);
  EXPECT_FALSE(r.core->session_open());
  // The devices: commands at 50 Hz, every node heard.
  const fi::CanNode* can = r.core->can();
  ASSERT_NE(can, nullptr);
  EXPECT_GT(static_cast<double>(can->spool().commands), 15.0 * rt::to_seconds(t));
  EXPECT_EQ(can->health().action, fi::SafeAction::None) << can->health().reasons;
  EXPECT_EQ(can->nodes().online_count(t), 5u);
  // The shutdown held the spool: its last command is zero speed.
  EXPECT_TRUE(can->hold());
  for (int i = 0; i < 500; ++i) r.devices(t + i * ms);  // the frames queued since
  EXPECT_EQ(r.spool->commanded(), 0.0);
  // Histograms: SIGUSR1, the link request (file + reply), the Bye, the exit.
  EXPECT_GE(r.core->histogram_files(), 4u);
  EXPECT_EQ(r.hist_replies, 1u);
  const nlohmann::json reply = nlohmann::json::parse(r.hist_json);
  EXPECT_TRUE(reply["snapshot"].get<bool>());
  const nlohmann::json file = nlohmann::json::parse(read_file(room_config(LinkMode::kLockstep).histograms));
  ASSERT_EQ(file["rows"].size(), kRows);
  EXPECT_EQ(file["rows"][kRowLocal]["name"], "local");
  EXPECT_EQ(file["rows"][kRowLocal]["cycles"].get<std::uint64_t>(), r.out.diag.local_cycles);
  EXPECT_GT(file["rows"][kRowLocal]["runtime"]["p99_ns"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(file["rows"][kRowGlobal]["phases"].size(), 4u);
  EXPECT_EQ(file["planner"]["state"], "done");
  EXPECT_EQ(file["can"]["nodes_online"].get<int>(), 5);
  EXPECT_GE(r.core->status_lines(), 1u);
  std::remove(room_config(LinkMode::kLockstep).histograms.c_str());
}

TEST(FcCore, HelloChecks) {
  auto rig = std::make_unique<Rig>();
  std::string err;
  ASSERT_TRUE(rig->init(LinkMode::kLockstep, &err)) << err;
  Rig& r = *rig;
  auto hello = [&](std::uint8_t mode, const lk::MissionDigest& d, std::uint16_t vmin, std::uint16_t vmax,
                   const lk::PeerAddr& from) {
    lk::Hello h;
    h.mode = mode;
    h.mission = d;
    h.version_min = vmin;
    h.version_max = vmax;
    r.send(lk::encode(h, r.seq++, r.tx, sizeof r.tx), from);
    r.row(kRowLink, 0);
    std::size_t n = 0;
    EXPECT_TRUE(r.link->to_vehicle.pop(r.rx, sizeof r.rx, &n, nullptr));
    lk::Header hd;
    EXPECT_EQ(lk::decode_header(r.rx, n, &hd), lk::DecodeError::kOk);
    lk::HelloAck a;
    EXPECT_EQ(lk::decode(r.rx + lk::kHeaderSize, hd.payload, &a), lk::DecodeError::kOk);
    return a;
  };
  lk::MissionDigest d = mission_digest(room_config(LinkMode::kLockstep));
  lk::HelloAck a = hello(lk::kModeCheckMission, d, lk::kVersion, lk::kVersion, r.link->vehicle);
  EXPECT_EQ(a.status, lk::HelloStatus::kBadMode);
  EXPECT_STREQ(a.reason, "link.mode: fc lockstep, vehicle free");
  a = hello(lk::kModeLockstep, d, lk::kVersion + 1, lk::kVersion + 2, r.link->vehicle);
  EXPECT_EQ(a.status, lk::HelloStatus::kBadVersion);
  lk::MissionDigest other = d;
  other.resolution = 0.2;
  a = hello(lk::kModeLockstep | lk::kModeCheckMission, other, lk::kVersion, lk::kVersion, r.link->vehicle);
  EXPECT_EQ(a.status, lk::HelloStatus::kBadMission);
  EXPECT_STREQ(a.reason, "map.resolution: fc 0.25, vehicle 0.20000000000000001");
  a = hello(lk::kModeLockstep | lk::kModeCheckMission, d, lk::kVersion, lk::kVersion, r.link->vehicle);
  EXPECT_EQ(a.status, lk::HelloStatus::kOk);
  EXPECT_STREQ(a.software, kSoftware);
  a = hello(lk::kModeLockstep, d, lk::kVersion, lk::kVersion, r.link->intruder);
  EXPECT_EQ(a.status, lk::HelloStatus::kBusy);
  EXPECT_EQ(r.core->link_stats().refused, 4u);
}

TEST(FcCore, LockstepStepsAreIdempotentAndWaitForChanges) {
  auto rig = std::make_unique<Rig>();
  std::string err;
  ASSERT_TRUE(rig->init(LinkMode::kLockstep, &err)) << err;
  Rig& r = *rig;
  lk::Hello h;
  h.mode = lk::kModeLockstep;
  r.send(lk::encode(h, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
  r.row(kRowLink, 0);
  r.drain();
  r.v.sense();
  // A step that says 100 changes were sent before any arrived: tape-fc asks for them.
  lk::Pose p;
  p.step = lk::Step::kGlobal;
  p.step_seq = 1;
  p.changes_total = 100;
  for (int k = 0; k < 3; ++k) p.position[k] = r.v.pos[k];
  r.send(lk::encode(p, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
  r.row(kRowLink, 0);
  ASSERT_EQ(r.drain(), 1);
  EXPECT_EQ(r.out.status, lk::OutputStatus::kNeedChanges);
  EXPECT_EQ(r.out.changes_received, 0u);
  EXPECT_EQ(r.out.diag.global_cycles, 0u);
  // A batch out of order (a gap) is dropped; then the right one.
  lk::MapChanges m;
  m.first_index = 50;
  m.count = 50;
  r.send(lk::encode(m, r.v.pending.data() + 50, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
  m.first_index = 0;
  m.count = 100;
  r.send(lk::encode(m, r.v.pending.data(), r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
  m.first_index = 60;  // a repeat of what is there: dropped
  m.count = 10;
  r.send(lk::encode(m, r.v.pending.data() + 60, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
  r.send(lk::encode(p, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
  r.row(kRowLink, 0);
  ASSERT_EQ(r.drain(), 1);
  EXPECT_EQ(r.out.status, lk::OutputStatus::kOk);
  EXPECT_EQ(r.out.changes_received, 100u);
  EXPECT_EQ(r.out.changes_consumed, 100u);
  EXPECT_EQ(r.out.diag.global_cycles, 1u);
  // The same step again (our answer was lost): the same answer, the cycle does not run twice.
  r.send(lk::encode(p, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
  r.row(kRowLink, 0);
  ASSERT_EQ(r.drain(), 1);
  EXPECT_EQ(r.out.diag.global_cycles, 1u);
  EXPECT_EQ(r.core->link_stats().step_repeats, 1u);
  // An older step is stale.
  p.step_seq = 0;
  r.send(lk::encode(p, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
  r.row(kRowLink, 0);
  ASSERT_EQ(r.drain(), 1);
  EXPECT_EQ(r.out.status, lk::OutputStatus::kStale);
  const LinkStats& ls = r.core->link_stats();
  EXPECT_EQ(ls.change_gaps, 1u);
  EXPECT_EQ(ls.change_repeats, 1u);
  EXPECT_EQ(ls.need_changes, 1u);
}

TEST(FcCore, FreeRunningMissionNoHeap) {
  auto rig = std::make_unique<Rig>();
  std::string err;
  ASSERT_TRUE(rig->init(LinkMode::kFree, &err)) << err;
  Rig& r = *rig;
  rt::AllocGuard guard;
  lk::Hello h;
  r.send(lk::encode(h, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
  r.row(kRowLink, 0);
  r.drain();
  const rt::Nanos ms = rt::kMillisecond;
  bool done = false;
  std::uint64_t outputs = 0, gcycle = 0, lcycle = 0;
  rt::Nanos next_local = 0;
  rt::Nanos t = 0;
  for (; t < 150 * rt::kSecond && !done; t += ms) {
    r.devices(t);
    if (t % (2 * ms) == 0) r.row(kRowCan, t);
    if (t % (20 * ms) == 0) {
      r.v.fly(0.020);
      r.v.sense();
      r.send_changes();
      lk::Pose p;
      p.time_ns = t;
      for (int k = 0; k < 3; ++k) p.position[k] = r.v.pos[k];
      r.send(lk::encode(p, r.seq++, r.tx, sizeof r.tx), r.link->vehicle);
    }
    r.row(kRowLink, t);
    // tape-fc's own clock releases the planner rows.
    if (t % (100 * ms) == 0) r.core->run(kRowGlobal, rt::Tick{gcycle++, t, t});
    if (t >= next_local) {
      r.core->run(kRowLocal, rt::Tick{lcycle++, next_local, t});
      next_local += kTasks[kRowLocal].period;
    }
    if (t % (100 * ms) == 0) r.row(kRowTelemetry, t);
    const int n = r.drain();
    outputs += static_cast<std::uint64_t>(n);
    if (n) {
      r.adopt_setpoints();
      done = r.out.state == static_cast<std::uint8_t>(planner::MissionState::kDone);
    }
  }
  r.core->shutdown(t, 2 * ms, false);
  EXPECT_EQ(guard.allocations(), 0u) << guard.describe();
  EXPECT_TRUE(done) << "not done after " << rt::to_seconds(t) << " s";
  EXPECT_EQ(r.out.reason, static_cast<std::uint8_t>(planner::ReturnReason::kExplored));
  EXPECT_EQ(r.out.step_seq, 0u);
  EXPECT_GE(outputs, lcycle - 2) << "an output after every local cycle";
  EXPECT_EQ(r.core->link_stats().changes, r.v.sent);
  std::remove(room_config(LinkMode::kFree).histograms.c_str());
}

// The daemon's threads (the executive) and its socket: free-running, the planner rows on their
// own clock, Outputs after every local cycle, a histogram request answered from the snapshots of
// four threads, a clean stop. A few seconds of real time.
TEST(FcDaemon, ThreadsAndSocketFreeRunning) {
  FcConfig c = room_config(LinkMode::kFree);
  c.link_address = "unix:/tmp/tape-test-fc-daemon-" + std::to_string(getpid()) + ".sock";
  lk::LinkAddress a;
  char err[200];
  ASSERT_TRUE(lk::parse_address(c.link_address.c_str(), &a, err, sizeof err)) << err;
  lk::LinkSocket server, client;
  ASSERT_TRUE(server.open_server(a, err, sizeof err)) << err;
  ASSERT_TRUE(client.open_client(a, err, sizeof err)) << err;
  auto rig = std::make_unique<Rig>();
  std::string e;
  // The CAN devices on the simulated bus have no thread here: the CAN row is left out.
  ASSERT_TRUE(rig->core->init(c, nullptr, &e)) << e;
  FlightCore& core = *rig->core;
  core.set_link(&server);
  Executive exec;
  const std::uint32_t rows = (1u << kRows) - 1 - (1u << kRowCan);
  ASSERT_TRUE(exec.start(core, rows, false, false));
  EXPECT_EQ(exec.report().threads, 3u);
  std::uint8_t buf[lk::kMaxDatagram + 1];
  lk::Hello h;
  ASSERT_TRUE(client.send(buf, lk::encode(h, 1, buf, sizeof buf), client.server()));
  int outputs = 0, acks = 0, hists = 0;
  const rt::Nanos t0 = rt::monotonic_now();
  std::uint32_t seq = 2;
  bool asked = false;
  while (rt::monotonic_now() - t0 < 2 * rt::kSecond) {
    lk::Pose p;
    p.time_ns = rt::monotonic_now() - t0;
    p.position[2] = 1.0;
    client.send(buf, lk::encode(p, seq++, buf, sizeof buf), client.server());
    if (!asked && rt::monotonic_now() - t0 > rt::kSecond) {
      lk::HistRequest r;
      client.send(buf, lk::encode(r, seq++, buf, sizeof buf), client.server());
      asked = true;
    }
    if (!client.wait_readable(20)) continue;
    std::size_t n = 0;
    while (client.receive(buf, sizeof buf, &n, nullptr)) {
      lk::Header hd;
      ASSERT_EQ(lk::decode_header(buf, n, &hd), lk::DecodeError::kOk);
      outputs += hd.type == lk::MsgType::kOutput;
      acks += hd.type == lk::MsgType::kHelloAck;
      hists += hd.type == lk::MsgType::kHist;
    }
  }
  exec.stop();
  core.shutdown(rt::monotonic_now(), 2 * rt::kMillisecond, false);
  EXPECT_EQ(acks, 1);
  EXPECT_GE(outputs, 20) << "15 Hz for 2 s";
  EXPECT_EQ(hists, 1);
  EXPECT_GE(core.row_stats(kRowLocal).cycles(), 25u);
  EXPECT_GE(core.row_stats(kRowGlobal).cycles(), 17u);
  EXPECT_GE(core.row_stats(kRowLink).cycles(), 1000u);
  EXPECT_EQ(core.link_stats().dropped(), 0u);
  std::remove(c.histograms.c_str());
}
