#include "ocu/testing/fake_agent.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kestrel::ocu::testing {
namespace {

constexpr double kClimbRateMps = 0.5;
constexpr double kWallMarginM =
    0.2;  // the fake vehicle stops short of the walls instead of crashing

protocol::EndpointOptions AgentEndpointOptions() {
  protocol::EndpointOptions o;
  o.direction = protocol::Direction::kAgentToOcu;
  return o;
}

protocol::CommandAck Ack(protocol::AckResult result, std::string reason = "") {
  protocol::CommandAck ack;
  ack.result = result;
  ack.reason = std::move(reason);
  return ack;
}

bool Flying(protocol::FlightMode m) {
  return m == protocol::FlightMode::kHold || m == protocol::FlightMode::kVelocity ||
         m == protocol::FlightMode::kTakingOff;
}

}  // namespace

double RangeToWall(const RoomScanOptions& room, double x_m, double y_m, double angle_rad) {
  const double dx = std::cos(angle_rad);
  const double dy = std::sin(angle_rad);
  double t = std::numeric_limits<double>::infinity();
  if (dx > 1e-12) t = std::min(t, (room.width_m - x_m) / dx);
  if (dx < -1e-12) t = std::min(t, -x_m / dx);
  if (dy > 1e-12) t = std::min(t, (room.depth_m - y_m) / dy);
  if (dy < -1e-12) t = std::min(t, -y_m / dy);
  return t;
}

protocol::LaserScan RoomScan(const RoomScanOptions& room, double x_m, double y_m, double yaw_rad) {
  protocol::LaserScan scan;
  scan.angle_min_rad = static_cast<float>(-room.field_of_view_rad / 2);
  scan.angle_increment_rad =
      static_cast<float>(room.beams > 1 ? room.field_of_view_rad / (room.beams - 1) : 0.0);
  scan.range_min_m = static_cast<float>(room.range_min_m);
  scan.range_max_m = static_cast<float>(room.range_max_m);
  scan.ranges_mm.reserve(room.beams);
  for (int i = 0; i < room.beams; ++i) {
    const double bearing = scan.angle_min_rad + i * static_cast<double>(scan.angle_increment_rad);
    const double r = RangeToWall(room, x_m, y_m, yaw_rad + bearing);
    scan.ranges_mm.push_back(r < room.range_min_m ? protocol::LaserScan::kNoReturn
                                                  : protocol::LaserScan::EncodeRange(
                                                        static_cast<float>(r), scan.range_max_m));
  }
  return scan;
}

FakeAgent::FakeAgent(const FakeAgentOptions& options, const protocol::Key& key)
    : options_(options),
      socket_(options.bind_address, options.port),
      endpoint_(
          AgentEndpointOptions(), key,
          [this](const protocol::PeerAddress& to, const std::vector<uint8_t>& d) {
            socket_.SendTo(to, d);
          },
          [](const std::string&) {}),
      x_m_(options.start_x_m),
      y_m_(options.start_y_m),
      yaw_rad_(options.start_yaw_rad),
      altitude_m_(options.start_flying ? options.start_altitude_m : 0.0),
      mode_(options.start_flying ? protocol::FlightMode::kHold : protocol::FlightMode::kLanded) {}

protocol::CommandAck FakeAgent::Execute(const protocol::PeerAddress& from,
                                        const protocol::Command& c, Time now) {
  using protocol::AckResult;
  using protocol::CommandType;
  using protocol::FlightMode;
  if (options_.refuse_all_commands)
    return Ack(AckResult::kRefused, "the fake agent refuses every command");
  if (c.type == CommandType::kTakeControl) {
    if (options_.refuse_take_control)
      return Ack(AckResult::kRefused, "another operator holds control");
    if (controller_) endpoint_.SetControlFlag(*controller_, false);
    controller_ = from;
    endpoint_.SetControlFlag(from, true);
    return Ack(AckResult::kAccepted);
  }
  if (!controller_ || *controller_ != from)
    return Ack(AckResult::kRefused, "this OCU does not hold control");
  switch (c.type) {
    case CommandType::kReleaseControl:
      endpoint_.SetControlFlag(from, false);
      controller_.reset();
      return Ack(AckResult::kAccepted);
    case CommandType::kVelocity:
      if (!Flying(mode_)) return Ack(AckResult::kRefused, "not flying: take off first");
      for (int i = 0; i < 3; ++i) velocity_body_mps_[i] = c.velocity_mps[i];
      yaw_rate_radps_ = c.yaw_rate_radps;
      mode_ = FlightMode::kVelocity;
      last_velocity_ = now;
      return Ack(AckResult::kAccepted);
    case CommandType::kHold:
      if (!Flying(mode_)) return Ack(AckResult::kRefused, "not flying");
      std::fill(std::begin(velocity_body_mps_), std::end(velocity_body_mps_), 0.0);
      yaw_rate_radps_ = 0;
      if (mode_ == FlightMode::kVelocity) mode_ = FlightMode::kHold;
      return Ack(AckResult::kAccepted);
    case CommandType::kTakeoff:
      if (mode_ == FlightMode::kLanded || mode_ == FlightMode::kLanding)
        mode_ = FlightMode::kTakingOff;
      return Ack(AckResult::kAccepted);
    case CommandType::kLand:
      std::fill(std::begin(velocity_body_mps_), std::end(velocity_body_mps_), 0.0);
      yaw_rate_radps_ = 0;
      if (mode_ != FlightMode::kLanded) mode_ = FlightMode::kLanding;
      return Ack(AckResult::kAccepted);
    case CommandType::kSetMode:
    case CommandType::kTakeControl:
    case CommandType::kGoTo:
    case CommandType::kVirtualPoint:
    case CommandType::kReturnHome:
      break;
  }
  return Ack(AckResult::kRefused, "the fake agent does not implement this command");
}

