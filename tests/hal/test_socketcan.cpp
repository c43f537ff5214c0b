// The SocketCAN backend. This machine's kernel has no CAN support, so opening a real interface must
// fail with one clear line; the framing, back-pressure, timestamps and error-frame logic are
// tested through attach() on an AF_UNIX socketpair that carries struct can_frame records.
#include <gtest/gtest.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "tape/hal/socketcan/can_bus.h"
#include "tape/rt/alloc_guard.h"

using namespace tape;
using hal::ErrorState;
using hal::SendResult;
using hal::SocketCanBus;

namespace {
bool kernel_has_can() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

struct Pair {
  int ours = -1, peer = -1;
  Pair() {
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_DGRAM, 0, sv) == 0) {
      ours = sv[0];
      peer = sv[1];
    }
  }
  ~Pair() {
    if (peer >= 0) ::close(peer);
  }
  void peer_send(canid_t id, std::uint8_t dlc, std::uint8_t fill = 0) const {
    can_frame cf{};
    cf.can_id = id;
    cf.can_dlc = dlc;
    for (int i = 0; i < 8; ++i) cf.data[i] = static_cast<std::uint8_t>(fill + i);
    ASSERT_EQ(::write(peer, &cf, sizeof cf), static_cast<ssize_t>(sizeof cf));
  }
  bool peer_read(can_frame& cf) const { return ::recv(peer, &cf, sizeof cf, MSG_DONTWAIT) == sizeof cf; }
};

hal::CanFrame frame(std::uint32_t id) {
  hal::CanFrame f;
  f.id = id;
  f.dlc = 8;
  for (std::uint8_t i = 0; i < 8; ++i) f.data[i] = i;
  return f;
}
}  // namespace

TEST(SocketCan, OpenFailsWithOneClearLineWithoutKernelSupport) {
  SocketCanBus bus;
  char err[256] = {};
  const bool ok = bus.open("vcan0", err, sizeof err);
  if (kernel_has_can()) {
    // A kernel with CAN: either vcan0 exists or the error names the missing interface.
    if (!ok) {
      EXPECT_NE(std::string(err).find("can: vcan0: "), std::string::npos) << err;
    }
    GTEST_SKIP() << "this kernel has SocketCAN; the no-support path cannot be exercised here";
  }
  EXPECT_FALSE(ok);
  EXPECT_FALSE(bus.is_open());
  EXPECT_STREQ(err, "can: vcan0: this kernel has no SocketCAN support (socket: Address family not supported by protocol)");
  EXPECT_EQ(std::strchr(err, '\n'), nullptr);
  EXPECT_EQ(bus.send(frame(1), 0, rt::kSecond), SendResult::Error);
  hal::CanFrame g;
  EXPECT_FALSE(bus.receive(g));
}

TEST(SocketCan, RejectsBadInterfaceNames) {
  SocketCanBus bus;
  char err[256] = {};
  EXPECT_FALSE(bus.open("a_very_long_interface_name", err, sizeof err));
  EXPECT_STREQ(err, "can: a_very_long_interface_name: not an interface name (1 to 15 characters)");
  EXPECT_FALSE(bus.open("", err, sizeof err));
}

