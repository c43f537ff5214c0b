// CanBus: the one interface to a classic CAN 2.0B bus (29-bit extended IDs, DLC <= 8), with two
// backends behind it in files of the same names (ArduPilot's AP_HAL style):
//   tape/hal/socketcan/can_bus.h  Linux SocketCAN (CAN_RAW), for the flight computer and vcan rigs;
//   tape/hal/sim/can_bus.h        an in-process simulated bus with fault injection, for lock-step
//                                 simulation and tests.
// The interface is non-blocking and never allocates. Time is always an argument (rt::Nanos on the
// caller's clock): the backends never decide what "now" is, so the simulated one stays
// deterministic and the real one measures deadlines on the daemon's monotonic clock.
//
// Sending: send() hands a frame to the backend with an absolute deadline. A frame that cannot go
// out at once waits in a small fixed transmit queue; poll() retries it; a frame still queued past
// its deadline is dropped and counted (tx_timeouts). A full queue refuses the frame (tx_full).
// Receiving: receive() pops the oldest received frame that passed the acceptance filters, with its
// receive timestamp. Frames lost because a receive queue was full are counted (rx_overruns).
// Error state follows the CAN fault confinement states; entering bus-off is counted.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "tape/rt/fixed_vector.h"
#include "tape/rt/time.h"

namespace tape::hal {

inline constexpr std::uint32_t kCanExtIdMask = 0x1FFFFFFFu;

// One classic CAN frame. Only extended (29-bit) data frames exist on this bus.
struct CanFrame {
  std::uint32_t id = 0;    // 29-bit extended identifier (bits 31..29 zero)
  std::uint8_t dlc = 0;    // 0..8 data bytes
  std::uint8_t data[8]{};  //
  rt::Nanos timestamp = 0; // receive: when the frame arrived (caller's clock); send: ignored
};

// True when the frame can be put on the bus: id within 29 bits, dlc <= 8. O(1).
constexpr bool is_valid(const CanFrame& f) { return (f.id & ~kCanExtIdMask) == 0 && f.dlc <= 8; }

// Acceptance filter: a frame passes when (frame.id & mask) == (id & mask). No filters: all pass.
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
};

// CAN fault confinement state (ISO 11898-1): error counters below 96 active, above warning,
// >= 128 passive, TEC > 255 bus-off (the node stops taking part until it recovers).
enum class ErrorState : std::uint8_t { Active, Warning, Passive, BusOff };
const char* to_string(ErrorState s);

struct CanStats {
  std::uint64_t tx = 0;              // frames put on the bus
  std::uint64_t rx = 0;              // frames received (after filtering)
  std::uint64_t tx_full = 0;         // send() refused: transmit queue full
  std::uint64_t tx_timeouts = 0;     // frames dropped from the transmit queue past their deadline
  std::uint64_t tx_errors = 0;       // send() refused: invalid frame, bus-off or a hard write error
  std::uint64_t rx_overruns = 0;     // frames lost because a receive queue was full
  std::uint64_t rx_filtered = 0;     // frames that did not pass the acceptance filters
  std::uint64_t errors = 0;          // error frames / error events seen
  std::uint64_t bus_off_count = 0;   // entries into bus-off
  std::uint64_t tx_retries = 0;      // transmit attempts refused by the driver (back-pressure)
};

enum class SendResult : std::uint8_t {
  Sent,      // on the bus (or in the driver's queue)
  Queued,    // in our transmit queue; poll() retries it until its deadline
  Full,      // refused: the transmit queue is full (counted in tx_full)
  Invalid,   // refused: id beyond 29 bits or dlc > 8 (counted in tx_errors)
  BusOff,    // refused: the controller is bus-off (counted in tx_errors)
  Error,     // refused: hard driver error (counted in tx_errors)
};

// Fixed-capacity acceptance filter list shared by the backends. Time: matches() O(filters).
class FilterSet {
 public:
  static constexpr std::size_t kMaxFilters = 8;
  // Replaces the list; false (list unchanged) if more than kMaxFilters.
  bool assign(std::span<const CanFilter> filters) {
    if (filters.size() > kMaxFilters) return false;
    list_.clear();
    for (const CanFilter& f : filters) list_.push_back(f);
    return true;
  }
  bool matches(std::uint32_t id) const {
    if (list_.empty()) return true;
    for (const CanFilter& f : list_)
      if ((id & f.mask) == (f.id & f.mask)) return true;
    return false;
  }
  std::span<const CanFilter> list() const { return list_.span(); }

 private:
  rt::FixedVector<CanFilter, kMaxFilters> list_;
};

class CanBus {
 public:
  virtual ~CanBus() = default;

  // Hands one frame to the bus, to be sent no later than `deadline` (absolute, caller's clock).
  // Non-blocking; O(1) plus one driver call. Never allocates.
  virtual SendResult send(const CanFrame& frame, rt::Nanos now, rt::Nanos deadline) = 0;
  // The oldest received frame into `out`; false when none is waiting. Non-blocking, O(1) plus one
  // driver call.
  virtual bool receive(CanFrame& out) = 0;
  // Housekeeping at `now`: retries queued transmissions, drops expired ones (counted), reads the
  // error state. Call once per cycle. O(transmit queue length).
  virtual void poll(rt::Nanos now) = 0;
  // Replaces the acceptance filters (at most FilterSet::kMaxFilters; false otherwise).
  virtual bool set_filters(std::span<const CanFilter> filters) = 0;
  virtual ErrorState error_state() const = 0;
  virtual CanStats stats() const = 0;
  // Frames waiting in our transmit queue.
  virtual std::size_t tx_pending() const = 0;
};

}  // namespace tape::hal
