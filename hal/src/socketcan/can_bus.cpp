// The SocketCAN backend (see tape/hal/socketcan/can_bus.h). By the book of the kernel's
// Documentation/networking/can.rst: PF_CAN/SOCK_RAW/CAN_RAW, SIOCGIFINDEX + bind, CAN_RAW_FILTER,
// CAN_RAW_ERR_FILTER, SO_TIMESTAMP, SO_RXQ_OVFL, struct can_frame records with CAN_EFF_FLAG.
#include "tape/hal/socketcan/can_bus.h"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace tape::hal {

namespace {

void fail(char* err, std::size_t n, const char* iface, const char* what, int e) {
  if (err && n) std::snprintf(err, n, "can: %s: %s (%s)", iface, what, std::strerror(e));
}

rt::Nanos realtime_now() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<rt::Nanos>(ts.tv_sec) * rt::kSecond + ts.tv_nsec;
}

bool set_nonblocking(int fd) {
  const int fl = fcntl(fd, F_GETFL, 0);
  return fl >= 0 && fcntl(fd, F_SETFL, fl | O_NONBLOCK) == 0;
}

}  // namespace

ErrorFrameEffect apply_error_frame(ErrorState current, std::uint32_t can_id, const std::uint8_t* data) {
  ErrorFrameEffect e{current, false, false};
  if ((can_id & CAN_ERR_FLAG) == 0) return e;
  const std::uint32_t cls = can_id & CAN_ERR_MASK;
  if (cls & CAN_ERR_CRTL) {
    const std::uint8_t c = data[1];
    if (c & CAN_ERR_CRTL_RX_OVERFLOW) e.rx_overflow = true;
    if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
      e.state = ErrorState::Passive;
    } else if (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) {
      e.state = ErrorState::Warning;
    } else if (c & CAN_ERR_CRTL_ACTIVE) {
      e.state = ErrorState::Active;
    }
  }
  if (cls & CAN_ERR_RESTARTED) e.state = ErrorState::Active;
  if (cls & CAN_ERR_BUSOFF) {
    e.entered_bus_off = current != ErrorState::BusOff;
    e.state = ErrorState::BusOff;
  }
  return e;
}

bool SocketCanBus::open(const char* iface, char* err, std::size_t err_len) {
  close();
  if (iface == nullptr || iface[0] == '\0' || std::strlen(iface) >= IFNAMSIZ) {
    if (err && err_len)
      std::snprintf(err, err_len, "can: %s: not an interface name (1 to %d characters)",
                    iface ? iface : "", IFNAMSIZ - 1);
    return false;
  }
  std::snprintf(name_, sizeof name_, "%s", iface);
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    const bool no_can = e == EAFNOSUPPORT || e == EPROTONOSUPPORT;
    if (err && err_len)
      std::snprintf(err, err_len, "can: %s: %s (socket: %s)", iface,
                    no_can ? "this kernel has no SocketCAN support" : "cannot open a CAN_RAW socket",
                    std::strerror(e));
    return false;
  }
  ifreq ifr{};
  std::snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", iface);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    const int e = errno;
    fail(err, err_len, iface, e == ENODEV ? "no such CAN interface" : "interface lookup failed", e);
    ::close(fd);
    return false;
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
    const int e = errno;
    fail(err, err_len, iface, "cannot bind the CAN_RAW socket", e);
    ::close(fd);
    return false;
  }
  const can_err_mask_t err_mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_ACK |
                                  CAN_ERR_BUSOFF | CAN_ERR_RESTARTED;
  const int one = 1;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0 ||
      ::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one) < 0 ||
      ::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0 || !set_nonblocking(fd)) {
    const int e = errno;
    fail(err, err_len, iface, "cannot configure the CAN_RAW socket", e);
    ::close(fd);
    return false;
  }
  fd_ = fd;
  kernel_can_ = true;
  state_ = ErrorState::Active;
  return set_filters(filters_.list());
}

bool SocketCanBus::attach(int fd, const char* name, char* err, std::size_t err_len) {
  close();
  std::snprintf(name_, sizeof name_, "%s", name ? name : "");
  if (fd < 0 || !set_nonblocking(fd)) {
    fail(err, err_len, name_, "not an open socket", fd < 0 ? EBADF : errno);
    return false;
  }
  const int one = 1;
  (void)::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one);  // best effort off CAN
  fd_ = fd;
  kernel_can_ = false;
  state_ = ErrorState::Active;
  return true;
}

void SocketCanBus::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  txq_.clear();
}

