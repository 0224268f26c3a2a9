#include "ocu/model/replay_agent.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace kestrel::ocu::model {
namespace {

protocol::EndpointOptions AgentEndpointOptions(protocol::EndpointOptions o) {
  o.direction = protocol::Direction::kAgentToOcu;
  return o;
}

// The kinds whose latest message is the state a window shows, resent after a seek.
constexpr size_t kStateKinds = 7;
std::optional<size_t> StateKind(const SessionRecordInfo& r) {
  using protocol::MessageId;
  switch (r.id) {
    case MessageId::kTelemetry:
      return 0;
    case MessageId::kLaserScan:
      return 1;
    case MessageId::kLocalizationStatus:
      return 2;
    case MessageId::kCollisionStatus:
      return 3;
    case MessageId::kCameraStatus:
      return 4;
    case MessageId::kVideoFrame:
      return r.video_mode == protocol::VideoMode::kDetail ? 6 : 5;
    default:
      return std::nullopt;
  }
}

}  // namespace

ReplayAgent::ReplayAgent(const std::string& path, const ReplayAgentOptions& options,
                         const protocol::Key& key)
    : socket_(options.bind_address, options.port),
      endpoint_(
          AgentEndpointOptions(options.endpoint), key,
          [this](const protocol::PeerAddress& to, const std::vector<uint8_t>& d) {
            socket_.SendTo(to, d);
          },
          [](const std::string&) {}) {
  if (!reader_.Open(path)) {
    error_ = reader_.error();
  } else if (!socket_.ok()) {
    error_ = socket_.error();
  }
}

void ReplayAgent::Poll(Time now) {
  while (auto d = socket_.Receive())
    endpoint_.OnDatagram(d->from, d->data.data(), d->data.size(), now);
  HandleRequests(now);
  endpoint_.Update(now);

  const std::vector<protocol::PeerAddress> peers = LivePeers();
  bool joined = false;
  for (const protocol::PeerAddress& peer : peers) joined |= peers_seen_.insert(peer).second;
  // To every OCU: a new epoch of the wall cloud must reach them all.
  if (joined) SendState(peers, now);
  watched_ = !peers.empty();
  AdvanceClock(now);
  if (!watched_) return;
  const size_t end = reader_.FirstAfter(position_);
  SendRecords(next_record_, end, peers, now);
  next_record_ = std::max(next_record_, end);
}

void ReplayAgent::AdvanceClock(Time now) {
  if (playing_ && watched_ && last_poll_) {
    const double elapsed_ns = static_cast<double>((now - *last_poll_).count()) * speed_;
    position_ += Duration(static_cast<int64_t>(std::llround(elapsed_ns)));
    if (position_ >= duration()) {
      position_ = duration();
      playing_ = false;
      ended_ = true;
    }
  }
  last_poll_ = now;
}

void ReplayAgent::Play(Time now) {
  AdvanceClock(now);
  if (ended_ || position_ >= duration()) Seek(Duration{0}, now);
  ended_ = false;
  playing_ = true;
}

void ReplayAgent::Pause(Time now) {
  AdvanceClock(now);
  playing_ = false;
}

void ReplayAgent::SetSpeed(double speed, Time now) {
  AdvanceClock(now);
  speed_ = std::clamp(speed, kMinSpeed, kMaxSpeed);
}

void ReplayAgent::Seek(Duration position, Time now) {
  AdvanceClock(now);
  position_ = std::clamp(position, Duration{0}, duration());
  ended_ = false;
  next_record_ = reader_.FirstAfter(position_);
  SendState(LivePeers(), now);
}

std::vector<protocol::PeerAddress> ReplayAgent::LivePeers() const {
  std::vector<protocol::PeerAddress> live;
  for (const protocol::PeerAddress& peer : endpoint_.Peers()) {
    const protocol::PeerStatus* status = endpoint_.Status(peer);
    if (status && status->last_heard && status->state != protocol::LinkState::kLost)
      live.push_back(peer);
  }
  return live;
}

void ReplayAgent::HandleRequests(Time now) {
  for (protocol::ReceivedMessage& r : endpoint_.TakeReceived()) {
    const uint32_t request_id = protocol::RequestIdOf(r.message);
    if (const auto* get = std::get_if<protocol::ParamGet>(&r.message)) {
      protocol::ParamList list = ParamsAtPosition();
      if (!get->name.empty()) {
        list.params.erase(
            std::remove_if(list.params.begin(), list.params.end(),
                           [&](const protocol::ParamInfo& p) { return p.name != get->name; }),
            list.params.end());
      }
      endpoint_.Respond(r.from, request_id, std::move(list), now);
    } else if (protocol::InfoOf(r.message).delivery == protocol::Delivery::kRequest) {
      protocol::CommandAck ack;
      ack.result = protocol::AckResult::kRefused;
      ack.reason = kRefusal;
      endpoint_.Respond(r.from, request_id, ack, now);
      ++requests_refused_;
    }
  }
}

