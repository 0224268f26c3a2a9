#include "agent/slam/wall_landmark.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "agent/slam/testing/synthetic_scan.h"

namespace kestrel::agent::slam {
namespace {

using geometry::Pose2D;

Pose2D P(double x, double y, double yaw) { return testing::Pose(x, y, yaw); }

WallLandmark Wall(double r, double alpha, int v) {
  WallLandmark w;
  w.mean = Eigen::Vector2d(r, alpha);
  w.v = v;
  return w;
}

// h as a function of the stacked (r, α) and (x, y, ψ), with the angle made continuous around a
// reference so that central differences do not straddle the wrap.
Eigen::Vector2d H(const WallLandmark& w, const Pose2D& p, double alpha_ref) {
  Eigen::Vector2d z = PredictMeasurement(w, p);
  z.y() = alpha_ref + geometry::NormalizeAngle(z.y() - alpha_ref);
  return z;
}

void ExpectJacobiansMatchNumeric(const WallLandmark& w, const Pose2D& p) {
  const double e = 1e-6;
  const double ref = PredictMeasurement(w, p).y();
  Eigen::Matrix2d num_f;
  for (int c = 0; c < 2; ++c) {
    WallLandmark a = w, b = w;
    a.mean[c] += e;
    b.mean[c] -= e;
    num_f.col(c) = (H(a, p, ref) - H(b, p, ref)) / (2 * e);
  }
  Eigen::Matrix<double, 2, 3> num_x;
  for (int c = 0; c < 3; ++c) {
    Pose2D a = p, b = p;
    if (c < 2) {
      a.translation[c] += e;
      b.translation[c] -= e;
    } else {
      a.yaw_rad += e;
      b.yaw_rad -= e;
    }
    num_x.col(c) = (H(w, a, ref) - H(w, b, ref)) / (2 * e);
  }
  EXPECT_TRUE(MeasurementJacobianWall(w, p).isApprox(num_f, 1e-6))
      << MeasurementJacobianWall(w, p) << "\nvs\n"
      << num_f;
  EXPECT_LT((MeasurementJacobianPose(w, p) - num_x).norm(), 1e-6)
      << MeasurementJacobianPose(w, p) << "\nvs\n"
      << num_x;
}

TEST(WallLandmarkTest, JacobiansMatchCentralDifferencesAtIdentityNearItAndAtRandomStates) {
  ExpectJacobiansMatchNumeric(Wall(2.0, 0.3, 1), P(0, 0, 0));
  ExpectJacobiansMatchNumeric(Wall(2.0, 0.3, 1), P(1e-3, -2e-3, 1e-3));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 50; ++i) {
    const WallLandmark w = Wall(3 + 2 * u(rng), M_PI + M_PI * u(rng), u(rng) > 0 ? 1 : -1);
    ExpectJacobiansMatchNumeric(w, P(u(rng), u(rng), M_PI * u(rng)));
  }
}

TEST(WallLandmarkTest, AWallFromALineIsSeenAsThatLineAgainFromTheSamePose) {
  // Lines in all four quadrants of the body frame, from poses on both sides of the origin.
  for (const Pose2D& pose : {P(0.5, 0.2, 0.3), P(-4, 3, -2.5), P(10, -7, 3.0)}) {
    for (double phi = 0.1; phi < 2 * M_PI; phi += 0.7) {
      LineFeature line;
      line.r_m = 1.7;
      line.alpha_rad = phi;
      line.start_m = Eigen::Vector2d(1.7 * std::cos(phi), 1.7 * std::sin(phi));
      line.end_m = line.start_m + Eigen::Vector2d(-std::sin(phi), std::cos(phi));
      const WallLandmark wall = WallFromLine(line, pose, WallLandmarkOptions());
      EXPECT_GE(wall.mean.x(), 0);
      EXPECT_GE(wall.mean.y(), 0);
      EXPECT_LT(wall.mean.y(), 2 * M_PI);
      const Eigen::Vector2d z = PredictMeasurement(wall, pose);
      EXPECT_NEAR(z.x(), 1.7, 1e-9);
      EXPECT_NEAR(geometry::NormalizeAngle(z.y() - phi), 0, 1e-9);
      EXPECT_NEAR(wall.extent_max_m - wall.extent_min_m, 1.0, 1e-9);
    }
  }
}

TEST(WallLandmarkTest, TheSideOfTheOriginDecidesV) {
  // The wall x = 3 seen from (1, 0) looking along +x: the origin is on the robot's side.
  LineFeature line;
  line.r_m = 2;
  line.alpha_rad = 0;
  EXPECT_EQ(WallFromLine(line, P(1, 0, 0), WallLandmarkOptions()).v, 1);
  // The wall x = 3 seen from (5, 0) looking along −x: the origin is behind the wall.
  line.alpha_rad = 0;
  const WallLandmark behind = WallFromLine(line, P(5, 0, M_PI), WallLandmarkOptions());
  EXPECT_EQ(behind.v, -1);
  EXPECT_NEAR(behind.mean.x(), 3, 1e-9);
  EXPECT_NEAR(behind.mean.y(), 0, 1e-9);
}

TEST(WallLandmarkTest, InnovationWrapsTheAngle) {
  const Eigen::Vector2d nu = Innovation({1, 0.01}, {1, 2 * M_PI - 0.01});
  EXPECT_NEAR(nu.y(), 0.02, 1e-12);
}

TEST(WallLandmarkTest, NormalizeFlipsANegativeDistance) {
  WallLandmark w = Wall(-2, 0.5, 1);
  w.covariance << 1, 0.2, 0.2, 1;
  w.extent_min_m = -1;
  w.extent_max_m = 2;
  Normalize(&w);
  EXPECT_NEAR(w.mean.x(), 2, 1e-12);
  EXPECT_NEAR(w.mean.y(), 0.5 + M_PI, 1e-12);
  EXPECT_EQ(w.v, -1);
  EXPECT_NEAR(w.covariance(0, 1), -0.2, 1e-12);
  EXPECT_NEAR(w.extent_min_m, -2, 1e-12);
  EXPECT_NEAR(w.extent_max_m, 1, 1e-12);
}

}  // namespace
}  // namespace kestrel::agent::slam
