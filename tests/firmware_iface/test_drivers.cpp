// The spool driver's control law and snag detector, the ESC bank's checks and the health policy,
// as units (the same reactions on the simulated bus with emulators are in tests/hil/test_can_rig).
#include <gtest/gtest.h>

#include <memory>

#include "tape/fi/can_node.h"
#include "tape/fi/device_health.h"
#include "tape/fi/esc_bank.h"
#include "tape/fi/spool.h"
#include "tape/hal/sim/can_bus.h"
#include "tape/rt/alloc_guard.h"

using namespace tape;
using namespace tape::fi;
using dronecan::ActuatorArrayCommand;
using dronecan::ActuatorCommand;
using dronecan::ActuatorStatus;

namespace {
constexpr rt::Nanos ms = rt::kMillisecond;
}

TEST(SpoolDriver, ControlLawTermsAndClamp) {
  SpoolConfig c;
  SpoolDriver d(c);
  ActuatorArrayCommand cmd;
  d.observe(0, 10.0);
  ASSERT_TRUE(d.command(0, false, cmd));
  EXPECT_EQ(cmd.commands[0].command_value, 0.0f) << "no status yet: no motion";
  d.on_status(ActuatorStatus{0, 9.0f, 5.0f, 0.0f, 127}, 1 * ms);
  d.observe(2 * ms, 10.0);
  ASSERT_TRUE(d.command(2 * ms, false, cmd)) << "a new status: answered at once";
  EXPECT_EQ(cmd.count, 1);
  EXPECT_EQ(cmd.commands[0].actuator_id, 0);
  EXPECT_EQ(cmd.commands[0].command_type, ActuatorCommand::kSpeed);
  EXPECT_NEAR(cmd.commands[0].command_value, 1.5 * 1.0, 1e-3) << "kp · (model − measured), tension at setpoint";
  EXPECT_EQ(d.state().command_status_time, 1 * ms);
  EXPECT_FALSE(d.command(3 * ms, false, cmd)) << "nothing new, period not over";
  d.on_status(ActuatorStatus{0, 10.0f, 25.0f, 0.0f, 127}, 4 * ms);
  d.observe(5 * ms, 10.0);
  ASSERT_TRUE(d.command(5 * ms, false, cmd));
  EXPECT_NEAR(cmd.commands[0].command_value, 0.05 * 20.0, 1e-3) << "too much tension: pay out";
  d.on_status(ActuatorStatus{0, 10.0f, 1.0f, 0.0f, 127}, 6 * ms);
  d.observe(7 * ms, 10.0);
  ASSERT_TRUE(d.command(7 * ms, false, cmd));
  EXPECT_NEAR(cmd.commands[0].command_value, -0.05 * 4.0, 1e-3) << "slack: rewind";
  d.on_status(ActuatorStatus{0, 0.0f, 5.0f, 0.0f, 127}, 8 * ms);
  d.observe(9 * ms, 10.0);
  ASSERT_TRUE(d.command(9 * ms, false, cmd));
  EXPECT_EQ(cmd.commands[0].command_value, 2.0f) << "clamped to max_speed";
  d.on_status(ActuatorStatus{0, 0.0f, 5.0f, 0.0f, 127}, 10 * ms);
  ASSERT_TRUE(d.command(11 * ms, true, cmd));
  EXPECT_EQ(cmd.commands[0].command_value, 0.0f) << "hold: speed 0";
  EXPECT_TRUE(d.state().holding);
  EXPECT_TRUE(d.command(11 * ms + c.command_period, false, cmd)) << "periodic without news";
  EXPECT_EQ(d.state().command_status_time, -1);
  d.on_status(ActuatorStatus{1, 50.0f, 5.0f, 0.0f, 127}, 12 * ms);
  EXPECT_EQ(d.state().paid_out, 0.0) << "another actuator's status is ignored";
}

TEST(SpoolDriver, FeedForwardFollowsTheModelRate) {
  SpoolDriver d;
  ActuatorArrayCommand cmd;
  for (rt::Nanos t = 0; t <= 2 * rt::kSecond; t += 10 * ms) {
    const double model = 5.0 + 0.5 * rt::to_seconds(t);  // 0.5 m/s
    d.on_status(ActuatorStatus{0, static_cast<float>(model), 5.0f, 0.5f, 127}, t);
    d.observe(t, model);
    d.command(t, false, cmd);
  }
  EXPECT_NEAR(cmd.commands[0].command_value, 0.5, 0.01);
}

TEST(SpoolDriver, ForceMode) {
  SpoolConfig c;
  c.mode = SpoolMode::Force;
  c.tension_setpoint = 7.0;
  SpoolDriver d(c);
  ActuatorArrayCommand cmd;
  d.on_status(ActuatorStatus{0, 1.0f, 5.0f, 0.0f, 127}, 0);
  d.observe(0, 1.0);
  ASSERT_TRUE(d.command(0, false, cmd));
  EXPECT_EQ(cmd.commands[0].command_type, ActuatorCommand::kForce);
  EXPECT_EQ(cmd.commands[0].command_value, 7.0f);
}

