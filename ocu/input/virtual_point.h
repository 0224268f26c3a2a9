#pragma once
// The joystick's virtual-point steering (confined-space-lrf-inspection.md, "Teleoperation
// interface": the operator "can also move a virtual point which is then followed by the vehicle
// control system"): the sticks move a point in the world at the velocity they would command, in
// the point's own heading frame, and the vehicle flies to it under the agent's collision guard.
// The point is kept on a leash to the vehicle, so that letting go of the sticks stops the vehicle
// within a short distance and a blocked vehicle (the guard holding it off a wall) does not build
// up a far target it would fly to once free.

#include <optional>

#include "ocu/input/keyboard_teleop.h"

namespace kestrel::ocu::input {

// A position (world frame, m) and heading (counter-clockwise from world x, rad).
struct PointPose {
  double x_m = 0, y_m = 0, z_m = 0;
  double yaw_rad = 0;
};

struct VirtualPointOptions {
  double lead_max_m = 1.0;        // horizontal distance of the point from the vehicle, at most
  double lead_max_up_m = 0.5;     // vertical
  double yaw_lead_max_rad = 0.6;  // heading ahead of the vehicle's
  double step_max_s = 0.2;        // a longer gap between commands moves the point this long only
};

class VirtualPoint {
 public:
  explicit VirtualPoint(const VirtualPointOptions& options = VirtualPointOptions());

  // Places the point on the vehicle.
  void Reset(const PointPose& vehicle);
  // Whether Reset has placed it.
  bool placed() const { return point_.has_value(); }
  // The point, when placed.
  const std::optional<PointPose>& point() const { return point_; }

  // Moves the point by command's velocity (body frame of the point's heading: forward, left, up;
  // yaw rate) over dt_s, then back within the leash of vehicle; places it on the vehicle first
  // when not yet placed. A hold command puts the point back on the vehicle. Returns the point.
  PointPose Move(const TeleopCommand& command, double dt_s, const PointPose& vehicle);

 private:
  const VirtualPointOptions options_;
  std::optional<PointPose> point_;
};

}  // namespace kestrel::ocu::input
