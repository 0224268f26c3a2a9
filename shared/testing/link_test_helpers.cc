#include "shared/testing/link_test_helpers.h"

#include <algorithm>

namespace kestrel::testing {

protocol::Key TestKey() {
  protocol::Key key;
  for (size_t i = 0; i < key.size(); ++i) key[i] = static_cast<uint8_t>(i);
  return key;
}

protocol::Message PeekMessage(const std::vector<uint8_t>& datagram, protocol::Direction direction) {
  protocol::RejectReason reason{};
  const auto opened =
      protocol::OpenDatagram(TestKey(), direction, datagram.data(), datagram.size(), &reason);
  if (!opened) return std::monostate{};
  protocol::DecodeResult decoded =
      protocol::DecodeMessage(opened->payload.data(), opened->payload.size());
  return std::move(decoded.message);
}

uint64_t ProveSession(protocol::LinkEndpoint& receiver, const protocol::PeerAddress& from,
                      uint64_t session,
                      const std::function<std::vector<uint8_t>()>& last_sent_to_sender, Time now) {
  auto send_heartbeat = [&](uint64_t sequence, const protocol::Heartbeat& hb) {
    protocol::DatagramHeader h;
    h.channel = protocol::Channel::kTelemetry;
    h.direction = protocol::Direction::kOcuToAgent;
    h.session_id = session;
    h.sequence = sequence;
    std::vector<uint8_t> payload;
    protocol::EncodeMessage(hb, &payload);
    const std::vector<uint8_t> d = protocol::SealDatagram(TestKey(), h, payload.data(), payload.size());
    receiver.OnDatagram(from, d.data(), d.size(), now);
  };
  protocol::Heartbeat hello;
  hello.challenge = 0x0C0C0C0C;
  send_heartbeat(1, hello);
  const protocol::Message answer = PeekMessage(last_sent_to_sender(), protocol::Direction::kAgentToOcu);
  protocol::Heartbeat proof;
  proof.challenge = hello.challenge;
  if (const auto* hb = std::get_if<protocol::Heartbeat>(&answer)) proof.challenge_response = hb->challenge;
  send_heartbeat(2, proof);
  receiver.TakeReceived();
  return 3;
}

LinkPair::LinkPair(const LinkPairOptions& options)
    : options_(options), delay_(options.one_way_delay), rng_(options.seed) {
  protocol::EndpointOptions agent_options = options_.agent;
  agent_options.direction = protocol::Direction::kAgentToOcu;
  agent_ = std::make_unique<protocol::LinkEndpoint>(
      agent_options, TestKey(),
      [this](const protocol::PeerAddress& to, const std::vector<uint8_t>& d) {
        Enqueue(agent_address_, to, d);
      },
      [this](const std::string& line) {
        agent_log_.push_back(LogLine{current_, line});
      });
  ocu_ = MakeOcu();
}

std::unique_ptr<protocol::LinkEndpoint> LinkPair::MakeOcu() {
  protocol::EndpointOptions ocu_options = options_.ocu;
  ocu_options.direction = protocol::Direction::kOcuToAgent;
  auto ocu = std::make_unique<protocol::LinkEndpoint>(
      ocu_options, TestKey(),
      [this](const protocol::PeerAddress& to, const std::vector<uint8_t>& d) {
        Enqueue(ocu_address_, to, d);
      },
      [this](const std::string& line) {
        ocu_log_.push_back(LogLine{current_, line});
      });
  current_ = now_;
  ocu->AddPeer(agent_address_, now_);
  return ocu;
}

void LinkPair::RestartOcu() {
  // Datagrams the old process had in flight still arrive; only its state is gone.
  ocu_.reset();
  ocu_ = MakeOcu();
}

void LinkPair::SetRandomLoss(double probability) {
  drop_ = [this, probability](const SentDatagram&) {
    return std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < probability;
  };
}

void LinkPair::Enqueue(const protocol::PeerAddress& from, const protocol::PeerAddress& to,
                       const std::vector<uint8_t>& data) {
  SentDatagram sent{from, to, data, current_, false};
  sent.dropped = drop_ && drop_(sent);
  if (!sent.dropped) in_flight_.emplace(current_ + delay_, InFlight{from, to, data});
  history_.push_back(std::move(sent));
}

void LinkPair::Deliver(protocol::LinkEndpoint& to_endpoint, const protocol::PeerAddress& from,
                       const std::vector<uint8_t>& data, Time at) {
  current_ = at;
  to_endpoint.OnDatagram(from, data.data(), data.size(), at);
  Drain();
}

void LinkPair::Drain() {
  for (protocol::ReceivedMessage& m : ocu_->TakeReceived()) {
    if (on_ocu_receive_) on_ocu_receive_(*ocu_, m);
    ocu_received_.push_back(std::move(m));
  }
  for (protocol::ReceivedMessage& m : agent_->TakeReceived()) {
    if (on_agent_receive_) on_agent_receive_(*agent_, m);
    agent_received_.push_back(std::move(m));
  }
}

void LinkPair::DeliverToOcu(const protocol::PeerAddress& from, const std::vector<uint8_t>& data) {
  Deliver(*ocu_, from, data, now_);
}

void LinkPair::DeliverToAgent(const protocol::PeerAddress& from, const std::vector<uint8_t>& data) {
  Deliver(*agent_, from, data, now_);
}

void LinkPair::DeliverDue() {
  while (!in_flight_.empty() && in_flight_.begin()->first <= now_) {
    const Time at = std::max(in_flight_.begin()->first, current_);
    InFlight d = std::move(in_flight_.begin()->second);
    in_flight_.erase(in_flight_.begin());
    if (d.to == agent_address_) {
      Deliver(*agent_, d.from, d.data, at);
    } else if (d.to == ocu_address_) {
      Deliver(*ocu_, d.from, d.data, at);
    }  // anything else has nobody listening
  }
}

void LinkPair::Step(Duration dt) {
  now_ += dt;
  DeliverDue();
  current_ = now_;
  ocu_->Update(now_);
  agent_->Update(now_);
  DeliverDue();
}

void LinkPair::RunFor(Duration duration, Duration step) {
  const Time end = now_ + duration;
  while (now_ < end) Step(std::min<Duration>(step, end - now_));
}

bool LinkPair::RunUntil(const std::function<bool()>& done, Duration timeout, Duration step) {
  const Time end = now_ + timeout;
  while (!done()) {
    if (now_ >= end) return false;
    Step(step);
  }
  return true;
}

}  // namespace kestrel::testing
