#include "agent/slam/line_extraction.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "agent/sim/laser_sim.h"
#include "agent/sim/testing/fake_world_sensors.h"
#include "agent/sim/world.h"
#include "shared/config/yaml_checker.h"
#include "shared/geometry/pose2d.h"
#include "shared/testing/test_files.h"

namespace kestrel::agent::slam {
namespace {

constexpr double kDeg = M_PI / 180;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

using geometry::Pose2D;
using geometry::Segment2D;

// A planar scanner's geometry.
struct Scanner {
  int beams = 1081;
  double angle_min_rad = -135 * kDeg;
  double angle_increment_rad = 0.25 * kDeg;
  double range_min_m = 0.1;
  double range_max_m = 30;
};

Scanner FullCircle() {
  Scanner s;
  s.beams = 1440;
  s.angle_min_rad = -M_PI;
  s.angle_increment_rad = 2 * M_PI / 1440;
  return s;
}

// Casts every beam from world_T_sensor at the world's segments; Gaussian range noise of sigma_m.
drivers::RangeScan CastScan(const std::vector<Segment2D>& world, const Pose2D& world_T_sensor,
                            const Scanner& scanner, double sigma_m, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, sigma_m);
  drivers::RangeScan scan;
  scan.angle_min_rad = static_cast<float>(scanner.angle_min_rad);
  scan.angle_increment_rad = static_cast<float>(scanner.angle_increment_rad);
  scan.range_min_m = static_cast<float>(scanner.range_min_m);
  scan.range_max_m = static_cast<float>(scanner.range_max_m);
  for (int i = 0; i < scanner.beams; ++i) {
    // The same float arithmetic the extractor sees.
    const double bearing = static_cast<double>(scan.angle_min_rad) +
                           i * static_cast<double>(scan.angle_increment_rad) +
                           world_T_sensor.yaw_rad;
    const Eigen::Vector2d dir(std::cos(bearing), std::sin(bearing));
    double best = std::numeric_limits<double>::infinity();
    for (const Segment2D& s : world) {
      if (auto t = geometry::RaySegmentDistance(world_T_sensor.translation, dir, s))
        best = std::min(best, *t);
    }
    scan.ranges_m.push_back(best <= scanner.range_max_m ? static_cast<float>(best + noise(rng))
                                                        : kNaN);
  }
  return scan;
}

// The Hessian (r, α) of the line through a and b as seen from sensor_T_world's origin.
struct Truth {
  double r_m;
  double alpha_rad;
};
Truth TrueLine(const Eigen::Vector2d& a_world, const Eigen::Vector2d& b_world,
               const Pose2D& world_T_sensor) {
  const Pose2D sensor_T_world = world_T_sensor.Inverse();
  const Eigen::Vector2d a = sensor_T_world * a_world, b = sensor_T_world * b_world;
  const Eigen::Vector2d d = (b - a).normalized();
  Eigen::Vector2d n(-d.y(), d.x());
  double r = n.dot(a);
  if (r < 0) n = -n, r = -r;
  double alpha = std::atan2(n.y(), n.x());
  if (alpha < 0) alpha += 2 * M_PI;
  return {r, alpha};
}

double AngleDiff(double a, double b) { return std::abs(std::remainder(a - b, 2 * M_PI)); }

// The extracted line closest to truth in (r, α), or nullptr.
const LineFeature* Closest(const std::vector<LineFeature>& lines, const Truth& t) {
  const LineFeature* best = nullptr;
  double best_cost = 1e9;
  for (const LineFeature& l : lines) {
    const double cost = std::abs(l.r_m - t.r_m) + AngleDiff(l.alpha_rad, t.alpha_rad);
    if (cost < best_cost) best_cost = cost, best = &l;
  }
  return best;
}

std::vector<Segment2D> Room(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  const Eigen::Vector2d a = lo, b(hi.x(), lo.y()), c = hi, d(lo.x(), hi.y());
  return {{a, b}, {b, c}, {c, d}, {d, a}};
}

TEST(Acos2Test, AllQuadrantsAndAxes) {
  const Eigen::Vector2d x = Eigen::Vector2d::UnitX();
  for (int deg = 0; deg < 360; deg += 45) {
    const double a = deg * kDeg;
    const Eigen::Vector2d n = 2.5 * Eigen::Vector2d(std::cos(a), std::sin(a));  // not unit
    EXPECT_NEAR(Acos2(x, n), a, 1e-12) << deg << "°";
  }
  EXPECT_NEAR(Acos2(x, Eigen::Vector2d(1, 1e-9)), 1e-9, 1e-15);              // just above the axis
  EXPECT_NEAR(Acos2(x, Eigen::Vector2d(1, -1e-9)), 2 * M_PI - 1e-9, 1e-12);  // just below
  EXPECT_EQ(Acos2(x, Eigen::Vector2d(1, -1e-300)), 0.0);  // rounds to 2π: kept in [0, 2π)
  // From another reference: from +y to +x is three quarters counter-clockwise.
  EXPECT_NEAR(Acos2(Eigen::Vector2d(0, 3), Eigen::Vector2d(1, 0)), 1.5 * M_PI, 1e-12);
  EXPECT_NEAR(Acos2(Eigen::Vector2d(-1, 0), Eigen::Vector2d(0, -1)), 0.5 * M_PI, 1e-12);
  EXPECT_EQ(Acos2(x, Eigen::Vector2d::Zero()), 0.0);
}

TEST(FitLineTest, HessianInAllQuadrantsHasTheNormalTowardTheLine) {
  for (int deg = 0; deg < 360; deg += 30) {
    const double alpha = deg * kDeg;
    const Eigen::Vector2d n(std::cos(alpha), std::sin(alpha)), d(-n.y(), n.x());
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i <= 20; ++i) pts.push_back(2.0 * n + (-1.0 + 0.1 * i) * d);
    const LineFeature l = FitLine(pts, 0.01);
    ASSERT_EQ(l.point_count, 21);
    EXPECT_NEAR(l.r_m, 2.0, 1e-9) << deg;
    EXPECT_NEAR(AngleDiff(l.alpha_rad, alpha), 0, 1e-9) << deg;
    EXPECT_GE(l.alpha_rad, 0);
    EXPECT_LT(l.alpha_rad, 2 * M_PI);
    // Counter-clockwise order: the sweep meets start first.
    EXPECT_NEAR((l.start_m - (2.0 * n - d)).norm(), 0, 1e-9) << deg;
    EXPECT_NEAR((l.end_m - (2.0 * n + d)).norm(), 0, 1e-9) << deg;
    EXPECT_NEAR(l.fit_rms_m, 0, 1e-9);
  }
  EXPECT_EQ(FitLine({{1, 1}}, 0.01).point_count, 0);
  EXPECT_EQ(FitLine({{1, 1}, {1, 1}, {1, 1}}, 0.01).point_count, 0);
}

