// Feeds mutated and random datagrams to the receiving side of the link. Runs under ASan and UBSan
// in CI: the properties are no crash, no forgery accepted and no message from a mutated datagram.

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "shared/protocol/catalog.h"
#include "shared/protocol/datagram.h"
#include "shared/protocol/fragmenter.h"
#include "shared/protocol/link_endpoint.h"
#include "shared/testing/link_test_helpers.h"
#include "shared/testing/sample_messages.h"

namespace kestrel::protocol {
namespace {

using Bytes = std::vector<uint8_t>;

constexpr uint32_t kSeed = 0x6B657374;  // fixed: a failure reproduces exactly
constexpr int kMutatedDatagrams = 120000;
constexpr int kRandomStrings = 30000;
constexpr int kRandomPayloads = 200000;
constexpr int kAuthenticGarbage = 30000;
const PeerAddress kSender{0x0A000002, 14550};

Bytes Encode(const Message& m) {
  Bytes b;
  EncodeMessage(m, &b);
  return b;
}

struct Payload {
  Bytes bytes;
  Channel channel;
};

// Encoded samples of every message, plus the fragments of messages too large for one datagram.
std::vector<Payload> ValidPayloads() {
  std::vector<Payload> out;
  for (const Message& m : testing::SampleMessages()) out.push_back({Encode(m), InfoOf(m).channel});
  uint32_t object_id = 1;
  for (const Message& m :
       std::vector<Message>{testing::SampleLaserScan(1081), testing::SampleLaserScan(3000),
                            testing::SampleParamList(40)}) {
    for (Bytes& f : SplitIntoFragments(Encode(m), object_id++, 1168)) {
      out.push_back({std::move(f), InfoOf(m).channel});
    }
  }
  return out;
}

class Mutator {
 public:
  explicit Mutator(uint32_t seed) : rng_(seed) {}

  size_t Below(size_t n) {
    return n == 0 ? 0 : std::uniform_int_distribution<size_t>(0, n - 1)(rng_);
  }
  uint8_t Byte() { return static_cast<uint8_t>(Below(256)); }
  Bytes RandomBytes(size_t n) {
    Bytes b(n);
    for (auto& x : b) x = Byte();
    return b;
  }

  // Applies one to three random corruptions; `other` is a second datagram to splice with.
  Bytes Mutate(const Bytes& original, const Bytes& other) {
    Bytes d = original;
    const size_t rounds = 1 + Below(3);
    for (size_t r = 0; r < rounds; ++r) MutateOnce(d, other);
    return d;
  }

 private:
  void MutateOnce(Bytes& d, const Bytes& other) {
    switch (Below(9)) {
      case 0:  // flip 1..8 bits
        for (size_t i = 0, n = 1 + Below(8); i < n && !d.empty(); ++i) {
          d[Below(d.size())] ^= static_cast<uint8_t>(1u << Below(8));
        }
        break;
      case 1:  // insert bytes
        for (size_t i = 0, n = 1 + Below(4); i < n; ++i) {
          d.insert(d.begin() + static_cast<std::ptrdiff_t>(Below(d.size() + 1)), Byte());
        }
        break;
      case 2:  // delete bytes
        for (size_t i = 0, n = 1 + Below(4); i < n && !d.empty(); ++i) {
          d.erase(d.begin() + static_cast<std::ptrdiff_t>(Below(d.size())));
        }
        break;
      case 3:  // truncate
        d.resize(Below(d.size() + 1));
        break;
      case 4: {  // random header fields, often with a plausible version and flags
        for (size_t i = 0; i < std::min<size_t>(kHeaderBytes, d.size()); ++i) {
          if (Below(3) == 0) d[i] = Byte();
        }
        if (d.size() >= 2 && Below(2) == 0) {
          d[0] = static_cast<uint8_t>(kProtocolVersion << 4 | Below(3) | (Below(2) ? 0x08 : 0));
        }
        break;
      }
      case 5:  // overwrite one byte
        if (!d.empty()) d[Below(d.size())] = Byte();
        break;
      case 6: {  // splice: this header, the other's body (or the reverse)
        const size_t cut = Below(std::min(d.size(), other.size()) + 1);
        if (Below(2) == 0) {
          d.resize(cut);
          d.insert(d.end(), other.begin() + static_cast<std::ptrdiff_t>(cut), other.end());
        } else {
          std::copy(other.begin(), other.begin() + static_cast<std::ptrdiff_t>(cut), d.begin());
        }
        break;
      }
      case 7: {  // append random bytes
        const Bytes tail = RandomBytes(1 + Below(32));
        d.insert(d.end(), tail.begin(), tail.end());
        break;
      }
      default: {  // duplicate a chunk in place
        if (d.size() < 2) break;
        const size_t from = Below(d.size()), len = 1 + Below(std::min<size_t>(16, d.size() - from));
        const Bytes chunk(d.begin() + static_cast<std::ptrdiff_t>(from),
                          d.begin() + static_cast<std::ptrdiff_t>(from + len));
        d.insert(d.begin() + static_cast<std::ptrdiff_t>(Below(d.size() + 1)), chunk.begin(),
                 chunk.end());
        break;
      }
    }
  }

