// The vehicle link's datagram socket (see tape/fi/link/socket.h).
#include "tape/fi/link/socket.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace tape::fi::link {

namespace {

__attribute__((format(printf, 3, 4))) void fail(char* err, std::size_t n, const char* fmt, ...) {
  if (!err || !n) return;
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(err, n, fmt, ap);
  va_end(ap);
}

bool make_peer(const LinkAddress& a, PeerAddr* p) {
  *p = PeerAddr{};
  if (a.transport == Transport::kUdp) {
    sockaddr_in in{};
    in.sin_family = AF_INET;
    in.sin_port = htons(a.port);
    if (inet_pton(AF_INET, a.host, &in.sin_addr) != 1) return false;
    std::memcpy(p->bytes, &in, sizeof in);
    p->len = sizeof in;
  } else {
    sockaddr_un un{};
    un.sun_family = AF_UNIX;
    std::memcpy(un.sun_path, a.path, std::strlen(a.path) + 1);
    std::memcpy(p->bytes, &un, sizeof un);
    p->len = static_cast<std::uint32_t>(offsetof(sockaddr_un, sun_path) + std::strlen(a.path) + 1);
  }
  return true;
}

}  // namespace

bool parse_address(const char* text, LinkAddress* out, char* err, std::size_t err_len) {
  *out = LinkAddress{};
  if (!text) text = "";
  if (std::strncmp(text, "unix:", 5) == 0) {
    const char* path = text + 5;
    const std::size_t n = std::strlen(path);
    if (n == 0 || n >= sizeof out->path) {
      fail(err, err_len, "'%s': a unix socket path must be 1..107 characters", text);
      return false;
    }
    out->transport = Transport::kUnix;
    std::memcpy(out->path, path, n + 1);
    return true;
  }
  if (std::strncmp(text, "udp:", 4) == 0) {
    const char* host = text + 4;
    const char* colon = std::strrchr(host, ':');
    if (!colon || colon == host || static_cast<std::size_t>(colon - host) >= sizeof out->host) {
      fail(err, err_len, "'%s': expected udp:HOST:PORT", text);
      return false;
    }
    const std::size_t hn = static_cast<std::size_t>(colon - host);
    char h[64];
    std::memcpy(h, host, hn);
    h[hn] = '\0';
    if (std::strcmp(h, "localhost") == 0) std::strcpy(h, "127.0.0.1");
    in_addr probe{};
    if (inet_pton(AF_INET, h, &probe) != 1) {
      fail(err, err_len, "'%s': '%s' is not a dotted IPv4 address (no name lookup)", text, h);
      return false;
    }
    char* end = nullptr;
    errno = 0;
    const long port = std::strtol(colon + 1, &end, 10);
    if (colon[1] == '\0' || *end != '\0' || errno != 0 || port < 1 || port > 65535) {
      fail(err, err_len, "'%s': the port must be 1..65535", text);
      return false;
    }
    out->transport = Transport::kUdp;
    std::memcpy(out->host, h, std::strlen(h) + 1);
    out->port = static_cast<std::uint16_t>(port);
    return true;
  }
  fail(err, err_len, "'%s': expected udp:HOST:PORT or unix:PATH", text);
  return false;
}

bool LinkSocket::make(const LinkAddress& a, char* err, std::size_t err_len) {
  close();
  addr_ = a;
  fd_ = ::socket(a.transport == Transport::kUdp ? AF_INET : AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    fail(err, err_len, "link: socket: %s", std::strerror(errno));
    return false;
  }
  // Room for a burst of map-change batches (the kernel caps this at net.core.[rw]mem_max).
  const int buf = 4 << 20;
  setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buf, sizeof buf);
  setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &buf, sizeof buf);
  return true;
}

bool LinkSocket::open_server(const LinkAddress& a, char* err, std::size_t err_len) {
  if (!make(a, err, err_len)) return false;
  PeerAddr self;
  if (!make_peer(a, &self)) {
    fail(err, err_len, "link: bad address");
    close();
    return false;
  }
  if (a.transport == Transport::kUnix) {
    struct stat st{};
    if (lstat(a.path, &st) == 0) {
      if (!S_ISSOCK(st.st_mode)) {
        fail(err, err_len, "link: unix:%s: exists and is not a socket", a.path);
        close();
        return false;
      }
      ::unlink(a.path);
    }
  }
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(self.bytes), self.len) != 0) {
    char where[160];
    if (a.transport == Transport::kUdp)
      std::snprintf(where, sizeof where, "udp:%s:%u", a.host, static_cast<unsigned>(a.port));
    else
      std::snprintf(where, sizeof where, "unix:%s", a.path);
    fail(err, err_len, "link: %s: cannot bind (%s)", where, std::strerror(errno));
    close();
    return false;
  }
  unlink_on_close_ = a.transport == Transport::kUnix;
  return true;
}

