#pragma once
// Two LinkEndpoints (an OCU and an agent) wired together in memory, with simulated delay and loss,
// stepped in simulated time: the link's MockLink for tests.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "shared/protocol/link_endpoint.h"
#include "shared/time/time.h"

namespace kestrel::testing {

// The fixed key of the tests: bytes 0, 1, ..., 31.
protocol::Key TestKey();

// Returns the message in a datagram sealed with TestKey() travelling in direction, or monostate
// when it does not open or decode (fragments also give monostate).
protocol::Message PeekMessage(const std::vector<uint8_t>& datagram, protocol::Direction direction);

// Proves a hand-sealed session (OCU to agent, sealed with TestKey) live to receiver, as a real
// peer's first heartbeats do: a heartbeat with sequence 1 makes the receiver answer with its
// challenge, which a heartbeat with sequence 2 echoes. last_sent_to_sender returns the receiver's
// latest datagram to `from`. Returns the next free sequence number (3).
uint64_t ProveSession(protocol::LinkEndpoint& receiver, const protocol::PeerAddress& from,
                      uint64_t session,
                      const std::function<std::vector<uint8_t>()>& last_sent_to_sender, Time now);

// One datagram handed to a SendFn.
struct SentDatagram {
  protocol::PeerAddress from;
  protocol::PeerAddress to;
  std::vector<uint8_t> data;
  Time sent_at{};
  bool dropped = false;
};

// A log line and the simulated time it was written at.
struct LogLine {
  Time time{};
  std::string text;
};

struct LinkPairOptions {
  protocol::EndpointOptions ocu;    // direction is forced to OCU-to-agent
  protocol::EndpointOptions agent;  // direction is forced to agent-to-OCU
  Duration one_way_delay{};
  uint32_t seed = 1;  // of the random loss
};

// An OCU endpoint and an agent endpoint joined by in-memory queues. The OCU knows the agent's
// address from the start (AddPeer); the agent learns the OCU from its first datagram.
class LinkPair {
 public:
  // Returns true to drop a datagram in flight.
  using DropFn = std::function<bool(const SentDatagram&)>;
  // Called for every message an endpoint delivers, right after the datagram that completed it.
  using ReceiveFn =
      std::function<void(protocol::LinkEndpoint& self, const protocol::ReceivedMessage&)>;

  explicit LinkPair(const LinkPairOptions& options = {});

  protocol::LinkEndpoint& ocu() { return *ocu_; }
  protocol::LinkEndpoint& agent() { return *agent_; }
  const protocol::PeerAddress& ocu_address() const { return ocu_address_; }
  const protocol::PeerAddress& agent_address() const { return agent_address_; }
  // The OCU's view of the agent and the agent's view of the OCU (nullptr before it heard the OCU).
  const protocol::PeerStatus& ocu_status() const { return *ocu_->Status(agent_address_); }
  const protocol::PeerStatus* agent_status() const { return agent_->Status(ocu_address_); }

  Time now() const { return now_; }
  // The time of the endpoint call in progress (a delivery inside a step is earlier than now()).
  Time current() const { return current_; }

  // Advances time by dt: delivers the datagrams due by then, runs both endpoints' Update, and
  // delivers again (for zero delay).
  void Step(Duration dt);
  // Steps in increments of step until duration has passed.
  void RunFor(Duration duration, Duration step = std::chrono::milliseconds(10));
  // Steps until done() is true or timeout passes; returns done().
  bool RunUntil(const std::function<bool()>& done, Duration timeout,
                Duration step = std::chrono::milliseconds(10));

  // Datagrams for which drop returns true are lost (nullptr: none).
  void SetDrop(DropFn drop) { drop_ = std::move(drop); }
  // Drops each datagram independently with this probability, in both directions.
  void SetRandomLoss(double probability);
  void SetDelay(Duration one_way) { delay_ = one_way; }

  // Handlers for delivered messages; without one, messages collect in
  // ocu_received()/agent_received().
  void OnOcuReceive(ReceiveFn fn) { on_ocu_receive_ = std::move(fn); }
  void OnAgentReceive(ReceiveFn fn) { on_agent_receive_ = std::move(fn); }
  std::vector<protocol::ReceivedMessage>& ocu_received() { return ocu_received_; }
  std::vector<protocol::ReceivedMessage>& agent_received() { return agent_received_; }

  // Hands a datagram to the OCU (or the agent) now, as if it came from `from`.
  void DeliverToOcu(const protocol::PeerAddress& from, const std::vector<uint8_t>& data);
  void DeliverToAgent(const protocol::PeerAddress& from, const std::vector<uint8_t>& data);

  // Replaces the OCU endpoint with a fresh one (a new session), as a restarted OCU process would.
  void RestartOcu();

  // Every datagram sent so far, in order, including dropped ones.
  const std::vector<SentDatagram>& history() const { return history_; }
  const std::vector<LogLine>& ocu_log() const { return ocu_log_; }
  const std::vector<LogLine>& agent_log() const { return agent_log_; }

 private:
  struct InFlight {
    protocol::PeerAddress from;
    protocol::PeerAddress to;
    std::vector<uint8_t> data;
  };
  std::unique_ptr<protocol::LinkEndpoint> MakeOcu();
  void Enqueue(const protocol::PeerAddress& from, const protocol::PeerAddress& to,
               const std::vector<uint8_t>& data);
  void DeliverDue();
  void Deliver(protocol::LinkEndpoint& to_endpoint, const protocol::PeerAddress& from,
               const std::vector<uint8_t>& data, Time at);
  void Drain();

  const LinkPairOptions options_;
  const protocol::PeerAddress ocu_address_{0x0A000002, 14550};    // 10.0.0.2
  const protocol::PeerAddress agent_address_{0x0A000001, 14551};  // 10.0.0.1
  Time now_{};
  Time current_{};  // the time of the endpoint call in progress, for timestamps of sends
  Duration delay_{};
  DropFn drop_;
  std::mt19937 rng_;
  std::multimap<Time, InFlight> in_flight_;  // by delivery time; equal times keep send order
  std::vector<SentDatagram> history_;
  std::vector<LogLine> ocu_log_;
  std::vector<LogLine> agent_log_;
  ReceiveFn on_ocu_receive_;
  ReceiveFn on_agent_receive_;
  std::vector<protocol::ReceivedMessage> ocu_received_;
  std::vector<protocol::ReceivedMessage> agent_received_;
  std::unique_ptr<protocol::LinkEndpoint> ocu_;
  std::unique_ptr<protocol::LinkEndpoint> agent_;
};

}  // namespace kestrel::testing
