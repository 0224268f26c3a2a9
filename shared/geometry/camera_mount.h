#pragma once
// Where the inspection camera looks from: the pan-tilt head at the front of the vehicle keeps the
// camera level (it cancels the body's roll and pitch up to a limit), turns with the body's yaw and
// tilts on command. The twin renders from this pose and the agent projects its map with it, so
// both use this one definition.

#include <Eigen/Geometry>

namespace kestrel::geometry {

struct CameraMount {
  // Where the head sits on the body (body frame: x forward, y left, z up).
  Eigen::Vector3d offset_body_m = Eigen::Vector3d(0.30, 0.0, -0.03);
  // Roll and pitch the head cancels; beyond, the camera follows the body by the excess.
  double stabilization_limit_rad = 0.5235987755982988;  // 30°
};

// The camera frame (x right, y down, z forward) in the head frame (x forward, y left, z up).
Eigen::Matrix3d HeadFromCamera();

// Returns world_T_camera for the body pose and the head's tilt (elevation: positive looks up).
Eigen::Isometry3d CameraPoseInWorld(const CameraMount& mount, const Eigen::Isometry3d& world_T_body,
                                    double tilt_rad);

}  // namespace kestrel::geometry
