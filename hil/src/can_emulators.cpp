// DroneCAN device emulators (see tape/hil/can_emulators.h).
#include "tape/hil/can_emulators.h"

#include <cmath>

namespace tape::hil {

using namespace fi::dronecan;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr rt::Nanos kTxDeadline = 50 * rt::kMillisecond;

void publish_node_status(Transmitter& tx, hal::CanBus& bus, rt::Nanos now, rt::Nanos start, std::uint8_t health) {
  NodeStatus s;
  s.uptime_sec = static_cast<std::uint32_t>((now - start) / rt::kSecond);
  s.health = health;
  s.mode = NodeStatus::kModeOperational;
  std::uint8_t buf[8];
  std::size_t len = 0;
  encode(s, buf, sizeof buf, len);
  tx.publish(bus, kNodeStatusType, kPriorityLow, buf, len, now, now + kTxDeadline);
}
}  // namespace

// ---- spool ---------------------------------------------------------------------------------------

SpoolEmulator::SpoolEmulator(hal::CanBus& bus, const SpoolEmuConfig& cfg)
    : bus_(bus), cfg_(cfg), tx_(cfg.node_id), paid_out_(cfg.initial_paid_out) {}

double SpoolEmulator::measured() const {
  const double res = 2.0 * kPi * cfg_.drum_radius / cfg_.encoder_cpr;
  return std::round(paid_out_ / res) * res;
}

rt::Nanos SpoolEmulator::status_sent_before(rt::Nanos t) const {
  for (std::size_t i = sent_.size(); i-- > 0;)
    if (sent_[i] <= t) return sent_[i];
  return -1;
}

void SpoolEmulator::step(rt::Nanos now, double geometric_length) {
  if (!started_) {
    started_ = true;
    start_ = last_ = next_status_ = next_node_status_ = now;
  }
  bus_.poll(now);
  hal::CanFrame f;
  while (bus_.receive(f)) {
    RxTransfer t;
    if (dead_ || rx_.accept(f, t) != RxStatus::Complete || t.type != &kActuatorArrayCommandType) continue;
    ActuatorArrayCommand c;
    if (!decode(t.payload, t.len, c)) continue;
    for (std::size_t i = 0; i < c.count; ++i) {
      if (c.commands[i].actuator_id != cfg_.actuator_id || !std::isfinite(c.commands[i].command_value)) continue;
      command_ = static_cast<double>(c.commands[i].command_value);
      command_type_ = c.commands[i].command_type;
      last_command_ = t.last_timestamp;
      ++commands_;
    }
  }

  const double dt = rt::to_seconds(now - last_);
  last_ = now;
  if (dt > 0) {
    double target = 0.0;
    if (last_command_ >= 0 && now - last_command_ <= cfg_.command_timeout) {
      if (command_type_ == ActuatorCommand::kSpeed)
        target = command_;
      else if (command_type_ == ActuatorCommand::kForce)
        target = cfg_.force_gain * (tension_ - command_);  // too much tension: pay out
    }
    target = std::fmax(-cfg_.max_speed, std::fmin(cfg_.max_speed, target));
    double dv = (target - speed_) * (dt / (cfg_.motor_tau + dt));
    const double amax = cfg_.max_accel * dt;
    dv = std::fmax(-amax, std::fmin(amax, dv));
    speed_ = jammed_ ? 0.0 : speed_ + dv;
    paid_out_ += speed_ * dt;
    if (paid_out_ < 0.0) {
      paid_out_ = 0.0;
      speed_ = 0.0;
    }
  }
  tension_ = cfg_.k_tether * std::fmax(0.0, geometric_length - paid_out_) + cfg_.base_tension;

  if (dead_) return;
  if (now >= next_status_) {
    next_status_ += cfg_.status_period;
    if (next_status_ <= now) next_status_ = now + cfg_.status_period;
    if (!mute_status_) {
      ActuatorStatus s;
      s.actuator_id = cfg_.actuator_id;
      s.position = static_cast<float>(measured());
      s.force = static_cast<float>(tension_);
      s.speed = static_cast<float>(speed_);
      s.power_rating_pct = static_cast<std::uint8_t>(std::fmin(100.0, std::fabs(speed_) / cfg_.max_speed * 100.0));
      std::uint8_t buf[8];
      std::size_t len = 0;
      encode(s, buf, sizeof buf, len);
      if (tx_.publish(bus_, kActuatorStatusType, kPriorityMedium, buf, len, now, now + kTxDeadline)) {
        ++statuses_;
        sent_.push_overwrite(now);
      }
    }
  }
  if (now >= next_node_status_) {
    next_node_status_ += rt::kSecond;
    publish_node_status(tx_, bus_, now, start_, NodeStatus::kHealthOk);
  }
}

