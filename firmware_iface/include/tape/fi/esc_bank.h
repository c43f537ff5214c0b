// The ESC bank: esc.Status telemetry of each configured ESC (node ID and esc_index), with the
// checks the health supervisor reacts to. The planner never drives the motors in flight:
// RawCommand exists only for bench use and the emulators.
//  - offline: its node not heard for 3 s (NodeMonitor);
//  - stale: no esc.Status for stale_after;
//  - over-temperature: temperature above max_temperature (K);
//  - errors rising: error_count grew by more than error_rise_limit over the last error_window
//    (sampled once a second into a small ring, so the flag holds while the rise lasts).
// Time: O(1) per status, O(ESCs) per update. Memory: inline, kMaxEscs · ~120 bytes.
#pragma once

#include <cstddef>
#include <cstdint>

#include "tape/fi/dronecan/codec.h"
#include "tape/fi/dronecan/node_monitor.h"
#include "tape/rt/ring_buffer.h"
#include "tape/rt/time.h"

namespace tape::fi {

struct EscBankConfig {
  static constexpr std::size_t kMaxEscs = 8;
  std::uint8_t count = 4;
  std::uint8_t node_ids[kMaxEscs] = {30, 31, 32, 33};
  double max_temperature = 373.15;       // K (100 °C)
  std::uint32_t error_rise_limit = 20;   // errors over error_window
  rt::Nanos error_window = 5 * rt::kSecond;
  rt::Nanos stale_after = 2 * rt::kSecond; // 40 telemetry periods at 20 Hz: robust to 30 % frame loss
};

struct EscState {
  std::uint8_t node_id = 0;
  bool have_status = false;
  bool online = false;
  bool stale = true;
  bool over_temperature = false;
  bool errors_rising = false;
  dronecan::EscStatus last{};
  rt::Nanos status_time = 0;
  std::uint64_t statuses = 0;
};

class EscBank {
 public:
  explicit EscBank(const EscBankConfig& c = {});
  const EscBankConfig& config() const { return cfg_; }

  // Index of the ESC with this node ID, or -1 (not configured). O(kMaxEscs).
  int index_of(std::uint8_t node) const;
  // An esc.Status from a configured node (others: false, nothing stored). O(1).
  bool on_status(std::uint8_t node, const dronecan::EscStatus& s, rt::Nanos t);
  // Refreshes the flags at `now`. O(ESCs).
  void update(rt::Nanos now, const dronecan::NodeMonitor& nodes);

  std::size_t count() const { return cfg_.count; }
  const EscState& esc(std::size_t i) const { return escs_[i]; }
  bool any_offline() const;
  bool any_stale() const;
  bool any_over_temperature() const;
  bool any_errors_rising() const;

 private:
  struct ErrSample {
    rt::Nanos t;
    std::uint32_t count;
  };
  EscBankConfig cfg_;
  EscState escs_[EscBankConfig::kMaxEscs];
  rt::RingBuffer<ErrSample, 16> err_[EscBankConfig::kMaxEscs];
};

}  // namespace tape::fi