bool LinkSocket::open_client(const LinkAddress& a, char* err, std::size_t err_len) {
  if (!make(a, err, err_len)) return false;
  if (!make_peer(a, &server_)) {
    fail(err, err_len, "link: bad address");
    close();
    return false;
  }
  int rc;
  if (a.transport == Transport::kUdp) {
    sockaddr_in any{};
    any.sin_family = AF_INET;
    rc = ::bind(fd_, reinterpret_cast<const sockaddr*>(&any), sizeof any);
  } else {
    // Autobind: an abstract name the server can answer to (Linux).
    sockaddr_un un{};
    un.sun_family = AF_UNIX;
    rc = ::bind(fd_, reinterpret_cast<const sockaddr*>(&un), sizeof(sa_family_t));
  }
  if (rc != 0) {
    fail(err, err_len, "link: client socket: cannot bind (%s)", std::strerror(errno));
    close();
    return false;
  }
  // Connected: only the server's datagrams arrive, and poll(POLLOUT) sees a Unix server's queue.
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(server_.bytes), server_.len) != 0) {
    if (a.transport == Transport::kUdp)
      fail(err, err_len, "link: udp:%s:%u: cannot connect (%s)", a.host, static_cast<unsigned>(a.port), std::strerror(errno));
    else
      fail(err, err_len, "link: unix:%s: no tape-fc there (%s)", a.path, std::strerror(errno));
    close();
    return false;
  }
  connected_ = true;
  return true;
}

void LinkSocket::close() {
  if (fd_ >= 0) ::close(fd_);
  if (unlink_on_close_) ::unlink(addr_.path);
  unlink_on_close_ = false;
  connected_ = false;
  fd_ = -1;
}

bool LinkSocket::receive(std::uint8_t* buf, std::size_t cap, std::size_t* len, PeerAddr* from) {
  if (fd_ < 0) return false;
  sockaddr_storage ss{};
  socklen_t sl = sizeof ss;
  const ssize_t n = ::recvfrom(fd_, buf, cap, MSG_DONTWAIT | MSG_TRUNC, reinterpret_cast<sockaddr*>(&ss), &sl);
  if (n < 0) return false;
  *len = static_cast<std::size_t>(n);
  if (from) {
    *from = PeerAddr{};
    const std::size_t l = sl < PeerAddr::kMax ? sl : PeerAddr::kMax;
    std::memcpy(from->bytes, &ss, l);
    from->len = static_cast<std::uint32_t>(l);
  }
  return true;
}

bool LinkSocket::send(const std::uint8_t* buf, std::size_t len, const PeerAddr& to) {
  if (fd_ < 0 || to.empty()) return false;
  if (connected_ && to == server_) return ::send(fd_, buf, len, MSG_DONTWAIT | MSG_NOSIGNAL) == static_cast<ssize_t>(len);
  const ssize_t n = ::sendto(fd_, buf, len, MSG_DONTWAIT | MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(to.bytes),
                             static_cast<socklen_t>(to.len));
  return n == static_cast<ssize_t>(len);
}

bool LinkSocket::wait_readable(int timeout_ms) const {
  if (fd_ < 0) return false;
  pollfd p{fd_, POLLIN, 0};
  int rc;
  do {
    rc = ::poll(&p, 1, timeout_ms);
  } while (rc < 0 && errno == EINTR);
  return rc > 0 && (p.revents & POLLIN);
}

bool LinkSocket::wait_writable(int timeout_ms) const {
  if (fd_ < 0) return false;
  pollfd p{fd_, POLLOUT, 0};
  int rc;
  do {
    rc = ::poll(&p, 1, timeout_ms);
  } while (rc < 0 && errno == EINTR);
  return rc > 0 && (p.revents & POLLOUT);
}

}  // namespace tape::fi::link
