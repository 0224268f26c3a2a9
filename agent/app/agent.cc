#include "agent/app/agent.h"

#include <cmath>
#include <iostream>

namespace kestrel::agent::app {

Agent::Agent(const AgentSetup& setup, ParamStore params) : setup_(setup), params_(std::move(params)) {
  if (!setup_.log) setup_.log = [](const std::string& line) { std::cerr << "kestrel-agent: " << line << "\n"; };
}

std::unique_ptr<Agent> Agent::Create(const AgentSetup& setup, ParamStore params, std::string* error) {
  std::unique_ptr<Agent> a(new Agent(setup, std::move(params)));
  const ParamStore& p = a->params_;
  *error = sim::LoadWorld(setup.world_path, p.Get("sim.vehicle_radius_m"), &a->world_);
  if (!error->empty()) return nullptr;

  sim::VehicleSimOptions vo;
  vo.velocity_time_constant_s = p.Get("sim.velocity_time_constant_s");
  vo.radius_m = p.Get("sim.vehicle_radius_m");
  vo.battery_endurance_s = p.Get("sim.battery_endurance_s");
  a->vehicle_ = std::make_unique<sim::VehicleSim>(vo, &a->world_);

  sim::LaserSimOptions lo;
  lo.beams = p.GetInt("laser.beams");
  lo.field_of_view_rad = p.Get("laser.field_of_view_rad");
  lo.range_min_m = p.Get("laser.range_min_m");
  lo.range_max_m = p.Get("laser.range_max_m");
  lo.noise_stddev_m = p.Get("laser.noise_stddev_m");
  a->laser_ = std::make_unique<sim::LaserSim>(lo, &a->world_, setup.seed);
  a->modes_ = std::make_unique<control::ModeManager>(a->ModeOptionsFromParams(), a->vehicle_->State());

  protocol::EndpointOptions eo;
  eo.max_datagram_bytes = static_cast<size_t>(p.GetInt("link.max_datagram_bytes"));
  eo.heartbeat_period_s = p.Get("link.heartbeat_period_s");
  eo.thresholds.degraded_after_s = p.Get("link.degraded_after_s");
  eo.thresholds.lost_after_s = p.Get("link.lost_after_s");
  eo.thresholds.degraded_loss_percent = p.Get("link.degraded_loss_percent");
  if (setup.serve_link) {
    a->socket_ = std::make_unique<protocol::UdpSocket>(setup.bind_address, static_cast<uint16_t>(p.GetInt("link.port")));
    if (!a->socket_->ok()) {
      *error = a->socket_->error();
      return nullptr;
    }
  }
  Agent* self = a.get();
  a->link_ = std::make_unique<link::OperatorLink>(
      eo, setup.key,
      [self](const protocol::PeerAddress& to, const std::vector<uint8_t>& d) {
        if (self->socket_) self->socket_->SendTo(to, d);
      },
      a->setup_.log);

  a->tick_period_ = Seconds(1.0 / p.Get("sim.physics_rate_hz"));
  a->laser_period_ = Seconds(1.0 / p.Get("laser.rate_hz"));
  a->telemetry_period_ = Seconds(1.0 / p.Get("telemetry.rate_hz"));
  return a;
}

control::ModeOptions Agent::ModeOptionsFromParams() const {
  control::ModeOptions m;
  m.deadman_s = params_.Get("control.deadman_s");
  m.max_speed_mps = params_.Get("control.max_speed_mps");
  m.max_climb_mps = params_.Get("control.max_climb_mps");
  m.max_yaw_rate_radps = params_.Get("control.max_yaw_rate_radps");
  m.hold_gain_per_s = params_.Get("control.hold_gain_per_s");
  m.takeoff_altitude_m = params_.Get("control.takeoff_altitude_m");
  return m;
}

void Agent::ServiceLink(Time now) {
  if (socket_) {
    // Bounded, so that a flood of datagrams cannot starve control, physics and the failsafes;
    // what is left waits in the socket for the next call.
    for (int i = 0; i < kMaxDatagramsPerService; ++i) {
      std::optional<protocol::UdpSocket::Datagram> d = socket_->Receive();
      if (!d) break;
      link_->OnDatagram(d->from, d->data.data(), d->data.size(), now);
    }
    // Datagrams the kernel refused to send are counted by the socket; say so, once a second.
    if (socket_->send_errors() != send_errors_reported_ && now - last_send_error_log_ >= Seconds(1.0)) {
      setup_.log("link: " + std::to_string(socket_->send_errors() - send_errors_reported_) +
                 " datagram(s) could not be sent");
      send_errors_reported_ = socket_->send_errors();
      last_send_error_log_ = now;
    }
  }
  link_->Update(now, *this);
  ForwardModeEvents(now);
}

void Agent::RunUntil(Time now) {
  while (next_tick_ <= now) {
    Tick(next_tick_);
    next_tick_ += tick_period_;
  }
}

void Agent::Tick(Time now) {
  const double dt_s = now == Time{0} ? 0.0 : ToSeconds(now - last_tick_);
  last_tick_ = now;
  ServiceLink(now);
  const control::Setpoint sp = modes_->Update(vehicle_->State(), now);
  vehicle_->SetVelocitySetpoint(sp.velocity_mps_world, sp.yaw_rate_radps);
  if (dt_s > 0) vehicle_->Step(now, dt_s);
  ForwardModeEvents(now);

  if (now >= next_laser_) {
    const drivers::VehicleState s = vehicle_->State();
    laser_->Sample(now, s.position_m.head<2>(), s.yaw_rad);
    if (auto scan = laser_->TakeScan()) PublishScan(*scan, now);
    next_laser_ += laser_period_;
  }
  if (now >= next_telemetry_) {
    PublishTelemetry(now);
    next_telemetry_ += telemetry_period_;
  }
}

void Agent::PublishScan(const drivers::RangeScan& scan, Time now) {
  ++scans_;
  const int decimation = params_.GetInt("telemetry.scan_decimation");
  if (scan.scan_id % static_cast<uint32_t>(decimation) != 0) return;
  protocol::LaserScan msg;
  msg.time_us = ToMicros(scan.time);
  msg.scan_id = scan.scan_id;
  msg.angle_min_rad = scan.angle_min_rad;
  msg.angle_increment_rad = scan.angle_increment_rad;
  msg.range_min_m = scan.range_min_m;
  msg.range_max_m = scan.range_max_m;
  msg.ranges_mm.reserve(scan.ranges_m.size());
  for (float r : scan.ranges_m) msg.ranges_mm.push_back(protocol::LaserScan::EncodeRange(r, scan.range_max_m));
  link_->Broadcast(msg, now);
}

void Agent::PublishTelemetry(Time now) {
  const drivers::VehicleState s = vehicle_->State();
  protocol::Telemetry t;
  t.time_us = ToMicros(now);
  for (int i = 0; i < 3; ++i) {
    t.position_m[i] = static_cast<float>(s.position_m[i]);
    t.velocity_mps[i] = static_cast<float>(s.velocity_mps[i]);
  }
  t.attitude_rad[2] = static_cast<float>(s.yaw_rad);
  t.altitude_m = static_cast<float>(s.position_m.z());
  t.mode = modes_->mode();
  t.battery_v = static_cast<float>(s.battery_v);
  t.battery_percent = static_cast<float>(s.battery_percent);
  t.last_command_time_us = ToMicros(modes_->last_command_time());
  ++telemetry_messages_;
  link_->Broadcast(t, now);
}

void Agent::ForwardModeEvents(Time now) {
  for (const control::ModeEvent& e : modes_->TakeEvents()) link_->SendEvent(e.severity, e.text, now);
}

std::string Agent::ExecuteCommand(const protocol::Command& command, Time now) {
  return modes_->HandleCommand(command, vehicle_->State(), now);
}

std::string Agent::SetParam(const std::string& name, double value) {
  const std::string problem = params_.Set(name, value);
  if (problem.empty()) modes_->SetOptions(ModeOptionsFromParams());
  return problem;
}

std::vector<protocol::ParamInfo> Agent::DescribeParams(const std::string& name) {
  return params_.Describe(name);
}

void Agent::OnControllerLost(Time now) {
  (void)now;
  modes_->Hold(vehicle_->State(), "link to the controlling OCU lost");
}

RunFigures Agent::figures() const {
  RunFigures f;
  f.duration_s = ToSeconds(last_tick_);
  f.contacts = vehicle_->contacts().size();
  f.min_obstacle_distance_m = vehicle_->min_clearance_m();
  f.distance_flown_m = vehicle_->distance_flown_m();
  f.scans = scans_;
  f.telemetry_messages = telemetry_messages_;
  return f;
}

}  // namespace kestrel::agent::app
