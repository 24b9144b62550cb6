// UdpSocket: one IPv4 UDP socket (POSIX), the transport of the rig protocol.
//
// Blocking only where asked: receive() waits at most `timeout` seconds (0 = poll).
// send_to()/send() never block for long (UDP). Errors of the OS throw
// std::runtime_error naming the call and errno's text. Not copyable; movable.
#pragma once

#include <netinet/in.h>

#include <cstdint>
#include <span>
#include <string>

namespace flexlab {

struct UdpPeer {
  sockaddr_in addr{};
  bool operator==(const UdpPeer& o) const {
    return addr.sin_addr.s_addr == o.addr.sin_addr.s_addr && addr.sin_port == o.addr.sin_port;
  }
};

class UdpSocket {
 public:
  /// Binds host:port (port 0 = any free port; host "" = 0.0.0.0).
  UdpSocket(const std::string& host, std::uint16_t port);
  ~UdpSocket();
  UdpSocket(UdpSocket&& o) noexcept;
  UdpSocket& operator=(UdpSocket&&) = delete;
  UdpSocket(const UdpSocket&) = delete;

  /// Resolves host (a dotted address or a name) to a peer; std::invalid_argument if unknown.
  static UdpPeer resolve(const std::string& host, std::uint16_t port);
  std::uint16_t local_port() const;

  void send_to(const UdpPeer& peer, std::span<const std::uint8_t> bytes);
  /// Waits up to timeout [s] (0 = poll) until a datagram can be read; true if one can.
  bool wait_readable(double timeout);
  /// Waits up to timeout [s] for a datagram; returns its size (0 if none came, or an empty one),
  /// the bytes in buf (truncated to buf's size) and the sender in *from.
  std::size_t receive(std::span<std::uint8_t> buf, double timeout, UdpPeer* from = nullptr);

 private:
  int fd_ = -1;
};

}  // namespace flexlab
