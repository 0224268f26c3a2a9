#include "agent/control/mode_manager.h"

#include <algorithm>
#include <cmath>

namespace kestrel::agent::control {
namespace {
using protocol::CommandType;
using protocol::FlightMode;
constexpr double kAltitudeReachedM = 0.05;
constexpr double kLandingSpeedFraction = 0.6;
constexpr double kFaceTravelBeyondM = 0.5;  // returning: turn to face the way only on longer legs
constexpr double kCentredStickMps = 1e-3;   // a vertical velocity under this holds the altitude
constexpr double kGoToLevelBandM =
    0.2;  // a go-to this much higher climbs first, lower descends last

double WrapAngle(double a) { return std::remainder(a, 2 * M_PI); }

bool UsesPosition(FlightMode m) {
  return m == FlightMode::kHold || m == FlightMode::kGoTo || m == FlightMode::kVirtualPoint ||
         m == FlightMode::kReturning;
}
}  // namespace

ModeManager::ModeManager(const ModeOptions& options, const control::VehicleState& initial)
    : options_(options),
      mode_(initial.on_ground ? FlightMode::kLanded : FlightMode::kHold),
      target_m_(initial.position_m),
      target_yaw_rad_(initial.yaw_rad),
      path_(options.path) {
  if (!initial.on_ground) path_.Start(initial.position_m);  // started in the air: home is here
}

void ModeManager::EnterHold(const control::VehicleState& state) {
  mode_ = FlightMode::kHold;
  target_m_ = state.position_m;
  target_yaw_rad_ = state.yaw_rad;
  hold_velocity_only_ = !state.position_valid;
}

void ModeManager::Hold(const control::VehicleState& state, const std::string& reason) {
  if (mode_ == FlightMode::kLanded) return;
  const bool was_holding = mode_ == FlightMode::kHold;
  EnterHold(state);
  if (!was_holding)
    events_.push_back({protocol::Severity::kWarning, "holding position: " + reason});
}

void ModeManager::Land(const control::VehicleState& state, const std::string& reason) {
  if (mode_ == FlightMode::kLanded || mode_ == FlightMode::kLanding) return;
  mode_ = FlightMode::kLanding;
  target_m_ = state.position_m;
  events_.push_back({protocol::Severity::kWarning, "landing: " + reason});
}

std::string ModeManager::ReturnHome(const control::VehicleState& state, const std::string& reason) {
  if (mode_ == FlightMode::kReturning) return "";
  const std::string refusal = StartReturn(state);
  if (refusal.empty()) {
    events_.push_back({protocol::Severity::kWarning, "returning to the takeoff point: " + reason});
  }
  return refusal;
}

std::string ModeManager::StartReturn(const control::VehicleState& state) {
  if (mode_ == FlightMode::kLanded) return "landed: nothing to return";
  if (!state.position_valid) return "return refused: localization lost";
  if (path_.empty()) return "return refused: no flown path (never took off)";
  return_route_ = path_.crumbs();  // flown back from the last
  mode_ = FlightMode::kReturning;
  target_yaw_rad_ = state.yaw_rad;
  return "";
}

std::optional<Eigen::Vector3d> ModeManager::home() const {
  if (path_.empty()) return std::nullopt;
  return path_.crumbs().front();
}

Eigen::Vector3d ModeManager::ClampVelocity(const Eigen::Vector3d& v) const {
  Eigen::Vector3d out = v;
  const double horizontal = out.head<2>().norm();
  if (horizontal > options_.max_speed_mps) out.head<2>() *= options_.max_speed_mps / horizontal;
  out.z() = std::clamp(out.z(), -options_.max_climb_mps, options_.max_climb_mps);
  return out;
}

std::string ModeManager::CheckTarget(const protocol::Command& c,
                                     const control::VehicleState& state) const {
  const char* what = protocol::ToString(c.type);
  for (float p : c.position_m) {
    if (!std::isfinite(p)) return std::string(what) + " refused: position must be finite";
  }
  if (!std::isfinite(c.yaw_rad)) return std::string(what) + " refused: heading must be finite";
  if (mode_ == FlightMode::kLanded) return std::string(what) + " refused: landed, take off first";
  if (mode_ == FlightMode::kTakingOff || mode_ == FlightMode::kLanding) {
    return std::string(what) + " refused: busy " + protocol::ToString(mode_) + ", hold first";
  }
  if (!state.position_valid) return std::string(what) + " refused: localization lost";
  const Eigen::Vector3d target(c.position_m[0], c.position_m[1], c.position_m[2]);
  const double distance = (target - state.position_m).norm();
  if (distance > options_.max_target_distance_m) {
    return std::string(what) + " refused: target " + std::to_string(distance).substr(0, 5) +
           " m away (at most " + std::to_string(options_.max_target_distance_m).substr(0, 5) +
           " m)";
  }
  return "";
}

std::string ModeManager::HandleCommand(const protocol::Command& c,
                                       const control::VehicleState& state, Time now) {
  switch (c.type) {
    case CommandType::kVelocity: {
      for (float v : c.velocity_mps) {
        if (!std::isfinite(v)) return "velocity must be finite";
      }
      if (!std::isfinite(c.yaw_rate_radps)) return "yaw rate must be finite";
      if (mode_ == FlightMode::kLanded) return "landed: take off first";
      if (mode_ == FlightMode::kTakingOff || mode_ == FlightMode::kLanding) {
        return std::string("busy ") + protocol::ToString(mode_) + ": hold first";
      }
      commanded_velocity_body_ = {c.velocity_mps[0], c.velocity_mps[1], c.velocity_mps[2]};
      if (std::abs(c.velocity_mps[2]) > kCentredStickMps) {
        velocity_hold_altitude_m_.reset();
      } else if (mode_ != FlightMode::kVelocity || !velocity_hold_altitude_m_) {
        velocity_hold_altitude_m_ = state.position_m.z();
      }
      commanded_yaw_rate_ = std::clamp<double>(c.yaw_rate_radps, -options_.max_yaw_rate_radps,
                                               options_.max_yaw_rate_radps);
      velocity_time_ = now;
      mode_ = FlightMode::kVelocity;
      break;
    }
    case CommandType::kHold:
      if (mode_ == FlightMode::kLanded) return "landed: nothing to hold";
      EnterHold(state);
      break;
    case CommandType::kTakeoff:
      if (mode_ != FlightMode::kLanded) return "already flying";
      mode_ = FlightMode::kTakingOff;
      target_m_ = state.position_m;
      target_yaw_rad_ = state.yaw_rad;
      // Above where it stands: a platform on scaffolding is the ground here.
      target_m_.z() = state.position_m.z() + options_.takeoff_altitude_m;
      break;
    case CommandType::kLand:
      if (mode_ == FlightMode::kLanded) return "already landed";
      mode_ = FlightMode::kLanding;
      target_m_ = state.position_m;
      break;
    case CommandType::kGoTo:
    case CommandType::kVirtualPoint: {
      const std::string refusal = CheckTarget(c, state);
      if (!refusal.empty()) return refusal;
      target_m_ = {c.position_m[0], c.position_m[1], c.position_m[2]};
      target_yaw_rad_ = WrapAngle(c.yaw_rad);
      goto_start_m_ = state.position_m;
      goto_climbed_ = false;
      mode_ = c.type == CommandType::kGoTo ? FlightMode::kGoTo : FlightMode::kVirtualPoint;
      break;
    }
    case CommandType::kReturnHome: {
      const std::string refusal = StartReturn(state);
      if (!refusal.empty()) return refusal;
      break;
    }
    case CommandType::kSetMode:
      if (c.mode == FlightMode::kHold) {
        if (mode_ == FlightMode::kLanded) return "landed: nothing to hold";
        EnterHold(state);
      } else if (c.mode == FlightMode::kLanding) {
        protocol::Command land = c;
        land.type = CommandType::kLand;
        return HandleCommand(land, state, now);
      } else if (c.mode == FlightMode::kReturning) {
        protocol::Command ret = c;
        ret.type = CommandType::kReturnHome;
        return HandleCommand(ret, state, now);
      } else {
        return std::string("mode '") + protocol::ToString(c.mode) +
               "' cannot be set directly (velocity, go-to, virtual point and takeoff have their "
               "own commands)";
      }
      break;
    case CommandType::kTakeControl:
    case CommandType::kReleaseControl:
      return "lease commands are handled by the link";
  }
  last_command_time_ = now;
  return "";
}

Setpoint ModeManager::PositionSetpoint(const Eigen::Vector3d& p, double yaw) const {
  Setpoint sp;
  sp.kind = Setpoint::Kind::kPosition;
  sp.position_m = p;
  sp.yaw_rad = yaw;
  sp.max_speed_mps = options_.max_speed_mps;
  sp.max_climb_mps = options_.max_climb_mps;
  return sp;
}

Setpoint ModeManager::ReturnSetpoint(const control::VehicleState& state) {
  // Crumbs reached are dropped; the last one is home, where the landing starts.
  while (return_route_.size() > 1 &&
         (return_route_.back() - state.position_m).norm() < options_.return_crumb_reached_m) {
    return_route_.pop_back();
  }
  const Eigen::Vector3d& next = return_route_.back();
  if (return_route_.size() == 1 &&
      (next - state.position_m).norm() < options_.return_crumb_reached_m) {
    mode_ = FlightMode::kLanding;
    target_m_ = next;
    events_.push_back({protocol::Severity::kInfo, "back over the takeoff point: landing"});
    return Update(state, state.time);
  }
  const Eigen::Vector2d leg = next.head<2>() - state.position_m.head<2>();
  // Face the way back: the laser is blind behind.
  if (leg.norm() > kFaceTravelBeyondM) target_yaw_rad_ = std::atan2(leg.y(), leg.x());
  Setpoint sp = PositionSetpoint(next, target_yaw_rad_);
  sp.max_speed_mps = std::min(options_.max_speed_mps, options_.return_speed_mps);
  return sp;
}

Setpoint ModeManager::Update(const control::VehicleState& state, Time now) {
  if (UsesPosition(mode_) && !state.position_valid && !hold_velocity_only_) {
    const bool was = mode_ == FlightMode::kHold;
    EnterHold(state);
    events_.push_back(
        {protocol::Severity::kError, std::string(was ? "" : "left the mode: ") +
                                         "no position: holding on the velocity estimate"});
  } else if (mode_ == FlightMode::kHold && hold_velocity_only_ && state.position_valid) {
    EnterHold(state);
    events_.push_back({protocol::Severity::kInfo, "position valid again: holding position"});
  }
  if (state.position_valid && !state.on_ground && mode_ != FlightMode::kTakingOff &&
      mode_ != FlightMode::kLanded && mode_ != FlightMode::kReturning) {
    path_.Add(state.position_m);
  }

  Setpoint sp;
  switch (mode_) {
    case FlightMode::kLanded:
      break;
    case FlightMode::kVelocity: {
      if (ToSeconds(now - velocity_time_) > options_.deadman_s) {
        EnterHold(state);
        events_.push_back(
            {protocol::Severity::kWarning, "velocity command expired (no fresh command for " +
                                               std::to_string(options_.deadman_s).substr(0, 4) +
                                               " s): holding position"});
        return Update(state, now);
      }
      const double c = std::cos(state.yaw_rad), s = std::sin(state.yaw_rad);
      const Eigen::Vector3d& b = commanded_velocity_body_;
      sp.kind = Setpoint::Kind::kVelocity;
      sp.velocity_mps_world = ClampVelocity({c * b.x() - s * b.y(), s * b.x() + c * b.y(), b.z()});
      sp.yaw_rate_radps = commanded_yaw_rate_;
      sp.max_speed_mps = options_.max_speed_mps;
      sp.max_climb_mps = options_.max_climb_mps;
      if (state.position_valid && velocity_hold_altitude_m_) {
        sp.hold_altitude_m = *velocity_hold_altitude_m_;
      }
      break;
    }
    case FlightMode::kHold:
      if (hold_velocity_only_) {
        sp.kind = Setpoint::Kind::kVelocity;  // zero velocity, whatever the position says
        sp.max_speed_mps = options_.max_speed_mps;
        sp.max_climb_mps = options_.max_climb_mps;
      } else {
        sp = PositionSetpoint(target_m_, target_yaw_rad_);
      }
      break;
    case FlightMode::kGoTo: {
      // Climb before moving off, descend only once over the target: what hangs below the laser's
      // plane (a banister's rail) is out of its sight, and the flown column is known free.
      Eigen::Vector3d p = target_m_;
      const double rise = target_m_.z() - state.position_m.z();
      const double away = (target_m_.head<2>() - state.position_m.head<2>()).norm();
      if (rise > kGoToLevelBandM && !goto_climbed_) {
        p.head<2>() = goto_start_m_.head<2>();
      } else if (rise < -kGoToLevelBandM && away > kGoToLevelBandM) {
        p.z() = goto_start_m_.z();
      }
      if (rise <= kGoToLevelBandM) goto_climbed_ = true;
      sp = PositionSetpoint(p, target_yaw_rad_);
      const bool there =
          (target_m_ - state.position_m).norm() < options_.goto_tolerance_m &&
          std::abs(WrapAngle(target_yaw_rad_ - state.yaw_rad)) < options_.goto_yaw_tolerance_rad;
      if (there) {
        mode_ = FlightMode::kHold;  // at the target itself, not where the tolerance let it stop
        hold_velocity_only_ = false;
        events_.push_back({protocol::Severity::kInfo, "go-to reached: holding"});
      }
      break;
    }
    case FlightMode::kVirtualPoint:
      sp = PositionSetpoint(target_m_, target_yaw_rad_);
      break;
    case FlightMode::kReturning:
      sp = ReturnSetpoint(state);
      break;
    case FlightMode::kTakingOff:
      sp = PositionSetpoint(target_m_, target_yaw_rad_);
      sp.climb_mps = options_.max_climb_mps;
      sp.floor_allowed = true;
      if (state.position_m.z() >= target_m_.z() - kAltitudeReachedM) {
        mode_ = FlightMode::kHold;
        hold_velocity_only_ = !state.position_valid;
        path_.Start(target_m_);
        events_.push_back({protocol::Severity::kInfo, "takeoff complete: holding"});
      }
      break;
    case FlightMode::kLanding:
      sp = PositionSetpoint({target_m_.x(), target_m_.y(), state.position_m.z()}, state.yaw_rad);
      sp.climb_mps = -options_.max_climb_mps * kLandingSpeedFraction;
      sp.floor_allowed = true;
      if (state.on_ground) {
        mode_ = FlightMode::kLanded;
        sp = Setpoint{};
        events_.push_back({protocol::Severity::kInfo, "landed"});
      }
      break;
  }
  if (sp.kind == Setpoint::Kind::kPosition && !state.position_valid) {
    // Takeoff and landing without a position: straight up or down, no horizontal pull.
    sp.kind = Setpoint::Kind::kVelocity;
    sp.velocity_mps_world = {0, 0, std::isnan(sp.climb_mps) ? 0.0 : sp.climb_mps};
  }
  return sp;
}

std::vector<ModeEvent> ModeManager::TakeEvents() {
  std::vector<ModeEvent> out;
  out.swap(events_);
  return out;
}

}  // namespace kestrel::agent::control
