#include "shared/protocol/datagram.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "shared/testing/link_test_helpers.h"

namespace kestrel::protocol {
namespace {

using Bytes = std::vector<uint8_t>;

DatagramHeader MakeHeader(Channel channel, Direction direction, uint64_t session,
                          uint64_t sequence) {
  DatagramHeader h;
  h.channel = channel;
  h.direction = direction;
  h.session_id = session;
  h.sequence = sequence;
  return h;
}

Bytes Seal(const Key& key, const DatagramHeader& h, const Bytes& payload) {
  return SealDatagram(key, h, payload.data(), payload.size());
}

std::optional<OpenedDatagram> Open(const Key& key, Direction expected, const Bytes& d,
                                   RejectReason* reason) {
  return OpenDatagram(key, expected, d.data(), d.size(), reason);
}

Bytes SamplePayload(size_t size) {
  Bytes p(size);
  for (size_t i = 0; i < size; ++i) p[i] = static_cast<uint8_t>(i * 7 + 3);
  return p;
}

TEST(DatagramTest, RoundTripsEveryChannelAndDirection) {
  const Key key = testing::TestKey();
  for (Channel channel : {Channel::kControl, Channel::kTelemetry, Channel::kBulk}) {
    for (Direction direction : {Direction::kOcuToAgent, Direction::kAgentToOcu}) {
      const DatagramHeader h = MakeHeader(channel, direction, 0xA1B2C3D4E5F607ull, 0x123456789ABCull);
      const Bytes payload = SamplePayload(100);
      RejectReason reason{};
      const auto opened = Open(key, direction, Seal(key, h, payload), &reason);
      ASSERT_TRUE(opened.has_value()) << ToString(reason);
      EXPECT_EQ(opened->payload, payload);
      EXPECT_EQ(opened->header.version, kProtocolVersion);
      EXPECT_EQ(opened->header.channel, channel);
      EXPECT_EQ(opened->header.direction, direction);
      EXPECT_EQ(opened->header.session_id, 0xA1B2C3D4E5F607ull);  // all 56 bits
      EXPECT_EQ(opened->header.sequence, 0x123456789ABCull);
    }
  }
}

TEST(DatagramTest, OverheadIsThirtyTwoBytes) {
  static_assert(kOverheadBytes == 32);
  static_assert(kOverheadBytes <= 32);
  const Key key = testing::TestKey();
  for (size_t size : {size_t{2}, size_t{3}, size_t{100}, size_t{1170}, size_t{65000}}) {
    const Bytes d =
        Seal(key, MakeHeader(Channel::kBulk, Direction::kAgentToOcu, 1, 1), SamplePayload(size));
    EXPECT_EQ(d.size(), size + 32) << size;
  }
}

TEST(DatagramTest, PayloadIsEncrypted) {
  const Key key = testing::TestKey();
  const Bytes payload(64, 0x41);
  const Bytes d = Seal(key, MakeHeader(Channel::kControl, Direction::kOcuToAgent, 9, 9), payload);
  const Bytes ciphertext(d.begin() + kHeaderBytes, d.end() - kTagBytes);
  EXPECT_NE(ciphertext, payload);
  // The same payload under the next sequence number encrypts differently (a fresh nonce).
  const Bytes next =
      Seal(key, MakeHeader(Channel::kControl, Direction::kOcuToAgent, 9, 10), payload);
  EXPECT_NE(Bytes(next.begin() + kHeaderBytes, next.end()),
            Bytes(d.begin() + kHeaderBytes, d.end()));
}

TEST(DatagramTest, WrongKeyFailsAuthentication) {
  const Key key = testing::TestKey();
  Key other = key;
  other[31] ^= 1;
  const Bytes d =
      Seal(key, MakeHeader(Channel::kTelemetry, Direction::kAgentToOcu, 5, 5), SamplePayload(20));
  RejectReason reason{};
  EXPECT_FALSE(Open(other, Direction::kAgentToOcu, d, &reason).has_value());
  EXPECT_EQ(reason, RejectReason::kAuthFailed);
}

TEST(DatagramTest, RejectsEverySingleBitFlip) {
  const Key key = testing::TestKey();
  const Bytes d = Seal(key, MakeHeader(Channel::kTelemetry, Direction::kAgentToOcu, 0x01020304, 77),
                       SamplePayload(40));
  RejectReason reason{};
  ASSERT_TRUE(Open(key, Direction::kAgentToOcu, d, &reason).has_value());
  for (size_t bit = 0; bit < d.size() * 8; ++bit) {
    Bytes bad = d;
    bad[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
    reason = RejectReason::kCount;
    ASSERT_FALSE(Open(key, Direction::kAgentToOcu, bad, &reason).has_value()) << "bit " << bit;
    if (bit >= 4 && bit < 8) {
      EXPECT_EQ(reason, RejectReason::kBadVersion) << "bit " << bit;
    } else if (bit < 4) {
      // Flags: the low channel bit turns telemetry (1) into control (0): only the tag notices.
      EXPECT_TRUE(reason == RejectReason::kBadHeader || reason == RejectReason::kAuthFailed)
          << "bit " << bit << ": " << ToString(reason);
    } else {
      EXPECT_EQ(reason, RejectReason::kAuthFailed) << "bit " << bit;
    }
  }
}

TEST(DatagramTest, RejectsTruncatedDatagrams) {
  const Key key = testing::TestKey();
  const Bytes d =
      Seal(key, MakeHeader(Channel::kControl, Direction::kOcuToAgent, 3, 3), SamplePayload(2));
  ASSERT_EQ(d.size(), kOverheadBytes + kMinPayloadBytes);
  for (size_t len = 0; len < d.size(); ++len) {
    RejectReason reason{};
    EXPECT_FALSE(OpenDatagram(key, Direction::kOcuToAgent, d.data(), len, &reason).has_value());
    EXPECT_EQ(reason, RejectReason::kTruncated) << len;
  }
  // Long enough for the header but cut short of its tag: authentication fails.
  const Bytes longer =
      Seal(key, MakeHeader(Channel::kControl, Direction::kOcuToAgent, 3, 4), SamplePayload(50));
  RejectReason reason{};
  EXPECT_FALSE(
      OpenDatagram(key, Direction::kOcuToAgent, longer.data(), longer.size() - 1, &reason));
  EXPECT_EQ(reason, RejectReason::kAuthFailed);
}

TEST(DatagramTest, RejectsEmptyPayload) {
  const Key key = testing::TestKey();
  const Bytes d = Seal(key, MakeHeader(Channel::kControl, Direction::kOcuToAgent, 3, 3), Bytes{});
  RejectReason reason{};
  EXPECT_FALSE(Open(key, Direction::kOcuToAgent, d, &reason).has_value());
  EXPECT_EQ(reason, RejectReason::kTruncated);
}

TEST(DatagramTest, RejectsOtherVersions) {
  const Key key = testing::TestKey();
  DatagramHeader h = MakeHeader(Channel::kControl, Direction::kOcuToAgent, 3, 3);
  for (uint8_t version : {uint8_t{0}, uint8_t{2}, uint8_t{255}}) {
    h.version = version;
    RejectReason reason{};
    EXPECT_FALSE(
        Open(key, Direction::kOcuToAgent, Seal(key, h, SamplePayload(8)), &reason).has_value());
    EXPECT_EQ(reason, RejectReason::kBadVersion) << int{version};
  }
}

TEST(DatagramTest, RejectsReservedFlagBitsAndUnknownChannel) {
  const Key key = testing::TestKey();
  const Bytes d =
      Seal(key, MakeHeader(Channel::kControl, Direction::kOcuToAgent, 3, 3), SamplePayload(8));
  Bytes reserved = d;
  reserved[0] |= 0x04;
  {
    RejectReason reason{};
    EXPECT_FALSE(Open(key, Direction::kOcuToAgent, reserved, &reason).has_value());
    EXPECT_EQ(reason, RejectReason::kBadHeader);
  }
  Bytes channel3 = d;
  channel3[0] |= 0x03;
  RejectReason reason{};
  EXPECT_FALSE(Open(key, Direction::kOcuToAgent, channel3, &reason).has_value());
  EXPECT_EQ(reason, RejectReason::kBadHeader);
}

TEST(DatagramTest, RejectsReflectedDatagrams) {
  const Key key = testing::TestKey();
  const Bytes ours =
      Seal(key, MakeHeader(Channel::kControl, Direction::kOcuToAgent, 3, 3), SamplePayload(8));
  RejectReason reason{};
  // The OCU expects agent-to-OCU datagrams: its own, reflected back, are refused by the header...
  EXPECT_FALSE(Open(key, Direction::kAgentToOcu, ours, &reason).has_value());
  EXPECT_EQ(reason, RejectReason::kBadHeader);
  // ...and flipping the direction bit to pass that check breaks the tag (the bit is in the nonce).
  Bytes flipped = ours;
  flipped[0] ^= 0x08;
  EXPECT_FALSE(Open(key, Direction::kAgentToOcu, flipped, &reason).has_value());
  EXPECT_EQ(reason, RejectReason::kAuthFailed);
}

TEST(DatagramTest, HeaderLayoutIsAsDocumented) {
  const Key key = testing::TestKey();
  const Bytes d = Seal(
      key, MakeHeader(Channel::kBulk, Direction::kAgentToOcu, 0xA1B2C3D4E5F607ull,
                      0x0102030405060708ull),
      SamplePayload(2));
  const Bytes header(d.begin(), d.begin() + kHeaderBytes);
  // Version 1 in the high nibble, direction bit 3, channel 2; session u56 LE; sequence u64 LE.
  const Bytes expected = {0x1A, 0x07, 0xF6, 0xE5, 0xD4, 0xC3, 0xB2, 0xA1,
                          0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01};
  EXPECT_EQ(header, expected);
}

// Pins the nonce derivation ([direction][session u56 LE][sequence LE] zero-padded to 24 bytes), the
// AEAD (XChaCha20-Poly1305 IETF with the 16-byte header as associated data) and the header layout:
// computed with a separate script calling libsodium 1.0.18 directly (not this code), and
// hard-coded. Any change here breaks compatibility with deployed vehicles.
TEST(DatagramTest, GoldenDatagram) {
  const Key key = testing::TestKey();  // bytes 0..31
  const DatagramHeader h = MakeHeader(Channel::kControl, Direction::kAgentToOcu, 0x01020304, 5);
  // The CommandAck of the catalog golden test: id 17, command 0x01020304, refused, "no".
  const Bytes payload = {0x11, 0x00, 0x04, 0x03, 0x02, 0x01, 0x01, 0x02, 0x00, 'n', 'o'};
  const Bytes expected = {
      0x18, 0x04, 0x03, 0x02, 0x01, 0x00, 0x00, 0x00,                    // header: flags, session
      0x05, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,                    //   sequence
      0xA0, 0x9F, 0x0B, 0x45, 0x84, 0x75, 0x4E, 0x57, 0xBE, 0xB1, 0x79,  // ciphertext
      0xB7, 0xFA, 0x2B, 0x4D, 0xD6, 0x0C, 0xD7, 0x92,                    // tag
      0x4E, 0x9C, 0x84, 0x5F, 0x9D, 0x1B, 0x52, 0xDC,                    //
  };
  const Bytes d = Seal(key, h, payload);
  EXPECT_EQ(d, expected);
  RejectReason reason{};
  const auto opened = Open(key, Direction::kAgentToOcu, expected, &reason);
  ASSERT_TRUE(opened.has_value()) << ToString(reason);
  EXPECT_EQ(opened->payload, payload);
}

TEST(DatagramTest, NamesEveryRejectReason) {
  for (int r = 0; r < kRejectReasonCount; ++r) {
    EXPECT_STRNE(ToString(static_cast<RejectReason>(r)), "unknown") << r;
  }
}

}  // namespace
}  // namespace kestrel::protocol
