#include "agent/slam/occupancy_grid.h"

#include <gtest/gtest.h>

namespace kestrel::agent::slam {
namespace {

TEST(OccupancyGridTest, ARayClearsItsWayAndMarksItsEnd) {
  OccupancyGrid g{OccupancyGridOptions()};
  EXPECT_DOUBLE_EQ(g.Probability({1, 1}), 0.5);
  g.InsertRays({0.02, 0.02}, {{2.02, 0.02}}, {1});
  EXPECT_GT(g.Probability({2.02, 0.02}), 0.6);
  for (double x = 0.1; x < 1.9; x += 0.05) EXPECT_LT(g.Probability({x, 0.02}), 0.45) << x;
  EXPECT_DOUBLE_EQ(g.Probability({1, 1}), 0.5);
  Eigen::Vector2i lo, hi;
  ASSERT_TRUE(g.Bounds(&lo, &hi));
  EXPECT_EQ(lo, Eigen::Vector2i(0, 0));
  EXPECT_EQ(hi, Eigen::Vector2i(41, 1));
}

TEST(OccupancyGridTest, NegativeCoordinatesAndGrowthKeepWhatWasWritten) {
  OccupancyGrid g{OccupancyGridOptions()};
  g.InsertRays({0, 0}, {{-3, -2}}, {1});
  const double before = g.Probability({-3, -2});
  g.InsertRays({0, 0}, {{40, 35}}, {1});  // far away: the tile array grows
  EXPECT_DOUBLE_EQ(g.Probability({-3, -2}), before);
  EXPECT_GT(g.Probability({40, 35}), 0.6);
}

TEST(OccupancyGridTest, ACopySharesTilesUntilOneWrites) {
  OccupancyGrid a{OccupancyGridOptions()};
  a.InsertRays({0, 0}, {{1, 0}}, {1});
  OccupancyGrid b = a;
  EXPECT_EQ(b.unshared_bytes() < a.tiles() * 8192, true);
  b.InsertRays({0, 0}, {{0, 1}}, {1});
  EXPECT_GT(b.Probability({0.02, 1.02}), 0.6);
  EXPECT_DOUBLE_EQ(a.Probability({0.02, 1.02}), 0.5);  // the original did not change
  EXPECT_GT(a.Probability({1.02, 0.02}), 0.6);
}

TEST(OccupancyGridTest, InterpolationGradientPointsTowardTheWall) {
  OccupancyGrid g{OccupancyGridOptions()};
  for (int i = 0; i < 5; ++i) {
    std::vector<Eigen::Vector2d> ends;
    for (double y = -0.5; y <= 0.5; y += 0.02) ends.emplace_back(1.0, y);
    g.InsertRays({0, 0}, ends, std::vector<uint8_t>(ends.size(), 1));
  }
  Eigen::Vector2d grad;
  const double m = g.InterpolatedProbability({0.96, 0.0}, &grad);
  EXPECT_GT(grad.x(), 0);
  EXPECT_GT(m, 0.05);
  EXPECT_LT(m, 0.95);
  // Numeric gradient.
  const double e = 1e-4;
  const double dx = (g.InterpolatedProbability({0.96 + e, 0}, nullptr) -
                     g.InterpolatedProbability({0.96 - e, 0}, nullptr)) /
                    (2 * e);
  EXPECT_NEAR(grad.x(), dx, 1e-3 * std::max(1.0, std::abs(dx)));
}

}  // namespace
}  // namespace kestrel::agent::slam
