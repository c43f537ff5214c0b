// The tether spool driver (see tape/fi/spool.h).
#include "tape/fi/spool.h"

#include <cmath>

namespace tape::fi {

void SpoolDriver::on_status(const dronecan::ActuatorStatus& s, rt::Nanos t) {
  if (s.actuator_id != cfg_.actuator_id) return;
  if (!std::isfinite(s.position) || !std::isfinite(s.force)) return;  // a reading we cannot use
  state_.have_status = true;
  state_.paid_out = static_cast<double>(s.position);
  state_.tension = static_cast<double>(s.force);
  state_.speed = std::isfinite(s.speed) ? static_cast<double>(s.speed) : 0.0;
  state_.status_time = t;
  ++state_.statuses;
  fresh_ = true;
}

void SpoolDriver::observe(rt::Nanos now, double model_length) {
  if (have_model_ && now > prev_time_) {
    const double dt = rt::to_seconds(now - prev_time_);
    const double raw = (model_length - prev_model_) / dt;
    rate_ += dt / (cfg_.ff_tau + dt) * (raw - rate_);
  }
  have_model_ = true;
  prev_model_ = model_length;
  prev_time_ = now;
  state_.model_length = model_length;
  state_.stale = !state_.have_status || now - state_.status_time > cfg_.stale_after;
  if (state_.have_status) state_.length_error = model_length - state_.paid_out;

  const rt::Nanos dt = last_observe_ >= 0 && now > last_observe_ ? now - last_observe_ : 0;
  last_observe_ = now;
  if (state_.stale) return;  // the snag timer is frozen on old data
  const double err = std::fabs(state_.length_error);
  if (err > cfg_.snag_length) {
    if (snag_accum_ == 0 || err > snag_ref_) snag_ref_ = err;
    if (err < snag_ref_ - cfg_.snag_closing) {  // closing: the spool is catching up
      snag_ref_ = err;
      snag_accum_ = 0;
    }
    snag_accum_ += dt;
    if (!state_.snag && snag_accum_ > cfg_.snag_time) {
      state_.snag = true;
      ++state_.snags;
    }
  } else {
    snag_accum_ = 0;
    if (err < 0.5 * cfg_.snag_length) state_.snag = false;
  }
}

bool SpoolDriver::command(rt::Nanos now, bool hold, dronecan::ActuatorArrayCommand& out) {
  state_.holding = hold;
  const bool due = fresh_ || state_.command_time < 0 || now - state_.command_time >= cfg_.command_period;
  if (!due) return false;
  double v = 0.0;
  std::uint8_t type = dronecan::ActuatorCommand::kSpeed;
  if (!hold && state_.have_status) {
    if (cfg_.mode == SpoolMode::Force) {
      v = cfg_.tension_setpoint;
      type = dronecan::ActuatorCommand::kForce;
    } else {
      v = rate_ + cfg_.kp * state_.length_error + cfg_.k_tension * (state_.tension - cfg_.tension_setpoint);
      if (v > cfg_.max_speed) v = cfg_.max_speed;
      if (v < -cfg_.max_speed) v = -cfg_.max_speed;
    }
  }
  out.count = 1;
  out.commands[0].actuator_id = cfg_.actuator_id;
  out.commands[0].command_type = type;
  out.commands[0].command_value = static_cast<float>(v);
  state_.command = v;
  state_.command_time = now;
  state_.command_status_time = fresh_ ? state_.status_time : -1;
  fresh_ = false;
  return true;
}

}  // namespace tape::fi
