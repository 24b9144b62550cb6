#include "hardware/udp_socket.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace flexlab {

namespace {
[[noreturn]] void fail(const char* call) {
  throw std::runtime_error(std::string("udp: ") + call + ": " + std::strerror(errno));
}
}  // namespace

UdpPeer UdpSocket::resolve(const std::string& host, std::uint16_t port) {
  UdpPeer p;
  p.addr.sin_family = AF_INET;
  p.addr.sin_port = htons(port);
  if (host.empty()) {
    p.addr.sin_addr.s_addr = htonl(INADDR_ANY);
    return p;
  }
  if (inet_pton(AF_INET, host.c_str(), &p.addr.sin_addr) == 1) return p;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  if (getaddrinfo(host.c_str(), nullptr, &hints, &res) != 0 || !res) {
    throw std::invalid_argument("rig: unknown host \"" + host + "\"");
  }
  p.addr.sin_addr = reinterpret_cast<sockaddr_in*>(res->ai_addr)->sin_addr;
  freeaddrinfo(res);
  return p;
}

UdpSocket::UdpSocket(const std::string& host, std::uint16_t port) {
  const UdpPeer local = resolve(host, port);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail("socket");
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local.addr), sizeof local.addr) != 0) {
    const int e = errno;
    ::close(fd_);
    errno = e;
    fail(("bind " + host + ":" + std::to_string(port)).c_str());
  }
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

UdpSocket::UdpSocket(UdpSocket&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }

std::uint16_t UdpSocket::local_port() const {
  sockaddr_in a{};
  socklen_t n = sizeof a;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n) != 0) fail("getsockname");
  return ntohs(a.sin_port);
}

void UdpSocket::send_to(const UdpPeer& peer, std::span<const std::uint8_t> bytes) {
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), 0,
                             reinterpret_cast<const sockaddr*>(&peer.addr), sizeof peer.addr);
  // A peer that is gone (ECONNREFUSED from an earlier ICMP) is not our error: the
  // watchdogs deal with silence.
  if (n < 0 && errno != ECONNREFUSED && errno != EAGAIN && errno != EWOULDBLOCK) fail("sendto");
}

bool UdpSocket::wait_readable(double timeout) {
  pollfd p{fd_, POLLIN, 0};
  const int ms = timeout <= 0 ? 0 : static_cast<int>(std::ceil(timeout * 1e3));
  for (;;) {
    const int r = ::poll(&p, 1, ms);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) fail("poll");
    return r > 0;
  }
}

std::size_t UdpSocket::receive(std::span<std::uint8_t> buf, double timeout, UdpPeer* from) {
  if (!wait_readable(timeout)) return 0;
  for (;;) {
    sockaddr_in a{};
    socklen_t n = sizeof a;
    const ssize_t got = ::recvfrom(fd_, buf.data(), buf.size(), MSG_DONTWAIT | MSG_TRUNC,
                                   reinterpret_cast<sockaddr*>(&a), &n);
    if (got < 0) {
      // An ICMP "port unreachable" for an earlier send is reported here: not a datagram.
      if (errno == ECONNREFUSED || errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
      fail("recvfrom");
    }
    if (from) from->addr = a;
    // MSG_TRUNC reports the datagram's real size: a longer one is cut to buf's size
    // and the decoder refuses it on its length.
    return std::min(static_cast<std::size_t>(got), buf.size());
  }
}

}  // namespace flexlab
