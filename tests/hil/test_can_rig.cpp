// The CAN rig in lock-step: every health reaction on the simulated bus with the device emulators,
// the fault string, and long runs under frame loss and bus-off.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "tape/fi/dronecan/transport.h"
#include "tape/hil/can_rig.h"
#include "tape/rt/alloc_guard.h"

using namespace tape;
using fi::SafeAction;
namespace health = fi::health;

namespace {
constexpr rt::Nanos kStep = rt::kMillisecond;

// A drone that flies out and back: the model tether length between 5 and 25 m (≤ 0.52 m/s).
double flight(rt::Nanos t) { return 15.0 - 10.0 * std::cos(2.0 * 3.14159265358979 * rt::to_seconds(t) / 120.0); }

struct Flight {
  std::unique_ptr<hil::CanRig> rig;
  rt::Nanos t = 0;
  double model = 5.0;
  double geometric_offset = 0.0;
  bool freeze_on_hold = true;  // the planner holds position on Hold and ReturnHome
  explicit Flight(hil::CanRigConfig c = {}) {
    c.spool.initial_paid_out = flight(0);  // the drone takes off with the model's length paid out
    rig = std::make_unique<hil::CanRig>(c);
  }
  // Steps until `until` (absolute); calls on(state) every step.
  template <typename F>
  void until(rt::Nanos end, F&& on) {
    for (; t < end; t += kStep) {
      const auto& h = rig->state().health;
      if (!(freeze_on_hold && h.action != SafeAction::None)) model = flight(t);
      const auto& s = rig->step(t, model, model + geometric_offset);
      on(s);
    }
  }
  void until(rt::Nanos end) {
    until(end, [](const hil::CanRigState&) {});
  }
  const fi::DeviceHealth& health() const { return rig->state().health; }
};

// Steps until `pred` first holds (that step included) or until `end`; the time, or -1.
template <typename P>
rt::Nanos first_time(Flight& r, rt::Nanos end, P&& pred) {
  for (; r.t < end;) {
    bool hit = false;
    r.until(r.t + kStep, [&](const hil::CanRigState& s) { hit = pred(s); });
    if (hit) return r.t - kStep;
  }
  return -1;
}
}  // namespace

TEST(CanRig, NominalFlightKeepsTheTetherTautAndHealthy) {
  Flight r;
  double worst_err = 0, tension_sum = 0;
  int n = 0, unhealthy = 0;
  std::uint32_t reasons = 0;
  r.until(10 * rt::kSecond, [&](const hil::CanRigState& s) { unhealthy += s.health.action != SafeAction::None; });
  EXPECT_EQ(unhealthy, 0) << "the start-up grace covers the devices' first announcements";
  r.until(70 * rt::kSecond, [&](const hil::CanRigState& s) {
    unhealthy += s.health.action != SafeAction::None;
    reasons |= s.health.reasons;
    worst_err = std::fmax(worst_err, std::fabs(r.model - s.true_paid_out));
    tension_sum += s.true_tension;
    ++n;
  });
  const auto& s = r.rig->state();
  EXPECT_EQ(unhealthy, 0) << "reasons seen 0x" << std::hex << reasons;
  EXPECT_LT(worst_err, 0.25) << "paid-out follows the model";
  EXPECT_GT(tension_sum / n, 2.0) << "taut: above the slack drag";
  EXPECT_LT(tension_sum / n, 12.0);
  EXPECT_FALSE(s.spool.snag);
  EXPECT_EQ(s.health.reasons & ~health::kForeignNode, 0u);
  EXPECT_EQ(r.rig->node().rx_stats().frame_errors(), 0u);
  EXPECT_EQ(r.rig->node().nodes().online_count(r.t), 5u);  // spool + 4 ESCs
  EXPECT_GT(r.rig->node().escs().esc(3).statuses, 1000u);
  EXPECT_GT(r.rig->spool().commands_received(), 3000u);
  // Latency from the spool's status to our command: one 1 ms step plus the bus.
  EXPECT_GT(r.rig->status_to_command().count(), 3000u);
  EXPECT_LE(r.rig->status_to_command().max(), 2 * rt::kMillisecond);
}