  std::mt19937 rng_;
};

EndpointOptions ReceiverOptions() {
  EndpointOptions o;
  o.direction = Direction::kAgentToOcu;     // the agent: it receives OCU-to-agent datagrams
  o.reassembly.memory_cap_bytes = 1 << 20;  // keeps forged-size fragment objects cheap
  return o;
}

uint64_t Total(const std::array<uint64_t, kRejectReasonCount>& a) {
  return std::accumulate(a.begin(), a.end(), uint64_t{0});
}

TEST(DatagramCorruptionTest, MutatedDatagramsNeverOpenNorDeliver) {
  const Key key = testing::TestKey();
  const std::vector<Payload> payloads = ValidPayloads();
  Mutator mut(kSeed);
  size_t log_lines = 0;
  Bytes last_out;
  LinkEndpoint receiver(
      ReceiverOptions(), key, [&](const PeerAddress&, const Bytes& d) { last_out = d; },
      [&](const std::string&) { ++log_lines; });
  DatagramHeader h;
  h.direction = Direction::kOcuToAgent;
  h.session_id = 0x51515151;
  Time now{};
  const uint64_t first_sequence =
      testing::ProveSession(receiver, kSender, h.session_id, [&] { return last_out; }, now);
  const uint64_t proof_datagrams = first_sequence - 1;
  Bytes previous;
  uint64_t originals = 0, opened_mutants = 0, delivered_by_mutants = 0, delivered = 0;
  for (int i = 0; i < kMutatedDatagrams; ++i) {
    const Payload& p = payloads[mut.Below(payloads.size())];
    h.channel = p.channel;
    h.sequence = static_cast<uint64_t>(i) + first_sequence;
    const Bytes original = SealDatagram(key, h, p.bytes.data(), p.bytes.size());
    if (previous.empty()) previous = original;
    // A splice can rebuild the other genuine datagram byte for byte: that is no mutant.
    Bytes mutated = mut.Mutate(original, previous);
    while (mutated == original || mutated == previous) mutated = mut.Mutate(original, previous);
    previous = original;

    RejectReason reason{};
    for (Direction d : {Direction::kOcuToAgent, Direction::kAgentToOcu}) {
      if (OpenDatagram(key, d, mutated.data(), mutated.size(), &reason)) ++opened_mutants;
    }
    const uint64_t rejected_before = Total(receiver.rejected());
    receiver.OnDatagram(i % 16 == 0 ? PeerAddress{0x0A000003, 1} : kSender, mutated.data(),
                        mutated.size(), now);
    ASSERT_EQ(Total(receiver.rejected()), rejected_before + 1)
        << "mutated datagram " << i << " not rejected";
    delivered_by_mutants += receiver.TakeReceived().size();

    // The genuine datagram still gets through afterwards: a mutant burns no sequence number.
    if (i % 4 == 0) {
      receiver.OnDatagram(kSender, original.data(), original.size(), now);
      ++originals;
      ASSERT_EQ(Total(receiver.rejected()), rejected_before + 1) << "original " << i << " rejected";
      ASSERT_EQ(receiver.Status(kSender)->datagrams_received, originals + proof_datagrams);
      delivered += receiver.TakeReceived().size();
    }
    now += std::chrono::microseconds(500);
    if (i % 200 == 0) receiver.Update(now);
  }
  EXPECT_EQ(opened_mutants, 0u) << "a mutated datagram authenticated";
  EXPECT_EQ(delivered_by_mutants, 0u) << "a mutated datagram delivered a message";
  EXPECT_GT(delivered, 1000u) << "the genuine datagrams were delivered";
  EXPECT_EQ(receiver.Peers().size(), 1u);
  // Rejections are logged in bursts, never one line per datagram.
  EXPECT_LT(log_lines, static_cast<size_t>(kMutatedDatagrams / 100));
}

TEST(DatagramCorruptionTest, RandomByteStringsAreRejected) {
  const Key key = testing::TestKey();
  Mutator mut(kSeed + 1);
  LinkEndpoint receiver(
      ReceiverOptions(), key, [](const PeerAddress&, const Bytes&) {}, [](const std::string&) {});
  Time now{};
  for (int i = 0; i < kRandomStrings; ++i) {
    Bytes d = mut.RandomBytes(mut.Below(1500));
    if (d.size() >= 2 && i % 2 == 0) {
      d[0] = static_cast<uint8_t>(kProtocolVersion << 4 | mut.Below(4) | (i % 4 == 0 ? 0x08 : 0));
    }
    RejectReason reason{};
    ASSERT_FALSE(OpenDatagram(key, Direction::kOcuToAgent, d.data(), d.size(), &reason));
    ASSERT_FALSE(OpenDatagram(key, Direction::kAgentToOcu, d.data(), d.size(), &reason));
    receiver.OnDatagram(PeerAddress{static_cast<uint32_t>(i), static_cast<uint16_t>(i)}, d.data(),
                        d.size(), now);
    ASSERT_TRUE(receiver.TakeReceived().empty());
    now += std::chrono::milliseconds(1);
    if (i % 100 == 0) receiver.Update(now);
  }
  EXPECT_EQ(Total(receiver.rejected()), static_cast<uint64_t>(kRandomStrings));
  EXPECT_TRUE(receiver.Peers().empty());
}

TEST(DatagramCorruptionTest, DecodeFailsOrReencodesExactly) {
  std::vector<Bytes> encoded;
  for (const Message& m : testing::SampleMessages()) encoded.push_back(Encode(m));
  std::vector<Bytes> fragment_pool;
  for (Payload& p : ValidPayloads()) {
    if (p.bytes[0] == static_cast<uint8_t>(kFragmentId) && p.bytes[1] == kFragmentId >> 8) {
      fragment_pool.push_back(std::move(p.bytes));
    }
  }
  std::vector<uint16_t> ids;
  for (uint32_t id = 0; id <= 0xFFFF; ++id) {
    if (FindMessageInfo(static_cast<uint16_t>(id))) ids.push_back(static_cast<uint16_t>(id));
  }
  Mutator mut(kSeed + 2);
  uint64_t decoded = 0, failed = 0, fragments = 0;
  for (int i = 0; i < kRandomPayloads; ++i) {
    Bytes p;
    if (i % 3 == 0) {  // a real id and random fields
      const uint16_t id = ids[mut.Below(ids.size())];
      p = mut.RandomBytes(2 + mut.Below(120));
      p[0] = static_cast<uint8_t>(id);
      p[1] = static_cast<uint8_t>(id >> 8);
    } else {  // a valid encoding, corrupted
      const Bytes& e = encoded[mut.Below(encoded.size())];
      p = mut.Mutate(e, encoded[mut.Below(encoded.size())]);
    }
    const DecodeResult r = DecodeMessage(p.data(), p.size());
    if (r.error == DecodeError::kNone) {
      ++decoded;
      ASSERT_FALSE(std::holds_alternative<std::monostate>(r.message));
      ASSERT_EQ(Encode(r.message), p) << "payload " << i << " decoded but re-encodes differently";
    } else {
      ++failed;
      ASSERT_TRUE(std::holds_alternative<std::monostate>(r.message));
    }
    if (i % 2 == 0) {  // a corrupted fragment
      p = mut.Mutate(fragment_pool[mut.Below(fragment_pool.size())],
                     fragment_pool[mut.Below(fragment_pool.size())]);
      if (auto f = ParseFragment(p.data(), p.size())) {
        ++fragments;
        ASSERT_LT(f->index, f->count);
        ASSERT_LE(f->total_bytes, kMaxObjectBytes);
        ASSERT_EQ(f->data.size() + Fragment::kHeaderBytes, p.size());
      }
    }
  }
  EXPECT_GT(decoded, static_cast<uint64_t>(kRandomPayloads / 50))
      << "too few successes to test anything";
  EXPECT_GT(failed, static_cast<uint64_t>(kRandomPayloads / 2));
  EXPECT_GT(fragments, static_cast<uint64_t>(kRandomPayloads / 100));
  RecordProperty("decoded", std::to_string(decoded));
  RecordProperty("fragments_parsed", std::to_string(fragments));
}

TEST(DatagramCorruptionTest, AuthenticGarbageIsHandled) {
  // A key holder sending malformed payloads: decoded, rejected by reason or delivered, never a
  // crash.
  const Key key = testing::TestKey();
  std::vector<Payload> payloads = ValidPayloads();
  Mutator mut(kSeed + 3);
  uint64_t sent_out = 0;
  Bytes last_out;
  LinkEndpoint receiver(
      ReceiverOptions(), key,
      [&](const PeerAddress&, const Bytes& d) {
        ++sent_out;
        last_out = d;
      },
      [](const std::string&) {});
  DatagramHeader h;
  h.direction = Direction::kOcuToAgent;
  h.session_id = 0x61616161;
  Time now{};
  const uint64_t first_sequence =
      testing::ProveSession(receiver, kSender, h.session_id, [&] { return last_out; }, now);
  uint64_t delivered = 0;
  for (int i = 0; i < kAuthenticGarbage; ++i) {
    const Payload& base = payloads[mut.Below(payloads.size())];
    Bytes p = mut.Mutate(base.bytes, payloads[mut.Below(payloads.size())].bytes);
    if (p.size() < 2) p.resize(2);
    h.channel = static_cast<Channel>(i % 7 == 0 ? mut.Below(3) : static_cast<size_t>(base.channel));
    h.sequence = static_cast<uint64_t>(i) + first_sequence;
    const Bytes d = SealDatagram(key, h, p.data(), p.size());
    receiver.OnDatagram(kSender, d.data(), d.size(), now);
    ASSERT_EQ(receiver.Status(kSender)->datagrams_received, h.sequence);
    for (const ReceivedMessage& m : receiver.TakeReceived()) {
      ++delivered;
      Bytes reencoded = Encode(m.message);
      ASSERT_GE(reencoded.size(), 2u);  // a real message, not monostate
    }
    // Answer some requests so that the answer cache and retransmissions are exercised too.
    if (i % 5 == 0) {
      receiver.Respond(kSender, static_cast<uint32_t>(mut.Below(50000)), CommandAck{}, now);
    }
    now += std::chrono::milliseconds(1);
    if (i % 50 == 0) receiver.Update(now);
  }
  EXPECT_GT(delivered, 100u);
  EXPECT_GT(Total(receiver.rejected()), 1000u);
  EXPECT_EQ(receiver.Status(kSender)->rejected[static_cast<int>(RejectReason::kAuthFailed)], 0u);
  EXPECT_GT(sent_out, 0u);
}

}  // namespace
}  // namespace kestrel::protocol
