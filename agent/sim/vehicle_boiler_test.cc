// The vehicle in the reference world (resources/worlds/boiler.yaml): a takeoff from the platform,
// a hover and a landing without contact, and a fast hit on a tube wall that it does not pass.

#include <gtest/gtest.h>

#include <cmath>

#include "agent/control/velocity_loop.h"
#include "agent/sim/flight_controller_sim.h"
#include "agent/sim/vehicle_dynamics.h"
#include "agent/sim/world.h"
#include "shared/testing/test_files.h"

namespace kestrel::agent::sim {
namespace {

class VehicleInBoilerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string error =
        LoadWorld(kestrel::testing::SourcePath("resources/worlds/boiler.yaml"), &world_);
    ASSERT_TRUE(error.empty()) << error;
  }
  // The hull's corners and face centres, at their distance from the world's solids.
  double HullDistance(const BodyState& s) const {
    const Eigen::Matrix3d r = s.world_R_body.toRotationMatrix();
    double d = 1e9;
    for (int i = 0; i < 27; ++i) {
      const Eigen::Vector3d u((i % 3) - 1, ((i / 3) % 3) - 1, (i / 9) - 1);
      if (u.isZero()) continue;
      const Eigen::Vector3d p = s.position_world + r * (0.5 * u.cwiseProduct(options_.size_m));
      d = std::min(d, world_.Nearest(p, ToSeconds(s.time)).distance_m);
    }
    return d;
  }
  World world_;
  VehicleOptions options_;
};

TEST_F(VehicleInBoilerTest, TakesOffFromThePlatformHoversAndLandsWithoutContact) {
  VehicleDynamics dynamics(options_, &world_);
  dynamics.Reset(Time{}, world_.start.position_m, world_.start.yaw_rad);
  ASSERT_TRUE(dynamics.state().on_ground);
  const double platform_z = dynamics.state().position_world.z();
  FlightControllerSim fc(FlightControllerOptions{}, options_, 3);
  control::VelocityLoop controller{control::VelocityLoopOptions{}};
  bool airborne = false;
  for (int i = 0; i < 20000; ++i) {
    const double t = i * 0.001;
    const Eigen::Vector3d setpoint(0, 0, t < 3 ? 0.5 : t < 6 ? 0.0 : -0.4);
    if (i % 10 == 0) {
      const BodyState& s = dynamics.state();
      control::VehicleState state;
      state.velocity_mps = s.velocity_world;
      state.yaw_rad = s.yaw_rad;
      state.roll_rad = fc.Status().roll_rad;
      state.pitch_rad = fc.Status().pitch_rad;
      state.on_ground = fc.Status().on_ground;
      fc.Command(controller.Update({setpoint, 0}, state, fc.Status(), 0.01));
    }
    dynamics.SetRotorCommands(fc.Update(dynamics.state()));
    dynamics.Step();
    airborne |= dynamics.state().position_world.z() > platform_z + 1.0;
  }
  EXPECT_TRUE(airborne);
  EXPECT_TRUE(dynamics.state().on_ground);
  EXPECT_NEAR(dynamics.state().position_world.z(), platform_z, 0.01);
  EXPECT_TRUE(dynamics.contacts().empty());
  EXPECT_GT(dynamics.min_clearance_m(), 0.3);  // the banister, beside the platform
  EXPECT_LT(dynamics.min_clearance_m(), 3.0);
  EXPECT_LT(static_cast<double>(dynamics.proximity_queries()) / 20000, 20.0);
}

TEST_F(VehicleInBoilerTest, AFastHitOnATubeWallIsRecordedAndTheWallHolds) {
  VehicleDynamics dynamics(options_, &world_);
  dynamics.Reset(Time{}, Eigen::Vector3d(3.8, 2.0, 10.0), 0, Eigen::Vector3d(0, -5, 0));
  dynamics.SetRotorCommands({5.4, 5.4, 5.4, 5.4});
  double deepest = 1e9;
  for (int i = 0; i < 1500; ++i) {
    dynamics.Step();
    deepest = std::min(deepest, HullDistance(dynamics.state()));
  }
  ASSERT_EQ(dynamics.contacts().size(), 1u);
  EXPECT_GT(dynamics.contacts()[0].speed_mps, 4.0);
  EXPECT_FALSE(dynamics.contacts()[0].what.empty());
  EXPECT_GT(deepest, -0.012);
  EXPECT_GT(dynamics.state().position_world.y(), 0.28);
}

}  // namespace
}  // namespace kestrel::agent::sim