TEST(CanRig, SpoolOfflineHoldsThenReturnsHome) {
  Flight r;
  r.until(20 * rt::kSecond);
  ASSERT_EQ(r.health().action, SafeAction::None);
  r.rig->spool().set_dead(true);
  const rt::Nanos hold = first_time(r, 40 * rt::kSecond, [](const auto& s) { return s.health.action == SafeAction::Hold; });
  ASSERT_GE(hold, 0);
  EXPECT_NEAR(rt::to_seconds(hold), 20.5, 0.05) << "stale status after 500 ms";
  EXPECT_TRUE(r.health().spool_hold);
  EXPECT_TRUE(r.health().reasons & health::kSpoolStale);
  EXPECT_FALSE(r.health().reasons & health::kSpoolOffline);
  r.until(23 * rt::kSecond + 100 * rt::kMillisecond);
  EXPECT_TRUE(r.health().reasons & health::kSpoolOffline) << "3 s of silence";
  EXPECT_EQ(r.health().action, SafeAction::Hold);
  Flight r2;
  r2.until(20 * rt::kSecond);
  r2.rig->spool().set_dead(true);
  bool held_at_zero = true;
  const rt::Nanos rth = first_time(r2, 40 * rt::kSecond, [&](const auto& s) {
    if (s.health.action == SafeAction::Hold && r2.rig->node().spool().command_time == r2.t)
      held_at_zero = held_at_zero && r2.rig->node().spool().command == 0.0;
    return s.health.action == SafeAction::ReturnHome;
  });
  EXPECT_TRUE(held_at_zero) << "Hold commands speed 0";
  EXPECT_NEAR(rt::to_seconds(rth), 25.5, 0.05) << "Hold for 5 s, then return home";
  EXPECT_TRUE(r2.health().cause & health::kSpoolOffline);
  r2.until(45 * rt::kSecond);
  EXPECT_EQ(r2.health().action, SafeAction::ReturnHome) << "latched";
  r2.rig->node().acknowledge_return_home();
  r2.until(46 * rt::kSecond);
  EXPECT_EQ(r2.health().action, SafeAction::ReturnHome) << "re-raised while the spool is still gone";
}

TEST(CanRig, StaleSpoolStatusHolds) {
  Flight r;
  r.until(20 * rt::kSecond);
  r.rig->spool().set_mute_status(true);  // NodeStatus keeps coming
  const rt::Nanos hold = first_time(r, 30 * rt::kSecond, [](const auto& s) { return s.health.action == SafeAction::Hold; });
  EXPECT_NEAR(rt::to_seconds(hold), 20.5, 0.05);
  EXPECT_TRUE(r.health().reasons & health::kSpoolStale);
  EXPECT_FALSE(r.health().reasons & health::kSpoolOffline);
  r.rig->spool().set_mute_status(false);  // back before 5 s: the hold clears, no return home
  const rt::Nanos clear = first_time(r, 35 * rt::kSecond, [](const auto& s) { return s.health.action == SafeAction::None; });
  EXPECT_GE(clear, 0);
  EXPECT_LT(rt::to_seconds(clear), 30.1);
  EXPECT_EQ(r.health().return_homes, 0u);
  EXPECT_EQ(r.health().holds, 1u);
}

TEST(CanRig, EscOfflineReturnsHome) {
  Flight r;
  r.until(10 * rt::kSecond);
  r.rig->esc(2).set_dead(true);
  const rt::Nanos rth = first_time(r, 20 * rt::kSecond, [](const auto& s) { return s.health.action == SafeAction::ReturnHome; });
  EXPECT_NEAR(rt::to_seconds(rth), 12.0, 0.06) << "esc.Status stale after 2 s";
  EXPECT_TRUE(r.health().cause & health::kEscStale);
  r.until(14 * rt::kSecond);
  EXPECT_TRUE(r.health().reasons & health::kEscOffline) << "node silent for 3 s";
  EXPECT_FALSE(r.rig->node().escs().esc(2).online);
  EXPECT_TRUE(r.rig->node().escs().esc(1).online);
}

