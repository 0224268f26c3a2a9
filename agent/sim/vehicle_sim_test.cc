#include "agent/sim/vehicle_sim.h"

#include <gtest/gtest.h>


#include "agent/sim/shipped_room_for_tests.h"

namespace kestrel::agent::sim {
namespace {

// Runs the vehicle for seconds at 200 Hz with a constant setpoint.
void Fly(VehicleSim& v, Time* now, double seconds, const Eigen::Vector3d& velocity) {
  v.SetVelocitySetpoint(velocity, 0);
  for (int i = 0; i < static_cast<int>(seconds * 200); ++i) {
    *now += Seconds(0.005);
    v.Step(*now, 0.005);
  }
}

TEST(VehicleSimTest, FirstOrderResponseToAVelocitySetpoint) {
  const World w = LoadShippedRoom();
  VehicleSim v(VehicleSimOptions{}, &w);
  Time now{};
  Fly(v, &now, 0.3, {1, 0, 0});  // one time constant
  EXPECT_NEAR(v.State().velocity_mps.x(), 1 - std::exp(-1.0), 0.01);
  Fly(v, &now, 2.7, {1, 0, 0});
  EXPECT_NEAR(v.State().velocity_mps.x(), 1.0, 0.01);
  // Distance of a first-order system after 3 s: v * (t - tau * (1 - exp(-t / tau))).
  EXPECT_NEAR(v.State().position_m.x() - 2.0, 3.0 - 0.3 * (1 - std::exp(-10.0)), 0.01);
  EXPECT_TRUE(v.contacts().empty());
}

TEST(VehicleSimTest, NeverPassesThroughAWallAndRecordsTheContact) {
  const World w = LoadShippedRoom();
  VehicleSim v(VehicleSimOptions{}, &w);
  Time now{};
  Fly(v, &now, 6.0, {-2, 0, 0});  // into the x = 0 wall at 2 m/s
  EXPECT_GE(v.State().position_m.x(), 0.35 - 1e-6);
  EXPECT_NEAR(v.State().position_m.y(), 2.0, 1e-6);
  ASSERT_EQ(v.contacts().size(), 1u);  // one contact, not one per step
  EXPECT_EQ(v.contacts()[0].what, "wall");
  EXPECT_GT(v.contacts()[0].speed_mps, 1.5);
  EXPECT_NEAR(v.min_clearance_m(), 0.0, 1e-6);
}

TEST(VehicleSimTest, FloorAndCeilingBoundTheAltitude) {
  const World w = LoadShippedRoom();
  VehicleSim v(VehicleSimOptions{}, &w);
  Time now{};
  Fly(v, &now, 5.0, {0, 0, -1});
  EXPECT_DOUBLE_EQ(v.State().position_m.z(), 0.0);
  EXPECT_TRUE(v.State().on_ground);
  Fly(v, &now, 8.0, {0, 0, 1});
  EXPECT_LE(v.State().position_m.z(), 3.0);
}

}  // namespace
}  // namespace kestrel::agent::sim
