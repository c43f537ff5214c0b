// The simulated CAN bus: an in-process bus with any number of nodes (up to kMaxNodes), each seeing
// it through its own CanBus endpoint. Time advances only through SimBus::advance(now); nothing here
// reads a clock, and all randomness (fault injection) comes from an rt::Rng seeded by the caller, so
// a run is a pure function of its inputs.
//
// Bus model:
//  - Each endpoint has a FIFO transmit queue (like a SocketCAN qdisc). When the bus is idle, the
//    heads of all queues whose frames are ready arbitrate and the lowest ID wins (ties: lower
//    endpoint index), as bitwise arbitration does; a queue's head blocks what is behind it.
//  - A frame occupies the bus for its nominal length at the bit rate (1 Mbit/s by default):
//    67 + 8·dlc bits for an extended data frame with interframe space (stuff bits not modelled).
//  - At the end of a frame every other endpoint whose filters pass it receives it after the
//    configured delay plus jitter; delivery order per receiver stays FIFO (a socket queue does not
//    reorder), so jitter only stretches gaps.
// Faults (SimFaults): per-receiver frame loss; per-receiver corruption (one data bit flipped, the
//    tail byte excluded, so the receiver's transport CRC/toggle checks must catch it); delay and
//    jitter; bus-off of an endpoint for a time (it neither sends nor receives, its queue ages out
//    by deadline, then it recovers to error-active); error-passive/warning states set by hand; a
//    babbling node flooding high-priority frames for a time at a given share of the bus.
//
// Memory: everything inline, kMaxNodes · (kTxQueue + kRxQueue) · sizeof(CanFrame) + O(1) ≈ 200 kB;
// make one at init (it is big for a stack). Time: advance() O(frames sent · nodes).
#pragma once

#include <cstddef>
#include <cstdint>

#include "tape/hal/can_bus.h"
#include "tape/rt/fixed_vector.h"
#include "tape/rt/prng.h"
#include "tape/rt/ring_buffer.h"
#include "tape/rt/time.h"

namespace tape::hal {

class SimBus;

struct SimFaults {
  double loss = 0.0;             // probability that a receiver misses a frame, 0..1
  double corrupt = 0.0;          // probability that a receiver gets one data bit flipped, 0..1
  rt::Nanos delay = 0;           // fixed delivery delay after the end of the frame
  rt::Nanos jitter = 0;          // extra delivery delay, uniform in [0, jitter]
  double babble_load = 0.0;      // share of the bus the babbler takes while active, 0..1 (0: off)
  rt::Nanos babble_at = 0;       // babbler active in [babble_at, babble_at + babble_for)
  rt::Nanos babble_for = 0;
  std::uint32_t babble_id = 0x00000063u;  // priority 0, message type 0, node 99: wins every arbitration
};

class SimCanBus final : public CanBus {
 public:
  static constexpr std::size_t kTxQueue = 64;
  static constexpr std::size_t kRxQueue = 256;

  SendResult send(const CanFrame& frame, rt::Nanos now, rt::Nanos deadline) override;
  bool receive(CanFrame& out) override;
  void poll(rt::Nanos now) override;
  bool set_filters(std::span<const CanFilter> filters) override;
  ErrorState error_state() const override { return state_; }
  CanStats stats() const override { return stats_; }
  std::size_t tx_pending() const override { return tx_.size(); }

  const char* name() const { return name_; }
  std::size_t index() const { return index_; }

 private:
  friend class SimBus;
  struct TxItem {
    CanFrame frame;
    rt::Nanos ready;     // when it was sent (it may not start before)
    rt::Nanos deadline;
  };
  SimBus* bus_ = nullptr;
  std::size_t index_ = 0;
  const char* name_ = "";
  ErrorState state_ = ErrorState::Active;
  ErrorState forced_state_ = ErrorState::Active;  // warning/passive set by hand
  rt::Nanos busoff_at_ = -1;                        // scheduled bus-off window
  rt::Nanos busoff_until_ = -1;
  rt::Nanos last_delivery_ = 0;                     // keeps per-receiver FIFO order under jitter
  FilterSet filters_;
  rt::RingBuffer<TxItem, kTxQueue> tx_;
  rt::RingBuffer<CanFrame, kRxQueue> rx_;           // timestamp = delivery time
  CanStats stats_{};
};

class SimBus {
 public:
  static constexpr std::size_t kMaxNodes = 16;

  explicit SimBus(std::uint64_t seed = 1, std::uint32_t bitrate = 1'000'000) : rng_(seed, 0x43414E), bitrate_(bitrate) {}
  SimBus(const SimBus&) = delete;
  SimBus& operator=(const SimBus&) = delete;

  // A new endpoint (name: a static string); nullptr when kMaxNodes exist. Init only. O(1).
  SimCanBus* add_node(const char* name);
  std::size_t node_count() const { return nodes_.size(); }
  SimCanBus& node(std::size_t i) { return nodes_[i]; }

  void set_faults(const SimFaults& f) { faults_ = f; }
  const SimFaults& faults() const { return faults_; }
  // Endpoint `node` goes bus-off at `at` and recovers (error-active) at `at + duration`.
  void schedule_bus_off(std::size_t node, rt::Nanos at, rt::Nanos duration);
  // Forces warning or passive (Active clears it); bus-off is only entered through schedule_bus_off.
  void set_error_state(std::size_t node, ErrorState s);

  // Runs the bus up to `now`: arbitration, transmission, delivery, faults, bus-off windows. Time
  // never goes back (an earlier `now` is ignored). O(frames · nodes).
  void advance(rt::Nanos now);
  rt::Nanos now() const { return now_; }

  // Nominal duration of a frame on this bus.
  rt::Nanos frame_time(std::uint8_t dlc) const {
    return static_cast<rt::Nanos>(67u + 8u * dlc) * rt::kSecond / bitrate_;
  }

  struct Stats {
    std::uint64_t frames = 0;          // frames that won arbitration and went on the wire
    std::uint64_t lost = 0;            // receptions dropped by the loss fault
    std::uint64_t corrupted = 0;       // receptions with a flipped bit
    std::uint64_t babble_frames = 0;   // frames the babbler sent
    rt::Nanos busy = 0;                // total time the wire was busy
  };
  const Stats& stats() const { return stats_; }

 private:
  friend class SimCanBus;
  void update_states(rt::Nanos t);
  bool babbler_ready(rt::Nanos t) const;
  void transmit(const CanFrame& f, std::size_t from, rt::Nanos start);

  rt::FixedVector<SimCanBus, kMaxNodes> nodes_;
  SimFaults faults_{};
  rt::Rng rng_;
  std::uint32_t bitrate_;
  rt::Nanos now_ = 0;
  rt::Nanos bus_free_ = 0;
  rt::Nanos babble_next_ = 0;
  Stats stats_{};
};

}  // namespace tape::hal
