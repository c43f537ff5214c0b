// The SocketCAN backend of CanBus: Linux CAN_RAW on one interface (can0, vcan0, …), non-blocking.
//  - Acceptance filters go to the kernel (CAN_RAW_FILTER, every filter with CAN_EFF_FLAG so only
//    extended frames pass); the same list is also checked here (a socketpair in tests has no
//    kernel filter).
//  - Error frames (CAN_RAW_ERR_FILTER: controller, bus-off, restarted, tx timeout, protocol, ACK)
//    drive error_state(): controller warning/passive/active reports, CAN_ERR_BUSOFF → bus-off
//    (counted), CAN_ERR_RESTARTED → active again. Recovery from bus-off is the kernel's
//    (`ip link set canX type can restart-ms N`); this backend refuses sends while bus-off.
//  - Back-pressure: when the driver's queue is full (ENOBUFS, or EAGAIN on a non-blocking socket)
//    the frame waits in a fixed transmit queue of kTxQueue frames, is retried by poll() and later
//    send() calls in order, and is dropped (tx_timeouts) once past its deadline.
//  - Receive timestamps come from the kernel (SO_TIMESTAMP, CLOCK_REALTIME) and are moved onto the
//    caller's clock with the offset measured at the last poll(now); kernel drop counts (SO_RXQ_OVFL)
//    and controller RX overflow reports go to rx_overruns.
// Time: every call O(1) system calls (poll: O(queued frames) writes at most). Memory: inline,
// kTxQueue · 32 bytes + O(1). No allocation after open().
#pragma once

#include <cstddef>
#include <cstdint>

#include "tape/hal/can_bus.h"
#include "tape/rt/ring_buffer.h"

namespace tape::hal {

// What one error frame means (linux/can/error.h), as a pure function for tests.
struct ErrorFrameEffect {
  ErrorState state;        // the state after the frame
  bool entered_bus_off;    // the frame reported a transition into bus-off
  bool rx_overflow;        // the controller lost received frames
};
// `can_id` is the error frame's id with CAN_ERR_FLAG; `data` its 8 bytes. O(1).
ErrorFrameEffect apply_error_frame(ErrorState current, std::uint32_t can_id, const std::uint8_t* data);

class SocketCanBus final : public CanBus {
 public:
  static constexpr std::size_t kTxQueue = 32;

  SocketCanBus() = default;
  ~SocketCanBus() override { close(); }
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  // Opens CAN_RAW on `iface` (bound, non-blocking, error frames, timestamps, drop counts). On
  // failure: false and one line in `err` naming the interface and the cause, e.g.
  // "can: vcan0: this kernel has no SocketCAN support (socket: Address family not supported by
  // protocol)". Init only; the name is copied.
  bool open(const char* iface, char* err, std::size_t err_len);
  // Adopts an open datagram socket that carries struct can_frame records (tests use an AF_UNIX
  // socketpair); it is made non-blocking. False and one line in `err` if fd < 0.
  bool attach(int fd, const char* name, char* err, std::size_t err_len);
  void close();
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  const char* name() const { return name_; }

  SendResult send(const CanFrame& frame, rt::Nanos now, rt::Nanos deadline) override;
  bool receive(CanFrame& out) override;
  void poll(rt::Nanos now) override;
  bool set_filters(std::span<const CanFilter> filters) override;
  ErrorState error_state() const override { return state_; }
  CanStats stats() const override { return stats_; }
  std::size_t tx_pending() const override { return txq_.size(); }

 private:
  enum class Write : std::uint8_t { Ok, Again, Fail };
  struct TxItem {
    CanFrame frame;
    rt::Nanos deadline;
  };
  Write write_frame(const CanFrame& f);
  void flush(rt::Nanos now);

  int fd_ = -1;
  bool kernel_can_ = false;                // a real CAN_RAW socket (filters go to the kernel)
  char name_[24] = {};
  ErrorState state_ = ErrorState::Active;
  rt::Nanos now_ = 0;                      // the caller's time at the last poll/send
  std::int64_t realtime_offset_ = 0;       // CLOCK_REALTIME − caller's clock, at the last poll
  std::uint32_t kernel_drops_ = 0;         // last SO_RXQ_OVFL count
  FilterSet filters_;
  rt::RingBuffer<TxItem, kTxQueue> txq_;
  CanStats stats_{};
};

}  // namespace tape::hal