TEST(FitLineTest, CovarianceShrinksWithPointsAndGrowsWithNoise) {
  auto wall = [](int n) {
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < n; ++i) pts.emplace_back(2.0, -1.0 + 2.0 * i / (n - 1));
    return pts;
  };
  const Eigen::Matrix2d few = FitLine(wall(50), 0.015).covariance;
  const Eigen::Matrix2d many = FitLine(wall(200), 0.015).covariance;
  EXPECT_LT(many(0, 0), 0.5 * few(0, 0));
  EXPECT_LT(many(1, 1), 0.5 * few(1, 1));
  const Eigen::Matrix2d noisy = FitLine(wall(50), 0.045).covariance;
  EXPECT_NEAR(noisy(0, 0) / few(0, 0), 9, 1e-6);
  EXPECT_NEAR(noisy(1, 1) / few(1, 1), 9, 1e-6);
  EXPECT_GT(few(0, 0), 0);
  EXPECT_GT(few(1, 1), 0);
  // A point seen head-on: 50 points of σ 15 mm leave σ_r ≈ 15 mm / √50 at the wall's middle.
  EXPECT_NEAR(std::sqrt(few(0, 0)), 0.015 / std::sqrt(50.0), 0.0006);
}

TEST(ExtractLinesTest, RectangularRoomSeenFromInsideOffCentreAndRotated) {
  const std::vector<Segment2D> room = Room({0, 0}, {6, 4});
  const Pose2D poses[] = {
      {{2.2, 1.3}, 25 * kDeg}, {{4.5, 2.9}, -140 * kDeg}, {{1.1, 3.2}, 200 * kDeg}};
  uint64_t seed = 1;
  for (const Pose2D& pose : poses) {
    const drivers::RangeScan scan = CastScan(room, pose, FullCircle(), 0.015, seed++);
    LineExtractionStats stats;
    const std::vector<LineFeature> lines = ExtractLines(scan, LineExtractionOptions(), &stats);
    ASSERT_EQ(lines.size(), 4u) << pose.translation.transpose();
    for (const Segment2D& wall : room) {
      const Truth t = TrueLine(wall.a, wall.b, pose);
      const LineFeature* l = Closest(lines, t);
      ASSERT_NE(l, nullptr);
      EXPECT_NEAR(l->r_m, t.r_m, 0.01) << wall.a.transpose() << " " << pose.translation.transpose();
      EXPECT_LT(AngleDiff(l->alpha_rad, t.alpha_rad), 0.5 * kDeg) << wall.a.transpose();
      EXPECT_GT(l->point_count, 100);
      EXPECT_LT(l->fit_rms_m, 0.025);
    }
    EXPECT_EQ(stats.valid_points, 1440);
  }
}

