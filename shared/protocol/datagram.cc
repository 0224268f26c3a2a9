#include "shared/protocol/datagram.h"

#include <sodium.h>

#include <cstdlib>
#include <cstring>

namespace kestrel::protocol {
namespace {

static_assert(crypto_aead_xchacha20poly1305_ietf_ABYTES == kTagBytes);
static_assert(kOverheadBytes <= 32, "the issue's budget: header plus tag at most 32 bytes");

constexpr uint8_t kDirectionBit = 0x08;
constexpr uint8_t kReservedBit = 0x04;
constexpr uint8_t kChannelMask = 0x03;
constexpr int kSessionBytes = 7;

void EnsureSodium() {
  static const bool ok = sodium_init() >= 0;
  if (!ok) std::abort();  // without libsodium nothing on the link can be trusted
}

void WriteHeader(const DatagramHeader& h, uint8_t* out) {
  out[0] = static_cast<uint8_t>(h.version << 4) |
           (h.direction == Direction::kAgentToOcu ? kDirectionBit : 0) |
           (static_cast<uint8_t>(h.channel) & kChannelMask);
  const uint64_t session = h.session_id & kSessionIdMask;
  std::memcpy(out + 1, &session, kSessionBytes);
  std::memcpy(out + 1 + kSessionBytes, &h.sequence, 8);
}

void MakeNonce(const DatagramHeader& h, uint8_t* nonce) {
  std::memset(nonce, 0, crypto_aead_xchacha20poly1305_ietf_NPUBBYTES);
  nonce[0] = static_cast<uint8_t>(h.direction);
  const uint64_t session = h.session_id & kSessionIdMask;
  std::memcpy(nonce + 1, &session, kSessionBytes);
  std::memcpy(nonce + 1 + kSessionBytes, &h.sequence, 8);
}

}  // namespace

const char* ToString(RejectReason r) {
  switch (r) {
    case RejectReason::kTruncated: return "truncated";
    case RejectReason::kBadVersion: return "bad version";
    case RejectReason::kBadHeader: return "bad header";
    case RejectReason::kAuthFailed: return "authentication failed";
    case RejectReason::kReplay: return "replay";
    case RejectReason::kUnknownMessage: return "unknown message id";
    case RejectReason::kBadLength: return "bad length";
    case RejectReason::kBadValue: return "bad value";
    case RejectReason::kBadFragment: return "bad fragment";
    case RejectReason::kWrongChannel: return "wrong channel";
    case RejectReason::kCount: break;
  }
  return "unknown";
}

std::vector<uint8_t> SealDatagram(const Key& key, const DatagramHeader& header,
                                  const uint8_t* payload, size_t payload_size) {
  EnsureSodium();
  std::vector<uint8_t> out(kHeaderBytes + payload_size + kTagBytes);
  WriteHeader(header, out.data());
  uint8_t nonce[crypto_aead_xchacha20poly1305_ietf_NPUBBYTES];
  MakeNonce(header, nonce);
  unsigned long long cipher_len = 0;
  crypto_aead_xchacha20poly1305_ietf_encrypt(out.data() + kHeaderBytes, &cipher_len, payload,
                                             payload_size, out.data(), kHeaderBytes, nullptr,
                                             nonce, key.data());
  out.resize(kHeaderBytes + cipher_len);
  return out;
}

std::optional<OpenedDatagram> OpenDatagram(const Key& key, Direction expected, const uint8_t* data,
                                           size_t size, RejectReason* reason) {
  EnsureSodium();
  if (size < kOverheadBytes + kMinPayloadBytes) {
    *reason = RejectReason::kTruncated;
    return std::nullopt;
  }
  if ((data[0] >> 4) != kProtocolVersion) {
    *reason = RejectReason::kBadVersion;
    return std::nullopt;
  }
  const uint8_t flags = data[0] & 0x0F;
  const uint8_t channel = flags & kChannelMask;
  const Direction direction = (flags & kDirectionBit) ? Direction::kAgentToOcu : Direction::kOcuToAgent;
  if ((flags & kReservedBit) != 0 || channel >= kChannelCount || direction != expected) {
    *reason = RejectReason::kBadHeader;
    return std::nullopt;
  }
  OpenedDatagram result;
  result.header.version = static_cast<uint8_t>(data[0] >> 4);
  result.header.channel = static_cast<Channel>(channel);
  result.header.direction = direction;
  std::memcpy(&result.header.session_id, data + 1, kSessionBytes);
  std::memcpy(&result.header.sequence, data + 1 + kSessionBytes, 8);
  uint8_t nonce[crypto_aead_xchacha20poly1305_ietf_NPUBBYTES];
  MakeNonce(result.header, nonce);
  result.payload.resize(size - kOverheadBytes);
  unsigned long long plain_len = 0;
  if (crypto_aead_xchacha20poly1305_ietf_decrypt(result.payload.data(), &plain_len, nullptr,
                                                 data + kHeaderBytes, size - kHeaderBytes, data,
                                                 kHeaderBytes, nonce, key.data()) != 0) {
    *reason = RejectReason::kAuthFailed;
    return std::nullopt;
  }
  result.payload.resize(plain_len);
  return result;
}

}  // namespace kestrel::protocol
