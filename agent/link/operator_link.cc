#include "agent/link/operator_link.h"

#include <algorithm>

namespace kestrel::agent::link {
namespace {

protocol::EndpointOptions AgentEndpointOptions(protocol::EndpointOptions o) {
  o.direction = protocol::Direction::kAgentToOcu;
  return o;
}

protocol::CommandAck MakeAck(const std::string& refusal) {
  protocol::CommandAck ack;
  ack.result = refusal.empty() ? protocol::AckResult::kAccepted : protocol::AckResult::kRefused;
  ack.reason = refusal;
  return ack;
}

}  // namespace

OperatorLink::OperatorLink(const protocol::EndpointOptions& options, const protocol::Key& key,
                           protocol::LinkEndpoint::SendFn send, protocol::LinkEndpoint::LogFn log)
    : endpoint_(AgentEndpointOptions(options), key, std::move(send), log), log_(std::move(log)) {}

void OperatorLink::OnDatagram(const protocol::PeerAddress& from, const uint8_t* data, size_t size,
                              Time now) {
  endpoint_.OnDatagram(from, data, size, now);
}

std::string OperatorLink::HandleLease(const protocol::PeerAddress& from, const protocol::Command& c,
                                      Time now) {
  if (c.type == protocol::CommandType::kTakeControl) {
    if (controller_ && *controller_ != from) {
      const protocol::PeerStatus* holder = endpoint_.Status(*controller_);
      if (holder && holder->state != protocol::LinkState::kLost) {
        return "control is held by " + controller_->ToString() + " (link " +
               protocol::ToString(holder->state) + ")";
      }
    }
    if (controller_ != from) {
      if (controller_) endpoint_.SetControlFlag(*controller_, false);
      controller_ = from;
      endpoint_.SetControlFlag(from, true);
      controller_lost_ = false;
      SendEvent(protocol::Severity::kInfo, "control taken by " + from.ToString(), now);
    }
    return "";
  }
  // Release.
  if (controller_ != from) return "this OCU does not hold control";
  endpoint_.SetControlFlag(from, false);
  controller_.reset();
  controller_lost_ = true;
  SendEvent(protocol::Severity::kInfo, "control released by " + from.ToString(), now);
  return "";
}

void OperatorLink::Update(Time now, OperatorHandler& handler) {
  endpoint_.Update(now);
  for (protocol::ReceivedMessage& r : endpoint_.TakeReceived()) {
    if (const auto* c = std::get_if<protocol::Command>(&r.message)) {
      std::string refusal;
      if (c->type == protocol::CommandType::kTakeControl ||
          c->type == protocol::CommandType::kReleaseControl) {
        refusal = HandleLease(r.from, *c, now);
        if (refusal.empty() && c->type == protocol::CommandType::kTakeControl)
          handler.OnControlTaken(now);
      } else if (controller_ != r.from) {
        refusal =
            std::string(protocol::ToString(c->type)) + " refused: watch only (take control first)";
      } else if (r.session_id == motion_session_ && c->command_id <= last_motion_id_) {
        refusal =
            std::string(protocol::ToString(c->type)) + " refused: superseded by a newer command";
      } else {
        motion_session_ = r.session_id;
        last_motion_id_ = c->command_id;
        refusal = handler.ExecuteCommand(*c, now);
      }
      endpoint_.Respond(r.from, c->command_id, MakeAck(refusal), now);
    } else if (const auto* get = std::get_if<protocol::ParamGet>(&r.message)) {
      protocol::ParamList list;
      list.params = handler.DescribeParams(get->name);
      if (!get->name.empty() && list.params.empty()) {
        endpoint_.Respond(r.from, get->command_id, MakeAck("unknown parameter '" + get->name + "'"),
                          now);
      } else {
        endpoint_.Respond(r.from, get->command_id, list, now);
      }
    } else if (const auto* set = std::get_if<protocol::ParamSet>(&r.message)) {
      const std::string refusal = controller_ != r.from
                                      ? "parameter changes need control (take control first)"
                                      : handler.SetParam(set->name, set->value);
      endpoint_.Respond(r.from, set->command_id, MakeAck(refusal), now);
      if (refusal.empty()) {
        SendEvent(protocol::Severity::kInfo,
                  "parameter " + set->name + " set to " + std::to_string(set->value), now);
      }
    } else if (const auto* cam = std::get_if<protocol::CameraCommand>(&r.message)) {
      endpoint_.Respond(r.from, cam->command_id, MakeAck(handler.ExecuteCameraCommand(*cam, now)),
                        now);
    } else if (const auto* e = std::get_if<protocol::Event>(&r.message)) {
      endpoint_.Respond(r.from, e->command_id, MakeAck("the agent does not take events"), now);
    }
  }
  WatchController(now, handler);
}

void OperatorLink::WatchController(Time now, OperatorHandler& handler) {
  if (!controller_) return;
  const protocol::PeerStatus* status = endpoint_.Status(*controller_);
  if (!status) {  // forgotten after a long loss
    SendEvent(protocol::Severity::kWarning,
              "controlling OCU " + controller_->ToString() + " gone: control released", now);
    controller_.reset();
    controller_lost_ = true;
    return;
  }
  const bool lost = status->state == protocol::LinkState::kLost;
  if (lost && !controller_lost_) {
    controller_lost_ = true;
    handler.OnControllerLost(now);
    SendEvent(protocol::Severity::kCritical,
              "link to the controlling OCU " + controller_->ToString() + " lost", now);
  } else if (!lost && controller_lost_ && status->state == protocol::LinkState::kUp) {
    controller_lost_ = false;
    SendEvent(protocol::Severity::kInfo,
              "link to the controlling OCU " + controller_->ToString() + " regained", now);
  }
}

double OperatorLink::controller_silent_s(Time now) const {
  if (!controller_) return 0;
  const protocol::PeerStatus* status = endpoint_.Status(*controller_);
  if (!status || !status->last_heard) return 1e9;  // forgotten: silent for good
  return std::max(0.0, ToSeconds(now - *status->last_heard));
}

void OperatorLink::Broadcast(const protocol::Message& message, Time now) {
  for (const protocol::PeerAddress& peer : endpoint_.Peers()) endpoint_.Send(peer, message, now);
}

void OperatorLink::SendEvent(protocol::Severity severity, const std::string& text, Time now) {
  records_.push_back({now, text});
  log_(std::string("event [") + protocol::ToString(severity) + "] " + text);
  protocol::Event e;
  e.time_us = ToMicros(now);
  e.severity = severity;
  e.text = text;
  for (const protocol::PeerAddress& peer : endpoint_.Peers()) {
    endpoint_.SendRequest(peer, e, now, nullptr);
  }
}

}  // namespace kestrel::agent::link
