// The agent's glue to the collision guard and the failsafes: their options from the parameters,
// the failsafes' actions through the flight modes, the alarms and the guard's status to the OCUs.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "agent/app/agent.h"

namespace kestrel::agent::app {

safety::CollisionOptions Agent::CollisionOptionsFromParams() const {
  safety::CollisionOptions c;
  c.sectors = params_.GetInt("collision.sectors");
  c.ttc_max_s = params_.Get("collision.ttc_max_s");
  c.thrust_od_mps = params_.Get("collision.thrust_od_mps");
  c.d_min_m = params_.Get("collision.d_min_m");
  c.warning_clearance_m = 2 * c.d_min_m;
  c.warning_ttc_s = c.ttc_max_s / 2;
  c.danger_ttc_s = std::min(c.danger_ttc_s, c.warning_ttc_s);
  c.braking_decel_mps2 = params_.Get("collision.braking_decel_mps2");
  c.hull_half_size_m += Eigen::Vector3d::Constant(params_.Get("collision.hull_margin_m"));
  c.response_time_s = params_.Get("collision.response_time_s");
  c.blind_max_speed_mps = params_.Get("collision.blind_max_speed_mps");
  c.obstacle_headway_s = params_.Get("collision.obstacle_headway_s");
  return c;
}

safety::FailsafeOptions Agent::FailsafeOptionsFromParams() const {
  safety::FailsafeOptions f;
  f.link_hold_after_s = params_.Get("failsafe.link_hold_after_s");
  f.link_action_after_s = params_.Get("failsafe.link_action_after_s");
  f.link_lost_return = params_.GetInt("failsafe.link_lost_return") == 1;
  f.battery_low_percent = params_.Get("failsafe.battery_low_percent");
  f.battery_critical_percent = params_.Get("failsafe.battery_critical_percent");
  f.battery_critical_return = params_.GetInt("failsafe.battery_critical_return") == 1;
  f.localization_lost_after_s = params_.Get("failsafe.localization_lost_after_s");
  return f;
}

Eigen::Vector2d Agent::HeadingFrame(const Eigen::Vector3d& v_world, double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  return {c * v_world.x() + s * v_world.y(), -s * v_world.x() + c * v_world.y()};
}

Eigen::Vector2d Agent::OwnVelocityBody(const control::VehicleState& state) const {
  // The estimate's while the localization holds, else what the vehicle was told to fly.
  return HeadingFrame(state.position_valid ? state.velocity_mps : last_velocity_command_,
                      state.yaw_rad);
}

void Agent::RunFailsafes(const control::VehicleState& state, Time now) {
  safety::FailsafeInputs in;
  in.now = now;
  in.airborne = modes_->mode() != protocol::FlightMode::kLanded;
  in.controller_present = link_->controller().has_value();
  in.controller_silent_s = link_->controller_silent_s(now);
  in.battery_percent = state.battery_percent;
  in.localization_lost =
      estimate_.valid && estimate_.health.state == slam::LocalizationState::kLost;
  in.scan_hold_required = guard_->HoldRequired(now);
  const safety::FailsafeAction action = failsafe_->Update(in);
  const std::string why = protocol::ToString(failsafe_->state());
  switch (action) {
    case safety::FailsafeAction::kNone:
      break;
    case safety::FailsafeAction::kHold:
      modes_->Hold(state, why);
      break;
    case safety::FailsafeAction::kLand:
      modes_->Land(state, why);
      break;
    case safety::FailsafeAction::kReturn: {
      const std::string refusal = modes_->ReturnHome(state, why);
      if (!refusal.empty()) {
        failsafe_->ReturnRefused(refusal, now);
        modes_->Land(state, refusal);
      }
      break;
    }
  }
  for (const safety::FailsafeEvent& e : failsafe_->TakeEvents())
    link_->SendEvent(e.severity, e.text, now);
}

void Agent::PublishCollision(Time now, bool alarm_rose) {
  // At once when an alarm rose (the operator hears of it with the scan that raised it), else at
  // the telemetry rate.
  if (!alarm_rose && now < next_telemetry_) return;
  link_->Broadcast(CollisionStatusMessage(), now);
}

protocol::CollisionStatus Agent::CollisionStatusMessage() const {
  protocol::CollisionStatus m;
  m.time_us = ToMicros(last_tick_);
  m.scan_id = last_scan_id_;
  m.avoid = params_.GetInt("collision.mode") == 1 ? 1 : 0;
  m.limiting = last_limit_.limited ? 1 : 0;
  m.level = guard_->MaxLevel();
  const Eigen::Vector2d push = guard_->RepulsionBody();
  m.repulsion_mps[0] = static_cast<float>(push.x());
  m.repulsion_mps[1] = static_cast<float>(push.y());
  const double width = guard_->options().span_deg * M_PI / 180 / guard_->options().sectors;
  auto add = [&m](protocol::GuardKind kind, const safety::SectorState& g, double w) {
    protocol::GuardState s;
    s.kind = kind;
    s.center_rad = static_cast<float>(g.direction_rad);
    s.width_rad = static_cast<float>(w);
    s.clearance_m = std::isfinite(g.clearance_m) ? static_cast<float>(g.clearance_m) : -1.0f;
    s.closing_speed_mps = static_cast<float>(-g.v_rho_mps);
    s.ttc_s = std::isfinite(g.ttc_s) ? static_cast<float>(g.ttc_s) : -1.0f;
    s.level = g.level;
    s.stale = g.stale ? 1 : 0;
    m.guards.push_back(s);
  };
  for (const safety::SectorState& g : guard_->sectors())
    add(protocol::GuardKind::kLaserSector, g, width);
  add(protocol::GuardKind::kUp, guard_->up(), 0);
  add(protocol::GuardKind::kDown, guard_->down(), 0);
  return m;
}

void Agent::ReportGuardInput(const std::string& problem, Time now) {
  // A bad or empty scan is the operator's business (it blinds the guard), but once per kind of
  // problem, not 40 times a second.
  if (problem == last_guard_error_) return;
  last_guard_error_ = problem;
  if (!problem.empty())
    link_->SendEvent(protocol::Severity::kWarning, "collision guard: " + problem, now);
}

bool Agent::ForwardCollisionAlarms(Time now) {
  bool alarm_rose = false;
  const protocol::FlightMode mode = modes_->mode();
  const bool near_ground_by_choice = mode == protocol::FlightMode::kLanded ||
                                     mode == protocol::FlightMode::kTakingOff ||
                                     mode == protocol::FlightMode::kLanding;
  for (const safety::LevelChange& change : guard_->TakeLevelChanges()) {
    // The floor is no danger on the way down or up, nor anything while the motors are off.
    if (mode == protocol::FlightMode::kLanded) continue;
    if (change.guard == safety::kDownGuard && near_ground_by_choice) continue;
    alarm_rose = true;
    const auto level = change.level;
    alarm_records_.push_back({now, change.guard, level});
    if (level < protocol::AlarmLevel::kWarning) continue;
    // Warnings and dangers also go to the event log, at most once a second per guard.
    const size_t slot = static_cast<size_t>(
        change.guard < 0 ? guard_->sectors().size() - 1 - change.guard : change.guard);
    if (last_alarm_event_.size() <= slot) last_alarm_event_.resize(slot + 1, Time{-1'000'000'000});
    if (now - last_alarm_event_[slot] < Seconds(1.0)) continue;
    last_alarm_event_[slot] = now;
    const safety::SectorState& g = change.guard == safety::kUpGuard ? guard_->up()
                                   : change.guard == safety::kDownGuard
                                       ? guard_->down()
                                       : guard_->sectors()[change.guard];
    char text[160];
    const std::string where =
        change.guard == safety::kUpGuard ? "above"
        : change.guard == safety::kDownGuard
            ? "below"
            : "sector " + std::to_string(change.guard + 1) + " (" +
                  std::to_string(static_cast<int>(std::lround(g.direction_rad * 180 / M_PI))) +
                  "°)";
    std::snprintf(text, sizeof text, "collision %s %s: %.2f m, time to collision %s",
                  protocol::ToString(level), where.c_str(), g.clearance_m,
                  std::isfinite(g.ttc_s) ? (std::to_string(g.ttc_s).substr(0, 4) + " s").c_str()
                                         : "none (not closing)");
    link_->SendEvent(level == protocol::AlarmLevel::kDanger ? protocol::Severity::kCritical
                                                            : protocol::Severity::kWarning,
                     text, now);
  }
  return alarm_rose;
}

}  // namespace kestrel::agent::app