TEST(ExtractLinesTest, TheRoomSeenByThe270DegreeScannerGivesTheWallsItSees) {
  const std::vector<Segment2D> room = Room({0, 0}, {6, 4});
  const Pose2D pose{{3.0, 2.0}, 0};  // the back wall x = 0 is behind, beyond ±135°
  const std::vector<LineFeature> lines =
      ExtractLines(CastScan(room, pose, Scanner(), 0.015, 7), LineExtractionOptions());
  ASSERT_EQ(lines.size(), 3u);
  // In beam order: right wall (y = 0), front (x = 6), left (y = 4).
  EXPECT_NEAR(lines[0].alpha_rad, 270 * kDeg, 0.5 * kDeg);
  EXPECT_LT(AngleDiff(lines[1].alpha_rad, 0), 0.5 * kDeg);
  EXPECT_NEAR(lines[2].alpha_rad, 90 * kDeg, 0.5 * kDeg);
  EXPECT_NEAR(lines[1].r_m, 3.0, 0.01);
  EXPECT_NEAR(lines[2].r_m, 2.0, 0.01);
}

TEST(ExtractLinesTest, BoxInFrontOfAWallMergesTheWallsTwoPieces) {
  // Wall x = 3; a box [1.8, 2.2] x [0.5, 1.4]: its front face shadows the wall, its side face
  // y = 0.5 is seen obliquely over a few beams.
  const Eigen::Vector2d lo(1.8, 0.5), hi(2.2, 1.4);
  std::vector<Segment2D> world = Room(lo, hi);
  world.push_back({{3, -4}, {3, 4}});
  const Pose2D pose{{0, 0}, 0};
  const drivers::RangeScan scan = CastScan(world, pose, Scanner(), 0.015, 11);
  LineExtractionStats stats;
  const std::vector<LineFeature> lines = ExtractLines(scan, LineExtractionOptions(), &stats);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(stats.merged, 1);
  const LineFeature* wall = Closest(lines, {3.0, 0});
  const LineFeature* face = Closest(lines, {1.8, 0});
  ASSERT_NE(wall, face);
  EXPECT_NEAR(wall->r_m, 3.0, 0.01);
  EXPECT_LT(AngleDiff(wall->alpha_rad, 0), 0.5 * kDeg);
  // The merged line spans both pieces: from y ≈ -4 to 4 across the shadow.
  EXPECT_LT(wall->start_m.y(), -3.8);
  EXPECT_GT(wall->end_m.y(), 3.8);
  EXPECT_NEAR(face->r_m, 1.8, 0.01);
  EXPECT_LT(AngleDiff(face->alpha_rad, 0), 1 * kDeg);
  EXPECT_NEAR(face->start_m.y(), 0.5, 0.05);
  EXPECT_NEAR(face->end_m.y(), 1.4, 0.05);
  // Without filter 4 the wall stays in two pieces.
  LineExtractionOptions no_merge;
  no_merge.merge_r_tolerance_m = 0;
  no_merge.merge_alpha_tolerance_rad = 0;
  no_merge.merge_gate_sigmas = 0;
  EXPECT_EQ(ExtractLines(scan, no_merge).size(), 3u);
}

