// Device emulators that speak DroneCAN on any hal::CanBus: the tether spool (a DroneCAN actuator)
// and the ESCs. Each sends NodeStatus at 1 Hz. They take time as an argument and never read a
// clock; per-step code does not allocate (tests prove it), so they run inside the lock-step rig
// (CanRig) and in `tape emu` on a real SocketCAN interface alike.
#pragma once

#include <cstddef>
#include <cstdint>

#include "tape/fi/dronecan/codec.h"
#include "tape/fi/dronecan/transport.h"
#include "tape/hal/can_bus.h"
#include "tape/rt/ring_buffer.h"
#include "tape/rt/time.h"

namespace tape::hil {

struct SpoolEmuConfig {
  std::uint8_t node_id = 20;
  std::uint8_t actuator_id = 0;
  double drum_radius = 0.05;          // m
  int encoder_cpr = 4096;             // counts per drum turn: length resolution 2πr/cpr (77 µm)
  double motor_tau = 0.05;            // s, first-order response of the drum speed to the command
  double max_accel = 5.0;             // m/s², drum surface
  double max_speed = 2.5;             // m/s
  double k_tether = 200.0;            // N/m: tension per metre the tether is short of the geometry
  double base_tension = 1.0;          // N, drag of a slack tether on the drum
  double force_gain = 0.05;           // m/s per N, the spool's own loop in FORCE mode
  double initial_paid_out = 0.0;      // m
  rt::Nanos status_period = 20 * rt::kMillisecond;   // actuator.Status at 50 Hz
  rt::Nanos command_timeout = 500 * rt::kMillisecond; // no command for this long: stop the drum
};

// Motor and drum: speed command with first-order response and an acceleration limit; paid-out
// length integrated from the drum speed and read through the encoder; tension from the tether
// geometry the simulator provides each step: k·max(0, geometric − paid_out) + base (slack when
// paid-out exceeds the geometry).
class SpoolEmulator {
 public:
  SpoolEmulator(hal::CanBus& bus, const SpoolEmuConfig& cfg);
  // Receives commands, moves the drum to `now`, and publishes what is due. O(frames received).
  void step(rt::Nanos now, double geometric_length);

  // Fault knobs.
  void set_dead(bool d) { dead_ = d; }                 // sends nothing, ignores commands (node gone)
  void set_mute_status(bool m) { mute_status_ = m; }   // NodeStatus continues, actuator.Status stops
  void set_jammed(bool j) { jammed_ = j; }             // the drum cannot turn (a snag at the spool)

  double paid_out() const { return paid_out_; }        // true length
  double measured() const;                             // through the encoder
  double tension() const { return tension_; }
  double speed() const { return speed_; }
  double commanded() const { return command_; }
  std::uint64_t commands_received() const { return commands_; }
  std::uint64_t statuses_sent() const { return statuses_; }
  // Send time of the last actuator.Status published at or before t (-1 if none in the last 16).
  rt::Nanos status_sent_before(rt::Nanos t) const;
  const fi::dronecan::RxStats& rx_stats() const { return rx_.stats(); }

 private:
  hal::CanBus& bus_;
  SpoolEmuConfig cfg_;
  fi::dronecan::Reassembler rx_;
  fi::dronecan::Transmitter tx_;
  bool dead_ = false, mute_status_ = false, jammed_ = false;
  bool started_ = false;
  rt::Nanos start_ = 0, last_ = 0, next_status_ = 0, next_node_status_ = 0, last_command_ = -1;
  double paid_out_, speed_ = 0.0, tension_ = 0.0, command_ = 0.0;
  std::uint8_t command_type_ = fi::dronecan::ActuatorCommand::kSpeed;
  std::uint64_t commands_ = 0, statuses_ = 0;
  rt::RingBuffer<rt::Nanos, 16> sent_;
};

struct EscEmuConfig {
  std::uint8_t node_id = 30;
  std::uint8_t esc_index = 0;
  rt::Nanos telemetry_period = 50 * rt::kMillisecond;  // 20 Hz (10–50 Hz on real ESCs)
  double supply_voltage = 22.2;       // V (6S)
  double internal_resistance = 0.02;  // Ω: the sag under load
  double hover_rpm = 6000.0;
  double hover_current = 8.0;         // A
  double max_current = 40.0;          // A, for power_rating_pct
  double ambient = 298.15;            // K
  double heat_per_amp = 1.5;          // K of steady rise per A
  double thermal_tau = 30.0;          // s
  std::uint32_t phase = 0;            // decorrelates the ESCs' deterministic wobble
};

// Hovering ESC telemetry (esc.Status): rpm with a small deterministic wobble (or from a bench
// RawCommand), current ∝ rpm³, voltage sagging with current, temperature rising first-order toward
// ambient + heat·current. Faults: over-temperature (adds to the steady temperature), errors rising
// (error_count grows at a rate), dead (silent).
class EscEmulator {
 public:
  EscEmulator(hal::CanBus& bus, const EscEmuConfig& cfg);
  void step(rt::Nanos now);

  void set_dead(bool d) { dead_ = d; }
  void set_over_temperature(double extra_kelvin) { extra_heat_ = extra_kelvin; }
  void set_error_rate(double per_second) { error_rate_ = per_second; }

  double temperature() const { return temp_; }
  std::uint32_t error_count() const { return static_cast<std::uint32_t>(errors_); }
  std::uint64_t statuses_sent() const { return statuses_; }
  std::uint64_t raw_commands() const { return raw_commands_; }

 private:
  hal::CanBus& bus_;
  EscEmuConfig cfg_;
  fi::dronecan::Reassembler rx_;
  fi::dronecan::Transmitter tx_;
  bool dead_ = false, started_ = false;
  rt::Nanos start_ = 0, last_ = 0, next_status_ = 0, next_node_status_ = 0;
  double temp_, extra_heat_ = 0.0, error_rate_ = 0.0, errors_ = 0.0;
  double bench_rpm_ = -1.0;           // from a RawCommand (bench); < 0: hover
  std::uint64_t statuses_ = 0, raw_commands_ = 0;
};

}  // namespace tape::hil
