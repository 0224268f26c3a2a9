#include "shared/protocol/link_endpoint.h"

#include <sodium.h>

#include <algorithm>
#include <cstring>

namespace kestrel::protocol {
namespace {

constexpr size_t kMaxRetiredSessions = 4096;
constexpr size_t kAnsweredCacheSize = 256;
constexpr double kRttSmoothing = 0.2;
// A new session must prove it is live (echo our challenge) within this time; until then its
// datagrams are held, up to these bounds.
constexpr double kCandidateTimeoutS = 3.0;
constexpr size_t kCandidateMaxDatagrams = 64;
constexpr size_t kCandidateMaxBytes = 1u << 20;

uint64_t RandomSessionId() {
  if (sodium_init() < 0) std::abort();
  uint64_t v = 0;
  while (v == 0) {
    randombytes_buf(&v, sizeof v);
    v &= kSessionIdMask;
  }
  return v;
}

RejectReason ReasonFor(const DecodeResult& r) {
  if (r.unknown_id) return RejectReason::kUnknownMessage;
  switch (r.error) {
    case DecodeError::kTruncated:
    case DecodeError::kBadLength: return RejectReason::kBadLength;
    default: return RejectReason::kBadValue;
  }
}

// A session heard from a peer's address that has not yet echoed our challenge: a restarted peer,
// or a recording played back. Its datagrams wait here; only the live one ever gets the echo.
struct CandidateSession {
  struct Held {
    Channel channel;
    size_t datagram_bytes;
    std::vector<uint8_t> payload;
  };
  uint64_t session = 0;
  ReplayWindow replay;
  uint64_t first_sequence = 0;
  uint64_t challenge = 0;  // the candidate's own challenge to us
  Time first_seen{};
  std::vector<Held> held;
  size_t held_bytes = 0;
};

}  // namespace

struct LinkEndpoint::Peer {
  struct Pending {
    std::vector<uint8_t> encoded;
    Channel channel = Channel::kControl;
    int attempts = 0;
    Time next_retry{};
    double interval_s = 0;
    int supersede_key = -1;
    ResponseFn done;
  };
  struct Answered {
    bool responded = false;
    Channel channel = Channel::kControl;
    std::vector<uint8_t> encoded;
  };

  PeerAddress address;
  bool added_by_user = false;
  PeerStatus status;

  // Sending side.
  uint64_t tx_session = RandomSessionId();
  uint64_t next_sequence = 1;
  uint32_t next_object_id = 1;
  uint32_t next_request_id = 1;
  std::map<uint32_t, Pending> pending;
  bool control_flag = false;
  Time next_heartbeat{};
  Time next_stats{};

  // Receiving side. rx_session is the peer's session that proved live (0: none yet).
  uint64_t rx_session = 0;
  std::optional<CandidateSession> candidate;  // see CandidateSession
  uint64_t challenge = RandomSessionId();  // what a new session of this peer must echo
  uint64_t peer_challenge = 0;             // the peer's challenge to our session, which we echo
  ReplayWindow replay;
  std::unique_ptr<Reassembler> reassembler;
  std::map<uint32_t, Answered> answered;
  std::optional<uint64_t> last_heartbeat_sender_us;
  Time last_heartbeat_received{};