// A wall x = 2, y in [-1, 1], seen from the origin without noise.
drivers::RangeScan StraightWall() {
  return CastScan({{{2, -1}, {2, 1}}}, Pose2D{{0, 0}, 0}, Scanner(), 0, 0);
}

int FiniteBeams(const drivers::RangeScan& scan, int* first) {
  int n = 0;
  *first = -1;
  for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
    if (std::isfinite(scan.ranges_m[i])) {
      if (*first < 0) *first = static_cast<int>(i);
      ++n;
    }
  }
  return n;
}

TEST(ExtractLinesTest, EdgeCutDropsTheConfiguredPointsAtBothEnds) {
  const drivers::RangeScan scan = StraightWall();
  int first = 0;
  const int beams = FiniteBeams(scan, &first);
  ASSERT_GT(beams, 100);
  LineExtractionOptions o;
  o.edge_cut_points = 0;
  LineExtractionStats stats;
  std::vector<LineFeature> lines = ExtractLines(scan, o, &stats);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].point_count, beams);
  EXPECT_EQ(stats.edge_points_cut, 0);
  o.edge_cut_points = 7;
  lines = ExtractLines(scan, o, &stats);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].point_count, beams - 14);
  EXPECT_EQ(stats.edge_points_cut, 14);
  // The line now starts at the 8th beam on the wall.
  const double bearing = scan.angle_min_rad + (first + 7) * double{scan.angle_increment_rad};
  EXPECT_NEAR(lines[0].start_m.y(), 2 * std::tan(bearing), 1e-4);
  EXPECT_NEAR(lines[0].end_m.y(), -lines[0].start_m.y(), 1e-3);  // symmetric
}

TEST(ExtractLinesTest, ScatteredSegmentIsRemoved) {
  drivers::RangeScan scan = StraightWall();
  std::mt19937_64 rng(5);
  std::bernoulli_distribution hole(0.5);
  for (float& r : scan.ranges_m)
    if (hole(rng)) r = kNaN;
  LineExtractionStats stats;
  EXPECT_TRUE(ExtractLines(scan, LineExtractionOptions(), &stats).empty());
  EXPECT_EQ(stats.removed_scattered, 1);
  // The same points are a line when holes are tolerated.
  LineExtractionOptions tolerant;
  tolerant.max_hole_fraction = 0.8;
  const std::vector<LineFeature> lines = ExtractLines(scan, tolerant, &stats);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(stats.removed_scattered, 0);
  EXPECT_NEAR(lines[0].r_m, 2, 1e-3);
}

TEST(ExtractLinesTest, FarSegmentIsRemovedByThePointOfViewFilter) {
  const drivers::RangeScan scan =
      CastScan({{{18, -3}, {18, 3}}}, Pose2D{{0, 0}, 0}, Scanner(), 0.025, 2);
  LineExtractionStats stats;
  EXPECT_TRUE(ExtractLines(scan, LineExtractionOptions(), &stats).empty());
  EXPECT_EQ(stats.removed_point_of_view, 1);
  LineExtractionOptions far;
  far.max_view_range_m = 25;
  const std::vector<LineFeature> lines = ExtractLines(scan, far, &stats);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(stats.removed_point_of_view, 0);
  EXPECT_NEAR(lines[0].r_m, 18, 0.03);
}

TEST(ExtractLinesTest, GrazingSegmentIsRemovedByThePointOfViewFilter) {
  // The wall y = 1 from x = 2 to 5.5: incidence 63° to 80°, about 75° at its centroid.
  const drivers::RangeScan scan =
      CastScan({{{2, 1}, {5.5, 1}}}, Pose2D{{0, 0}, 0}, Scanner(), 0.005, 4);
  LineExtractionStats stats;
  EXPECT_TRUE(ExtractLines(scan, LineExtractionOptions(), &stats).empty());
  EXPECT_GE(stats.removed_point_of_view, 1);
  LineExtractionOptions oblique;
  oblique.max_view_incidence_rad = 85 * kDeg;
  const std::vector<LineFeature> lines = ExtractLines(scan, oblique, &stats);
  ASSERT_GE(lines.size(), 1u);
  EXPECT_NEAR(lines[0].r_m, 1, 0.01);
  EXPECT_LT(AngleDiff(lines[0].alpha_rad, 90 * kDeg), 1 * kDeg);
}

