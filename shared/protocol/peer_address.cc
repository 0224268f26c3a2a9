#include "shared/protocol/peer_address.h"

#include <arpa/inet.h>

namespace kestrel::protocol {

std::string PeerAddress::ToString() const {
  return std::to_string(ipv4 >> 24) + "." + std::to_string((ipv4 >> 16) & 255) + "." +
         std::to_string((ipv4 >> 8) & 255) + "." + std::to_string(ipv4 & 255) + ":" +
         std::to_string(port);
}

std::optional<PeerAddress> PeerAddress::Parse(const std::string& host, uint16_t port) {
  const std::string h = host == "localhost" ? "127.0.0.1" : host;
  in_addr addr{};
  if (inet_pton(AF_INET, h.c_str(), &addr) != 1) return std::nullopt;
  return PeerAddress{ntohl(addr.s_addr), port};
}

}  // namespace kestrel::protocol