protocol::ParamList ReplayAgent::ParamsAtPosition() {
  // The list recorded last before the position, else the first one (asked before it arrived).
  const auto& records = reader_.records();
  std::optional<size_t> found;
  for (size_t i = next_record_; i-- > 0 && !found;) {
    if (records[i].id == protocol::MessageId::kParamList) found = i;
  }
  for (size_t i = next_record_; i < records.size() && !found; ++i) {
    if (records[i].id == protocol::MessageId::kParamList) found = i;
  }
  if (found) {
    if (std::optional<protocol::Message> m = reader_.Read(*found))
      return std::get<protocol::ParamList>(std::move(*m));
  }
  return protocol::ParamList();
}

void ReplayAgent::SendRecords(size_t begin, size_t end,
                              const std::vector<protocol::PeerAddress>& peers, Time now) {
  for (size_t i = begin; i < end; ++i) {
    if (std::optional<protocol::Message> m = reader_.Read(i)) SendRecord(std::move(*m), peers, now);
  }
}

void ReplayAgent::StartMapEpoch(uint32_t recorded_epoch) {
  recorded_map_epoch_ = recorded_epoch;
  map_epoch_ = map_epoch_ == UINT32_MAX ? 1 : map_epoch_ + 1;
  map_update_id_ = 0;
}

void ReplayAgent::SendRecord(protocol::Message message,
                             const std::vector<protocol::PeerAddress>& peers, Time now) {
  if (peers.empty()) return;
  if (auto* event = std::get_if<protocol::Event>(&message)) {
    for (const protocol::PeerAddress& peer : peers)
      endpoint_.SendRequest(peer, *event, now, nullptr);
    ++records_sent_;
    return;
  }
  if (protocol::InfoOf(message).delivery != protocol::Delivery::kPlain ||
      std::holds_alternative<protocol::Heartbeat>(message) ||
      std::holds_alternative<protocol::LinkStats>(message))
    return;  // answers go only to requests; the link's own messages are this link's to send
  if (auto* frame = std::get_if<protocol::VideoFrame>(&message)) frame->frame_id = ++frame_id_;
  if (auto* update = std::get_if<protocol::MapUpdate>(&message)) {
    if (map_epoch_ == 0 || update->epoch != recorded_map_epoch_) StartMapEpoch(update->epoch);
    update->epoch = map_epoch_;
    update->update_id = ++map_update_id_;
  }
  for (const protocol::PeerAddress& peer : peers) endpoint_.Send(peer, message, now);
  ++records_sent_;
}

void ReplayAgent::SendState(const std::vector<protocol::PeerAddress>& peers, Time now) {
  if (peers.empty()) return;
  const auto& records = reader_.records();
  std::array<std::optional<size_t>, kStateKinds> latest;
  size_t missing = kStateKinds;
  for (size_t i = next_record_; i-- > 0 && missing > 0;) {
    const std::optional<size_t> kind = StateKind(records[i]);
    if (kind && !latest[*kind]) {
      latest[*kind] = i;
      --missing;
    }
  }
  std::vector<size_t> state;
  for (const std::optional<size_t>& i : latest) {
    if (i) state.push_back(*i);
  }
  std::sort(state.begin(), state.end());
  for (size_t i : state) SendRecords(i, i + 1, peers, now);
  SendMapState(peers, now);
}

void ReplayAgent::SendMapState(const std::vector<protocol::PeerAddress>& peers, Time now) {
  const auto& records = reader_.records();
  const bool has_map = std::any_of(records.begin(), records.end(), [](const SessionRecordInfo& r) {
    return r.id == protocol::MessageId::kMapUpdate;
  });
  if (!has_map) return;
  // The cloud at the position is every update of the latest recorded epoch before it, sent again
  // in a new epoch so that the OCU starts its cloud over.
  std::vector<protocol::MapUpdate> updates;
  for (size_t i = next_record_; i-- > 0;) {
    if (records[i].id != protocol::MessageId::kMapUpdate) continue;
    std::optional<protocol::Message> m = reader_.Read(i);
    if (!m) continue;
    auto& update = std::get<protocol::MapUpdate>(*m);
    if (!updates.empty() && update.epoch != updates.front().epoch) break;
    updates.push_back(std::move(update));
  }
  StartMapEpoch(updates.empty() ? 0 : updates.front().epoch);
  if (updates.empty()) {
    protocol::MapUpdate empty;  // clears what a later position had shown
    empty.epoch = map_epoch_;
    empty.update_id = ++map_update_id_;
    for (const protocol::PeerAddress& peer : peers) endpoint_.Send(peer, empty, now);
    return;
  }
  for (auto it = updates.rbegin(); it != updates.rend(); ++it)
    SendRecord(std::move(*it), peers, now);
}

}  // namespace kestrel::ocu::model