TEST(ExtractLinesTest, ShortSegmentIsRemoved) {
  // 40 cm of wall at 2 m: about 45 beams, 39 after the edge cut.
  const drivers::RangeScan scan =
      CastScan({{{2, -0.2}, {2, 0.2}}}, Pose2D{{0, 0}, 0}, Scanner(), 0.005, 6);
  LineExtractionStats stats;
  LineExtractionOptions o;
  ASSERT_GT(o.min_length_m, 0.4);
  ASSERT_LT(o.min_points, 39);
  EXPECT_TRUE(ExtractLines(scan, o, &stats).empty());  // too short
  EXPECT_EQ(stats.removed_short, 1);
  o.min_length_m = 0.3;
  EXPECT_EQ(ExtractLines(scan, o, &stats).size(), 1u);
  EXPECT_EQ(stats.removed_short, 0);
  o.min_points = 45;  // long enough now, but too few points
  EXPECT_TRUE(ExtractLines(scan, o, &stats).empty());
  EXPECT_EQ(stats.removed_short, 1);
}

TEST(ExtractLinesTest, InvalidBeamsAreIgnored) {
  drivers::RangeScan scan = StraightWall();
  int first = 0;
  const int beams = FiniteBeams(scan, &first);
  const float bad[] = {kNaN,
                       std::numeric_limits<float>::infinity(),
                       -std::numeric_limits<float>::infinity(),
                       -1.0f,
                       0.05f,
                       40.0f};
  for (int k = 0; k < 6; ++k) scan.ranges_m[first + 20 + 30 * k] = bad[k];
  scan.ranges_m[0] = 0.05f;  // below range_min where nothing was
  scan.ranges_m[1] = 35.0f;  // beyond range_max
  LineExtractionStats stats;
  const std::vector<LineFeature> lines = ExtractLines(scan, LineExtractionOptions(), &stats);
  EXPECT_EQ(stats.valid_points, beams - 6);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NEAR(lines[0].r_m, 2, 1e-4);
  EXPECT_LT(AngleDiff(lines[0].alpha_rad, 0), 1e-4);
}

TEST(ExtractLinesTest, EmptyAndAllNaNScansGiveNoLines) {
  drivers::RangeScan scan = StraightWall();
  LineExtractionStats stats;
  for (float& r : scan.ranges_m) r = kNaN;
  EXPECT_TRUE(ExtractLines(scan, LineExtractionOptions(), &stats).empty());
  EXPECT_EQ(stats.valid_points, 0);
  scan.ranges_m.clear();
  EXPECT_TRUE(ExtractLines(scan, LineExtractionOptions(), &stats).empty());
  EXPECT_TRUE(ExtractLines(drivers::RangeScan(), LineExtractionOptions()).empty());
  scan = StraightWall();
  scan.angle_increment_rad = kNaN;
  EXPECT_TRUE(ExtractLines(scan, LineExtractionOptions()).empty());
  scan = StraightWall();
  scan.ranges_m.resize(1);
  EXPECT_TRUE(ExtractLines(scan, LineExtractionOptions()).empty());
}

TEST(ExtractLinesTest, ReportedCovarianceMatchesTheSpreadOverNoisyScans) {
  // An oblique wall covered asymmetrically, so r and α are correlated.
  const std::vector<Segment2D> world = {{{2.0, -0.5}, {2.6, 2.5}}};
  const Pose2D pose{{0, 0}, 0};
  const int kScans = 500;
  std::vector<Eigen::Vector2d> estimates;
  Eigen::Matrix2d reported = Eigen::Matrix2d::Zero();
  for (int k = 0; k < kScans; ++k) {
    const std::vector<LineFeature> lines =
        ExtractLines(CastScan(world, pose, Scanner(), 0.015, 1000 + k), LineExtractionOptions());
    ASSERT_EQ(lines.size(), 1u) << k;
    estimates.emplace_back(lines[0].r_m, lines[0].alpha_rad);
    reported += lines[0].covariance / kScans;
  }
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& e : estimates) mean += e / kScans;
  Eigen::Matrix2d empirical = Eigen::Matrix2d::Zero();
  for (const auto& e : estimates) empirical += (e - mean) * (e - mean).transpose() / (kScans - 1);
  const Truth t = TrueLine(world[0].a, world[0].b, pose);
  EXPECT_NEAR(mean.x(), t.r_m, 0.002);
  EXPECT_NEAR(mean.y(), t.alpha_rad, 0.002);
  for (int i = 0; i < 2; ++i) {
    const double ratio = empirical(i, i) / reported(i, i);
    EXPECT_GT(ratio, 1 / 1.5) << i;
    EXPECT_LT(ratio, 1.5) << i;
  }
  const double rho_empirical = empirical(0, 1) / std::sqrt(empirical(0, 0) * empirical(1, 1));
  const double rho_reported = reported(0, 1) / std::sqrt(reported(0, 0) * reported(1, 1));
  EXPECT_GT(std::abs(rho_reported), 0.3);  // the setup does correlate them
  EXPECT_NEAR(rho_empirical, rho_reported, 0.15);
}