// ---- ESC -----------------------------------------------------------------------------------------

EscEmulator::EscEmulator(hal::CanBus& bus, const EscEmuConfig& cfg)
    : bus_(bus), cfg_(cfg), tx_(cfg.node_id), temp_(cfg.ambient) {}

void EscEmulator::step(rt::Nanos now) {
  if (!started_) {
    started_ = true;
    start_ = last_ = now;
    next_status_ = now + static_cast<rt::Nanos>(cfg_.phase) * rt::kMillisecond;
    next_node_status_ = now + static_cast<rt::Nanos>(cfg_.phase) * 7 * rt::kMillisecond;
  }
  bus_.poll(now);
  hal::CanFrame f;
  while (bus_.receive(f)) {
    RxTransfer t;
    if (dead_ || rx_.accept(f, t) != RxStatus::Complete || t.type != &kEscRawCommandType) continue;
    EscRawCommand c;
    if (!decode(t.payload, t.len, c) || cfg_.esc_index >= c.count) continue;
    // Bench use only: RawCommand −8192…8191 → 0…1.5 × hover rpm (negative: stop).
    bench_rpm_ = c.cmd[cfg_.esc_index] <= 0 ? 0.0 : 1.5 * cfg_.hover_rpm * c.cmd[cfg_.esc_index] / 8191.0;
    ++raw_commands_;
  }
  const double dt = rt::to_seconds(now - last_);
  last_ = now;
  const double ts = rt::to_seconds(now - start_);
  const double rpm = bench_rpm_ >= 0.0 ? bench_rpm_
                                       : cfg_.hover_rpm * (1.0 + 0.02 * std::sin(0.7 * ts + 1.3 * cfg_.phase));
  const double current = cfg_.hover_current * std::pow(rpm / cfg_.hover_rpm, 3.0);
  if (dt > 0) {
    const double steady = cfg_.ambient + cfg_.heat_per_amp * current + extra_heat_;
    temp_ += (steady - temp_) * (dt / (cfg_.thermal_tau + dt));
    errors_ += error_rate_ * dt;
  }
  if (dead_) return;
  if (now >= next_status_) {
    next_status_ += cfg_.telemetry_period;
    if (next_status_ <= now) next_status_ = now + cfg_.telemetry_period;
    EscStatus s;
    s.error_count = static_cast<std::uint32_t>(errors_);
    s.voltage = static_cast<float>(cfg_.supply_voltage - cfg_.internal_resistance * current);
    s.current = static_cast<float>(current);
    s.temperature = static_cast<float>(temp_);
    s.rpm = static_cast<std::int32_t>(std::lround(rpm));
    s.power_rating_pct = static_cast<std::uint8_t>(std::fmin(127.0, 100.0 * current / cfg_.max_current));
    s.esc_index = cfg_.esc_index;
    std::uint8_t buf[16];
    std::size_t len = 0;
    encode(s, buf, sizeof buf, len);
    if (tx_.publish(bus_, kEscStatusType, kPriorityMedium, buf, len, now, now + kTxDeadline)) ++statuses_;
  }
  if (now >= next_node_status_) {
    next_node_status_ += rt::kSecond;
    publish_node_status(tx_, bus_, now, start_, NodeStatus::kHealthOk);
  }
}

}  // namespace tape::hil
