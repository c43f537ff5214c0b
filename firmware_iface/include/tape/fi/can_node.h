// CanNode: the flight computer's node on the CAN bus: the DroneCAN transport, node monitor, spool
// driver, ESC bank and health supervisor on one hal::CanBus (SocketCAN on the flight computer,
// an endpoint of the simulated bus in simulation). One step() per cycle:
//   1. poll the bus; receive up to max_rx_per_step frames (the rest wait for the next step;
//      hitting the budget is counted) and reassemble them;
//   2. dispatch completed transfers: NodeStatus → monitor; actuator.Status from the spool node →
//      spool driver; esc.Status from a configured ESC → ESC bank. Transfers from node IDs that are
//      not configured (not the spool, not an ESC) are ignored and counted (foreign); payloads that
//      do not decode are counted (decode_errors);
//   3. update the drivers and the health supervisor; send the spool command when due (Hold when
//      the health says so) and our NodeStatus once per node_status_period (health: OK / WARNING
//      for Hold / ERROR for ReturnHome).
// Nothing allocates; all state is inline. Time per step: O(frames received · sessions).
#pragma once

#include <cstddef>
#include <cstdint>

#include "tape/fi/device_health.h"
#include "tape/fi/dronecan/node_monitor.h"
#include "tape/fi/dronecan/transport.h"
#include "tape/fi/esc_bank.h"
#include "tape/fi/spool.h"
#include "tape/hal/can_bus.h"
#include "tape/rt/time.h"

namespace tape::fi {

struct CanNodeConfig {
  std::uint8_t node_id = 10;                         // ours
  SpoolConfig spool{};
  EscBankConfig escs{};
  HealthPolicy policy{};
  rt::Nanos node_status_period = rt::kSecond;
  rt::Nanos tx_deadline = 50 * rt::kMillisecond;     // a frame not out by then is dropped
  std::size_t max_rx_per_step = 256;
  std::uint8_t command_priority = dronecan::kPriorityHigh;
  std::uint8_t status_priority = dronecan::kPriorityLow;
};

struct CanNodeStats {
  std::uint64_t frames = 0;          // received
  std::uint64_t transfers = 0;       // completed
  std::uint64_t foreign = 0;         // transfers from unconfigured node IDs (ignored)
  std::uint64_t decode_errors = 0;   // payloads that did not decode
  std::uint64_t ignored = 0;         // known types we do not consume (e.g. someone's ArrayCommand)
  std::uint64_t rx_budget_hits = 0;  // steps that stopped at max_rx_per_step
  std::uint64_t node_status_sent = 0;
};

class CanNode {
 public:
  CanNode(hal::CanBus& bus, const CanNodeConfig& cfg);

  // One cycle at `now` with the planner's tether model length (m). Returns the health.
  const DeviceHealth& step(rt::Nanos now, double model_tether_length);

  const DeviceHealth& health() const { return health_.health(); }
  void acknowledge_return_home() { health_.acknowledge(); }
  // Hold the spool whatever the health says (tape-fc's shutdown: the tether must not run free
  // while nobody follows the drone); false gives the decision back to the health supervisor.
  void set_hold(bool hold) { hold_ = hold; }
  bool hold() const { return hold_; }
  const SpoolState& spool() const { return spool_.state(); }
  const EscBank& escs() const { return escs_; }
  const dronecan::NodeMonitor& nodes() const { return nodes_; }
  const dronecan::RxStats& rx_stats() const { return rx_.stats(); }
  const dronecan::TxStats& tx_stats() const { return tx_.stats(); }
  const CanNodeStats& stats() const { return stats_; }
  const CanNodeConfig& config() const { return cfg_; }
  hal::CanBus& bus() { return bus_; }

 private:
  bool configured(std::uint8_t node) const;
  void dispatch(const dronecan::RxTransfer& t);

  hal::CanBus& bus_;
  CanNodeConfig cfg_;
  dronecan::Reassembler rx_;
  dronecan::Transmitter tx_;
  dronecan::NodeMonitor nodes_;
  SpoolDriver spool_;
  EscBank escs_;
  HealthSupervisor health_;
  CanNodeStats stats_{};
  rt::Nanos start_ = -1;
  rt::Nanos next_status_ = 0;
  rt::Nanos last_expire_ = 0;
  bool hold_ = false;
};

}  // namespace tape::fi
