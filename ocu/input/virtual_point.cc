#include "ocu/input/virtual_point.h"

#include <algorithm>
#include <cmath>

namespace kestrel::ocu::input {
namespace {

double WrapAngle(double a) { return std::remainder(a, 2 * M_PI); }

}  // namespace

VirtualPoint::VirtualPoint(const VirtualPointOptions& options) : options_(options) {}

void VirtualPoint::Reset(const PointPose& vehicle) { point_ = vehicle; }

PointPose VirtualPoint::Move(const TeleopCommand& command, double dt_s, const PointPose& vehicle) {
  if (!point_ || command.hold) point_ = vehicle;
  PointPose& p = *point_;
  const double dt = std::clamp(std::isfinite(dt_s) ? dt_s : 0.0, 0.0, options_.step_max_s);
  const double c = std::cos(p.yaw_rad), s = std::sin(p.yaw_rad);
  p.x_m += (c * command.forward_mps - s * command.left_mps) * dt;
  p.y_m += (s * command.forward_mps + c * command.left_mps) * dt;
  p.z_m += command.up_mps * dt;
  p.yaw_rad = WrapAngle(p.yaw_rad + command.yaw_rate_radps * dt);

  // The leash: horizontally on a circle, vertically and in heading on an interval.
  const double dx = p.x_m - vehicle.x_m, dy = p.y_m - vehicle.y_m;
  const double lead = std::hypot(dx, dy);
  if (lead > options_.lead_max_m) {
    p.x_m = vehicle.x_m + dx * options_.lead_max_m / lead;
    p.y_m = vehicle.y_m + dy * options_.lead_max_m / lead;
  }
  p.z_m =
      std::clamp(p.z_m, vehicle.z_m - options_.lead_max_up_m, vehicle.z_m + options_.lead_max_up_m);
  const double yaw_lead = std::clamp(WrapAngle(p.yaw_rad - vehicle.yaw_rad),
                                     -options_.yaw_lead_max_rad, options_.yaw_lead_max_rad);
  p.yaw_rad = WrapAngle(vehicle.yaw_rad + yaw_lead);
  return p;
}

}  // namespace kestrel::ocu::input
