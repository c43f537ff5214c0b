// Device health: what the CAN devices mean for the mission, as one small plain struct the planner
// consumes (its mission state machine reads `action`), and the supervisor that fills it.
//
// Policy (HealthPolicy holds the times; every reaction has a test on the simulated bus):
//   reason                      action                          escalation
//   spool offline / stale       Hold (the spool stops paying    ReturnHome if it lasts
//                               out and rewinding; the drone    spool_hold_for (5 s)
//                               holds position)
//   snag                        Hold (do not pull harder)       ReturnHome after snag_hold_for (5 s)
//   bus-off                     Hold, let the controller        ReturnHome if not recovered in
//                               recover (SocketCAN: the         bus_off_for (3 s)
//                               kernel's restart-ms; sim: the
//                               scheduled window ends)
//   ESC offline / stale /       ReturnHome at once (propulsion  —
//   errors rising / over-temp   health unknown or degrading)
//   bus error-passive/warning   None (reported)                 —
//   frames from unconfigured    None: ignored and counted       —
//   node IDs
// For startup_grace after the first update, and while the bus is off and for recovery_grace after
// it recovers, device staleness and silence are not acted on (devices are still announcing
// themselves, or the silence is the bus's fault) (the bus-off row decides), so a short bus-off does not look like every device
// failing at once. ReturnHome latches (with the reasons that caused it) until the planner calls
// acknowledge(); Hold clears by itself when its reasons clear.
// Time: O(1) per update. Memory: inline.
#pragma once

#include <cstdint>

#include "tape/rt/time.h"

namespace tape::fi {

enum class SafeAction : std::uint8_t { None = 0, Hold = 1, ReturnHome = 2 };
const char* to_string(SafeAction a);

namespace health {
inline constexpr std::uint32_t kSpoolOffline = 1u << 0;
inline constexpr std::uint32_t kSpoolStale = 1u << 1;
inline constexpr std::uint32_t kSnag = 1u << 2;
inline constexpr std::uint32_t kEscOffline = 1u << 3;
inline constexpr std::uint32_t kEscStale = 1u << 4;
inline constexpr std::uint32_t kEscErrors = 1u << 5;
inline constexpr std::uint32_t kEscOverTemp = 1u << 6;
inline constexpr std::uint32_t kBusOff = 1u << 7;
inline constexpr std::uint32_t kBusDegraded = 1u << 8;   // error-warning or error-passive
inline constexpr std::uint32_t kForeignNode = 1u << 9;   // frames from unconfigured node IDs lately
inline constexpr std::uint32_t kRxErrors = 1u << 10;     // transport rejections lately (CRC, toggle, …)
inline constexpr std::uint32_t kTxDrops = 1u << 11;      // our frames dropped lately (deadline, queue full)
inline constexpr int kCount = 12;
// "spool_offline", "snag", …; nullptr for an unknown bit.
const char* name(std::uint32_t bit);
}  // namespace health

struct DeviceHealth {
  SafeAction action = SafeAction::None;
  std::uint32_t reasons = 0;          // health:: bits true now
  std::uint32_t cause = 0;            // the reasons that set the current action (latched for ReturnHome)
  rt::Nanos action_since = 0;         // when the current action began
  rt::Nanos escalate_at = -1;         // Hold: when it becomes ReturnHome unless the reasons clear
  bool spool_hold = false;            // the spool is being held
  std::uint64_t foreign_frames = 0;   // frames from unconfigured node IDs (ignored)
  std::uint64_t rx_errors = 0;        // transport rejections
  std::uint64_t holds = 0;            // entries into Hold
  std::uint64_t return_homes = 0;     // entries into ReturnHome
};

struct HealthPolicy {
  rt::Nanos spool_hold_for = 5 * rt::kSecond;
  rt::Nanos snag_hold_for = 5 * rt::kSecond;
  rt::Nanos bus_off_for = 3 * rt::kSecond;
  rt::Nanos recovery_grace = 1500 * rt::kMillisecond;
  rt::Nanos startup_grace = 3 * rt::kSecond;  // devices announce themselves (NodeStatus at 1 Hz)
  rt::Nanos recent = rt::kSecond;     // how long counters' increases keep their (informational) bit
};

// What the drivers observed this step (the CanNode fills it).
struct HealthInputs {
  bool spool_offline = false;
  bool spool_stale = false;
  bool snag = false;
  bool esc_offline = false;
  bool esc_stale = false;
  bool esc_errors = false;
  bool esc_over_temp = false;
  bool bus_off = false;
  bool bus_degraded = false;
  std::uint64_t foreign_frames = 0;   // running totals
  std::uint64_t rx_errors = 0;
  std::uint64_t tx_drops = 0;
};

class HealthSupervisor {
 public:
  explicit HealthSupervisor(const HealthPolicy& p = {}) : policy_(p) {}
  const DeviceHealth& update(rt::Nanos now, const HealthInputs& in);
  // The planner has taken the ReturnHome into its mission: the latch opens (re-raised next update
  // if its reasons persist).
  void acknowledge();
  const DeviceHealth& health() const { return h_; }
  const HealthPolicy& policy() const { return policy_; }

 private:
  HealthPolicy policy_;
  DeviceHealth h_{};
  rt::Nanos started_ = -1;
  rt::Nanos bus_off_since_ = -1;
  rt::Nanos bus_back_at_ = -1;     // when the bus last recovered
  rt::Nanos spool_bad_since_ = -1;
  rt::Nanos snag_since_ = -1;
  std::uint64_t last_foreign_ = 0, last_rx_err_ = 0, last_tx_drop_ = 0;
  rt::Nanos foreign_at_ = -1, rx_err_at_ = -1, tx_drop_at_ = -1;
};

}  // namespace tape::fi
