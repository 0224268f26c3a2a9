#include "shared/protocol/udp_socket.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace kestrel::protocol {

UdpSocket::UdpSocket(const std::string& bind_address, uint16_t port) : buffer_(65536) {
  std::optional<PeerAddress> addr = PeerAddress::Parse(bind_address, port);
  if (!addr) {
    error_ = "invalid bind address '" + bind_address + "'";
    return;
  }
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    error_ = std::string("socket: ") + std::strerror(errno);
    return;
  }
  // Bulk bursts (a scan is two datagrams, images many) overflow the default buffer. Unprivileged,
  // the kernel caps the request at net.core.rmem_max; what we got is kept for the owner to report.
  const int buffer_bytes = 4 << 20;
  if (::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &buffer_bytes, sizeof buffer_bytes) != 0) {
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buffer_bytes, sizeof buffer_bytes);
  }
  if (::setsockopt(fd_, SOL_SOCKET, SO_SNDBUFFORCE, &buffer_bytes, sizeof buffer_bytes) != 0) {
    ::setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &buffer_bytes, sizeof buffer_bytes);
  }
  socklen_t opt_len = sizeof receive_buffer_bytes_;
  ::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes_, &opt_len);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(port);
  sa.sin_addr.s_addr = htonl(addr->ipv4);
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0) {
    error_ = "cannot bind UDP " + addr->ToString() + ": " + std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    return;
  }
  socklen_t len = sizeof sa;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&sa), &len);
  port_ = ntohs(sa.sin_port);
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSocket::SendTo(const PeerAddress& to, const std::vector<uint8_t>& datagram) {
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(to.port);
  sa.sin_addr.s_addr = htonl(to.ipv4);
  const ssize_t n = ::sendto(fd_, datagram.data(), datagram.size(), 0,
                             reinterpret_cast<sockaddr*>(&sa), sizeof sa);
  if (n != static_cast<ssize_t>(datagram.size())) {
    ++send_errors_;
    return false;
  }
  return true;
}

std::optional<UdpSocket::Datagram> UdpSocket::Receive() {
  if (fd_ < 0) return std::nullopt;
  for (;;) {
    sockaddr_in sa{};
    socklen_t len = sizeof sa;
    const ssize_t n = ::recvfrom(fd_, buffer_.data(), buffer_.size(), 0,
                                 reinterpret_cast<sockaddr*>(&sa), &len);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == ECONNREFUSED) continue;  // ICMP from a peer that went away; try the next one
      return std::nullopt;
    }
    Datagram d;
    d.from = PeerAddress{ntohl(sa.sin_addr.s_addr), ntohs(sa.sin_port)};
    d.data.assign(buffer_.begin(), buffer_.begin() + n);
    return d;
  }
}

bool UdpSocket::WaitReadable(int timeout_ms) const {
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0;
}

}  // namespace kestrel::protocol
