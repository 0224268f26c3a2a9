#include "shared/geometry/camera_mount.h"

#include <algorithm>
#include <cmath>

namespace kestrel::geometry {

Eigen::Matrix3d HeadFromCamera() {
  Eigen::Matrix3d m;
  m.col(0) = Eigen::Vector3d(0, -1, 0);
  m.col(1) = Eigen::Vector3d(0, 0, -1);
  m.col(2) = Eigen::Vector3d(1, 0, 0);
  return m;
}

Eigen::Isometry3d CameraPoseInWorld(const CameraMount& mount, const Eigen::Isometry3d& world_T_body,
                                    double tilt_rad) {
  const Eigen::Matrix3d r = world_T_body.linear();
  // ZYX Euler angles of the body.
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double lim = mount.stabilization_limit_rad;
  const double residual_roll = roll - std::clamp(roll, -lim, lim);
  const double residual_pitch = pitch - std::clamp(pitch, -lim, lim);
  const Eigen::Matrix3d world_R_head =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(residual_pitch, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(residual_roll, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(-tilt_rad, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
  world_T_camera.linear() = world_R_head * HeadFromCamera();
  world_T_camera.translation() = world_T_body.translation() + r * mount.offset_body_m;
  return world_T_camera;
}

}  // namespace kestrel::geometry
