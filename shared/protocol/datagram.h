#pragma once
// The datagram frame: a 16-byte plaintext header (authenticated) followed by the encrypted payload
// and a 16-byte Poly1305 tag (XChaCha20-Poly1305, libsodium). Overhead: 32 bytes per datagram.
//
//   offset size field
//   0      1    bits 4-7 version (kProtocolVersion), bit 3 direction (1 = agent to OCU),
//               bit 2 zero, bits 0-1 channel
//   1      7    session id of the sender (u56 LE), random per sender and peer
//   8      8    sequence number (u64 LE), per session, starting at 1
//   16     n    ciphertext of the payload: [u16 message id][fields]
//   16+n   16   tag
//
// The nonce is [direction][session][sequence] padded with zeros: a sender never repeats a
// sequence within a session, and 56 random bits make two sessions under one key alike only by a
// chance of about n^2 / 2^57 for n sessions ever, so a nonce is not reused for the key.

#include <cstdint>
#include <optional>
#include <vector>

#include "shared/protocol/catalog.h"
#include "shared/protocol/key_file.h"

namespace kestrel::protocol {

inline constexpr uint8_t kProtocolVersion = 1;
inline constexpr size_t kHeaderBytes = 16;
inline constexpr size_t kTagBytes = 16;
inline constexpr size_t kOverheadBytes = kHeaderBytes + kTagBytes;
inline constexpr size_t kMinPayloadBytes = 2;  // the message id

// Which way a datagram travels; part of the nonce, so a datagram reflected back is rejected.
enum class Direction : uint8_t { kOcuToAgent = 0, kAgentToOcu = 1 };

struct DatagramHeader {
  uint8_t version = kProtocolVersion;
  Channel channel = Channel::kTelemetry;
  Direction direction = Direction::kOcuToAgent;
  uint64_t session_id = 0;  // 56 bits used
  uint64_t sequence = 0;
};

inline constexpr uint64_t kSessionIdMask = (uint64_t{1} << 56) - 1;

// Why a received datagram was rejected. Every reason is counted in the link statistics.
enum class RejectReason : uint8_t {
  kTruncated = 0,       // shorter than header + message id + tag
  kBadVersion,          // version byte we do not speak
  kBadHeader,           // reserved flag bits set, unknown channel, or our own direction
  kAuthFailed,          // wrong key, forged or corrupted
  kReplay,              // sequence already seen, too old for the window, or a retired session
  kUnknownMessage,      // authentic, but the message id is not in the catalog
  kBadLength,           // a length inside the payload disagrees with the datagram
  kBadValue,            // a field outside its allowed values
  kBadFragment,         // inconsistent fragment of a bulk object
  kWrongChannel,        // message sent on a channel the catalog does not give it
  kCount
};
inline constexpr int kRejectReasonCount = static_cast<int>(RejectReason::kCount);
const char* ToString(RejectReason r);

// Encrypts payload into a complete datagram.
std::vector<uint8_t> SealDatagram(const Key& key, const DatagramHeader& header,
                                  const uint8_t* payload, size_t payload_size);

// A datagram that passed authentication.
struct OpenedDatagram {
  DatagramHeader header;
  std::vector<uint8_t> payload;
};

// Parses and decrypts a datagram that must travel in `expected` direction. On failure returns
// nothing and sets *reason.
std::optional<OpenedDatagram> OpenDatagram(const Key& key, Direction expected, const uint8_t* data,
                                           size_t size, RejectReason* reason);

}  // namespace kestrel::protocol
