// Cost of the link protocol per message, without sockets: encode, seal, open and decode (and for
// messages larger than a datagram, fragment and reassemble), as both sides do for every message.
// The target: a 1081-beam scan (the LRF at 40 Hz) round trip under 20 µs on the
// development machine, see BM_LaserScan1081RoundTrip and its cpu_per_round_trip counter.

#include <benchmark/benchmark.h>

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

constexpr size_t kMaxDatagramBytes = 1200;  // the default EndpointOptions::max_datagram_bytes
constexpr double kTargetScanRoundTripUs = 20;

// What one message costs both sides, the way LinkEndpoint does it: returns the bytes on the wire.
struct RoundTripper {
  Key key = kestrel::testing::TestKey();
  DatagramHeader header;
  Reassembler reassembler{ReassemblyOptions{}};
  uint32_t next_object_id = 1;

  size_t Run(const Message& message) {
    Bytes encoded;
    EncodeMessage(message, &encoded);
    header.channel = InfoOf(message).channel;
    size_t wire_bytes = 0;
    if (encoded.size() + kOverheadBytes <= kMaxDatagramBytes) {
      ++header.sequence;
      const Bytes datagram = SealDatagram(key, header, encoded.data(), encoded.size());
      wire_bytes = datagram.size();
      RejectReason reason{};
      auto opened = OpenDatagram(key, header.direction, datagram.data(), datagram.size(), &reason);
      DecodeResult decoded = DecodeMessage(opened->payload.data(), opened->payload.size());
      benchmark::DoNotOptimize(decoded);
      return wire_bytes;
    }
    for (const Bytes& fragment :
         SplitIntoFragments(encoded, next_object_id++, kMaxDatagramBytes - kOverheadBytes)) {
      ++header.sequence;
      const Bytes datagram = SealDatagram(key, header, fragment.data(), fragment.size());
      wire_bytes += datagram.size();
      RejectReason reason{};
      auto opened = OpenDatagram(key, header.direction, datagram.data(), datagram.size(), &reason);
      auto parsed = ParseFragment(opened->payload.data(), opened->payload.size());
      bool inconsistent = false;
      if (auto whole = reassembler.Add(*parsed, Time{}, &inconsistent)) {
        DecodeResult decoded = DecodeMessage(whole->data(), whole->size());
        benchmark::DoNotOptimize(decoded);
      }
    }
    return wire_bytes;
  }
};

size_t DatagramCount(const Message& m) {
  Bytes encoded;
  EncodeMessage(m, &encoded);
  if (encoded.size() + kOverheadBytes <= kMaxDatagramBytes) return 1;
  return SplitIntoFragments(encoded, 1, kMaxDatagramBytes - kOverheadBytes).size();
}

void SetCounters(benchmark::State& state, const Message& m, size_t wire_bytes) {
  state.counters["wire_bytes"] = static_cast<double>(wire_bytes);
  state.counters["datagrams"] = static_cast<double>(DatagramCount(m));
  // CPU seconds per round trip (shown as e.g. "11.9us"), the figure to hold against a target.
  state.counters["cpu_per_round_trip"] = benchmark::Counter(
      1, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(wire_bytes));
}

void BM_MessageRoundTrip(benchmark::State& state, const Message& message) {
  RoundTripper rt;
  size_t wire_bytes = 0;
  for (auto _ : state) wire_bytes = rt.Run(message);
  SetCounters(state, message, wire_bytes);
}
BENCHMARK_CAPTURE(BM_MessageRoundTrip, Heartbeat, Message(testing::SampleHeartbeat()));
BENCHMARK_CAPTURE(BM_MessageRoundTrip, LinkStats, Message(testing::SampleLinkStats()));
BENCHMARK_CAPTURE(BM_MessageRoundTrip, Telemetry, Message(testing::SampleTelemetry()));
BENCHMARK_CAPTURE(BM_MessageRoundTrip, LaserScan5, Message(testing::SampleLaserScan(5)));
BENCHMARK_CAPTURE(BM_MessageRoundTrip, Command, Message(testing::SampleCommand()));
BENCHMARK_CAPTURE(BM_MessageRoundTrip, CommandAck, Message(testing::SampleCommandAck()));
BENCHMARK_CAPTURE(BM_MessageRoundTrip, Event, Message(testing::SampleEvent()));
BENCHMARK_CAPTURE(BM_MessageRoundTrip, ParamGet, Message(testing::SampleParamGet()));
BENCHMARK_CAPTURE(BM_MessageRoundTrip, ParamList3, Message(testing::SampleParamList(3)));
BENCHMARK_CAPTURE(BM_MessageRoundTrip, ParamList100, Message(testing::SampleParamList(100)));
BENCHMARK_CAPTURE(BM_MessageRoundTrip, ParamSet, Message(testing::SampleParamSet()));