TEST(CanRig, EscErrorCountRisingReturnsHome) {
  Flight r;
  r.until(10 * rt::kSecond);
  r.rig->esc(0).set_error_rate(10.0);  // 20 errors allowed per 5 s
  const rt::Nanos rth = first_time(r, 20 * rt::kSecond, [](const auto& s) { return s.health.action == SafeAction::ReturnHome; });
  ASSERT_GE(rth, 0);
  EXPECT_GT(rt::to_seconds(rth), 12.0);
  EXPECT_LT(rt::to_seconds(rth), 15.5);
  EXPECT_EQ(r.health().cause, health::kEscErrors);
  EXPECT_TRUE(r.rig->node().escs().esc(0).errors_rising);
  EXPECT_FALSE(r.rig->node().escs().esc(1).errors_rising);
}

TEST(CanRig, EscOverTemperatureReturnsHome) {
  Flight r;
  r.until(10 * rt::kSecond);
  const double t10 = r.rig->esc(3).temperature();
  r.rig->esc(3).set_over_temperature(120.0);
  const double steady = 298.15 + 1.5 * 8.0 + 120.0;  // ambient + heat·hover current + the fault
  const double expect = 10.0 - 30.0 * std::log(1.0 - (373.15 - t10) / (steady - t10));
  const rt::Nanos rth = first_time(r, 60 * rt::kSecond, [](const auto& s) { return s.health.action == SafeAction::ReturnHome; });
  ASSERT_GE(rth, 0);
  EXPECT_EQ(r.health().cause, health::kEscOverTemp);
  EXPECT_GT(r.rig->node().escs().esc(3).last.temperature, 373.15f);
  EXPECT_NEAR(rt::to_seconds(rth), expect, 0.5) << "first order, tau 30 s, from " << t10 << " K toward 430 K";
}

TEST(CanRig, ShortBusOffHoldsAndRecovers) {
  hil::CanRigConfig c;
  std::string err;
  ASSERT_TRUE(hil::parse_can_faults("busoff_at=20,busoff_for=2", c.faults, err)) << err;
  Flight r(c);
  r.until(20 * rt::kSecond);
  r.until(20 * rt::kSecond + 2 * kStep);
  EXPECT_EQ(r.health().action, SafeAction::Hold);
  EXPECT_TRUE(r.health().reasons & health::kBusOff);
  EXPECT_EQ(r.rig->state().bus_state, hal::ErrorState::BusOff);
  r.until(22 * rt::kSecond + 2 * kStep);
  EXPECT_EQ(r.rig->state().bus_state, hal::ErrorState::Active);
  r.until(30 * rt::kSecond);
  EXPECT_EQ(r.health().action, SafeAction::None) << r.health().reasons;
  EXPECT_EQ(r.health().return_homes, 0u);
  EXPECT_EQ(r.health().holds, 1u);
  EXPECT_EQ(r.rig->node().bus().stats().bus_off_count, 1u);
}

TEST(CanRig, LongBusOffReturnsHome) {
  hil::CanRigConfig c;
  std::string err;
  ASSERT_TRUE(hil::parse_can_faults("busoff_at=20,busoff_for=10", c.faults, err)) << err;
  Flight r(c);
  const rt::Nanos rth = first_time(r, 40 * rt::kSecond, [](const auto& s) { return s.health.action == SafeAction::ReturnHome; });
  EXPECT_NEAR(rt::to_seconds(rth), 23.0, 0.01) << "not recovered within 3 s";
  EXPECT_EQ(r.health().cause, health::kBusOff);
}

TEST(CanRig, SnagIsRaisedWhenPaidOutAndModelDisagree) {
  Flight r;
  r.until(20 * rt::kSecond);
  EXPECT_FALSE(r.rig->state().spool.snag);
  // The tether is caught on something the model does not know: the real path grows 3 m longer;
  // the tension rises, the spool pays out to relieve it, and paid-out leaves the model behind.
  r.geometric_offset = 3.0;
  const rt::Nanos snag = first_time(r, 40 * rt::kSecond, [](const auto& s) { return s.spool.snag; });
  ASSERT_GE(snag, 0);
  EXPECT_GT(rt::to_seconds(snag), 22.0);
  EXPECT_LT(rt::to_seconds(snag), 26.0);
  EXPECT_EQ(r.health().action, SafeAction::Hold);
  EXPECT_TRUE(r.health().cause & health::kSnag);
  const rt::Nanos rth = first_time(r, 40 * rt::kSecond, [](const auto& s) { return s.health.action == SafeAction::ReturnHome; });
  EXPECT_NEAR(rt::to_seconds(rth - snag), 5.0, 0.01);
  EXPECT_EQ(r.rig->node().spool().snags, 1u);
}