void FakeAgent::Integrate(Time now) {
  using protocol::FlightMode;
  const double dt = last_integrate_ ? ToSeconds(now - *last_integrate_) : 0.0;
  last_integrate_ = now;
  if (mode_ == FlightMode::kVelocity && last_velocity_ &&
      ToSeconds(now - *last_velocity_) > options_.velocity_timeout_s) {
    std::fill(std::begin(velocity_body_mps_), std::end(velocity_body_mps_), 0.0);
    yaw_rate_radps_ = 0;
    mode_ = FlightMode::kHold;
  }
  if (dt <= 0) return;
  if (mode_ == FlightMode::kTakingOff) {
    altitude_m_ = std::min(options_.start_altitude_m, altitude_m_ + kClimbRateMps * dt);
    if (altitude_m_ >= options_.start_altitude_m) mode_ = FlightMode::kHold;
  } else if (mode_ == FlightMode::kLanding) {
    altitude_m_ = std::max(0.0, altitude_m_ - kClimbRateMps * dt);
    if (altitude_m_ <= 0) mode_ = FlightMode::kLanded;
  } else if (mode_ == FlightMode::kVelocity) {
    const double c = std::cos(yaw_rad_), s = std::sin(yaw_rad_);
    x_m_ += (c * velocity_body_mps_[0] - s * velocity_body_mps_[1]) * dt;
    y_m_ += (s * velocity_body_mps_[0] + c * velocity_body_mps_[1]) * dt;
    x_m_ = std::clamp(x_m_, kWallMarginM, options_.room.width_m - kWallMarginM);
    y_m_ = std::clamp(y_m_, kWallMarginM, options_.room.depth_m - kWallMarginM);
    altitude_m_ = std::max(0.1, altitude_m_ + velocity_body_mps_[2] * dt);
    yaw_rad_ = std::remainder(yaw_rad_ + yaw_rate_radps_ * dt, 2 * M_PI);
  }
}

void FakeAgent::Poll(Time now) {
  if (silent_) {
    while (socket_.Receive()) {
    }
    last_integrate_ = now;
    return;
  }
  while (auto d = socket_.Receive())
    endpoint_.OnDatagram(d->from, d->data.data(), d->data.size(), now);
  for (protocol::ReceivedMessage& r : endpoint_.TakeReceived()) {
    if (const auto* c = std::get_if<protocol::Command>(&r.message)) {
      commands_.push_back(*c);
      endpoint_.Respond(r.from, c->command_id, Execute(r.from, *c, now), now);
    }
  }
  Integrate(now);
  endpoint_.Update(now);

  const bool telemetry_due = !next_telemetry_ || now >= *next_telemetry_;
  const bool scan_due = !next_scan_ || now >= *next_scan_;
  if (telemetry_due) next_telemetry_ = now + Seconds(1.0 / options_.telemetry_rate_hz);
  if (scan_due) next_scan_ = now + Seconds(1.0 / options_.scan_rate_hz);
  if (!telemetry_due && !scan_due) return;

  protocol::Telemetry t;
  t.time_us = ToMicros(now);
  t.position_m[0] = static_cast<float>(x_m_);
  t.position_m[1] = static_cast<float>(y_m_);
  t.position_m[2] = static_cast<float>(altitude_m_);
  const double c = std::cos(yaw_rad_), s = std::sin(yaw_rad_);
  const bool moving = mode_ == protocol::FlightMode::kVelocity;
  t.velocity_mps[0] =
      moving ? static_cast<float>(c * velocity_body_mps_[0] - s * velocity_body_mps_[1]) : 0;
  t.velocity_mps[1] =
      moving ? static_cast<float>(s * velocity_body_mps_[0] + c * velocity_body_mps_[1]) : 0;
  t.velocity_mps[2] = moving ? static_cast<float>(velocity_body_mps_[2]) : 0;
  t.attitude_rad[2] = static_cast<float>(yaw_rad_);
  t.altitude_m = static_cast<float>(altitude_m_);
  t.mode = mode_;
  t.battery_v = 15.8f;
  t.battery_percent = 87.0f;
  t.last_command_time_us = last_velocity_ ? ToMicros(*last_velocity_) : 0;
  protocol::LaserScan scan;
  if (scan_due) {
    scan = RoomScan(options_.room, x_m_, y_m_, yaw_rad_);
    scan.time_us = ToMicros(now);
    scan.scan_id = ++scan_id_;
  }
  for (const protocol::PeerAddress& peer : endpoint_.Peers()) {
    const protocol::PeerStatus* status = endpoint_.Status(peer);
    if (!status || status->state == protocol::LinkState::kLost || !status->last_heard) continue;
    if (telemetry_due) endpoint_.Send(peer, t, now);
    if (scan_due) endpoint_.Send(peer, scan, now);
  }
}

void FakeAgent::SendEvent(protocol::Severity severity, const std::string& text, Time now) {
  protocol::Event e;
  e.time_us = ToMicros(now);
  e.severity = severity;
  e.text = text;
  for (const protocol::PeerAddress& peer : endpoint_.Peers())
    endpoint_.SendRequest(peer, e, now, nullptr);
}

void FakeAgent::SendLocalization(const protocol::LocalizationStatus& status, Time now) {
  for (const protocol::PeerAddress& peer : endpoint_.Peers()) endpoint_.Send(peer, status, now);
}

}  // namespace kestrel::ocu::testing
