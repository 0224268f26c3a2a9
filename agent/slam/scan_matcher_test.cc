#include "agent/slam/scan_matcher.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "agent/slam/testing/synthetic_scan.h"

namespace kestrel::agent::slam {
namespace {

using geometry::Pose2D;

Pose2D P(double x, double y, double yaw) { return testing::Pose(x, y, yaw); }

// An L-shaped room with a pillar: no symmetry a matcher could confuse.
std::vector<geometry::Segment2D> World() {
  std::vector<geometry::Segment2D> w = {
      {{-2, -2}, {6, -2}},    {{6, -2}, {6, 1}},       {{6, 1}, {2, 1}},       {{2, 1}, {2, 4}},
      {{2, 4}, {-2, 4}},      {{-2, 4}, {-2, -2}},     {{0.5, 0.3}, {1, 0.3}}, {{1, 0.3}, {1, 0.8}},
      {{1, 0.8}, {0.5, 0.8}}, {{0.5, 0.8}, {0.5, 0.3}}};
  return w;
}

std::vector<Eigen::Vector2d> Points(const drivers::RangeScan& s) {
  std::vector<Eigen::Vector2d> p;
  for (size_t i = 0; i < s.ranges_m.size(); ++i) {
    if (!std::isfinite(s.ranges_m[i])) continue;
    const double a = s.angle_min_rad + i * s.angle_increment_rad;
    p.emplace_back(s.ranges_m[i] * std::cos(a), s.ranges_m[i] * std::sin(a));
  }
  return p;
}

OccupancyGrid MapFrom(const Pose2D& pose, std::mt19937_64* rng) {
  OccupancyGrid g{OccupancyGridOptions()};
  testing::ScanGeometry geo;
  geo.beams = 1081;
  geo.angle_min_rad = -0.75 * M_PI;
  geo.angle_increment_rad = 1.5 * M_PI / 1080;
  for (int i = 0; i < 3; ++i) {
    const auto pts = Points(testing::Scan(World(), pose, geo, 0.01, rng));
    std::vector<Eigen::Vector2d> ends;
    for (const auto& p : pts) ends.push_back(pose * p);
    g.InsertRays(pose.translation, ends, std::vector<uint8_t>(ends.size(), 1));
  }
  return g;
}

TEST(ScanMatcherTest, SearchFindsALargeUnknownMotion) {
  std::mt19937_64 rng(3);
  const OccupancyGrid grid = MapFrom(P(0, 0, 0), &rng);
  const Pose2D truth = P(0.45, -0.3, 0.35);
  const auto pts = Points(testing::Scan(World(), truth, testing::ScanGeometry(), 0.01, &rng));
  const ScanMatcher matcher{ScanMatcherOptions()};
  const ScanMatch m = matcher.Search(grid, pts, P(0, 0, 0), 1.0, 0.6);
  ASSERT_TRUE(m.converged);
  EXPECT_NEAR(m.world_T_body.translation.x(), truth.translation.x(), 0.02);
  EXPECT_NEAR(m.world_T_body.translation.y(), truth.translation.y(), 0.02);
  EXPECT_NEAR(m.world_T_body.yaw_rad, truth.yaw_rad, 0.01);
  EXPECT_GT(m.score, 0.5);
}

// A corridor 1 m wide along x with its end wall at x = 5, whose side walls the map holds only up to
// x = 2 (further on, grazing beams cleared them or nothing saw them yet), and a scan taken at
// x = 1 seeing the side walls up to the end: shifted back, its many side-wall points fit more of
// the mapped walls than the few end-wall points lose. Normal-space weighting gives the end wall
// as much say as the side walls together and the true position wins.
TEST(ScanMatcherTest, NormalSpaceWeightingKeepsTheEndWallOfACorridor) {
  OccupancyGrid grid{OccupancyGridOptions()};
  auto hit = [&](const Eigen::Vector2d& p) { grid.InsertRays(p, {p}, {1}); };
  for (double x = -4; x <= 2.0; x += 0.05) {
    hit({x, -0.5});
    hit({x, 0.5});
  }
  for (double y = -0.45; y <= 0.451; y += 0.05) hit({5, y});
  const Pose2D truth = P(1, 0, 0);
  std::vector<Eigen::Vector2d> world;  // in scan order: right wall, end wall, left wall
  for (double x = 1.05; x < 4.99; x += 0.05) world.emplace_back(x, -0.5);
  for (double y = -0.45; y <= 0.451; y += 0.05) world.emplace_back(5, y);
  for (double x = 4.95; x > 1.04; x -= 0.05) world.emplace_back(x, 0.5);
  std::vector<Eigen::Vector2d> pts;
  for (const Eigen::Vector2d& w : world) pts.push_back(truth.Inverse() * w);

  ScanMatcherOptions plain;
  const ScanMatch drowned = ScanMatcher(plain).Search(grid, pts, P(0, 0, 0), 1.5, 0.2);
  ASSERT_TRUE(drowned.converged);
  EXPECT_LT(drowned.world_T_body.translation.x(), 0.5);  // pulled back onto the mapped walls

  ScanMatcherOptions weighted;
  weighted.search_normal_bins = 8;
  const ScanMatch m = ScanMatcher(weighted).Search(grid, pts, P(0, 0, 0), 1.5, 0.2);
  ASSERT_TRUE(m.converged);
  EXPECT_NEAR(m.world_T_body.translation.x(), 1.0, 0.05);
  EXPECT_NEAR(m.world_T_body.translation.y(), 0.0, 0.05);
  EXPECT_NEAR(m.world_T_body.yaw_rad, 0.0, 0.02);
}

TEST(ScanMatcherTest, RefineConvergesFromAFewCentimetres) {
  std::mt19937_64 rng(4);
  const OccupancyGrid grid = MapFrom(P(0, 0, 0), &rng);
  const Pose2D truth = P(0.2, 0.1, 0.05);
  const auto pts = Points(testing::Scan(World(), truth, testing::ScanGeometry(), 0.01, &rng));
  const ScanMatcher matcher{ScanMatcherOptions()};
  const Pose2D start = P(0.23, 0.08, 0.07);
  const ScanMatch m = matcher.Refine(grid, pts, start, start, Eigen::Matrix3d::Zero());
  ASSERT_TRUE(m.converged);
  EXPECT_NEAR(m.world_T_body.translation.x(), 0.2, 0.01);
  EXPECT_NEAR(m.world_T_body.translation.y(), 0.1, 0.01);
  EXPECT_NEAR(m.world_T_body.yaw_rad, 0.05, 0.005);
  // The covariance is a real one: positive definite and small where the map constrains.
  EXPECT_GT(m.covariance.determinant(), 0);
  EXPECT_LT(m.covariance(0, 0), 1e-3);
}

TEST(ScanMatcherTest, RefineNeverEndsWorseThanItStarts) {
  // From a few sigmas off the walls a bare Gauss-Newton step on the narrow likelihood field
  // overshoots; the refinement keeps only steps that lower the cost.
  std::mt19937_64 rng(6);
  const OccupancyGrid grid = MapFrom(P(0, 0, 0), &rng);
  const Pose2D truth = P(0.3, -0.2, 0.1);
  const auto pts = Points(testing::Scan(World(), truth, testing::ScanGeometry(), 0.01, &rng));
  const ScanMatcher matcher{ScanMatcherOptions()};
  for (const Pose2D& start : {P(0.38, -0.2, 0.1), P(0.3, -0.12, 0.12), P(0.25, -0.27, 0.08)}) {
    const double before = matcher.Score(grid, pts, start, nullptr);
    const ScanMatch m = matcher.Refine(grid, pts, start, start, Eigen::Matrix3d::Zero());
    EXPECT_GE(m.score, before);
  }
}

TEST(ScanMatcherTest, RefineReportsTheScoreAndLikelihoodAtItsPose) {
  std::mt19937_64 rng(8);
  const OccupancyGrid grid = MapFrom(P(0, 0, 0), &rng);
  const auto pts =
      Points(testing::Scan(World(), P(0.1, 0.05, 0.03), testing::ScanGeometry(), 0.01, &rng));
  const ScanMatcher matcher{ScanMatcherOptions()};
  const ScanMatch m =
      matcher.Refine(grid, pts, P(0.13, 0.02, 0.04), P(0.13, 0.02, 0.04), Eigen::Matrix3d::Zero());
  double log_likelihood = 0;
  EXPECT_NEAR(m.score, matcher.Score(grid, pts, m.world_T_body, &log_likelihood), 1e-9);
  EXPECT_NEAR(m.log_likelihood, log_likelihood, 1e-9);
  EXPECT_NEAR(m.world_T_body.translation.x(), 0.1, 0.01);
  EXPECT_NEAR(m.world_T_body.translation.y(), 0.05, 0.01);
  EXPECT_NEAR(m.world_T_body.yaw_rad, 0.03, 0.005);
}

TEST(ScanMatcherTest, AScanOfSomewhereElseIsNotTrusted) {
  std::mt19937_64 rng(5);
  const OccupancyGrid grid = MapFrom(P(0, 0, 0), &rng);
  // A round room far from anything mapped: no straight wall to slide onto the map's.
  std::vector<geometry::Segment2D> other;
  for (int i = 0; i < 64; ++i) {
    const double a = 2 * M_PI * i / 64, b = 2 * M_PI * (i + 1) / 64;
    other.push_back({{25 + 2.7 * std::cos(a), 21 + 2.7 * std::sin(a)},
                     {25 + 2.7 * std::cos(b), 21 + 2.7 * std::sin(b)}});
  }
  const auto pts = Points(testing::Scan(other, P(25, 21, 0), testing::ScanGeometry(), 0.01, &rng));
  const ScanMatcher matcher{ScanMatcherOptions()};
  EXPECT_FALSE(matcher.Search(grid, pts, P(0, 0, 0), 1.0, 0.5).converged);
  EXPECT_FALSE(matcher.Search(grid, {}, P(0, 0, 0), 1.0, 0.5).converged);
}

}  // namespace
}  // namespace kestrel::agent::slam
