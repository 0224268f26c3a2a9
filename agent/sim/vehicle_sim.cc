#include "agent/sim/vehicle_sim.h"

#include <algorithm>
#include <cmath>

namespace kestrel::agent::sim {
namespace {
constexpr double kFullBatteryV = 16.8;
constexpr double kEmptyBatteryV = 14.0;
constexpr double kCeilingMarginM = 0.1;
}  // namespace

VehicleSim::VehicleSim(const VehicleSimOptions& options, const World* world)
    : options_(options), world_(world) {
  state_.position_m = world->start_position_m;
  state_.yaw_rad = world->start_yaw_rad;
  state_.on_ground = world->start_position_m.z() <= 0;
  state_.battery_percent = 100;
  state_.battery_v = kFullBatteryV;
  min_clearance_m_ = world->Clearance(state_.position_m.head<2>()) - options_.radius_m;
}

void VehicleSim::SetVelocitySetpoint(const Eigen::Vector3d& velocity_mps_world, double yaw_rate_radps) {
  setpoint_mps_ = velocity_mps_world;
  yaw_rate_setpoint_ = yaw_rate_radps;
}

void VehicleSim::Step(Time now, double dt_s) {
  const double a = 1.0 - std::exp(-dt_s / options_.velocity_time_constant_s);
  state_.velocity_mps += a * (setpoint_mps_ - state_.velocity_mps);
  state_.yaw_rate_radps += a * (yaw_rate_setpoint_ - state_.yaw_rate_radps);
  const Eigen::Vector3d before = state_.position_m;
  state_.position_m += state_.velocity_mps * dt_s;
  state_.yaw_rad = geometry::NormalizeAngle(state_.yaw_rad + state_.yaw_rate_radps * dt_s);

  // Floor and ceiling.
  if (state_.position_m.z() <= 0) {
    state_.position_m.z() = 0;
    state_.velocity_mps.z() = std::max(0.0, state_.velocity_mps.z());
  }
  const double ceiling = world_->room_height_m - kCeilingMarginM;
  if (state_.position_m.z() > ceiling) {
    state_.position_m.z() = ceiling;
    state_.velocity_mps.z() = std::min(0.0, state_.velocity_mps.z());
  }
  state_.on_ground = state_.position_m.z() <= 1e-3;

  // Walls: the hull may touch a face but never pass it. Push back along the face normal.
  std::string what;
  Eigen::Vector2d p = state_.position_m.head<2>();
  double clearance = world_->Clearance(p, &what) - options_.radius_m;
  bool touching = false;
  for (int iteration = 0; iteration < 4 && clearance < 0; ++iteration) {
    touching = true;
    // Numerical gradient of the clearance: the direction away from the nearest face.
    const double h = 1e-4;
    const Eigen::Vector2d grad((world_->Clearance(p + Eigen::Vector2d(h, 0)) - world_->Clearance(p - Eigen::Vector2d(h, 0))) / (2 * h),
                               (world_->Clearance(p + Eigen::Vector2d(0, h)) - world_->Clearance(p - Eigen::Vector2d(0, h))) / (2 * h));
    const Eigen::Vector2d n = grad.norm() > 1e-9 ? grad.normalized() : Eigen::Vector2d(1, 0);
    const double into = -state_.velocity_mps.head<2>().dot(n);
    if (!in_contact_ && iteration == 0) {
      contacts_.push_back(Contact{now, state_.position_m, std::max(0.0, into), what});
    }
    if (into > 0) state_.velocity_mps.head<2>() += into * n;
    p += (-clearance + 1e-6) * n;
    clearance = world_->Clearance(p, &what) - options_.radius_m;
  }
  state_.position_m.head<2>() = p;
  in_contact_ = touching || clearance <= 1e-5;
  min_clearance_m_ = std::min(min_clearance_m_, std::max(0.0, clearance));

  distance_flown_m_ += (state_.position_m - before).norm();
  if (!state_.on_ground) flight_time_s_ += dt_s;
  state_.battery_percent = std::max(0.0, 100.0 * (1.0 - flight_time_s_ / options_.battery_endurance_s));
  state_.battery_v = kEmptyBatteryV + (kFullBatteryV - kEmptyBatteryV) * state_.battery_percent / 100.0;
  state_.time = now;
}

}  // namespace kestrel::agent::sim
