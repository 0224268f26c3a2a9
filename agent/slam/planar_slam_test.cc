#include "agent/slam/planar_slam.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>

#include "agent/slam/testing/synthetic_scan.h"
#include "shared/config/yaml_checker.h"

namespace kestrel::agent::slam {
namespace {

using geometry::Pose2D;

Pose2D P(double x, double y, double yaw) { return testing::Pose(x, y, yaw); }

std::vector<geometry::Segment2D> World() {
  std::vector<geometry::Segment2D> w = testing::Room(-3, -2, 7, 5);
  // A partition and two boxes make the room asymmetric.
  w.push_back({{2, 5}, {2, 2.5}});
  for (const auto& s : testing::Room(4, -1, 4.6, -0.4)) w.push_back(s);
  for (const auto& s : testing::Room(-1.5, 2.5, -0.9, 3.2)) w.push_back(s);
  return w;
}

// A loop around the room, as truth poses 0.1 s apart.
std::vector<Pose2D> Loop() {
  std::vector<Pose2D> path;
  for (int i = 0; i <= 200; ++i) {
    const double a = 2 * M_PI * i / 200.0;
    path.push_back(P(2 + 2.5 * std::cos(a), 1.2 + 1.2 * std::sin(a), a + M_PI / 2));
  }
  return path;
}

drivers::RangeScan HokuyoScan(const Pose2D& pose, std::mt19937_64* rng) {
  testing::ScanGeometry g;
  g.beams = 1081;
  g.angle_min_rad = -0.75 * M_PI;
  g.angle_increment_rad = 1.5 * M_PI / 1080;
  return testing::Scan(World(), pose, g, 0.015, rng);
}

struct RunResult {
  double max_error_m = 0, max_error_rad = 0;
  Pose2D last;
};

RunResult Fly(const PlanarSlamOptions& options, uint64_t seed, bool odometry) {
  PlanarSlam slam(options, seed);
  std::mt19937_64 rng(seed + 100);
  std::normal_distribution<double> n(0, 1);
  const std::vector<Pose2D> path = Loop();
  RunResult out;
  for (size_t i = 0; i < path.size(); ++i) {
    MotionPrior prior = UnknownMotion(0.1, 2.0, 2.0);
    if (odometry && i > 0) {
      prior.delta = path[i - 1].Inverse() * path[i];
      prior.delta.translation += Eigen::Vector2d(0.01 * n(rng), 0.01 * n(rng));
      prior.delta.yaw_rad += 0.005 * n(rng);
      prior.covariance = Eigen::Vector3d(1e-4, 1e-4, 2.5e-5).asDiagonal();
    }
    const SlamUpdate u = slam.Update(HokuyoScan(path[i], &rng), prior);
    EXPECT_TRUE(u.used);
    // The map's frame is the first pose's.
    const Pose2D truth = path[0].Inverse() * path[i];
    out.max_error_m =
        std::max(out.max_error_m, (u.world_T_body.translation - truth.translation).norm());
    out.max_error_rad =
        std::max(out.max_error_rad,
                 std::abs(geometry::NormalizeAngle(u.world_T_body.yaw_rad - truth.yaw_rad)));
    out.last = u.world_T_body;
  }
  return out;
}

TEST(PlanarSlamTest, ScanMatchProposalFollowsALoopFromScansAlone) {
  PlanarSlamOptions o;
  o.particles = 10;
  const RunResult r = Fly(o, 1, /*odometry=*/false);
  EXPECT_LT(r.max_error_m, 0.05);
  EXPECT_LT(r.max_error_rad, 0.02);
}

TEST(PlanarSlamTest, WallLineProposalFollowsALoopWithOdometry) {
  PlanarSlamOptions o;
  o.particles = 10;
  o.proposal = Proposal::kImu;
  const RunResult r = Fly(o, 2, /*odometry=*/true);
  EXPECT_LT(r.max_error_m, 0.05);
  EXPECT_LT(r.max_error_rad, 0.02);
}

TEST(PlanarSlamTest, TheSameSeedGivesTheSameTrajectory) {
  PlanarSlamOptions o;
  o.particles = 5;
  const RunResult a = Fly(o, 9, false), b = Fly(o, 9, false);
  EXPECT_EQ(a.last.translation, b.last.translation);
  EXPECT_EQ(a.last.yaw_rad, b.last.yaw_rad);
}

TEST(PlanarSlamTest, AnEmptyScanIsReportedNotUsed) {
  PlanarSlam slam(PlanarSlamOptions(), 1);
  std::mt19937_64 rng(1);
  slam.Update(HokuyoScan(P(0, 0, 0), &rng), MotionPrior());
  drivers::RangeScan empty = HokuyoScan(P(0, 0, 0), &rng);
  for (float& r : empty.ranges_m) r = std::numeric_limits<float>::quiet_NaN();
  const SlamUpdate u = slam.Update(empty, MotionPrior());
  EXPECT_FALSE(u.used);
  EXPECT_NE(u.health.state, LocalizationState::kOk);
  EXPECT_NE(u.health.reason.find("valid beams"), std::string::npos);
  MotionPrior bad;
  bad.delta.yaw_rad = std::nan("");
  EXPECT_FALSE(slam.Update(HokuyoScan(P(0, 0, 0), &rng), bad).used);
  EXPECT_TRUE(slam.last().world_T_body.translation.allFinite());
}

TEST(PlanarSlamTest, NanAndOutOfRangeBeamsAreIgnored) {
  PlanarSlamOptions o;
  o.particles = 5;
  PlanarSlam slam(o, 3);
  std::mt19937_64 rng(3);
  const std::vector<Pose2D> path = Loop();
  for (size_t i = 0; i < 40; ++i) {
    drivers::RangeScan s = HokuyoScan(path[i], &rng);
    for (size_t b = 0; b < s.ranges_m.size(); b += 7) s.ranges_m[b] = std::nan("");
    for (size_t b = 3; b < s.ranges_m.size(); b += 11) s.ranges_m[b] = -1.f;
    for (size_t b = 5; b < s.ranges_m.size(); b += 13) s.ranges_m[b] = 1e6f;
    const SlamUpdate u = slam.Update(s, UnknownMotion(0.1, 2.0, 2.0));
    const Pose2D truth = path[0].Inverse() * path[i];
    EXPECT_LT((u.world_T_body.translation - truth.translation).norm(), 0.05) << i;
  }
}

// A corridor 2 m wide along x with doorways on both sides and an end wall 20 m away; beyond 80° of
// incidence the laser gets no return (as the twin's), so the side walls are seen only to a few
// metres ahead, and what lies ahead enters the map as the vehicle advances.
std::vector<geometry::Segment2D> Corridor() {
  std::vector<geometry::Segment2D> w = {{{0, -1}, {0, 1}}, {{20, -1}, {20, 1}}};
  for (double x = 0; x < 20; x += 4) {
    w.push_back({{x, -1}, {x + 2.5, -1}});
    w.push_back({{x + 1.5, 1}, {x + 3.5, 1}});
  }
  for (double x = 2.5; x < 20; x += 4) {  // the rooms behind the doorways
    for (const auto& s : testing::Room(x, -4, x + 1.5, -1)) w.push_back(s);
  }
  return w;
}

drivers::RangeScan CorridorScan(const Pose2D& pose, std::mt19937_64* rng) {
  testing::ScanGeometry g;
  g.beams = 1081;
  g.angle_min_rad = -0.75 * M_PI;
  g.angle_increment_rad = 1.5 * M_PI / 1080;
  drivers::RangeScan s = testing::Scan(Corridor(), pose, g, 0.015, rng);
  const double cos_max_incidence = std::cos(80 * M_PI / 180);
  for (size_t i = 0; i < s.ranges_m.size(); ++i) {
    const double a =
        pose.yaw_rad + g.angle_min_rad + static_cast<double>(i) * g.angle_increment_rad;
    const Eigen::Vector2d p =
        pose.translation + s.ranges_m[i] * Eigen::Vector2d(std::cos(a), std::sin(a));
    // Every wall is axis-aligned: one along x is met with cos(incidence) = |sin a|.
    const bool along_x = std::abs(std::abs(p.y()) - 1) < 0.1 || std::abs(p.y() + 4) < 0.1;
    if ((along_x ? std::abs(std::sin(a)) : std::abs(std::cos(a))) < cos_max_incidence)
      s.ranges_m[i] = std::numeric_limits<float>::quiet_NaN();
  }
  return s;
}

TEST(PlanarSlamTest, AlongACorridorTheMotionIsKept) {
  // Flown straight along the corridor at 0.5 m/s, 40 scans a second, with the vehicle's prior
  // (the motion with a centimetre's noise): the estimate must neither run ahead nor fall behind.
  PlanarSlamOptions o;
  o.particles = 10;
  PlanarSlam slam(o, 4);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0, 1);
  const double step_m = 0.5 / 40;
  Pose2D truth = P(1, 0, 0), previous = truth;
  SlamUpdate u;
  for (int i = 0; truth.translation.x() < 9; ++i) {
    MotionPrior prior;
    const double sigma_m = 0.01 + 0.2 * step_m;
    prior.delta = previous.Inverse() * truth;
    prior.delta.translation += 0.3 * sigma_m * Eigen::Vector2d(n(rng), n(rng));
    prior.covariance = Eigen::Vector3d(sigma_m * sigma_m, sigma_m * sigma_m, 5e-5).asDiagonal();
    u = slam.Update(CorridorScan(truth, &rng), prior);
    ASSERT_TRUE(u.used) << i;
    previous = truth;
    truth.translation.x() += step_m;
  }
  const Pose2D expected = P(1, 0, 0).Inverse() * previous;
  const double travelled_m = expected.translation.x();
  EXPECT_GT(travelled_m, 7.9);
  // The twin's flight lost 2 % along its corridor: here less than 0.3 %.
  EXPECT_NEAR(u.world_T_body.translation.x(), travelled_m, 0.003 * travelled_m);
  EXPECT_NEAR(u.world_T_body.translation.y(), 0, 0.03);
}

// Through a narrow doorway into a room the map has not seen, scans a metre and 3.5 s apart and no
// inertial prior (the Intel log's scan 761): the map explains almost nothing of the room, and the
// still prior alone would leave the estimate at the door. The last scans, which saw the room
// through the door, measure the motion.
double DoorwayError(int recent_scans) {
  PlanarSlamOptions o;
  o.particles = 10;
  o.recent_scans = recent_scans;
  PlanarSlam slam(o, 3);
  std::mt19937_64 rng(4);
  testing::ScanGeometry g;  // the Intel log's SICK: 180 beams, 1° apart
  g.beams = 180;
  g.angle_min_rad = -M_PI / 2;
  g.angle_increment_rad = M_PI / 180;
  // A hall (x < 0), a 1 m wide, 4 m long passage, a furnished room beyond it, of which the hall
  // sees only a strip of the far wall through the passage.
  std::vector<geometry::Segment2D> world = {
      {{-6, -3}, {0, -3}},  {{0, -3}, {0, -0.5}}, {{0, -0.5}, {4, -0.5}}, {{4, -0.5}, {4, -4}},
      {{4, -4}, {10, -4}},  {{10, -4}, {10, 4}},  {{10, 4}, {4, 4}},      {{4, 4}, {4, 0.5}},
      {{4, 0.5}, {0, 0.5}}, {{0, 0.5}, {0, 3}},   {{0, 3}, {-6, 3}},      {{-6, 3}, {-6, -3}}};
  for (const auto& box : {testing::Room(6, -2.5, 7, -1.8), testing::Room(7.5, 1.5, 8.5, 2.2),
                          testing::Room(5.2, 2.6, 5.8, 3.4)})
    world.insert(world.end(), box.begin(), box.end());
  // Chairs' legs: beams through the passage pass between them and clear the cells their
  // returns later fall in, so that the map's free space argues against the true pose.
  for (double x = 5.5; x < 9; x += 0.6) {
    for (double y : {-1.2, -0.8, 0.8, 1.2}) {
      const auto leg = testing::Room(x, y, x + 0.05, y + 0.05);
      world.insert(world.end(), leg.begin(), leg.end());
    }
  }
  // Turning on the spot in the hall to map it (15° a scan), then through the passage, 1 m a scan.
  std::vector<Pose2D> path;
  for (int i = 0; i <= 12; ++i) path.push_back(P(-2, 0, M_PI / 2 - i * M_PI / 12));
  for (int i = 1; i <= 6; ++i) path.push_back(P(-2, 0, -M_PI / 2 + i * M_PI / 12));
  for (double x = -1; x <= 7.01; x += 1) path.push_back(P(x, 0, 0));
  double error = 0;
  for (size_t i = 0; i < path.size(); ++i) {
    const MotionPrior prior = UnknownMotion(3.5, 1.0, M_PI / 3);
    const SlamUpdate u = slam.Update(testing::Scan(world, path[i], g, 0.01, &rng), prior);
    const Pose2D truth = path[0].Inverse() * path[i];
    error = std::max(error, (u.world_T_body.translation - truth.translation).norm());
  }
  return error;
}

TEST(PlanarSlamTest, ARoomEnteredForTheFirstTimeIsTrackedByTheRecentScans) {
  const double with_recent = DoorwayError(3);
  const double prior_only = DoorwayError(0);
  std::printf("doorway: worst error %.3f m with the recent scans, %.3f m with the prior alone\n",
              with_recent, prior_only);
  EXPECT_LT(with_recent, 0.1);
  EXPECT_GT(prior_only, 0.5);  // the case is a real one: without the fallback it is lost
}

// Two floors of different plan, one above the other: the vehicle hovers on the lower, climbs to
// the upper, and comes back down. With a map per altitude band the lower floor's map is still
// there on return; with one map it was rewritten with the upper floor's walls.
double ReturnScore(double layer_height_m, int* layers) {
  PlanarSlamOptions o;
  o.particles = 5;
  o.layer_height_m = layer_height_m;
  PlanarSlam slam(o, 9);
  std::mt19937_64 rng(10);
  testing::ScanGeometry g;
  g.beams = 1081;
  g.angle_min_rad = -0.75 * M_PI;
  g.angle_increment_rad = 1.5 * M_PI / 1080;
  // The same outer walls, other partitions.
  std::vector<geometry::Segment2D> upper = testing::Room(-3, -2, 7, 5);
  upper.push_back({{-1, -2}, {-1, 1.5}});
  upper.push_back({{4.5, 5}, {4.5, 1}});
  upper.push_back({{1, 1.5}, {3, 1.5}});
  // Back and forth along 1 m at 2 cm a scan, so that each floor's map is written many times.
  auto pose_at = [](int i) { return P(0.02 * std::abs((i % 100) - 50), 0, 0); };
  auto fly = [&](const std::vector<geometry::Segment2D>& world, double altitude_m, int from,
                 int scans) {
    SlamUpdate u;
    for (int i = from; i < from + scans; ++i) {
      MotionPrior prior;
      prior.delta = pose_at(i - 1).Inverse() * pose_at(i);
      prior.covariance = Eigen::Vector3d(1e-4, 1e-4, 1e-5).asDiagonal();
      u = slam.Update(testing::Scan(world, pose_at(i), g, 0.015, &rng), prior, altitude_m);
    }
    return u;
  };
  fly(World(), 1.0, 1, 200);
  fly(upper, 4.0, 201, 200);
  const SlamUpdate back = fly(World(), 1.0, 401, 1);
  *layers = slam.layers();
  return back.health.scan_match_score;
}

TEST(PlanarSlamTest, EachFloorKeepsItsMap) {
  int layers = 0, one = 0;
  const double layered = ReturnScore(1.5, &layers);
  const double single = ReturnScore(0, &one);
  EXPECT_EQ(layers, 2);
  EXPECT_EQ(one, 1);
  // Measured: 0.878 with a map per band, 0.759 with one (the upper floor's scans cleared the lower
  // floor's partition).
  EXPECT_GT(layered, 0.8);
  EXPECT_GT(layered, single + 0.08);
}

TEST(PlanarSlamTest, OptionsParseAndRejectUnknownKeys) {
  const YAML::Node good = YAML::Load(
      "slam: {particles: 12, proposal: imu, refresh_after_scans: 0, layer_height_m: 2, "
      "recent_scans: 5, recent_min_score: 0.15, "
      "matcher: {max_search_deg: 30, "
      "converged_step_m: 0.002, converged_step_deg: 0.1, search_free_penalty: 0.5, "
      "search_sigma_m: 0.1, search_normal_bins: 8}, grid: {max_grazing_gap_m: 0.5}}");
  config::YamlChecker c("test.yaml");
  PlanarSlamOptions o;
  ASSERT_TRUE(ParsePlanarSlamOptions(good["slam"], &c, &o)) << c.errors();
  EXPECT_EQ(o.particles, 12);
  EXPECT_EQ(o.proposal, Proposal::kImu);
  EXPECT_EQ(o.refresh_after_scans, 0);
  EXPECT_DOUBLE_EQ(o.layer_height_m, 2);
  EXPECT_NEAR(o.matcher.max_search_rad, M_PI / 6, 1e-12);
  EXPECT_DOUBLE_EQ(o.matcher.converged_step_m, 0.002);
  EXPECT_NEAR(o.matcher.converged_step_rad, 0.1 * M_PI / 180, 1e-12);
  EXPECT_DOUBLE_EQ(o.matcher.search_free_penalty, 0.5);
  EXPECT_DOUBLE_EQ(o.matcher.search_sigma_m, 0.1);
  EXPECT_DOUBLE_EQ(o.grid.max_grazing_gap_m, 0.5);
  EXPECT_EQ(o.matcher.search_normal_bins, 8);
  EXPECT_EQ(o.recent_scans, 5);
  EXPECT_DOUBLE_EQ(o.recent_min_score, 0.15);
  const YAML::Node bad = YAML::Load("slam: {particle: 12}");
  config::YamlChecker c2("test.yaml");
  PlanarSlamOptions o2;
  EXPECT_FALSE(ParsePlanarSlamOptions(bad["slam"], &c2, &o2));
  EXPECT_NE(c2.errors().find("particle"), std::string::npos);
  EXPECT_EQ(o2.particles, PlanarSlamOptions().particles);
}

}  // namespace
}  // namespace kestrel::agent::slam
