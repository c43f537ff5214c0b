// CanRig: the CAN side of the simulator in lock-step. It owns a simulated bus, our flight node
// (fi::CanNode: transport, spool driver, ESC bank, health supervisor) on one endpoint, and the
// spool and ESC emulators on others. step() advances everything to `now` deterministically (same
// config and seed: same run, bit for bit) and returns the spool and health state the planner sees.
//
//   hil::CanRigConfig cfg;                 // defaults: our node 10, spool 20, ESCs 30..33
//   std::string err;
//   if (!hil::parse_can_faults("loss=0.3,busoff_at=20,busoff_for=2", cfg.faults, err)) … err
//   hil::CanRig rig(cfg);
//   for (t = 0; …; t += 1 ms) {
//     const hil::CanRigState& s = rig.step(t, model_tether_length, geometric_tether_length);
//     s.health.action  (fi::SafeAction: None / Hold / ReturnHome) → the mission state machine
//     s.spool.paid_out, s.spool.tension, s.spool.snag …
//   }
//
// Order inside a step: the bus runs to `now` (frames sent in earlier steps arrive), the emulators
// step (they read commands, move, publish), our node steps (reads statuses, commands the spool).
// Frames sent in this step go on the bus at the next step's advance, so step at 1 kHz or faster
// for realistic latencies (the status→command latency is recorded in status_to_command()).
// Memory: made once (about 250 kB, heap at construction); step() does not allocate.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "tape/fi/can_node.h"
#include "tape/hal/sim/can_bus.h"
#include "tape/hil/can_emulators.h"
#include "tape/rt/histogram.h"
#include "tape/rt/time.h"

namespace tape::hil {

// Faults of a run, usually from a `--can-faults` string.
struct CanFaults {
  double loss = 0.0;                 // loss=P          per-receiver frame loss, 0..1
  double corrupt = 0.0;              // corrupt=P       per-receiver one-bit corruption, 0..1
  rt::Nanos delay = 0;               // delay_us=N      fixed delivery delay
  rt::Nanos jitter = 0;              // jitter_us=N     uniform extra delay
  rt::Nanos busoff_at = -1;          // busoff_at=S     bus-off of busoff_node at S seconds
  rt::Nanos busoff_for = 0;          // busoff_for=S    … recovering after S seconds
  int busoff_node = 0;               // busoff_node=ours|spool|escK (K = 0..)  (0: ours)
  double babble = 0.0;               // babble=LOAD     babbling node's bus share, 0..1 (0: off)
  rt::Nanos babble_at = 0;           // babble_at=S
  rt::Nanos babble_for = INT64_MAX / 2;  // babble_for=S (default: to the end)
  std::uint64_t seed = 1;            // seed=N
};

// Parses "key=value,key=value" (empty: no faults). On error: false and one line in `err` naming
// the key and what is wrong, e.g. "--can-faults: loss=1.5: must be in [0, 1]".
bool parse_can_faults(std::string_view s, CanFaults& out, std::string& err);

struct CanRigConfig {
  fi::CanNodeConfig node{};
  SpoolEmuConfig spool{};
  std::size_t esc_count = 4;
  EscEmuConfig escs[fi::EscBankConfig::kMaxEscs]{};
  CanFaults faults{};
  CanRigConfig();  // ESC emulators 30..33 matching node.escs, spool 20 matching node.spool
};

struct CanRigState {
  fi::SpoolState spool{};        // what our driver believes
  fi::DeviceHealth health{};     // what the planner consumes
  double true_paid_out = 0.0;    // the emulator's truth
  double true_tension = 0.0;
  hal::ErrorState bus_state = hal::ErrorState::Active;  // our endpoint's
};

class CanRig {
 public:
  explicit CanRig(const CanRigConfig& cfg);
  CanRig(const CanRig&) = delete;
  CanRig& operator=(const CanRig&) = delete;

  // Advances to `now` (non-decreasing) with the planner's model length and the simulator's
  // geometric (true taut-path) length of the tether, in metres. O(frames on the bus).
  const CanRigState& step(rt::Nanos now, double model_tether_length, double geometric_tether_length);
  const CanRigState& state() const { return state_; }

  fi::CanNode& node() { return *node_; }
  SpoolEmulator& spool() { return *spool_; }
  EscEmulator& esc(std::size_t i) { return *escs_[i]; }
  std::size_t esc_count() const { return cfg_.esc_count; }
  hal::SimBus& bus() { return *bus_; }
  // Sim time from the spool's status going out to our command answering it.
  const rt::LatencyHistogram& status_to_command() const { return latency_; }

 private:
  CanRigConfig cfg_;
  std::unique_ptr<hal::SimBus> bus_;
  std::unique_ptr<fi::CanNode> node_;
  std::unique_ptr<SpoolEmulator> spool_;
  std::unique_ptr<EscEmulator> escs_[fi::EscBankConfig::kMaxEscs];
  CanRigState state_{};
  rt::LatencyHistogram latency_;
  rt::Nanos last_command_ = -1;
};

}  // namespace tape::hil
