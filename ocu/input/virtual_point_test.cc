#include "ocu/input/virtual_point.h"

#include <gtest/gtest.h>

#include <cmath>

namespace kestrel::ocu::input {
namespace {

TeleopCommand Velocity(double forward, double left, double up, double yaw_rate) {
  TeleopCommand c;
  c.forward_mps = forward;
  c.left_mps = left;
  c.up_mps = up;
  c.yaw_rate_radps = yaw_rate;
  return c;
}

// Facing world +y, the stick's forward moves the point along +y and its left along -x.
TEST(VirtualPointTest, MovesInThePointsHeadingFrame) {
  VirtualPoint point;
  const PointPose vehicle{2, 3, 1.5, M_PI / 2};
  point.Reset(vehicle);
  PointPose p = point.Move(Velocity(0.5, 0, 0, 0), 0.4, vehicle);
  EXPECT_NEAR(p.x_m, 2, 1e-9);
  EXPECT_NEAR(p.y_m, 3.1, 1e-9);  // the step is clamped to 0.2 s
  p = point.Move(Velocity(0, 0.5, 0.25, 0), 0.1, vehicle);
  EXPECT_NEAR(p.x_m, 1.95, 1e-9);
  EXPECT_NEAR(p.y_m, 3.1, 1e-9);
  EXPECT_NEAR(p.z_m, 1.525, 1e-9);
  p = point.Move(Velocity(0, 0, 0, 0.5), 0.1, vehicle);
  EXPECT_NEAR(p.yaw_rad, M_PI / 2 + 0.05, 1e-9);
}

// Held against the stick while the vehicle stands still (the guard keeps it off a wall), the
// point stops 1 m ahead, 0.5 m above and 0.6 rad round; the vehicle moving drags it along.
TEST(VirtualPointTest, StaysOnTheLeash) {
  VirtualPoint point;
  PointPose vehicle{0, 0, 1, 0};
  PointPose p{};
  for (int i = 0; i < 100; ++i) p = point.Move(Velocity(0.5, 0, 0.3, 0.5), 0.05, vehicle);
  EXPECT_NEAR(std::hypot(p.x_m, p.y_m), 1.0, 1e-9);
  EXPECT_NEAR(p.z_m, 1.5, 1e-9);
  EXPECT_NEAR(p.yaw_rad, 0.6, 1e-9);
  vehicle = {3, 0, 1, 0};  // it flew past the point
  p = point.Move(Velocity(0, 0, 0, 0), 0.05, vehicle);
  EXPECT_LE(std::hypot(p.x_m - 3, p.y_m), 1.0 + 1e-9);
}

// A hold, or a first move without Reset, puts the point on the vehicle; a bad dt moves nothing.
TEST(VirtualPointTest, HoldAndBadInputPutThePointOnTheVehicle) {
  VirtualPoint point;
  EXPECT_FALSE(point.placed());
  const PointPose vehicle{1, 1, 1, 0.3};
  PointPose p = point.Move(Velocity(0.5, 0, 0, 0), NAN, vehicle);
  EXPECT_TRUE(point.placed());
  EXPECT_DOUBLE_EQ(p.x_m, 1);
  point.Move(Velocity(0.5, 0, 0, 0), 0.1, vehicle);
  TeleopCommand hold;
  hold.hold = true;
  p = point.Move(hold, 0.1, vehicle);
  EXPECT_DOUBLE_EQ(p.x_m, 1);
  EXPECT_DOUBLE_EQ(p.y_m, 1);
  EXPECT_DOUBLE_EQ(p.yaw_rad, 0.3);
}

}  // namespace
}  // namespace kestrel::ocu::input