TEST(CanRig, JammedDrumIsASnag) {
  Flight r;
  r.until(30 * rt::kSecond);  // paying out at ~0.45 m/s
  r.rig->spool().set_jammed(true);
  const rt::Nanos snag = first_time(r, 40 * rt::kSecond, [](const auto& s) { return s.spool.snag; });
  ASSERT_GE(snag, 0);
  EXPECT_LT(rt::to_seconds(snag), 36.0);
}

TEST(CanRig, FramesFromUnconfiguredNodesAreIgnoredAndCounted) {
  Flight r;
  r.until(10 * rt::kSecond);
  // An impostor at node 77 claims to be a spool (actuator 0) reporting 999 m, and an ESC.
  hal::SimCanBus* rogue = r.rig->bus().add_node("rogue");
  ASSERT_NE(rogue, nullptr);
  fi::dronecan::Transmitter tx(77);
  int sent = 0;
  r.until(20 * rt::kSecond, [&](const hil::CanRigState& s) {
    if (r.t % (10 * rt::kMillisecond) == 0) {
      fi::dronecan::ActuatorStatus a{0, 999.0f, 500.0f, 0.0f, 127};
      std::uint8_t b[16];
      std::size_t len;
      fi::dronecan::encode(a, b, sizeof b, len);
      tx.publish(*rogue, fi::dronecan::kActuatorStatusType, 16, b, len, r.t, r.t + rt::kSecond);
      fi::dronecan::EscStatus e{1000, 10.0f, 50.0f, 500.0f, 1, 0, 0};
      fi::dronecan::encode(e, b, sizeof b, len);
      tx.publish(*rogue, fi::dronecan::kEscStatusType, 16, b, len, r.t, r.t + rt::kSecond);
      ++sent;
    }
    hal::CanFrame f;
    while (rogue->receive(f)) {
    }
    EXPECT_NE(s.health.action, SafeAction::ReturnHome);
    EXPECT_LT(s.spool.paid_out, 100.0) << "the impostor's numbers never reach the driver";
  });
  EXPECT_EQ(r.health().action, SafeAction::None);
  EXPECT_TRUE(r.health().reasons & health::kForeignNode);
  EXPECT_GE(r.rig->node().stats().foreign, static_cast<std::uint64_t>(2 * sent - 4));
  EXPECT_EQ(r.health().foreign_frames, r.rig->node().stats().foreign);
  r.until(22 * rt::kSecond);
  EXPECT_FALSE(r.health().reasons & health::kForeignNode) << "the bit fades after 1 s of quiet";
}

TEST(CanRig, BabblingNodeStarvesTheBusAndIsReported) {
  hil::CanRigConfig c;
  std::string err;
  ASSERT_TRUE(hil::parse_can_faults("babble=1,babble_at=10,babble_for=4", c.faults, err)) << err;
  Flight r(c);
  const rt::Nanos hold = first_time(r, 20 * rt::kSecond, [](const auto& s) { return s.health.action != SafeAction::None; });
  EXPECT_NEAR(rt::to_seconds(hold), 10.5, 0.05) << "spool status stale first";
  r.until(20 * rt::kSecond);
  EXPECT_EQ(r.health().action, SafeAction::ReturnHome) << "ESC telemetry lost for 2 s";
  EXPECT_TRUE(r.health().cause & health::kEscStale);
  EXPECT_GT(r.rig->node().bus().stats().tx_timeouts, 100u);
  EXPECT_GT(r.rig->bus().stats().babble_frames, 25000u);
}