// One scan of the twin's UTM-30LX (its shipped config: noise, dust, dropouts) in the boiler.
drivers::RangeScan BoilerScan(const sim::World& world, const Eigen::Vector3d& p, double yaw,
                              uint64_t seed) {
  config::YamlChecker checker(testing::SourcePath("resources/config/sensors/hokuyo_utm30lx.yaml"));
  const YAML::Node root = checker.Load();
  sim::LaserSimOptions options;
  EXPECT_TRUE(sim::ParseLaserOptions(root["laser"], &checker, &options)) << checker.errors();
  sim::LaserSim laser(options, &world, seed);
  sim::BodyState state = sim::testing::Pose(Time{}, p, 0, 0, yaw);
  for (int i = 0; i < 100; ++i, state.time += std::chrono::milliseconds(1)) {
    laser.Update(state);
    if (auto scan = laser.TakeScan()) return *scan;
  }
  ADD_FAILURE() << "no scan";
  return {};
}

TEST(ExtractLinesTest, TwinBoilerGivesOneLinePerTubeWall) {
  sim::World world;
  const std::string problems =
      sim::LoadWorld(testing::SourcePath("resources/worlds/boiler.yaml"), &world);
  ASSERT_EQ(problems, "");
  ASSERT_TRUE(world.shell.lining.has_value());
  // The tubes are circles centred on the wall plane: their crests stand a radius into the chamber.
  const double crest_m = world.shell.lining->tube_diameter_m / 2;
  const sim::Wall walls[] = {sim::Wall::kXMin, sim::Wall::kXMax, sim::Wall::kYMin,
                             sim::Wall::kYMax};
  struct Case {
    Eigen::Vector3d p;
    double yaw;
  };
  // The middle of the chamber, and two off-centre poses with the scanner's blind 90° toward a
  // corner so that all four walls are in view.
  const Case cases[] = {
      {{3.8, 5.5, 8.0}, 20 * kDeg}, {{2.9, 4.0, 8.0}, 54 * kDeg}, {{4.6, 6.8, 13.0}, -125 * kDeg}};
  uint64_t seed = 21;
  for (const Case& c : cases) {
    const drivers::RangeScan scan = BoilerScan(world, c.p, c.yaw, seed++);
    LineExtractionStats stats;
    const std::vector<LineFeature> lines = ExtractLines(scan, LineExtractionOptions(), &stats);
    const Pose2D pose{c.p.head<2>(), c.yaw};
    for (sim::Wall w : walls) {
      const Eigen::Vector3d a3 = world.WallPoint(w, 0, c.p.z(), crest_m);
      const Eigen::Vector3d b3 = world.WallPoint(w, 1, c.p.z(), crest_m);
      const Truth t = TrueLine(a3.head<2>(), b3.head<2>(), pose);
      int matches = 0;
      for (const LineFeature& l : lines) {
        if (AngleDiff(l.alpha_rad, t.alpha_rad) > 10 * kDeg || std::abs(l.r_m - t.r_m) > 0.5)
          continue;
        ++matches;
        EXPECT_NEAR(l.r_m, t.r_m, 0.03) << sim::WallName(w) << " from " << c.p.transpose();
        EXPECT_LT(AngleDiff(l.alpha_rad, t.alpha_rad), 1 * kDeg) << sim::WallName(w);
        EXPECT_GT(l.point_count, 30) << sim::WallName(w);
      }
      EXPECT_EQ(matches, 1) << sim::WallName(w) << " from " << c.p.transpose() << " yaw "
                            << c.yaw / kDeg;
    }
  }
}