TEST(SpoolDriver, SnagNeedsASustainedDifferenceOnFreshData) {
  SpoolConfig c;  // 1 m for 2 s
  SpoolDriver d(c);
  rt::Nanos t = 0;
  auto run = [&](rt::Nanos until, float measured, double model, bool send = true) {
    for (; t < until; t += 10 * ms) {
      if (send) d.on_status(ActuatorStatus{0, measured, 5.0f, 0.0f, 127}, t);
      d.observe(t, model);
    }
  };
  run(rt::kSecond, 10.0f, 10.0);
  run(2500 * ms, 10.0f, 11.5);  // 1.5 m for 1.5 s: not yet
  EXPECT_FALSE(d.state().snag);
  run(3000 * ms, 10.0f, 10.2);  // back within: the timer restarts
  run(4900 * ms, 10.0f, 11.5);
  EXPECT_FALSE(d.state().snag);
  run(5200 * ms, 10.0f, 11.5);
  EXPECT_TRUE(d.state().snag);
  EXPECT_EQ(d.state().snags, 1u);
  run(6000 * ms, 10.0f, 10.7);  // within 1 m but above 0.5 m: stays (hysteresis)
  EXPECT_TRUE(d.state().snag);
  run(6100 * ms, 10.0f, 10.3);
  EXPECT_FALSE(d.state().snag);
  // Stale data freezes the timer: no status for 10 s with a large difference raises nothing.
  run(7000 * ms, 10.0f, 10.0);
  run(17000 * ms, 10.0f, 15.0, false);
  EXPECT_TRUE(d.state().stale);
  EXPECT_FALSE(d.state().snag);
}

TEST(SpoolDriver, ASpoolCatchingUpWithTheModelIsNoSnag) {
  // The model's length steps down 4 m (the string came off a contact); the spool reels in at
  // 1 m/s, so the difference stays above 1 m for 3 s, but it keeps closing.
  auto fly = [](double reel_in) {
    SpoolDriver d{SpoolConfig{}};
    double measured = 30.0;
    for (rt::Nanos t = 0; t < 10 * rt::kSecond; t += 10 * ms) {
      const double model = t < rt::kSecond ? 30.0 : 26.0;
      if (t >= rt::kSecond) measured = std::max(model, measured - reel_in * 0.01);
      d.on_status(ActuatorStatus{0, static_cast<float>(measured), 5.0f, 0.0f, 127}, t);
      d.observe(t, model);
    }
    return d.state().snags;
  };
  EXPECT_EQ(fly(1.0), 0u);
  EXPECT_EQ(fly(0.2), 1u);  // 0.4 m per 2 s: too slow to be catching up
  EXPECT_EQ(fly(0.0), 1u);  // not following at all (a jammed drum)
}

TEST(EscBank, Checks) {
  EscBankConfig c;
  EscBank b(c);
  dronecan::NodeMonitor nodes;
  EXPECT_EQ(b.index_of(31), 1);
  EXPECT_EQ(b.index_of(99), -1);
  EXPECT_FALSE(b.on_status(99, {}, 0)) << "not configured";
  for (rt::Nanos t = 0; t <= 10 * rt::kSecond; t += 50 * ms) {
    for (std::uint8_t i = 0; i < 4; ++i) {
      dronecan::EscStatus s{};
      s.temperature = i == 2 ? 380.0f : 310.0f;
      s.error_count = i == 1 ? static_cast<std::uint32_t>(t / (100 * ms)) : 3u;  // 10 per second
      s.esc_index = i;
      b.on_status(static_cast<std::uint8_t>(30 + i), s, t);
      nodes.on_transfer(static_cast<std::uint8_t>(30 + i), t);
    }
    b.update(t, nodes);
  }
  EXPECT_FALSE(b.esc(0).over_temperature);
  EXPECT_FALSE(b.esc(0).errors_rising);
  EXPECT_TRUE(b.esc(1).errors_rising);
  EXPECT_TRUE(b.esc(2).over_temperature);
  EXPECT_FALSE(b.any_stale());
  EXPECT_FALSE(b.any_offline());
  b.update(12500 * ms, nodes);
  EXPECT_TRUE(b.any_stale());
  EXPECT_FALSE(b.any_offline());
  b.update(13100 * ms, nodes);
  EXPECT_TRUE(b.any_offline());
  // An ESC that restarts (error count back to 0) is not "errors rising".
  EscBank r(c);
  r.on_status(30, dronecan::EscStatus{1000, 0, 0, 300, 0, 0, 0}, 0);
  r.on_status(30, dronecan::EscStatus{0, 0, 0, 300, 0, 0, 0}, 2 * rt::kSecond);
  r.update(2 * rt::kSecond, nodes);
  EXPECT_FALSE(r.esc(0).errors_rising);
}

