#include "shared/geometry/camera_mount.h"

#include <gtest/gtest.h>

#include <cmath>

namespace kestrel::geometry {
namespace {

constexpr double kDeg = M_PI / 180;

Eigen::Isometry3d Body(const Eigen::Vector3d& p, double roll, double pitch, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  t.translation() = p;
  return t;
}

Eigen::Vector3d Forward(const Eigen::Isometry3d& world_T_camera) {
  return world_T_camera.linear().col(2);
}

TEST(CameraMountTest, LooksAlongTheHeadingFromTheMountPoint) {
  const CameraMount mount;
  const Eigen::Isometry3d c =
      CameraPoseInWorld(mount, Body(Eigen::Vector3d(1, 2, 3), 0, 0, M_PI / 2), 0);
  EXPECT_TRUE(Forward(c).isApprox(Eigen::Vector3d(0, 1, 0), 1e-12));
  EXPECT_TRUE(c.linear().col(0).isApprox(Eigen::Vector3d(1, 0, 0), 1e-12)) << "x: right";
  EXPECT_TRUE(c.linear().col(1).isApprox(Eigen::Vector3d(0, 0, -1), 1e-12)) << "y: down";
  EXPECT_TRUE(c.translation().isApprox(Eigen::Vector3d(1, 2.30, 2.97), 1e-12));
}

TEST(CameraMountTest, TiltsOnCommandAndStaysLevelWithinItsLimit) {
  const CameraMount mount;
  // Tilted 90° down, it looks straight down whatever the heading.
  EXPECT_TRUE(Forward(CameraPoseInWorld(mount, Body(Eigen::Vector3d::Zero(), 0, 0, 1.0), -M_PI / 2))
                  .isApprox(Eigen::Vector3d(0, 0, -1), 1e-12));
  // 10° of roll and pitch are cancelled; 40° of roll leave 10°.
  const Eigen::Isometry3d level =
      CameraPoseInWorld(mount, Body(Eigen::Vector3d::Zero(), 10 * kDeg, -10 * kDeg, 0), 0);
  EXPECT_TRUE(Forward(level).isApprox(Eigen::Vector3d(1, 0, 0), 1e-12));
  const Eigen::Isometry3d rolled =
      CameraPoseInWorld(mount, Body(Eigen::Vector3d::Zero(), 40 * kDeg, 0, 0), 0);
  // The camera's x axis (right) dips by the 10° the head could not cancel.
  EXPECT_NEAR(std::asin(-rolled.linear().col(0).z()), 10 * kDeg, 1e-9);
}

}  // namespace
}  // namespace kestrel::geometry
