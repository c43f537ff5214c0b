// The tether spool driver. The spool is a DroneCAN actuator (shared/DESIGN.md §7): we command it
// with uavcan.equipment.actuator.ArrayCommand (SPEED in m/s of tether at the drum, > 0 pays out; or
// FORCE in N), and it reports uavcan.equipment.actuator.Status: position = paid-out tether length
// (m), force = tension (N), speed (m/s).
//
// Control law (SpoolMode::Speed), evaluated on every new status and at least every
// command_period, so the command follows a status frame within one step:
//   v = dL_model/dt (feed-forward, low-pass filtered)
//     + kp · (L_model − L_measured)                         (follow the planner's tether model)
//     + k_tension · (T_measured − T_setpoint)               (keep it taut: slack → rewind)
// clamped to ±max_speed. Hold (asked by the health supervisor) commands speed 0: the spool stops
// paying out and stops rewinding. SpoolMode::Force sends FORCE = tension_setpoint instead and
// leaves the taut-keeping to the spool's own controller.
//
// Snag: |L_model − L_measured| > snag_length for longer than snag_time, judged on fresh statuses
// only (a stale or missing status freezes the timer rather than raising a snag on old data), and
// not while the difference is closing (down by snag_closing from its peak: the timer restarts),
// so a spool catching up with a step of the model is not a snag. The snag clears when the
// difference falls below snag_length / 2.
// Stale: no status for stale_after.
// Time: O(1) per call. Memory: inline, 248 bytes (x86-64).
#pragma once

#include <cstdint>

#include "tape/fi/dronecan/codec.h"
#include "tape/rt/time.h"

namespace tape::fi {

enum class SpoolMode : std::uint8_t { Speed, Force };

struct SpoolConfig {
  std::uint8_t node_id = 20;            // the spool's DroneCAN node
  std::uint8_t actuator_id = 0;         // its actuator ID in ArrayCommand / Status
  SpoolMode mode = SpoolMode::Speed;
  double kp = 1.5;                      // 1/s on the length error
  double k_tension = 0.05;              // m/s per N of tension error
  double tension_setpoint = 5.0;        // N
  double max_speed = 2.0;               // m/s
  double ff_tau = 0.1;                  // s, low-pass of the model length rate
  rt::Nanos command_period = 20 * rt::kMillisecond;  // at least this often (50 Hz)
  rt::Nanos stale_after = 500 * rt::kMillisecond;    // no actuator.Status for this long: stale
  double snag_length = 1.0;             // m
  rt::Nanos snag_time = 2 * rt::kSecond;
  // A difference that has shrunk by this much since its peak (or since it last shrank so) is the
  // spool catching up, not a snag: the timer starts again. The model's length steps down by
  // metres when the string comes off a contact, and a spool reeling in at max_speed while the
  // drone flies on takes seconds to follow (stope-large seed 25 under --can: a 3.2 m release,
  // 1.2 m of difference 1.6 s later, a snag, a held spool that could then not close it, and the
  // mission sent home with 88 % seen).
  double snag_closing = 0.5;            // m
};

struct SpoolState {
  bool have_status = false;
  bool stale = true;              // no fresh status (also before the first one)
  bool snag = false;
  bool holding = false;
  double paid_out = 0.0;          // m, last reported
  double tension = 0.0;           // N, last reported
  double speed = 0.0;             // m/s, last reported
  rt::Nanos status_time = 0;      // receive time of the last status
  double model_length = 0.0;      // m, the planner's, last step
  double length_error = 0.0;      // m, model − measured
  double command = 0.0;           // m/s (or N in Force mode), last sent
  rt::Nanos command_time = -1;    // when it was sent
  rt::Nanos command_status_time = -1;  // receive time of the status it answered (-1: periodic)
  std::uint64_t statuses = 0;
  std::uint64_t commands = 0;
  std::uint64_t snags = 0;        // rising edges
};

class SpoolDriver {
 public:
  explicit SpoolDriver(const SpoolConfig& c = {}) : cfg_(c) {}
  const SpoolConfig& config() const { return cfg_; }

  // An actuator.Status from the spool node (other actuator IDs are ignored). O(1).
  void on_status(const dronecan::ActuatorStatus& s, rt::Nanos t);
  // One step, first half: the planner's model length at `now`; updates the feed-forward, the
  // staleness and the snag detector. O(1).
  void observe(rt::Nanos now, double model_length);
  // Second half: true when a command is due (a new status arrived, or command_period passed),
  // then `out` holds it (one Command for our actuator); `hold` commands speed 0. O(1).
  bool command(rt::Nanos now, bool hold, dronecan::ActuatorArrayCommand& out);
  void note_sent(bool ok) { if (ok) ++state_.commands; }
  const SpoolState& state() const { return state_; }

 private:
  SpoolConfig cfg_;
  SpoolState state_{};
  bool fresh_ = false;            // a status arrived since the last command
  bool have_model_ = false;
  double prev_model_ = 0.0;
  rt::Nanos prev_time_ = 0;
  double rate_ = 0.0;             // filtered dL_model/dt
  rt::Nanos last_observe_ = -1;
  rt::Nanos snag_accum_ = 0;      // time over the snag threshold, on fresh statuses only
  double snag_ref_ = 0.0;         // |difference| the closing is measured from (see snag_closing)
};

}  // namespace tape::fi
