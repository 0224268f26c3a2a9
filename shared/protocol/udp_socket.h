#pragma once
// A non-blocking IPv4 UDP socket: the one transport of the link.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "shared/protocol/peer_address.h"

namespace kestrel::protocol {

class UdpSocket {
 public:
  // Binds to bind_address:port (port 0 picks a free port). On failure, ok() is false and
  // error() says why.
  UdpSocket(const std::string& bind_address, uint16_t port);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  bool ok() const { return fd_ >= 0; }
  const std::string& error() const { return error_; }
  // The port actually bound.
  uint16_t port() const { return port_; }
  int fd() const { return fd_; }

  // Sends one datagram; returns false (and counts it) when the kernel refused it.
  bool SendTo(const PeerAddress& to, const std::vector<uint8_t>& datagram);

  struct Datagram {
    PeerAddress from;
    std::vector<uint8_t> data;
  };
  // Returns the next waiting datagram, or nothing when none is waiting.
  std::optional<Datagram> Receive();

  // Waits up to timeout_ms for a datagram to arrive; returns true when one is waiting.
  bool WaitReadable(int timeout_ms) const;

  uint64_t send_errors() const { return send_errors_; }
  // The receive buffer the kernel granted (it may be smaller than asked for).
  int receive_buffer_bytes() const { return receive_buffer_bytes_; }

 private:
  int fd_ = -1;
  uint16_t port_ = 0;
  std::string error_;
  uint64_t send_errors_ = 0;
  int receive_buffer_bytes_ = 0;
  std::vector<uint8_t> buffer_;
};

}  // namespace kestrel::protocol
