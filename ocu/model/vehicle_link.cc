#include "ocu/model/vehicle_link.h"

#include <algorithm>

namespace kestrel::ocu::model {
namespace {

// Motion commands (velocity, hold, takeoff, land, mode) share one supersede key: a newer one
// stops the retries of an older one, so a retried velocity can never arrive after a hold.
constexpr int kMotionSupersedeKey = 1;

bool IsMotion(protocol::CommandType t) {
  return t != protocol::CommandType::kTakeControl && t != protocol::CommandType::kReleaseControl;
}

protocol::EndpointOptions OcuEndpointOptions(protocol::EndpointOptions o) {
  o.direction = protocol::Direction::kOcuToAgent;
  return o;
}

// Adapts a request callback to one that sees the CommandAck, if the answer was one.
protocol::LinkEndpoint::ResponseFn ToResponseFn(VehicleLink::AckFn done) {
  if (!done) return nullptr;
  return [done = std::move(done)](protocol::RequestOutcome outcome, const protocol::Message* m) {
    const protocol::CommandAck* ack = m ? std::get_if<protocol::CommandAck>(m) : nullptr;
    done(outcome, ack);
  };
}

}  // namespace

VehicleLink::VehicleLink(const VehicleLinkOptions& options, const protocol::Key& key,
                         protocol::LinkEndpoint::LogFn log)
    : options_(options),
      socket_(options.bind_address, options.bind_port),
      endpoint_(
          OcuEndpointOptions(options.endpoint), key,
          [this](const protocol::PeerAddress& to, const std::vector<uint8_t>& d) {
            socket_.SendTo(to, d);
          },
          log),
      log_(log) {
  endpoint_.AddPeer(options_.agent, Time{0});
}

const protocol::PeerStatus& VehicleLink::status() const {
  return *endpoint_.Status(
      options_.agent);  // the agent is added in the constructor, never forgotten
}

PollChanges VehicleLink::Poll(Time now) {
  PollChanges changes;
  if (!socket_.ok()) return changes;
  // Bounded, so that a flood cannot freeze the caller (the GUI thread); the rest waits in the
  // socket.
  for (int i = 0; i < kMaxDatagramsPerPoll; ++i) {
    std::optional<protocol::UdpSocket::Datagram> d = socket_.Receive();
    if (!d) break;
    endpoint_.OnDatagram(d->from, d->data.data(), d->data.size(), now);
  }
  endpoint_.Update(now);
  for (protocol::ReceivedMessage& r : endpoint_.TakeReceived()) {
    if (r.from != options_.agent)
      continue;  // only our agent's messages matter; others are logged by the endpoint
    if (auto* t = std::get_if<protocol::Telemetry>(&r.message)) {
      telemetry_ = *t;
      ++telemetry_received_;
      changes.telemetry = true;
    } else if (auto* s = std::get_if<protocol::LaserScan>(&r.message)) {
      if (!scan_ || s->scan_id != scan_->scan_id) ++scans_received_;
      scan_ = std::move(*s);
      changes.scan = true;
    } else if (auto* l = std::get_if<protocol::LocalizationStatus>(&r.message)) {
      localization_ = std::move(*l);
      changes.localization = true;
    } else if (auto* k = std::get_if<protocol::CollisionStatus>(&r.message)) {
      collision_ = std::move(*k);
      changes.collision = true;
    } else if (auto* v = std::get_if<protocol::VideoFrame>(&r.message)) {
      // Bulk overtaking drops late frames in the link already; a reordered older one is ignored.
      const bool detail = v->mode == protocol::VideoMode::kDetail;
      std::optional<protocol::VideoFrame>& slot = detail ? detail_ : overview_;
      if (!slot || v->frame_id > slot->frame_id) {
        slot = std::move(*v);
        ++(detail ? details_received_ : overviews_received_);
        (detail ? changes.detail : changes.overview) = true;
      }
    } else if (auto* cs = std::get_if<protocol::CameraStatus>(&r.message)) {
      camera_ = std::move(*cs);
      changes.camera = true;
    } else if (auto* mu = std::get_if<protocol::MapUpdate>(&r.message)) {
      OnMapUpdate(*mu, &changes);
    } else if (auto* e = std::get_if<protocol::Event>(&r.message)) {
      protocol::CommandAck ack;
      ack.result = protocol::AckResult::kAccepted;
      endpoint_.Respond(r.from, e->command_id, ack, now);
      events_.push_back(*e);
      ++events_received_;
      while (events_.size() > options_.max_events) events_.pop_front();
      changes.events = true;
    } else if (auto* c = std::get_if<protocol::Command>(&r.message)) {
      protocol::CommandAck ack;  // an OCU takes no commands
      ack.result = protocol::AckResult::kRefused;
      ack.reason = "the OCU does not accept commands";
      endpoint_.Respond(r.from, c->command_id, ack, now);
    }
  }
  if (params_changed_) {
    changes.params = true;
    params_changed_ = false;
  }
  return changes;
}

void VehicleLink::OnMapUpdate(protocol::MapUpdate& m, PollChanges* changes) {
  std::string problem = protocol::MapUpdateProblem(m);
  if (problem.empty() && m.epoch == map_cloud_.epoch && m.update_id <= map_last_update_id_) {
    problem = "stale: update " + std::to_string(m.update_id) + " after " +
              std::to_string(map_last_update_id_);
  }
  if (!problem.empty()) {
    ++map_cloud_.rejected;
    map_cloud_.last_error = problem;
    if (log_) log_("map update rejected: " + problem);
    return;
  }
  if (m.epoch != map_cloud_.epoch) {  // the agent's map started over (it restarted)
    MapCloud fresh;
    fresh.epoch = m.epoch;
    fresh.rejected = map_cloud_.rejected;
    fresh.last_error = std::move(map_cloud_.last_error);
    map_cloud_ = std::move(fresh);
    map_have_.clear();
    changes->map_cloud = true;
  }
  map_last_update_id_ = m.update_id;
  ++map_cloud_.updates;
  map_cloud_.agent_points = m.cloud_points;
  const size_t kept = std::min<size_t>(m.cloud_points, options_.max_map_points);
  map_cloud_.dropped = m.cloud_points - kept;
  if (map_have_.size() < kept) map_have_.resize(kept, false);
  for (size_t i = 0; i < m.points.size(); ++i) {
    const size_t index = size_t{m.first_index} + i;
    if (index >= kept) break;
    if (map_have_[index]) continue;
    map_have_[index] = true;
    map_cloud_.points.push_back(m.points[i]);
    changes->map_cloud = true;
  }
  wall_lines_ = std::move(m.walls);
  wall_lines_time_us_ = m.time_us;
  changes->wall_lines = true;
}

std::vector<protocol::Event> VehicleLink::EventsSince(uint64_t* seen) const {
  const uint64_t fresh = std::min<uint64_t>(events_received_ - *seen, events_.size());
  *seen = events_received_;
  return std::vector<protocol::Event>(events_.end() - static_cast<std::ptrdiff_t>(fresh),
                                      events_.end());
}

void VehicleLink::SendVelocity(float forward_mps, float left_mps, float up_mps,
                               float yaw_rate_radps, Time now, AckFn done) {
  protocol::Command c;
  c.type = protocol::CommandType::kVelocity;
  c.velocity_mps[0] = forward_mps;
  c.velocity_mps[1] = left_mps;
  c.velocity_mps[2] = up_mps;
  c.yaw_rate_radps = yaw_rate_radps;
  endpoint_.SendRequest(options_.agent, c, now, ToResponseFn(std::move(done)), kMotionSupersedeKey);
}

void VehicleLink::SendCommand(protocol::Command command, Time now, AckFn done) {
  endpoint_.SendRequest(options_.agent, command, now, ToResponseFn(std::move(done)),
                        IsMotion(command.type) ? kMotionSupersedeKey : -1);
}

void VehicleLink::TakeControl(Time now, AckFn done) {
  protocol::Command c;
  c.type = protocol::CommandType::kTakeControl;
  SendCommand(c, now, std::move(done));
}

void VehicleLink::ReleaseControl(Time now, AckFn done) {
  protocol::Command c;
  c.type = protocol::CommandType::kReleaseControl;
  SendCommand(c, now, std::move(done));
}

void VehicleLink::RequestParams(Time now) {
  protocol::ParamGet get;
  endpoint_.SendRequest(
      options_.agent, get, now,
      [this](protocol::RequestOutcome outcome, const protocol::Message* m) {
        if (outcome != protocol::RequestOutcome::kAnswered || !m) {
          log_("parameter list request " +
               std::string(outcome == protocol::RequestOutcome::kTimedOut ? "timed out"
                                                                          : "superseded"));
          return;
        }
        if (const auto* list = std::get_if<protocol::ParamList>(m)) {
          for (const protocol::ParamInfo& p : list->params) params_[p.name] = p;
          params_changed_ = true;
        } else if (const auto* ack = std::get_if<protocol::CommandAck>(m)) {
          log_("parameter list refused: " + ack->reason);
        }
      });
}

void VehicleLink::SendCameraCommand(protocol::CameraCommand command, Time now, AckFn done) {
  endpoint_.SendRequest(options_.agent, command, now, ToResponseFn(std::move(done)));
}

void VehicleLink::SelectAoi(float x0_px, float y0_px, float x1_px, float y1_px, Time now,
                            AckFn done) {
  protocol::CameraCommand c;
  c.type = protocol::CameraCommandType::kSelectAoi;
  c.rect_px[0] = x0_px;
  c.rect_px[1] = y0_px;
  c.rect_px[2] = x1_px;
  c.rect_px[3] = y1_px;
  SendCameraCommand(c, now, std::move(done));
}

void VehicleLink::SetParam(const std::string& name, double value, Time now, AckFn done) {
  protocol::ParamSet set;
  set.name = name;
  set.value = value;
  endpoint_.SendRequest(options_.agent, set, now,
                        [this, name, value, done = std::move(done)](
                            protocol::RequestOutcome outcome, const protocol::Message* m) {
                          const protocol::CommandAck* ack =
                              m ? std::get_if<protocol::CommandAck>(m) : nullptr;
                          if (ack && ack->result == protocol::AckResult::kAccepted) {
                            auto it = params_.find(name);
                            if (it != params_.end()) it->second.value = value;
                            params_changed_ = true;
                          }
                          if (done) done(outcome, ack);
                        });
}

}  // namespace kestrel::ocu::model