TEST(ParseLineExtractionOptionsTest, ReadsAGoodSection) {
  const std::string path = testing::WriteTempFile(
      "lines:\n"
      "  range_sigma_m: 0.02\n"
      "  breakpoint_min_surface_angle_deg: 12\n"
      "  split_distance_m: 0.07\n"
      "  edge_cut_points: 2\n"
      "  max_hole_fraction: 0.4\n"
      "  max_view_range_m: 12\n"
      "  max_view_incidence_deg: 60\n"
      "  merge_r_tolerance_m: 0.05\n"
      "  merge_alpha_tolerance_deg: 2\n"
      "  merge_gate_sigmas: 2.5\n"
      "  min_points: 20\n"
      "  min_length_m: 0.5\n");
  config::YamlChecker checker(path);
  const YAML::Node root = checker.Load();
  LineExtractionOptions o;
  ASSERT_TRUE(ParseLineExtractionOptions(root["lines"], &checker, &o)) << checker.errors();
  EXPECT_EQ(o.range_sigma_m, 0.02);
  EXPECT_NEAR(o.breakpoint_min_surface_angle_rad, 12 * kDeg, 1e-12);
  EXPECT_EQ(o.split_distance_m, 0.07);
  EXPECT_EQ(o.edge_cut_points, 2);
  EXPECT_EQ(o.max_hole_fraction, 0.4);
  EXPECT_EQ(o.max_view_range_m, 12);
  EXPECT_NEAR(o.max_view_incidence_rad, 60 * kDeg, 1e-12);
  EXPECT_EQ(o.merge_r_tolerance_m, 0.05);
  EXPECT_NEAR(o.merge_alpha_tolerance_rad, 2 * kDeg, 1e-12);
  EXPECT_EQ(o.merge_gate_sigmas, 2.5);
  EXPECT_EQ(o.min_points, 20);
  EXPECT_EQ(o.min_length_m, 0.5);
  // An empty map keeps the defaults.
  config::YamlChecker empty(testing::WriteTempFile("lines: {}\n"));
  LineExtractionOptions d;
  ASSERT_TRUE(ParseLineExtractionOptions(empty.Load()["lines"], &empty, &d)) << empty.errors();
  EXPECT_EQ(d.split_distance_m, LineExtractionOptions().split_distance_m);
}

TEST(ParseLineExtractionOptionsTest, UnknownKeyIsAnErrorWithItsLine) {
  const std::string path = testing::WriteTempFile(
      "lines:\n"
      "  split_distance_m: 0.07\n"
      "  split_distanse_m: 0.09\n");
  config::YamlChecker checker(path);
  const YAML::Node root = checker.Load();
  LineExtractionOptions o;
  EXPECT_FALSE(ParseLineExtractionOptions(root["lines"], &checker, &o));
  EXPECT_NE(checker.errors().find("split_distanse_m"), std::string::npos) << checker.errors();
  EXPECT_NE(checker.errors().find(":3"), std::string::npos) << checker.errors();
  EXPECT_EQ(o.split_distance_m, LineExtractionOptions().split_distance_m);  // unchanged
}

TEST(ParseLineExtractionOptionsTest, OutOfRangeValueIsAnError) {
  const std::string path = testing::WriteTempFile(
      "lines:\n"
      "  min_points: 5\n"
      "  max_hole_fraction: 1.5\n");
  config::YamlChecker checker(path);
  const YAML::Node root = checker.Load();
  LineExtractionOptions o;
  EXPECT_FALSE(ParseLineExtractionOptions(root["lines"], &checker, &o));
  EXPECT_NE(checker.errors().find("max_hole_fraction"), std::string::npos) << checker.errors();
  EXPECT_NE(checker.errors().find(":3"), std::string::npos) << checker.errors();
  EXPECT_EQ(o.min_points, LineExtractionOptions().min_points);  // nothing applied
  config::YamlChecker missing(testing::WriteTempFile("other: 1\n"));
  EXPECT_FALSE(ParseLineExtractionOptions(missing.Load()["lines"], &missing, &o));
  EXPECT_FALSE(missing.ok());
}

}  // namespace
}  // namespace kestrel::agent::slam