bool SocketCanBus::set_filters(std::span<const CanFilter> filters) {
  if (!filters_.assign(filters)) return false;
  if (fd_ < 0 || !kernel_can_) return true;
  can_filter kf[FilterSet::kMaxFilters];
  std::size_t n = 0;
  for (const CanFilter& f : filters_.list()) {
    kf[n].can_id = (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
    kf[n].can_mask = (f.mask & CAN_EFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    ++n;
  }
  if (n == 0) {  // everything extended, no remote frames
    kf[0].can_id = CAN_EFF_FLAG;
    kf[0].can_mask = CAN_EFF_FLAG | CAN_RTR_FLAG;
    n = 1;
  }
  return ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, kf, static_cast<socklen_t>(n * sizeof(can_filter))) == 0;
}

SocketCanBus::Write SocketCanBus::write_frame(const CanFrame& f) {
  can_frame cf{};
  cf.can_id = (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
  cf.can_dlc = f.dlc;
  std::memcpy(cf.data, f.data, f.dlc);
  const ssize_t n = ::write(fd_, &cf, sizeof cf);
  if (n == static_cast<ssize_t>(sizeof cf)) return Write::Ok;
  if (n < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK)) return Write::Again;
  return Write::Fail;
}

void SocketCanBus::flush(rt::Nanos now) {
  while (!txq_.empty()) {
    TxItem& head = txq_[0];
    TxItem gone;
    if (head.deadline < now) {
      txq_.pop(gone);
      ++stats_.tx_timeouts;
      continue;
    }
    const Write w = write_frame(head.frame);
    if (w == Write::Again) {
      ++stats_.tx_retries;
      return;
    }
    txq_.pop(gone);
    if (w == Write::Ok)
      ++stats_.tx;
    else
      ++stats_.tx_errors;
  }
}

SendResult SocketCanBus::send(const CanFrame& frame, rt::Nanos now, rt::Nanos deadline) {
  now_ = now;
  if (!is_valid(frame) || fd_ < 0) {
    ++stats_.tx_errors;
    return fd_ < 0 ? SendResult::Error : SendResult::Invalid;
  }
  if (state_ == ErrorState::BusOff) {
    ++stats_.tx_errors;
    return SendResult::BusOff;
  }
  flush(now);
  if (txq_.empty()) {
    const Write w = write_frame(frame);
    if (w == Write::Ok) {
      ++stats_.tx;
      return SendResult::Sent;
    }
    if (w == Write::Fail) {
      ++stats_.tx_errors;
      return SendResult::Error;
    }
    ++stats_.tx_retries;
  }
  if (!txq_.push(TxItem{frame, deadline})) {
    ++stats_.tx_full;
    return SendResult::Full;
  }
  return SendResult::Queued;
}

void SocketCanBus::poll(rt::Nanos now) {
  now_ = now;
  realtime_offset_ = realtime_now() - now;
  if (fd_ >= 0) flush(now);
}

bool SocketCanBus::receive(CanFrame& out) {
  if (fd_ < 0) return false;
  for (;;) {
    can_frame cf{};
    iovec iov{&cf, sizeof cf};
    alignas(cmsghdr) unsigned char ctrl[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = ctrl;
    msg.msg_controllen = sizeof ctrl;
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) return false;  // EAGAIN: nothing waiting (other errors: next poll tries again)
    if (static_cast<std::size_t>(n) < sizeof cf) {
      ++stats_.errors;  // CAN FD or a short record: not ours
      continue;
    }
    rt::Nanos ts = now_;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMP) {
        timeval tv;
        std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
        ts = static_cast<rt::Nanos>(tv.tv_sec) * rt::kSecond + tv.tv_usec * rt::kMicrosecond - realtime_offset_;
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t drops;
        std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
        stats_.rx_overruns += drops - kernel_drops_;  // the kernel's count is cumulative
        kernel_drops_ = drops;
      }
    }
    if (cf.can_id & CAN_ERR_FLAG) {
      const ErrorFrameEffect e = apply_error_frame(state_, cf.can_id, cf.data);
      ++stats_.errors;
      if (e.entered_bus_off) ++stats_.bus_off_count;
      if (e.rx_overflow) ++stats_.rx_overruns;
      state_ = e.state;
      continue;
    }
    if ((cf.can_id & CAN_EFF_FLAG) == 0 || (cf.can_id & CAN_RTR_FLAG) || cf.can_dlc > 8) {
      ++stats_.rx_filtered;  // standard-ID, remote or malformed frames are not DroneCAN
      continue;
    }
    const std::uint32_t id = cf.can_id & CAN_EFF_MASK;
    if (!filters_.matches(id)) {
      ++stats_.rx_filtered;
      continue;
    }
    out.id = id;
    out.dlc = cf.can_dlc;
    std::memcpy(out.data, cf.data, 8);
    out.timestamp = ts;
    ++stats_.rx;
    return true;
  }
}

}  // namespace tape::hal
