#include "agent/slam/occupancy_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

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

// A vehicle flying along a tube wall 1 m away (crowns at y = 1.045, 7.5 cm pitch, the returns
// within 2.5 cm of it, as the boiler's lining): each scan's beams far along the wall meet it at a
// few degrees, and cleared to a cell short of their end they run through the wall's own cells.
OccupancyGrid FlyAlongAWall(const OccupancyGridOptions& options) {
  OccupancyGrid g{options};
  for (double ox = -3; ox <= 3; ox += 0.25) {
    // A beam each 0.25° (the UTM-30LX), kept at least 5 cm apart (PlanarSlam's point spacing):
    // far along the wall the returns are sparse and the grazing beams many.
    std::vector<Eigen::Vector2d> ends;
    for (double a = 7; a <= 173; a += 0.25) {
      const double x = ox + 1.0 / std::tan(a * M_PI / 180);
      const Eigen::Vector2d p(x, 1.02 + 0.025 * std::abs(std::sin(M_PI * x / 0.075)));
      if (ends.empty() || (p - ends.back()).norm() >= 0.05) ends.push_back(p);
    }
    g.InsertRays({ox, 0.02}, ends, std::vector<uint8_t>(ends.size(), 1));
  }
  return g;
}

TEST(OccupancyGridTest, GrazingBeamsDoNotClearTheWallTheyRunAlong) {
  const OccupancyGrid kept = FlyAlongAWall(OccupancyGridOptions());
  OccupancyGridOptions one_cell;
  one_cell.max_grazing_gap_m = 0;
  const OccupancyGrid eaten = FlyAlongAWall(one_cell);
  // The wall's cells, out to where the last beams (7° from it) reach it.
  int wall_cells = 0, kept_cells = 0, eaten_cells = 0;
  for (double x = -11; x <= 11; x += 0.05) {
    ++wall_cells;
    kept_cells += kept.Probability({x, 1.02}) > 0.5;
    eaten_cells += eaten.Probability({x, 1.02}) > 0.5;
  }
  // Measured: 398 of 440 kept, 354 with the one-cell gap (the far ends, where hits are sparse).
  EXPECT_GE(kept_cells, 0.88 * wall_cells);
  EXPECT_LT(eaten_cells, kept_cells - 30);
  // The room in front of the wall is still cleared.
  for (double x = -5; x <= 5; x += 0.5) EXPECT_LT(kept.Probability({x, 0.5}), 0.4) << x;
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

TEST(OccupancyGridTest, SurfaceLikelihoodIsTheBestNearbyReturnsGaussian) {
  // Walls across a tile corner (tiles are 32 cells, 1.6 m) and a few returns on either side.
  OccupancyGrid g{OccupancyGridOptions()};
  std::vector<Eigen::Vector2d> ends;
  for (double t = -0.6; t <= 0.6; t += 0.013) {
    ends.emplace_back(1.6 + 0.3 * t, 1.6 + t);
    ends.emplace_back(1.6 + t, 1.61 - 0.2 * t);
  }
  for (int i = 0; i < 3; ++i) g.InsertRays({0.3, 0.2}, ends, std::vector<uint8_t>(ends.size(), 1));
  const double sigma = 0.05;
  // The definition: the largest (2p − 1) exp(−d²/2σ²) over the 3 × 3 cells around the point, d to
  // the mean of the returns in a cell, which is where the cell's returns fell.
  auto expected = [&](const Eigen::Vector2d& p) {
    const Eigen::Vector2i c = g.CellOf(p);
    double best = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const Eigen::Vector2i cell = c + Eigen::Vector2i(dx, dy);
        const double prob = g.Probability(g.CenterOf(cell));
        Eigen::Vector2d mean = Eigen::Vector2d::Zero();
        int n = 0;
        for (const Eigen::Vector2d& e : ends) {
          if (g.CellOf(e) == cell) {
            mean += e;
            ++n;
          }
        }
        if (n == 0 || prob <= 0.5) continue;
        mean /= n;
        best = std::max(best,
                        (2 * prob - 1) * std::exp(-(p - mean).squaredNorm() / (2 * sigma * sigma)));
      }
    }
    return best;
  };
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.9, 2.3);
  int near_a_wall = 0, checked = 0, mismatched = 0;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector2d p(u(rng), u(rng));
    Eigen::Vector2d grad;
    const double m = g.SurfaceLikelihood(p, sigma, &grad);
    ASSERT_NEAR(m, expected(p), 1e-4) << p.transpose();
    near_a_wall += m > 0.1;
    // The gradient is the derivative of the winning Gaussian (away from cell edges, and but for
    // the few points where two candidates tie: the largest of them has a kink there).
    const double e = 1e-4;  // the field is float: a smaller step is lost in rounding
    const Eigen::Vector2d ex(e, 0), ey(0, e);
    if (g.CellOf(p + ex) == g.CellOf(p - ex) && g.CellOf(p + ey) == g.CellOf(p - ey)) {
      const double gx = (g.SurfaceLikelihood(p + ex, sigma, nullptr) -
                         g.SurfaceLikelihood(p - ex, sigma, nullptr)) /
                        (2 * e);
      const double gy = (g.SurfaceLikelihood(p + ey, sigma, nullptr) -
                         g.SurfaceLikelihood(p - ey, sigma, nullptr)) /
                        (2 * e);
      ++checked;
      mismatched += std::abs(grad.x() - gx) > 0.02 * std::max(1.0, std::abs(gx)) ||
                    std::abs(grad.y() - gy) > 0.02 * std::max(1.0, std::abs(gy));
    }
  }
  EXPECT_GT(near_a_wall, 20);
  EXPECT_GT(checked, 300);
  EXPECT_LE(mismatched, checked / 50);
  EXPECT_EQ(g.SurfaceLikelihood({30, 30}, sigma, nullptr), 0);  // nothing mapped there
}

}  // namespace
}  // namespace kestrel::agent::slam