TEST(SocketCan, FramesGoOutExtendedAndComeInWithTimestamps) {
  Pair p;
  SocketCanBus bus;
  char err[128];
  ASSERT_TRUE(bus.attach(p.ours, "pair", err, sizeof err)) << err;
  const rt::Nanos now = 5 * rt::kSecond;
  bus.poll(now);
  EXPECT_EQ(bus.send(frame(0x0804060A), now, now + rt::kSecond), SendResult::Sent);
  can_frame cf;
  ASSERT_TRUE(p.peer_read(cf));
  EXPECT_EQ(cf.can_id, 0x0804060Au | CAN_EFF_FLAG);
  EXPECT_EQ(cf.can_dlc, 8);
  EXPECT_EQ(cf.data[7], 7);

  p.peer_send(0x1234 | CAN_EFF_FLAG, 3, 0x10);
  p.peer_send(0x123, 8);                          // standard ID: not DroneCAN
  p.peer_send(0x99 | CAN_EFF_FLAG | CAN_RTR_FLAG, 0);  // remote frame
  hal::CanFrame g;
  ASSERT_TRUE(bus.receive(g));
  EXPECT_EQ(g.id, 0x1234u);
  EXPECT_EQ(g.dlc, 3);
  EXPECT_EQ(g.data[2], 0x12);
  // The kernel stamped it (CLOCK_REALTIME), moved onto the caller's clock: within a second of now.
  EXPECT_GE(g.timestamp, now - rt::kSecond);
  EXPECT_LE(g.timestamp, now + rt::kSecond);
  EXPECT_FALSE(bus.receive(g));
  EXPECT_EQ(bus.stats().rx, 1u);
  EXPECT_EQ(bus.stats().rx_filtered, 2u);
}

TEST(SocketCan, SoftwareFiltersOnAttachedSockets) {
  Pair p;
  SocketCanBus bus;
  char err[128];
  ASSERT_TRUE(bus.attach(p.ours, "pair", err, sizeof err));
  const hal::CanFilter f[] = {{0x0000007F, 0x0000007F}};
  ASSERT_TRUE(bus.set_filters(f));
  p.peer_send(0x100 | CAN_EFF_FLAG, 1);
  p.peer_send(0x17F | CAN_EFF_FLAG, 1);
  hal::CanFrame g;
  ASSERT_TRUE(bus.receive(g));
  EXPECT_EQ(g.id, 0x17Fu);
  EXPECT_EQ(bus.stats().rx_filtered, 1u);
}

TEST(SocketCan, BackPressureQueuesRetriesAndDropsPastDeadline) {
  Pair p;
  const int small = 4096;
  ASSERT_EQ(::setsockopt(p.ours, SOL_SOCKET, SO_SNDBUF, &small, sizeof small), 0);
  SocketCanBus bus;
  char err[128];
  ASSERT_TRUE(bus.attach(p.ours, "pair", err, sizeof err));
  rt::Nanos now = 0;
  bus.poll(now);
  int sent = 0;
  SendResult r = SendResult::Sent;
  while ((r = bus.send(frame(0x10), now, now + 10 * rt::kMillisecond)) == SendResult::Sent) ++sent;
  ASSERT_EQ(r, SendResult::Queued) << "the socket filled up: the frame waits in our queue";
  ASSERT_GT(sent, 0);
  for (std::size_t i = 1; i < SocketCanBus::kTxQueue; ++i) EXPECT_EQ(bus.send(frame(0x11), now, now + 10 * rt::kMillisecond), SendResult::Queued);
  EXPECT_EQ(bus.send(frame(0x12), now, now + 10 * rt::kMillisecond), SendResult::Full);
  EXPECT_EQ(bus.tx_pending(), SocketCanBus::kTxQueue);
  EXPECT_EQ(bus.stats().tx_full, 1u);

  // The peer reads a few: poll() retries in order.
  can_frame cf;
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(p.peer_read(cf));
  now = rt::kMillisecond;
  bus.poll(now);
  EXPECT_LT(bus.tx_pending(), SocketCanBus::kTxQueue);
  const std::uint64_t tx_before = bus.stats().tx;
  EXPECT_GT(tx_before, static_cast<std::uint64_t>(sent));

  // Nobody reads any more; past the deadline the rest is dropped and counted.
  now = 20 * rt::kMillisecond;
  bus.poll(now);
  EXPECT_EQ(bus.tx_pending(), 0u);
  EXPECT_GT(bus.stats().tx_timeouts, 0u);
  EXPECT_EQ(bus.stats().tx + bus.stats().tx_timeouts, static_cast<std::uint64_t>(sent) + SocketCanBus::kTxQueue);
  EXPECT_GT(bus.stats().tx_retries, 0u);
}