  // The current statistics window.
  Time window_start{};
  uint64_t window_received = 0;
  uint64_t window_start_highest = 0;
  std::array<uint64_t, kChannelCount> window_rx_bytes{};
  std::array<uint64_t, kChannelCount> window_tx_bytes{};
};

LinkEndpoint::LinkEndpoint(const EndpointOptions& options, const Key& key, SendFn send, LogFn log)
    : options_(options),
      key_(key),
      expected_rx_direction_(options.direction == Direction::kAgentToOcu ? Direction::kOcuToAgent
                                                                        : Direction::kAgentToOcu),
      send_(std::move(send)),
      log_(std::move(log)) {}

LinkEndpoint::~LinkEndpoint() = default;

LinkEndpoint::Peer* LinkEndpoint::FindPeer(const PeerAddress& addr) {
  auto it = peers_.find(addr);
  return it == peers_.end() ? nullptr : it->second.get();
}

LinkEndpoint::Peer& LinkEndpoint::CreatePeer(const PeerAddress& addr, bool added_by_user, Time now) {
  auto peer = std::make_unique<Peer>();
  peer->address = addr;
  peer->added_by_user = added_by_user;
  peer->reassembler = std::make_unique<Reassembler>(options_.reassembly);
  peer->next_heartbeat = now;
  peer->next_stats = now + Seconds(options_.stats_period_s);
  peer->window_start = now;
  Peer& ref = *peer;
  peers_[addr] = std::move(peer);
  return ref;
}

void LinkEndpoint::RetireSession(uint64_t session_id) {
  session_addresses_.erase(session_id);
  forgotten_windows_.erase(session_id);
  if (!retired_sessions_.insert(session_id).second) return;
  retired_order_.push_back(session_id);
  if (retired_order_.size() > kMaxRetiredSessions) {
    retired_sessions_.erase(retired_order_.front());
    retired_order_.pop_front();
  }
}

void LinkEndpoint::AddPeer(const PeerAddress& peer, Time now) {
  if (Peer* p = FindPeer(peer)) {
    p->added_by_user = true;
    return;
  }
  CreatePeer(peer, true, now);
}

void LinkEndpoint::Reject(const PeerAddress& from, Peer* peer, RejectReason reason, Time now) {
  const int r = static_cast<int>(reason);
  ++rejected_[r];
  ++rejected_since_log_[r];
  if (peer) ++peer->status.rejected[r];
  auto& last = last_reject_log_[r];
  if (!last || now - *last >= Seconds(1.0)) {
    log_("link: rejected " + std::to_string(rejected_since_log_[r]) + " datagram(s) (" +
         ToString(reason) + "), latest from " + from.ToString());
    rejected_since_log_[r] = 0;
    last = now;
  }
}

void LinkEndpoint::OnDatagram(const PeerAddress& from, const uint8_t* data, size_t size, Time now) {
  Peer* peer = FindPeer(from);
  RejectReason reason{};
  std::optional<OpenedDatagram> opened = OpenDatagram(key_, expected_rx_direction_, data, size, &reason);
  if (!opened) return Reject(from, peer, reason, now);
  const DatagramHeader& h = opened->header;
  // A session belongs to the address it was first heard from, and an ended session stays ended:
  // a datagram captured and replayed from elsewhere, or after its peer was forgotten, would
  // otherwise start a fresh replay window.
  if (retired_sessions_.count(h.session_id)) return Reject(from, peer, RejectReason::kReplay, now);
  if (auto owner = session_addresses_.find(h.session_id);
      owner != session_addresses_.end() && owner->second != from) {
    return Reject(from, peer, RejectReason::kReplay, now);
  }

  if (!peer) {
    if (peers_.size() >= options_.max_peers) {
      log_("link: refusing new peer " + from.ToString() + ": already " +
           std::to_string(peers_.size()) + " peers");
      return Reject(from, nullptr, RejectReason::kBadHeader, now);
    }
    peer = &CreatePeer(from, false, now);
    if (auto window = forgotten_windows_.find(h.session_id); window != forgotten_windows_.end()) {
      log_("link: forgotten peer " + from.ToString() + " is back");
      peer->rx_session = h.session_id;
      peer->replay = window->second;
      peer->window_start_highest = window->second.highest();
      forgotten_windows_.erase(window);
    } else {
      log_("link: new peer " + from.ToString());
    }
  }

  if (h.session_id != peer->rx_session) {
    return OnCandidateDatagram(*peer, h, std::move(opened->payload), size, now);
  }
  if (!peer->replay.Check(h.sequence)) return Reject(from, peer, RejectReason::kReplay, now);
  peer->replay.Accept(h.sequence);

  peer->status.last_heard = now;
  ++peer->status.datagrams_received;
  ++peer->window_received;
  peer->window_rx_bytes[static_cast<int>(h.channel)] += size;
  HandlePayload(*peer, h.channel, opened->payload, now);
  UpdateState(*peer, now);
}

void LinkEndpoint::OnCandidateDatagram(Peer& peer, const DatagramHeader& h,
                                       std::vector<uint8_t> payload, size_t datagram_bytes, Time now) {
  if (!peer.candidate || peer.candidate->session != h.session_id) {
    if (peer.candidate) DropCandidate(peer, "replaced by another", now);
    peer.candidate.emplace();
    peer.candidate->session = h.session_id;
    peer.candidate->first_sequence = h.sequence;
    peer.candidate->first_seen = now;
    session_addresses_[h.session_id] = peer.address;
  }
  CandidateSession& c = *peer.candidate;
  if (!c.replay.Check(h.sequence)) return Reject(peer.address, &peer, RejectReason::kReplay, now);
  c.replay.Accept(h.sequence);
  if (c.held.size() >= kCandidateMaxDatagrams || c.held_bytes + payload.size() > kCandidateMaxBytes) {
    return Reject(peer.address, &peer, RejectReason::kReplay, now);  // an unproven session's flood
  }

  bool proven = false;
  uint16_t id = 0;
  std::memcpy(&id, payload.data(), 2);
  if (id == static_cast<uint16_t>(MessageId::kHeartbeat)) {
    const DecodeResult decoded = DecodeMessage(payload.data(), payload.size());
    if (const auto* hb = std::get_if<Heartbeat>(&decoded.message)) {
      c.challenge = hb->challenge;
      proven = hb->challenge_response == peer.challenge;
      // With no live session yet, answer the candidate's challenge at once: both sides of a
      // fresh link need the other's echo, and waiting for the heartbeat period costs 100 ms.
      if (peer.rx_session == 0 && hb->challenge != 0 && hb->challenge != peer.peer_challenge) {
        peer.peer_challenge = hb->challenge;
        SendHeartbeat(peer, now);
      }
    }
  }
  c.held_bytes += payload.size();
  c.held.push_back({h.channel, datagram_bytes, std::move(payload)});
  if (proven) PromoteCandidate(peer, now);
}

void LinkEndpoint::PromoteCandidate(Peer& peer, Time now) {
  CandidateSession c = std::move(*peer.candidate);
  peer.candidate.reset();
  if (peer.rx_session != 0) {
    log_("link: peer " + peer.address.ToString() + " started a new session");
    RetireSession(peer.rx_session);
  }
  peer.rx_session = c.session;
  peer.replay = c.replay;
  peer.reassembler = std::make_unique<Reassembler>(options_.reassembly);
  peer.status.bulk = ReassemblyStats{};
  peer.answered.clear();
  peer.last_heartbeat_sender_us.reset();
  peer.window_start_highest = c.first_sequence - 1;
  peer.window_received = 0;
  if (c.challenge != 0) peer.peer_challenge = c.challenge;
  for (CandidateSession::Held& d : c.held) {
    peer.status.last_heard = now;
    ++peer.status.datagrams_received;
    ++peer.window_received;
    peer.window_rx_bytes[static_cast<int>(d.channel)] += d.datagram_bytes;
    HandlePayload(peer, d.channel, d.payload, now);
  }
  UpdateState(peer, now);
}

void LinkEndpoint::DropCandidate(Peer& peer, const std::string& why, Time now) {
  const size_t held = peer.candidate->held.size();
  log_("link: session from " + peer.address.ToString() + " " + why + " without proving it is live (" +
       std::to_string(held) + " datagram(s) dropped; a recording played back?)");
  for (size_t i = 0; i < held; ++i) Reject(peer.address, &peer, RejectReason::kReplay, now);
  peer.candidate.reset();
}

void LinkEndpoint::HandlePayload(Peer& peer, Channel channel, const std::vector<uint8_t>& payload,
                                 Time now) {
  uint16_t id = 0;
  std::memcpy(&id, payload.data(), 2);  // OpenDatagram guarantees at least the id
  if (id == kFragmentId) {
    std::optional<Fragment> fragment = ParseFragment(payload.data(), payload.size());
    if (!fragment) return Reject(peer.address, &peer, RejectReason::kBadFragment, now);
    bool inconsistent = false;
    std::optional<std::vector<uint8_t>> whole = peer.reassembler->Add(*fragment, now, &inconsistent);
    if (inconsistent) return Reject(peer.address, &peer, RejectReason::kBadFragment, now);
    if (!whole) return;
    DecodeResult decoded = DecodeMessage(whole->data(), whole->size());
    if (decoded.error != DecodeError::kNone) return Reject(peer.address, &peer, ReasonFor(decoded), now);
    return HandleMessage(peer, channel, std::move(decoded.message), now);
  }
  DecodeResult decoded = DecodeMessage(payload.data(), payload.size());
  if (decoded.error != DecodeError::kNone) return Reject(peer.address, &peer, ReasonFor(decoded), now);
  HandleMessage(peer, channel, std::move(decoded.message), now);
}

void LinkEndpoint::HandleMessage(Peer& peer, Channel channel, Message message, Time now) {
  const MessageInfo& info = InfoOf(message);
  if (info.channel != channel) return Reject(peer.address, &peer, RejectReason::kWrongChannel, now);

  if (const auto* hb = std::get_if<Heartbeat>(&message)) {
    peer.last_heartbeat_sender_us = hb->sender_time_us;
    peer.last_heartbeat_received = now;
    if (hb->challenge != 0) peer.peer_challenge = hb->challenge;
    peer.status.peer_says_we_have_control = hb->has_control != 0;
    if (hb->echo_time_us != 0) {
      const double rtt_ms =
          (static_cast<double>(ToMicros(now)) - static_cast<double>(hb->echo_time_us) -
           static_cast<double>(hb->echo_hold_us)) * 1e-3;
      if (rtt_ms >= 0) {
        peer.status.rtt_ms = peer.status.rtt_ms == 0
                                 ? rtt_ms
                                 : (1 - kRttSmoothing) * peer.status.rtt_ms + kRttSmoothing * rtt_ms;
      }
    }
    return;
  }
  if (const auto* stats = std::get_if<LinkStats>(&message)) {
    peer.status.remote = *stats;
    return;
  }

  const uint32_t request_id = RequestIdOf(message);
  if (info.delivery == Delivery::kRequest) {
    if (request_id == 0) return Reject(peer.address, &peer, RejectReason::kBadValue, now);
    auto it = peer.answered.find(request_id);
    if (it != peer.answered.end()) {
      ++peer.status.duplicate_requests;  // a retransmission: executed once, answered again
      if (it->second.responded) Transmit(peer, it->second.channel, it->second.encoded, now);
      return;
    }
    peer.answered[request_id] = Peer::Answered{};
    while (peer.answered.size() > kAnsweredCacheSize) peer.answered.erase(peer.answered.begin());
  } else if (info.delivery == Delivery::kResponse) {
    auto it = peer.pending.find(request_id);
    if (it == peer.pending.end()) return;  // answer to a retransmission already answered
    ResponseFn done = std::move(it->second.done);
    peer.pending.erase(it);
    if (done) done(RequestOutcome::kAnswered, &message);
    return;
  }
  received_.push_back(ReceivedMessage{peer.address, peer.rx_session, channel, std::move(message)});
}

void LinkEndpoint::Transmit(Peer& peer, Channel channel, const std::vector<uint8_t>& encoded, Time now) {
  (void)now;
  auto seal_and_send = [&](const std::vector<uint8_t>& payload) {
    DatagramHeader h;
    h.channel = channel;
    h.direction = options_.direction;
    h.session_id = peer.tx_session;
    h.sequence = peer.next_sequence++;
    std::vector<uint8_t> datagram = SealDatagram(key_, h, payload.data(), payload.size());
    peer.window_tx_bytes[static_cast<int>(channel)] += datagram.size();
    ++peer.status.datagrams_sent;
    send_(peer.address, datagram);
  };
  if (encoded.size() + kOverheadBytes <= options_.max_datagram_bytes) return seal_and_send(encoded);
  const auto fragments = SplitIntoFragments(encoded, peer.next_object_id++,
                                            options_.max_datagram_bytes - kOverheadBytes);
  if (fragments.empty()) {
    log_("link: message of " + std::to_string(encoded.size()) + " bytes is too large to send to " +
         peer.address.ToString());
    return;
  }
  for (const auto& f : fragments) seal_and_send(f);
}

void LinkEndpoint::Send(const PeerAddress& to, const Message& message, Time now) {
  Peer* peer = FindPeer(to);
  if (!peer) return;
  std::vector<uint8_t> encoded;
  EncodeMessage(message, &encoded);
  Transmit(*peer, InfoOf(message).channel, encoded, now);
}

uint32_t LinkEndpoint::SendRequest(const PeerAddress& to, Message request, Time now, ResponseFn done,
                                   int supersede_key) {
  Peer* peer = FindPeer(to);
  if (!peer) {
    if (done) done(RequestOutcome::kTimedOut, nullptr);
    return 0;
  }
  std::vector<ResponseFn> superseded;
  if (supersede_key >= 0) {
    for (auto it = peer->pending.begin(); it != peer->pending.end();) {
      if (it->second.supersede_key == supersede_key) {
        superseded.push_back(std::move(it->second.done));
        it = peer->pending.erase(it);
      } else {
        ++it;
      }
    }
  }
  const uint32_t id = peer->next_request_id++;
  SetRequestId(request, id);
  Peer::Pending p;
  EncodeMessage(request, &p.encoded);
  p.channel = InfoOf(request).channel;
  p.attempts = 1;
  p.interval_s = options_.retry.initial_interval_s;
  p.next_retry = now + Seconds(p.interval_s);
  p.supersede_key = supersede_key;
  p.done = std::move(done);
  Transmit(*peer, p.channel, p.encoded, now);
  peer->pending[id] = std::move(p);
  for (auto& fn : superseded) {
    if (fn) fn(RequestOutcome::kSuperseded, nullptr);
  }
  return id;
}

void LinkEndpoint::Respond(const PeerAddress& to, uint32_t request_id, Message response, Time now) {
  Peer* peer = FindPeer(to);
  if (!peer) return;
  SetRequestId(response, request_id);
  Peer::Answered answer;
  answer.responded = true;
  answer.channel = InfoOf(response).channel;
  EncodeMessage(response, &answer.encoded);
  Transmit(*peer, answer.channel, answer.encoded, now);
  peer->answered[request_id] = std::move(answer);
}

std::vector<ReceivedMessage> LinkEndpoint::TakeReceived() {
  std::vector<ReceivedMessage> out;
  out.swap(received_);
  return out;
}

void LinkEndpoint::SetControlFlag(const PeerAddress& to, bool has_control) {
  if (Peer* peer = FindPeer(to)) peer->control_flag = has_control;
}

std::vector<PeerAddress> LinkEndpoint::Peers() const {
  std::vector<PeerAddress> out;
  for (const auto& [addr, peer] : peers_) {
    if (peer->added_by_user || peer->rx_session != 0) out.push_back(addr);
  }
  return out;
}

const PeerStatus* LinkEndpoint::Status(const PeerAddress& peer) const {
  auto it = peers_.find(peer);
  return it == peers_.end() ? nullptr : &it->second->status;
}

void LinkEndpoint::SendHeartbeat(Peer& peer, Time now) {
  Heartbeat hb;
  hb.sender_time_us = ToMicros(now);
  if (peer.last_heartbeat_sender_us) {
    hb.echo_time_us = *peer.last_heartbeat_sender_us;
    hb.echo_hold_us = static_cast<uint32_t>(ToMicros(now - peer.last_heartbeat_received));
  }
  hb.has_control = peer.control_flag ? 1 : 0;
  hb.challenge = peer.challenge;
  hb.challenge_response = peer.peer_challenge;
  Send(peer.address, hb, now);
}

void LinkEndpoint::RollStatsWindow(Peer& peer, Time now) {
  const double window_s = std::max(1e-3, ToSeconds(now - peer.window_start));
  for (int c = 0; c < kChannelCount; ++c) {
    peer.status.rx_bytes_per_s[c] = static_cast<double>(peer.window_rx_bytes[c]) / window_s;
    peer.status.tx_bytes_per_s[c] = static_cast<double>(peer.window_tx_bytes[c]) / window_s;
  }
  const uint64_t highest = peer.replay.highest();
  const uint64_t expected = highest > peer.window_start_highest ? highest - peer.window_start_highest : 0;
  if (expected > 0) {
    const double received = static_cast<double>(std::min(peer.window_received, expected));
    peer.status.loss_percent = 100.0 * (1.0 - received / static_cast<double>(expected));
  } else if (peer.status.last_heard) {
    peer.status.loss_percent = peer.status.state == LinkState::kLost ? 100.0 : 0.0;
  }
  // Objects dropped incomplete are worth a line, once per window.
  const ReassemblyStats& bulk = peer.reassembler->stats();
  const uint64_t incomplete = bulk.timed_out + bulk.evicted;
  const uint64_t reported = peer.status.bulk.timed_out + peer.status.bulk.evicted;
  if (incomplete > reported) {
    log_("link: " + std::to_string(incomplete - reported) + " fragmented object(s) from " +
         peer.address.ToString() + " dropped incomplete (timed out or over the memory cap)");
  }
  peer.status.bulk = bulk;
  peer.window_start = now;
  peer.window_start_highest = highest;
  peer.window_received = 0;
  peer.window_rx_bytes.fill(0);
  peer.window_tx_bytes.fill(0);
}

void LinkEndpoint::SendStats(Peer& peer, Time now) {
  LinkStats s;
  s.state = peer.status.state;
  s.rtt_ms = static_cast<float>(peer.status.rtt_ms);
  s.loss_percent = static_cast<float>(peer.status.loss_percent);
  for (int c = 0; c < kChannelCount; ++c) {
    s.rx_bytes_per_s[c] = static_cast<float>(peer.status.rx_bytes_per_s[c]);
    s.tx_bytes_per_s[c] = static_cast<float>(peer.status.tx_bytes_per_s[c]);
  }
  uint64_t rejected = 0;
  for (uint64_t r : peer.status.rejected) rejected += r;
  s.rejected_datagrams = static_cast<uint32_t>(std::min<uint64_t>(rejected, UINT32_MAX));
  Send(peer.address, s, now);
}

void LinkEndpoint::UpdateState(Peer& peer, Time now) {
  LinkState next = LinkState::kConnecting;
  if (peer.status.last_heard) {
    const double silence_s = ToSeconds(now - *peer.status.last_heard);
    if (silence_s > options_.thresholds.lost_after_s) {
      next = LinkState::kLost;
    } else if (silence_s > options_.thresholds.degraded_after_s ||
               peer.status.loss_percent >= options_.thresholds.degraded_loss_percent) {
      next = LinkState::kDegraded;
    } else {
      next = LinkState::kUp;
    }
  }
  if (next != peer.status.state) {
    log_("link: " + peer.address.ToString() + " " + ToString(peer.status.state) + " -> " +
         ToString(next));
    peer.status.state = next;
  }
}

void LinkEndpoint::Update(Time now) {
  std::vector<ResponseFn> timed_out;
  for (auto it = peers_.begin(); it != peers_.end();) {
    Peer& peer = *it->second;
    UpdateState(peer, now);
    if (peer.candidate && ToSeconds(now - peer.candidate->first_seen) > kCandidateTimeoutS) {
      DropCandidate(peer, "timed out", now);
    }
    if (!peer.added_by_user && peer.rx_session == 0 && !peer.candidate) {
      for (auto& [id, p] : peer.pending) timed_out.push_back(std::move(p.done));
      it = peers_.erase(it);  // it never proved live: nothing to remember
      continue;
    }
    if (!peer.added_by_user && peer.status.state == LinkState::kLost &&
        ToSeconds(now - *peer.status.last_heard) > options_.forget_peer_after_s) {
      log_("link: forgetting peer " + peer.address.ToString());
      for (auto& [id, p] : peer.pending) timed_out.push_back(std::move(p.done));
      if (peer.rx_session != 0) {
        forgotten_windows_[peer.rx_session] = peer.replay;
        forgotten_order_.push_back(peer.rx_session);
        if (forgotten_order_.size() > kMaxRetiredSessions) {
          const uint64_t oldest = forgotten_order_.front();
          forgotten_order_.pop_front();
          // Past the bound the session is banned: safe, at worst the peer must restart.
          if (forgotten_windows_.erase(oldest)) RetireSession(oldest);
        }
      }
      it = peers_.erase(it);
      continue;
    }
    if (now >= peer.next_heartbeat) {
      SendHeartbeat(peer, now);
      peer.next_heartbeat = now + Seconds(options_.heartbeat_period_s);
    }
    if (now >= peer.next_stats) {
      RollStatsWindow(peer, now);
      UpdateState(peer, now);
      SendStats(peer, now);
      peer.next_stats = now + Seconds(options_.stats_period_s);
    }
    for (auto p = peer.pending.begin(); p != peer.pending.end();) {
      if (now < p->second.next_retry) {
        ++p;
        continue;
      }
      if (p->second.attempts >= options_.retry.max_attempts) {
        ++peer.status.requests_timed_out;
        timed_out.push_back(std::move(p->second.done));
        p = peer.pending.erase(p);
        continue;
      }
      Transmit(peer, p->second.channel, p->second.encoded, now);
      ++p->second.attempts;
      p->second.interval_s = std::min(p->second.interval_s * options_.retry.backoff_factor,
                                      options_.retry.max_interval_s);
      p->second.next_retry = now + Seconds(p->second.interval_s);
      ++p;
    }
    peer.reassembler->Expire(now);
    ++it;
  }
  // Summaries of rejections that arrived after the last log line of their kind.
  for (int r = 0; r < kRejectReasonCount; ++r) {
    if (rejected_since_log_[r] > 0 && last_reject_log_[r] && now - *last_reject_log_[r] >= Seconds(1.0)) {
      log_("link: rejected " + std::to_string(rejected_since_log_[r]) + " more datagram(s) (" +
           ToString(static_cast<RejectReason>(r)) + ") in the last second");
      rejected_since_log_[r] = 0;
      last_reject_log_[r] = now;
    }
  }
  for (auto& fn : timed_out) {
    if (fn) fn(RequestOutcome::kTimedOut, nullptr);
  }
}

}  // namespace kestrel::protocol