TEST(HealthPolicy, TheTable) {
  HealthPolicy p;
  auto at = [](double s) { return rt::from_seconds(s); };
  {
    HealthSupervisor h(p);
    HealthInputs in;
    in.spool_offline = in.spool_stale = true;
    EXPECT_EQ(h.update(at(0), in).action, SafeAction::None) << "start-up grace";
    EXPECT_EQ(h.update(at(3), in).action, SafeAction::Hold);
    EXPECT_TRUE(h.health().spool_hold);
    EXPECT_EQ(h.health().escalate_at, at(8));
    EXPECT_EQ(h.update(at(7.9), in).action, SafeAction::Hold);
    EXPECT_EQ(h.update(at(8), in).action, SafeAction::ReturnHome);
    EXPECT_FALSE(h.health().spool_hold) << "the spool follows the model home";
    in = {};
    EXPECT_EQ(h.update(at(9), in).action, SafeAction::ReturnHome) << "latched";
    EXPECT_EQ(h.health().cause, health::kSpoolOffline | health::kSpoolStale);
    h.acknowledge();
    EXPECT_EQ(h.update(at(10), in).action, SafeAction::None);
    EXPECT_EQ(h.health().holds, 1u);
    EXPECT_EQ(h.health().return_homes, 1u);
  }
  for (auto set : {+[](HealthInputs& i) { i.esc_offline = true; }, +[](HealthInputs& i) { i.esc_stale = true; },
                   +[](HealthInputs& i) { i.esc_errors = true; }, +[](HealthInputs& i) { i.esc_over_temp = true; }}) {
    HealthSupervisor h(p);
    HealthInputs in;
    h.update(at(0), in);
    set(in);
    EXPECT_EQ(h.update(at(5), in).action, SafeAction::ReturnHome) << "ESC problems: at once";
  }
  {
    HealthSupervisor h(p);
    HealthInputs in;
    h.update(at(0), in);
    in.bus_off = in.spool_stale = in.esc_stale = true;  // everything silent: the bus's fault
    EXPECT_EQ(h.update(at(10), in).action, SafeAction::Hold);
    EXPECT_EQ(h.health().cause, health::kBusOff);
    in.bus_off = false;  // recovered, devices not heard again yet
    EXPECT_EQ(h.update(at(12), in).action, SafeAction::None) << "recovery grace";
    EXPECT_EQ(h.update(at(13.6), in).action, SafeAction::ReturnHome) << "still silent after the grace";
  }
  {
    HealthSupervisor h(p);
    HealthInputs in;
    h.update(at(0), in);
    in.bus_off = true;
    h.update(at(10), in);
    EXPECT_EQ(h.update(at(13), in).action, SafeAction::ReturnHome) << "bus-off for 3 s";
  }
  {
    HealthSupervisor h(p);
    HealthInputs in;
    h.update(at(0), in);
    in.snag = true;
    EXPECT_EQ(h.update(at(10), in).action, SafeAction::Hold);
    EXPECT_EQ(h.update(at(15), in).action, SafeAction::ReturnHome);
    EXPECT_EQ(h.health().cause, health::kSnag);
  }
  {
    HealthSupervisor h(p);
    HealthInputs in;
    h.update(at(0), in);
    in.bus_degraded = true;
    in.foreign_frames = 5;
    in.rx_errors = 2;
    in.tx_drops = 1;
    EXPECT_EQ(h.update(at(10), in).action, SafeAction::None);
    EXPECT_EQ(h.health().reasons, health::kBusDegraded | health::kForeignNode | health::kRxErrors | health::kTxDrops);
    in.bus_degraded = false;
    EXPECT_EQ(h.update(at(11.5), in).reasons, 0u) << "informational bits fade";
    EXPECT_EQ(h.health().foreign_frames, 5u);
  }
  for (std::uint32_t b = 0; b < static_cast<std::uint32_t>(health::kCount); ++b) EXPECT_NE(health::name(1u << b), nullptr);
  EXPECT_EQ(health::name(1u << health::kCount), nullptr);
}

TEST(CanNode, PublishesNodeStatusAtOneHertzAndCommandsWithoutAllocating) {
  auto bus = std::make_unique<hal::SimBus>();
  auto* ours = bus->add_node("tape");
  auto* peer = bus->add_node("peer");
  CanNodeConfig cfg;
  auto node = std::make_unique<CanNode>(*ours, cfg);
  dronecan::Reassembler rx;
  int statuses = 0, commands = 0;
  rt::AllocGuard guard;
  for (rt::Nanos t = 0; t < 10 * rt::kSecond; t += ms) {
    bus->advance(t);
    node->step(t, 10.0);
    hal::CanFrame f;
    while (peer->receive(f)) {
      dronecan::RxTransfer tr;
      if (rx.accept(f, tr) != dronecan::RxStatus::Complete) continue;
      statuses += tr.type == &dronecan::kNodeStatusType;
      commands += tr.type == &dronecan::kActuatorArrayCommandType;
      EXPECT_EQ(tr.source, cfg.node_id);
    }
  }
  EXPECT_EQ(guard.allocations(), 0u) << guard.describe();
  EXPECT_EQ(statuses, 10);
  EXPECT_EQ(commands, 500) << "50 Hz without statuses";
  EXPECT_EQ(node->health().action, SafeAction::ReturnHome) << "no ESCs on this bus (after the 3 s start-up grace)";
  EXPECT_TRUE(node->health().cause & health::kEscOffline);
  EXPECT_TRUE(node->health().reasons & health::kSpoolOffline);
}