// The case: a full 1081-beam scan (2196 encoded bytes, two 1200-byte datagrams), target
// under 20 µs for both sides together; cpu_per_round_trip is the figure to compare.
void BM_LaserScan1081RoundTrip(benchmark::State& state) {
  const Message scan = testing::SampleLaserScan(1081);
  RoundTripper rt;
  size_t wire_bytes = 0;
  for (auto _ : state) wire_bytes = rt.Run(scan);
  SetCounters(state, scan, wire_bytes);
  state.counters["target"] = kTargetScanRoundTripUs * 1e-6;  // seconds, like cpu_per_round_trip
}
BENCHMARK(BM_LaserScan1081RoundTrip);

// The same scan without encryption, to show what the AEAD costs.
void BM_LaserScan1081EncodeDecode(benchmark::State& state) {
  const Message scan = testing::SampleLaserScan(1081);
  for (auto _ : state) {
    Bytes encoded;
    EncodeMessage(scan, &encoded);
    DecodeResult decoded = DecodeMessage(encoded.data(), encoded.size());
    benchmark::DoNotOptimize(decoded);
  }
}
BENCHMARK(BM_LaserScan1081EncodeDecode);

// The whole receive path of LinkEndpoint (replay window, reassembly, statistics) on top.
void BM_LinkEndpointLaserScan1081(benchmark::State& state) {
  const PeerAddress agent_address{0x0A000001, 1}, ocu_address{0x0A000002, 2};
  std::vector<Bytes> in_flight, to_agent;
  EndpointOptions agent_options;
  agent_options.direction = Direction::kAgentToOcu;
  LinkEndpoint agent(
      agent_options, kestrel::testing::TestKey(),
      [&](const PeerAddress&, const Bytes& d) { in_flight.push_back(d); },
      [](const std::string&) {});
  LinkEndpoint ocu(
      EndpointOptions{}, kestrel::testing::TestKey(),
      [&](const PeerAddress&, const Bytes& d) { to_agent.push_back(d); },
      [](const std::string&) {});
  ocu.AddPeer(agent_address, Time{});
  // The sessions prove themselves live (challenge and response) before anything is delivered.
  Time now{};
  for (int i = 0; i < 10; ++i, now += std::chrono::milliseconds(10)) {
    ocu.Update(now);
    agent.Update(now);
    for (const Bytes& d : to_agent) agent.OnDatagram(ocu_address, d.data(), d.size(), now);
    for (const Bytes& d : in_flight) ocu.OnDatagram(agent_address, d.data(), d.size(), now);
    to_agent.clear();
    in_flight.clear();
  }
  if (ocu.Status(agent_address)->state != LinkState::kUp) {
    state.SkipWithError("link did not come up");
    return;
  }
  ocu.TakeReceived();
  const Message scan = testing::SampleLaserScan(1081);
  size_t delivered = 0, wire_bytes = 0;
  for (auto _ : state) {
    in_flight.clear();
    agent.Send(ocu_address, scan, now);
    wire_bytes = 0;
    for (const Bytes& d : in_flight) {
      wire_bytes += d.size();
      ocu.OnDatagram(agent_address, d.data(), d.size(), now);
    }
    delivered += ocu.TakeReceived().size();
  }
  if (delivered != static_cast<size_t>(state.iterations()))
    state.SkipWithError("scan not delivered");
  SetCounters(state, scan, wire_bytes);
}
BENCHMARK(BM_LinkEndpointLaserScan1081);

}  // namespace
}  // namespace kestrel::protocol
