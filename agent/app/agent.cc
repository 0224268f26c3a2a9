#include "agent/app/agent.h"

#include <cmath>
#include <iostream>

namespace kestrel::agent::app {

Agent::Agent(const AgentSetup& setup, ParamStore params)
    : setup_(setup), params_(std::move(params)) {
  if (!setup_.log)
    setup_.log = [](const std::string& line) { std::cerr << "kestrel-agent: " << line << "\n"; };
}

std::unique_ptr<Agent> Agent::Create(const AgentSetup& setup, ParamStore params,
                                     std::string* error) {
  std::unique_ptr<Agent> a(new Agent(setup, std::move(params)));
  const ParamStore& p = a->params_;
  sim::TwinConfig twin_config;
  *error = sim::LoadTwinConfig(setup.twin_config_path, &twin_config);
  if (!error->empty()) return nullptr;
  twin_config.start_override = setup.start;
  a->twin_ = sim::Twin::Create(setup.world_path, twin_config, setup.seed, error, setup.camera);
  if (!a->twin_) return nullptr;
  if (!setup.truth_log_path.empty()) {
    a->truth_log_ = std::make_unique<sim::TruthLog>(setup.truth_log_path);
    if (!a->truth_log_->ok()) {
      *error = a->truth_log_->error();
      return nullptr;
    }
    a->twin_->SetTruthLog(a->truth_log_.get());
  }
  if (!setup.estimate_log_path.empty()) {
    a->estimate_log_ = std::make_unique<EstimateLog>(setup.estimate_log_path);
    if (!a->estimate_log_->ok()) {
      *error = a->estimate_log_->error();
      return nullptr;
    }
    a->estimate_log_period_ = Seconds(1.0 / twin_config.truth_log_rate_hz);  // rows side by side
  }
  slam::LocalizationOptions lo;
  *error = slam::LoadLocalizationOptions(setup.localization_config_path, &lo);
  if (!error->empty()) return nullptr;
  // The map's origin is the takeoff pose, which the agent is told (on hardware: the platform).
  const sim::BodyState& start = a->twin_->truth();
  slam::LocalizationStart ls;
  ls.x_m = start.position_world.x();
  ls.y_m = start.position_world.y();
  ls.yaw_rad = start.yaw_rad;
  ls.z_m = start.position_world.z();
  ls.landed = start.on_ground;
  a->localization_ = std::make_unique<slam::Localization>(lo, ls, setup.seed);
  a->map_stream_ = std::make_unique<MapStream>(MapStreamOptionsFor(lo));
  a->start_position_m_ = start.position_world;
  a->start_yaw_rad_ = start.yaw_rad;
  try {
    a->guard_ = std::make_unique<safety::CollisionGuard>(a->CollisionOptionsFromParams());
    a->failsafe_ = std::make_unique<safety::Failsafe>(a->FailsafeOptionsFromParams());
    control::PositionLoopOptions pl;
    pl.horizontal_p_per_s = p.Get("control.position_p_per_s");
    pl.horizontal_brake_mps2 = p.Get("control.brake_mps2");
    pl.yaw_p_per_s = p.Get("control.yaw_p_per_s");
    pl.max_yaw_rate_radps = p.Get("control.max_yaw_rate_radps");
    a->position_loop_ = std::make_unique<control::PositionLoop>(pl);
    control::VelocityLoopOptions vl;
    vl.horizontal_p_rad_per_mps = p.Get("control.velocity_p_rad_per_mps");
    vl.horizontal_i_rad_per_m = p.Get("control.velocity_i_rad_per_m");
    vl.max_tilt_rad = p.Get("control.max_tilt_rad");
    vl.max_yaw_rate_radps = p.Get("control.max_yaw_rate_radps");
    vl.bias_learning_s = p.Get("control.bias_learning_s");
    a->velocity_loop_ = std::make_unique<control::VelocityLoop>(vl);
  } catch (const std::invalid_argument& e) {
    *error = std::string("bad control or safety parameters: ") + e.what();
    return nullptr;
  }
  a->modes_ =
      std::make_unique<control::ModeManager>(a->ModeOptionsFromParams(), a->vehicle_state());
  if (setup.mission) {
    a->mission_ = std::make_unique<MissionExecutor>(
        *setup.mission,
        [log = a->setup_.log](const std::string& line) { log("mission: " + line); });
  }

  protocol::EndpointOptions eo;
  eo.max_datagram_bytes = static_cast<size_t>(p.GetInt("link.max_datagram_bytes"));
  eo.heartbeat_period_s = p.Get("link.heartbeat_period_s");
  eo.thresholds.degraded_after_s = p.Get("link.degraded_after_s");
  eo.thresholds.lost_after_s = p.Get("link.lost_after_s");
  eo.thresholds.degraded_loss_percent = p.Get("link.degraded_loss_percent");
  if (setup.serve_link) {
    a->socket_ = std::make_unique<protocol::UdpSocket>(
        setup.bind_address, static_cast<uint16_t>(p.GetInt("link.port")));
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

  a->tick_period_ = Seconds(1.0 / p.Get("control.rate_hz"));
  a->telemetry_period_ = Seconds(1.0 / p.Get("telemetry.rate_hz"));
  if (setup.camera) {
    *error = a->StartCamera();
    if (!error->empty()) return nullptr;
  }
  return a;
}

control::VehicleState Agent::vehicle_state() const {
  const drivers::FlightControllerStatus fc = twin_->flight_controller().Status();
  control::VehicleState s;
  s.time = last_tick_;
  if (estimate_.valid) {
    s.position_m = estimate_.world_T_body.translation();
    s.velocity_mps = estimate_.velocity_world_mps;
    s.yaw_rad = estimate_.yaw_rad;
    s.position_valid = estimate_.health.state != slam::LocalizationState::kLost;
  } else {
    // Before the first scan: at rest where the vehicle was put (on hardware, the platform).
    s.position_m = start_position_m_;
    s.yaw_rad = start_yaw_rad_;
  }
  s.roll_rad = fc.roll_rad;
  s.pitch_rad = fc.pitch_rad;
  s.yaw_rate_radps = fc.yaw_rate_radps;
  s.battery_v = fc.battery_v;
  s.battery_percent = fc.battery_percent;
  // The board reports the gear contact from its first step on; before it, the agent knows how it
  // was put down (on hardware: on the platform).
  s.on_ground = fc.time == Time{0} ? twin_->world().start.landed : fc.on_ground;
  return s;
}

control::ModeOptions Agent::ModeOptionsFromParams() const {
  control::ModeOptions m;
  m.deadman_s = params_.Get("control.deadman_s");
  m.max_speed_mps = params_.Get("control.max_speed_mps");
  m.max_climb_mps = params_.Get("control.max_climb_mps");
  m.max_yaw_rate_radps = params_.Get("control.max_yaw_rate_radps");
  m.takeoff_altitude_m = params_.Get("control.takeoff_altitude_m");
  m.goto_tolerance_m = params_.Get("control.goto_tolerance_m");
  m.return_speed_mps = params_.Get("control.return_speed_mps");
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
    if (socket_->send_errors() != send_errors_reported_ &&
        now - last_send_error_log_ >= Seconds(1.0)) {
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
  twin_->AdvanceTo(now);
  if (truth_log_ && !truth_log_->ok() && run_error_.empty()) {
    run_error_ = truth_log_->error();
    setup_.log(run_error_);
  }
  if (estimate_log_ && !estimate_log_->ok() && run_error_.empty()) {
    run_error_ = estimate_log_->error();
    setup_.log(run_error_);
  }
  ReadSensors(now);
  estimate_ = localization_->Estimate(now);
  const control::VehicleState state = vehicle_state();
  // The velocity the loops were last asked to fly, beside the estimated one.
  guard_->Update(now, OwnVelocityBody(state), HeadingFrame(last_velocity_command_, state.yaw_rad));
  RunFailsafes(state, now);
  if (mission_) RunMission(state, now);
  const control::Setpoint sp = modes_->Update(state, now);
  twin_->flight_controller().Command(Fly(sp, state, now, dt_s));
  ForwardModeEvents(now);
  PublishCollision(now, ForwardCollisionAlarms(now));
  ServiceCamera(now);
  ServiceMap(now);
  CompareWithTruth(now);
  if (now >= next_telemetry_) {
    PublishTelemetry(now);
    if (camera_) link_->Broadcast(camera_->Status(now), now);
    next_telemetry_ += telemetry_period_;
  }
}

drivers::AttitudeCommand Agent::Fly(const control::Setpoint& sp, const control::VehicleState& state,
                                    Time now, double dt_s) {
  control::VelocityReference ref;
  const bool position_kind = sp.kind == control::Setpoint::Kind::kPosition;
  if (position_kind != was_position_kind_) position_loop_->Reset();  // no stale integral or history
  was_position_kind_ = position_kind;
  if (position_kind) {
    control::PositionTarget target;
    target.position_world_m = sp.position_m;
    target.feed_forward_velocity_world_mps = sp.velocity_mps_world;
    target.yaw_rad = sp.yaw_rad;
    ref = position_loop_->Update(target, state, dt_s, sp.max_speed_mps, sp.max_climb_mps);
    if (!std::isnan(sp.climb_mps)) ref.velocity_world_mps.z() = sp.climb_mps;
  } else {
    ref.velocity_world_mps = sp.velocity_mps_world;
    ref.yaw_rate_radps = sp.yaw_rate_radps;
    if (!std::isnan(sp.hold_altitude_m)) {
      ref.velocity_world_mps.z() = control::PositionLoop::ShapedSpeed(
          sp.hold_altitude_m - state.position_m.z(), params_.Get("control.position_p_per_s"),
          params_.Get("control.brake_mps2"), sp.max_climb_mps);
    }
  }
  // The operator's stick is a step: followed as one, the vehicle overshoots it by a quarter (the
  // estimate lags). The reference changes by at most control.max_accel_mps2; the guard's cut
  // below stays immediate.
  if (sp.kind == control::Setpoint::Kind::kMotorsOff) {
    slewed_velocity_mps_.setZero();
  } else {
    const Eigen::Vector3d change = ref.velocity_world_mps - slewed_velocity_mps_;
    const double most = params_.Get("control.max_accel_mps2") * dt_s;
    slewed_velocity_mps_ += change.norm() > most ? change * (most / change.norm()) : change;
    ref.velocity_world_mps = slewed_velocity_mps_;
  }
  last_limit_ = safety::LimitResult{};
  if (sp.kind != control::Setpoint::Kind::kMotorsOff) {
    // The guard works in the levelled body frame, from the raw scan: it holds even while the
    // localization is lost.
    const double c = std::cos(state.yaw_rad), s = std::sin(state.yaw_rad);
    const Eigen::Vector3d& w = ref.velocity_world_mps;
    Eigen::Vector3d body(c * w.x() + s * w.y(), -s * w.x() + c * w.y(), w.z());
    if (params_.GetInt("collision.mode") == 1) body.head<2>() += guard_->RepulsionBody();
    last_limit_ = guard_->Limit(body, now, sp.floor_allowed);
    if (last_limit_.limited) ++limited_ticks_;
    const Eigen::Vector3d& b = last_limit_.velocity_body_mps;
    ref.velocity_world_mps = {c * b.x() - s * b.y(), s * b.x() + c * b.y(), b.z()};
  }
  last_velocity_command_ = ref.velocity_world_mps;
  return velocity_loop_->Update(ref, state, twin_->flight_controller().Status(), dt_s);
}

void Agent::RunMission(const control::VehicleState& state, Time now) {
  // The mission flies like an operator: a command a failsafe refuses ends it.
  if (mission_->finished()) return;
  if (std::optional<protocol::Command> c =
          mission_->Tick(now, state.position_m, state.yaw_rad, modes_->mode())) {
    mission_->OnCommandResult(ExecuteCommand(*c, now), now);
  }
}

void Agent::ReadSensors(Time now) {
  // Every sample is taken, so none piles up in a driver; the IR data wait for the OCU's motion
  // capture and are counted.
  const drivers::FlightControllerStatus fc = twin_->flight_controller().Status();
  for (const drivers::ImuSample& s : twin_->imu().TakeSamples()) {
    localization_->AddImu(s, fc.roll_rad, fc.pitch_rad, fc.on_ground);
    ++imu_samples_;
  }
  for (drivers::RangeSensor* sensor : {&twin_->range_down(), &twin_->range_up()}) {
    while (std::optional<drivers::RangeReading> r = sensor->TakeReading()) {
      localization_->AddRange(*r, fc.roll_rad, fc.pitch_rad);
      ReportGuardInput(guard_->AddRange(*r), now);
      ++range_readings_;
    }
  }
  while (std::optional<drivers::RangeScan> scan = twin_->laser().TakeScan()) {
    // The guard first: it must not wait for the SLAM.
    ReportGuardInput(guard_->AddScan(*scan), now);
    last_scan_id_ = scan->scan_id;
    localization_->AddScan(*scan);
    PublishScan(*scan, now);
    latest_scan_time_ = scan->time;
  }
  if (std::optional<slam::SlamHealth> change = localization_->TakeStateChange()) {
    // Never a silent jump: the operator hears of every change, with its reason.
    const protocol::Severity severity =
        change->state == slam::LocalizationState::kOk         ? protocol::Severity::kInfo
        : change->state == slam::LocalizationState::kDegraded ? protocol::Severity::kWarning
                                                              : protocol::Severity::kError;
    std::string text = std::string("localization ") + slam::LocalizationStateName(change->state);
    if (!change->reason.empty()) text += ": " + change->reason;
    link_->SendEvent(severity, text, now);
  }
  for (size_t c = 0; c < twin_->config().ir_tracking.cameras.size(); ++c) {
    twin_->ir_tracking().TakeReports(static_cast<int>(c), &ir_buffer_);
    twin_->ir_tracking().TakeTruth(static_cast<int>(c), &ir_truth_buffer_);  // a full queue shifts
    ir_reports_ += ir_buffer_.size();
  }
}

void Agent::CompareWithTruth(Time now) {
  const slam::PoseEstimate& e = estimate_;
  if (estimate_log_ && now >= next_estimate_row_) {
    estimate_log_->Write(e, localization_->altitude().levels().size());
    next_estimate_row_ = now + estimate_log_period_;
  }
  if (!e.valid) return;
  const sim::BodyState& truth = twin_->truth();
  const double planar =
      (e.world_T_body.translation().head<2>() - truth.position_world.head<2>()).norm();
  const double yaw_deg = std::abs(std::remainder(e.yaw_rad - truth.yaw_rad, 2 * M_PI)) * 180 / M_PI;
  const double alt = std::abs(e.world_T_body.translation().z() - truth.position_world.z());
  LocalizationFigures& f = loc_figures_;
  ++f.samples;
  sum_planar2_ += planar * planar;
  sum_yaw2_ += yaw_deg * yaw_deg;
  sum_alt2_ += alt * alt;
  f.planar_max_m = std::max(f.planar_max_m, planar);
  f.yaw_max_deg = std::max(f.yaw_max_deg, yaw_deg);
  f.altitude_max_m = std::max(f.altitude_max_m, alt);
  if (e.health.state == slam::LocalizationState::kDegraded) ++f.ticks_degraded;
  if (e.health.state == slam::LocalizationState::kLost) ++f.ticks_lost;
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
  for (float r : scan.ranges_m)
    msg.ranges_mm.push_back(protocol::LaserScan::EncodeRange(r, scan.range_max_m));
  link_->Broadcast(msg, now);
}

void Agent::PublishTelemetry(Time now) {
  const control::VehicleState s = vehicle_state();
  protocol::Telemetry t;
  t.time_us = ToMicros(now);
  for (int i = 0; i < 3; ++i) {
    t.position_m[i] = static_cast<float>(s.position_m[i]);
    t.velocity_mps[i] = static_cast<float>(s.velocity_mps[i]);
  }
  t.attitude_rad[0] = static_cast<float>(s.roll_rad);
  t.attitude_rad[1] = static_cast<float>(s.pitch_rad);
  t.attitude_rad[2] = static_cast<float>(s.yaw_rad);
  t.altitude_m = static_cast<float>(s.position_m.z());
  t.mode = modes_->mode();
  t.battery_v = static_cast<float>(s.battery_v);
  t.battery_percent = static_cast<float>(s.battery_percent);
  t.last_command_time_us = ToMicros(modes_->last_command_time());
  t.failsafe = failsafe_->state();
  ++telemetry_messages_;
  link_->Broadcast(t, now);
  // The localization's health beside it, so that the operator sees a degraded estimate.
  const slam::PoseEstimate& e = estimate_;
  protocol::LocalizationStatus l;
  l.time_us = ToMicros(now);
  l.state = static_cast<protocol::LocalizationState>(e.health.state);
  l.effective_sample_size = static_cast<float>(e.health.effective_sample_size);
  l.association_rate = static_cast<float>(e.health.association_rate);
  l.scan_match_score = static_cast<float>(e.health.scan_match_score);
  l.position_sigma_m = static_cast<float>(
      std::sqrt(std::max(0.0, e.planar_covariance(0, 0) + e.planar_covariance(1, 1))));
  l.yaw_sigma_rad = static_cast<float>(std::sqrt(std::max(0.0, e.planar_covariance(2, 2))));
  l.altitude_sigma_m = static_cast<float>(std::sqrt(std::max(0.0, e.altitude_variance_m2)));
  l.landmarks =
      static_cast<uint16_t>(std::min<size_t>(0xFFFF, localization_->slam().walls().size()));
  l.levels =
      static_cast<uint16_t>(std::min<size_t>(0xFFFF, localization_->altitude().levels().size()));
  const slam::AltitudeEstimator& altitude = localization_->altitude();
  if (altitude.initialized()) {
    const Eigen::Vector2d xy = e.world_T_body.translation().head<2>();
    if (const slam::Level* g = altitude.LevelAround(slam::LevelKind::kGround, xy, altitude.z_m()))
      l.ground_level_m = static_cast<float>(g->elevation_m);
    if (const slam::Level* c = altitude.LevelAround(slam::LevelKind::kCeiling, xy, altitude.z_m()))
      l.ceiling_level_m = static_cast<float>(c->elevation_m);
  }
  l.reason = e.health.reason;
  link_->Broadcast(l, now);
}

void Agent::ForwardModeEvents(Time now) {
  for (const control::ModeEvent& e : modes_->TakeEvents())
    link_->SendEvent(e.severity, e.text, now);
}

std::string Agent::ExecuteCommand(const protocol::Command& command, Time now) {
  const std::string refusal = failsafe_->RefusalFor(command.type);
  if (!refusal.empty()) return refusal;
  return modes_->HandleCommand(command, vehicle_state(), now);
}

std::string Agent::SetParam(const std::string& name, double value) {
  const double previous = params_.Get(name);
  std::string problem = params_.Set(name, value);
  if (!problem.empty()) return problem;
  // Each value in its range may still make a set that does not hold together (a critical battery
  // above the low one): refused as a whole, the old value kept.
  problem = safety::ValidateFailsafeOptions(FailsafeOptionsFromParams());
  if (problem.empty()) problem = safety::ValidateCollisionOptions(CollisionOptionsFromParams());
  if (!problem.empty()) {
    params_.Set(name, previous);
    return name + " refused: " + problem;
  }
  modes_->SetOptions(ModeOptionsFromParams());
  failsafe_->SetOptions(FailsafeOptionsFromParams());
  if (name.rfind("collision.", 0) == 0 && name != "collision.mode") {
    // The guard keeps a const copy of its options: a new guard, fed from the next scan on.
    guard_ = std::make_unique<safety::CollisionGuard>(CollisionOptionsFromParams());
  }
  return "";
}

std::vector<protocol::ParamInfo> Agent::DescribeParams(const std::string& name) {
  return params_.Describe(name);
}

void Agent::OnControllerLost(Time now) {
  // The failsafe has held since the controller went silent (failsafe.link_hold_after_s); the
  // link's LOST comes later and changes nothing here.
  (void)now;
}

void Agent::OnControlTaken(Time now) { failsafe_->OnControlTaken(now); }

RunFigures Agent::figures() const {
  RunFigures f;
  f.localization = loc_figures_;
  LocalizationFigures& l = f.localization;
  if (l.samples > 0) {
    const double n = static_cast<double>(l.samples);
    l.planar_rms_m = std::sqrt(sum_planar2_ / n);
    l.yaw_rms_deg = std::sqrt(sum_yaw2_ / n);
    l.altitude_rms_m = std::sqrt(sum_alt2_ / n);
  }
  l.scans_used = localization_->scans_used();
  l.cloud_points = localization_->cloud_points();
  l.cloud_dropped = localization_->cloud_dropped();
  l.levels = localization_->altitude().levels().size();
  l.walls = localization_->slam().walls().size();
  l.map_layers = localization_->slam().layers();
  f.duration_s = ToSeconds(last_tick_);
  f.contacts = twin_->dynamics().contacts().size();
  f.collision_alarms = alarm_records_.size();
  f.velocity_limited_ticks = limited_ticks_;
  f.pitch_bias_estimate_rad = velocity_loop_->pitch_bias_estimate_rad();
  f.pitch_bias_truth_rad = twin_->flight_controller_sim().pitch_bias_rad();
  f.min_obstacle_distance_m = twin_->dynamics().min_clearance_m();
  f.path_length_m = twin_->dynamics().path_length_m();
  f.scans = scans_;
  f.imu_samples = imu_samples_;
  f.range_readings = range_readings_;
  f.ir_reports = ir_reports_;
  f.physics_steps = twin_->physics_steps();
  f.telemetry_messages = telemetry_messages_;
  return f;
}

}  // namespace kestrel::agent::app