TEST(SocketCan, ErrorFramesDriveTheErrorState) {
  Pair p;
  SocketCanBus bus;
  char err[128];
  ASSERT_TRUE(bus.attach(p.ours, "pair", err, sizeof err));
  auto error_frame = [&](canid_t cls, std::uint8_t d1) {
    can_frame cf{};
    cf.can_id = CAN_ERR_FLAG | cls;
    cf.can_dlc = CAN_ERR_DLC;
    cf.data[1] = d1;
    ASSERT_EQ(::write(p.peer, &cf, sizeof cf), static_cast<ssize_t>(sizeof cf));
  };
  hal::CanFrame g;
  error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING);
  EXPECT_FALSE(bus.receive(g));
  EXPECT_EQ(bus.error_state(), ErrorState::Warning);
  error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE);
  bus.receive(g);
  EXPECT_EQ(bus.error_state(), ErrorState::Passive);
  error_frame(CAN_ERR_BUSOFF, 0);
  bus.receive(g);
  EXPECT_EQ(bus.error_state(), ErrorState::BusOff);
  EXPECT_EQ(bus.send(frame(1), 0, rt::kSecond), SendResult::BusOff);
  error_frame(CAN_ERR_BUSOFF, 0);  // repeated report: still one entry
  error_frame(CAN_ERR_RESTARTED, 0);
  error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW);
  p.peer_send(0x55 | CAN_EFF_FLAG, 2);
  ASSERT_TRUE(bus.receive(g)) << "error frames are consumed, the data frame behind them returned";
  EXPECT_EQ(g.id, 0x55u);
  EXPECT_EQ(bus.error_state(), ErrorState::Active);
  EXPECT_EQ(bus.stats().bus_off_count, 1u);
  EXPECT_EQ(bus.stats().errors, 6u);
  EXPECT_EQ(bus.stats().rx_overruns, 1u);
}

TEST(SocketCan, ErrorFrameMapping) {
  const std::uint8_t none[8] = {};
  std::uint8_t d[8] = {};
  auto e = hal::apply_error_frame(ErrorState::Active, CAN_ERR_FLAG | CAN_ERR_BUSOFF, none);
  EXPECT_EQ(e.state, ErrorState::BusOff);
  EXPECT_TRUE(e.entered_bus_off);
  e = hal::apply_error_frame(ErrorState::BusOff, CAN_ERR_FLAG | CAN_ERR_BUSOFF, none);
  EXPECT_FALSE(e.entered_bus_off);
  d[1] = CAN_ERR_CRTL_RX_WARNING;
  EXPECT_EQ(hal::apply_error_frame(ErrorState::Active, CAN_ERR_FLAG | CAN_ERR_CRTL, d).state, ErrorState::Warning);
  d[1] = CAN_ERR_CRTL_ACTIVE;
  EXPECT_EQ(hal::apply_error_frame(ErrorState::Passive, CAN_ERR_FLAG | CAN_ERR_CRTL, d).state, ErrorState::Active);
  EXPECT_EQ(hal::apply_error_frame(ErrorState::Warning, CAN_ERR_FLAG | CAN_ERR_PROT, none).state, ErrorState::Warning);
  EXPECT_EQ(hal::apply_error_frame(ErrorState::Warning, 0x1234, none).state, ErrorState::Warning) << "not an error frame";
}

TEST(SocketCan, SteadyTrafficDoesNotAllocate) {
  Pair p;
  SocketCanBus bus;
  char err[128];
  ASSERT_TRUE(bus.attach(p.ours, "pair", err, sizeof err));
  rt::AllocGuard guard;
  can_frame cf;
  hal::CanFrame g;
  for (int i = 0; i < 2000; ++i) {
    bus.poll(i * rt::kMillisecond);
    bus.send(frame(0x100), i * rt::kMillisecond, (i + 10) * rt::kMillisecond);
    while (p.peer_read(cf)) {
    }
    p.peer_send(0x200 | CAN_EFF_FLAG, 8);
    while (bus.receive(g)) {
    }
  }
  EXPECT_EQ(guard.allocations(), 0u) << guard.describe();
  EXPECT_EQ(bus.stats().rx, 2000u);
}