TEST(CanRig, CorruptedFramesAreCaughtByTheTransport) {
  hil::CanRigConfig c;
  std::string err;
  ASSERT_TRUE(hil::parse_can_faults("corrupt=0.02,seed=3", c.faults, err)) << err;
  Flight r(c);
  double worst = 0;
  r.until(120 * rt::kSecond, [&](const hil::CanRigState& s) {
    if (s.spool.have_status) worst = std::fmax(worst, std::fabs(s.spool.paid_out - s.true_paid_out));
  });
  EXPECT_LT(worst, 0.1) << "no corrupted status reached the driver";
  const auto& rx = r.rig->node().rx_stats();
  EXPECT_GT(rx.bad_crc, 50u);
  EXPECT_EQ(rx.frame_outcomes(), rx.frames);
  EXPECT_EQ(r.health().return_homes, 0u);
  EXPECT_FALSE(r.rig->state().spool.snag);
  std::printf("corrupt=0.02 for 120 s: bus corrupted %llu receptions; ours: bad_crc %llu bad_toggle %llu "
              "unexpected_tid %llu missed_start %llu; spool emulator bad_crc %llu\n",
              static_cast<unsigned long long>(r.rig->bus().stats().corrupted),
              static_cast<unsigned long long>(rx.bad_crc), static_cast<unsigned long long>(rx.bad_toggle),
              static_cast<unsigned long long>(rx.unexpected_tid), static_cast<unsigned long long>(rx.missed_start),
              static_cast<unsigned long long>(r.rig->spool().rx_stats().bad_crc));
}

TEST(CanRig, SameSeedSameRun) {
  hil::CanRigConfig c;
  std::string err;
  ASSERT_TRUE(hil::parse_can_faults("loss=0.2,corrupt=0.01,jitter_us=300,seed=9", c.faults, err));
  auto trace = [&] {
    Flight r(c);
    double h = 0;
    r.until(20 * rt::kSecond, [&](const hil::CanRigState& s) { h = h * 1.000001 + s.spool.command + s.spool.paid_out; });
    return h;
  };
  EXPECT_EQ(trace(), trace());
}

TEST(CanFaults, ParsesAndRefusesWithOneLine) {
  hil::CanFaults f;
  std::string err;
  ASSERT_TRUE(hil::parse_can_faults("loss=0.3,corrupt=0.01,jitter_us=200,busoff_at=20,busoff_for=2,babble=0", f, err)) << err;
  EXPECT_EQ(f.loss, 0.3);
  EXPECT_EQ(f.corrupt, 0.01);
  EXPECT_EQ(f.jitter, 200 * rt::kMicrosecond);
  EXPECT_EQ(f.busoff_at, 20 * rt::kSecond);
  EXPECT_EQ(f.busoff_for, 2 * rt::kSecond);
  EXPECT_EQ(f.babble, 0.0);
  ASSERT_TRUE(hil::parse_can_faults("", f, err));
  ASSERT_TRUE(hil::parse_can_faults("busoff_node=esc2,busoff_at=1,seed=42", f, err));
  EXPECT_EQ(f.busoff_node, 4);
  EXPECT_EQ(f.seed, 42u);
  const char* bad[][2] = {
      {"loss=1.5", "--can-faults: loss=1.5: must be in [0, 1]"},
      {"loss=abc", "--can-faults: loss=abc: not a number"},
      {"loss=", "--can-faults: loss=: not a number"},
      {"los=0.1", "--can-faults: unknown key 'los'"},
      {"loss", "--can-faults: 'loss': expected key=value"},
      {"loss=0.1,,corrupt=0", "--can-faults: empty item"},
      {"jitter_us=-5", "--can-faults: jitter_us=-5: must be in"},
      {"busoff_for=2", "--can-faults: busoff_for given without busoff_at"},
      {"busoff_node=esc9", "--can-faults: busoff_node=esc9: must be ours, spool or escK"},
      {"seed=1.5", "--can-faults: seed=1.5: must be a whole number"},
      {"loss=nan", "--can-faults: loss=nan: not a number"},
  };
  for (auto& b : bad) {
    hil::CanFaults g;
    g.loss = 0.77;
    EXPECT_FALSE(hil::parse_can_faults(b[0], g, err)) << b[0];
    EXPECT_EQ(err.rfind(b[1], 0), 0u) << b[0] << " → " << err;
    EXPECT_EQ(err.find('\n'), std::string::npos);
    EXPECT_EQ(g.loss, 0.77) << "untouched on error";
  }
}

// ---- long runs --------------------------------------------------------------------------------------

