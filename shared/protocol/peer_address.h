#pragma once
// An IPv4 UDP address, the identity of a peer on the link.

#include <cstdint>
#include <optional>
#include <string>

namespace kestrel::protocol {

struct PeerAddress {
  uint32_t ipv4 = 0;  // host byte order
  uint16_t port = 0;

  // Formats as "a.b.c.d:port".
  std::string ToString() const;
  // Parses a dotted IPv4 address (or "localhost") and a port; nothing when malformed.
  static std::optional<PeerAddress> Parse(const std::string& host, uint16_t port);

  bool operator==(const PeerAddress& o) const { return ipv4 == o.ipv4 && port == o.port; }
  bool operator!=(const PeerAddress& o) const { return !(*this == o); }
  bool operator<(const PeerAddress& o) const {
    return ipv4 != o.ipv4 ? ipv4 < o.ipv4 : port < o.port;
  }
};

}  // namespace kestrel::protocol
