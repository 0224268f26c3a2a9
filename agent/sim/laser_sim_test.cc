#include "agent/sim/laser_sim.h"

#include <gtest/gtest.h>

#include <cmath>

#include "agent/sim/shipped_room_for_tests.h"

namespace kestrel::agent::sim {
namespace {

TEST(LaserSimTest, GeometryOfAScanMatchesTheRoom) {
  const World w = LoadShippedRoom();
  LaserSimOptions o;
  o.noise_stddev_m = 0;
  LaserSim laser(o, &w, 1);
  laser.Sample(Seconds(1), {2, 2}, 0);
  const auto scan = laser.TakeScan();
  ASSERT_TRUE(scan);
  EXPECT_FALSE(laser.TakeScan());  // taken once
  ASSERT_EQ(scan->ranges_m.size(), 1081u);
  EXPECT_NEAR(scan->angle_min_rad, -3 * M_PI / 4, 1e-6);
  EXPECT_NEAR(scan->angle_increment_rad, 0.25 * M_PI / 180, 1e-7);
  EXPECT_NEAR(scan->ranges_m[540], 8.0, 1e-4);   // straight ahead: x = 10 wall
  EXPECT_NEAR(scan->ranges_m[900], 6.0, 1e-4);   // +90 deg (left): y = 8 wall
  EXPECT_NEAR(scan->ranges_m[180], 2.0, 1e-4);   // -90 deg (right): y = 0 wall
  EXPECT_NEAR(scan->ranges_m[0], 2.0 * std::sqrt(2.0), 1e-4);  // -135 deg: the corner at the origin
}

TEST(LaserSimTest, NoiseIsSeededAndBounded) {
  const World w = LoadShippedRoom();
  LaserSim a(LaserSimOptions{}, &w, 7), b(LaserSimOptions{}, &w, 7), c(LaserSimOptions{}, &w, 8);
  a.Sample(Time{}, {2, 2}, 0.3);
  b.Sample(Time{}, {2, 2}, 0.3);
  c.Sample(Time{}, {2, 2}, 0.3);
  const auto sa = a.TakeScan(), sb = b.TakeScan(), sc = c.TakeScan();
  EXPECT_EQ(sa->ranges_m, sb->ranges_m);
  EXPECT_NE(sa->ranges_m, sc->ranges_m);
  LaserSimOptions exact = LaserSimOptions{};
  exact.noise_stddev_m = 0;
  LaserSim d(exact, &w, 7);
  d.Sample(Time{}, {2, 2}, 0.3);
  const auto sd = d.TakeScan();
  for (size_t i = 0; i < sd->ranges_m.size(); ++i) EXPECT_NEAR(sa->ranges_m[i], sd->ranges_m[i], 0.06);
}

TEST(LaserSimTest, BeyondRangeIsInfinity) {
  const World w = LoadShippedRoom();
  LaserSimOptions o;
  o.range_max_m = 5.0;
  o.noise_stddev_m = 0;
  LaserSim laser(o, &w, 1);
  laser.Sample(Time{}, {2, 2}, 0);
  const auto scan = laser.TakeScan();
  EXPECT_TRUE(std::isinf(scan->ranges_m[540]));
  EXPECT_NEAR(scan->ranges_m[180], 2.0, 1e-4);
}

}  // namespace
}  // namespace kestrel::agent::sim