namespace {
struct Outcome {
  std::uint64_t steps = 0, holds = 0, return_homes = 0, snags = 0;
  rt::Nanos hold_time = 0;
  double worst_len_err = 0;
  std::uint32_t reasons_seen = 0;
  std::uint64_t allocations = 0;
};

Outcome long_run(const char* faults, rt::Nanos duration, hil::CanRig** out_rig = nullptr,
                 std::unique_ptr<Flight>* keep = nullptr) {
  hil::CanRigConfig c;
  std::string err;
  EXPECT_TRUE(hil::parse_can_faults(faults, c.faults, err)) << err;
  auto r = std::make_unique<Flight>(c);
  Outcome o;
  rt::AllocGuard guard;
  r->until(duration, [&](const hil::CanRigState& s) {
    ++o.steps;
    if (s.health.action != SafeAction::None) o.hold_time += kStep;
    o.reasons_seen |= s.health.reasons;
    o.worst_len_err = std::fmax(o.worst_len_err, std::fabs(r->model - s.true_paid_out));
  });
  o.allocations = guard.allocations();
  o.holds = r->health().holds;
  o.return_homes = r->health().return_homes;
  o.snags = r->rig->node().spool().snags;
  if (out_rig) *out_rig = r->rig.get();
  if (keep) *keep = std::move(r);
  return o;
}

void print(const char* name, const Outcome& o, hil::CanRig& rig) {
  const auto& rx = rig.node().rx_stats();
  const auto& lat = rig.status_to_command();
  std::printf("%s: %llu steps, holds %llu (%.2f s), return_homes %llu, snags %llu, worst |model - paid_out| %.3f m, "
              "reasons seen 0x%x, allocations %llu\n"
              "  rx frames %llu transfers %llu errors %llu (missed_start %llu bad_toggle %llu bad_crc %llu timeouts %llu); "
              "status→command latency p50 %.3f ms p99 %.3f ms max %.3f ms (%llu)\n",
              name, static_cast<unsigned long long>(o.steps), static_cast<unsigned long long>(o.holds),
              rt::to_seconds(o.hold_time), static_cast<unsigned long long>(o.return_homes),
              static_cast<unsigned long long>(o.snags), o.worst_len_err, o.reasons_seen,
              static_cast<unsigned long long>(o.allocations), static_cast<unsigned long long>(rx.frames),
              static_cast<unsigned long long>(rx.transfers), static_cast<unsigned long long>(rx.frame_errors()),
              static_cast<unsigned long long>(rx.missed_start), static_cast<unsigned long long>(rx.bad_toggle),
              static_cast<unsigned long long>(rx.bad_crc), static_cast<unsigned long long>(rx.timeouts),
              static_cast<double>(lat.percentile(0.5)) / 1e6, static_cast<double>(lat.percentile(0.99)) / 1e6,
              static_cast<double>(lat.max()) / 1e6, static_cast<unsigned long long>(lat.count()));
}
}  // namespace

TEST(CanRigLong, TwoMinutesUnderThirtyPercentLossWithoutAllocation) {
  std::unique_ptr<Flight> keep;
  const Outcome o = long_run("loss=0.3,seed=1", 120 * rt::kSecond, nullptr, &keep);
  print("loss=0.3 for 120 s", o, *keep->rig);
  EXPECT_EQ(o.allocations, 0u);
  EXPECT_EQ(o.snags, 0u);
  EXPECT_EQ(o.return_homes, 0u);
}

TEST(CanRigLong, TenMinutesUnderThirtyPercentLoss) {
  std::unique_ptr<Flight> keep;
  const Outcome o = long_run("loss=0.3,jitter_us=200,seed=2", 600 * rt::kSecond, nullptr, &keep);
  print("loss=0.3,jitter_us=200 for 600 s", o, *keep->rig);
  EXPECT_EQ(o.allocations, 0u);
  EXPECT_EQ(o.snags, 0u) << "no snag false positives";
  EXPECT_EQ(o.return_homes, 0u);
  EXPECT_LT(o.worst_len_err, 0.5);
}

TEST(CanRigLong, TenMinutesWithBusOffAndRecovery) {
  std::unique_ptr<Flight> keep;
  const Outcome o = long_run("busoff_at=200,busoff_for=2,loss=0.05,seed=3", 600 * rt::kSecond, nullptr, &keep);
  print("busoff_at=200,busoff_for=2,loss=0.05 for 600 s", o, *keep->rig);
  EXPECT_EQ(o.allocations, 0u);
  EXPECT_EQ(o.holds, 1u);
  EXPECT_EQ(o.return_homes, 0u);
  EXPECT_EQ(o.snags, 0u);
  EXPECT_LT(rt::to_seconds(o.hold_time), 2.1);
}
