#include "shared/geometry/pose2d.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace kestrel::geometry {
namespace {

constexpr double kEps = 1e-9;

// True when a and b are the same angle, whatever multiple of 2 pi apart.
::testing::AssertionResult SameAngle(double a, double b, double eps = kEps) {
  const double d = std::remainder(a - b, 2 * M_PI);
  if (std::abs(d) <= eps) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << a << " and " << b << " differ by " << d << " rad";
}

::testing::AssertionResult IsNearly(const Pose2D& a, const Pose2D& b, double eps = kEps) {
  if ((a.translation - b.translation).norm() <= eps && SameAngle(a.yaw_rad, b.yaw_rad, eps)) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "(" << a.translation.transpose() << ", " << a.yaw_rad << ") vs ("
         << b.translation.transpose() << ", " << b.yaw_rad << ")";
}

Pose2D RandomPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> xy(-20, 20), yaw(-10, 10);
  return Pose2D{Eigen::Vector2d(xy(rng), xy(rng)), yaw(rng)};
}

TEST(NormalizeAngleTest, WrapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(NormalizeAngle(0), 0);
  EXPECT_DOUBLE_EQ(NormalizeAngle(0.5), 0.5);
  EXPECT_DOUBLE_EQ(NormalizeAngle(-0.5), -0.5);
  EXPECT_DOUBLE_EQ(NormalizeAngle(M_PI), M_PI);   // pi is in (-pi, pi]
  EXPECT_DOUBLE_EQ(NormalizeAngle(-M_PI), M_PI);  // -pi is not
  EXPECT_DOUBLE_EQ(NormalizeAngle(3 * M_PI), M_PI);
  EXPECT_DOUBLE_EQ(NormalizeAngle(-3 * M_PI), M_PI);
  EXPECT_NEAR(NormalizeAngle(2 * M_PI), 0, kEps);
  EXPECT_NEAR(NormalizeAngle(7.0), 7.0 - 2 * M_PI, kEps);
  EXPECT_NEAR(NormalizeAngle(-7.0), -7.0 + 2 * M_PI, kEps);
  EXPECT_NEAR(NormalizeAngle(M_PI + 0.1), -M_PI + 0.1, kEps);
  EXPECT_NEAR(NormalizeAngle(-M_PI - 0.1), M_PI - 0.1, kEps);
}

TEST(NormalizeAngleTest, KeepsTheAngleAtRandom) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> angle(-1000, 1000);
  for (int i = 0; i < 10000; ++i) {
    const double a = angle(rng);
    const double n = NormalizeAngle(a);
    ASSERT_GT(n, -M_PI) << a;
    ASSERT_LE(n, M_PI) << a;
    ASSERT_TRUE(SameAngle(n, a, 1e-9)) << a;
  }
}

TEST(Pose2DTest, MapsPointsFromChildToParent) {
  const Pose2D parent_T_child{Eigen::Vector2d(1, 2), M_PI / 2};
  const Eigen::Vector2d p = parent_T_child * Eigen::Vector2d(1, 0);
  EXPECT_NEAR(p.x(), 1, kEps);
  EXPECT_NEAR(p.y(), 3, kEps);
  const Eigen::Vector2d q = parent_T_child * Eigen::Vector2d(0, 1);
  EXPECT_NEAR(q.x(), 0, kEps);
  EXPECT_NEAR(q.y(), 2, kEps);
}

TEST(Pose2DTest, ComposesAsExpected) {
  const Pose2D a{Eigen::Vector2d(1, 0), M_PI / 2};
  const Pose2D b{Eigen::Vector2d(2, 0), M_PI / 2};
  EXPECT_TRUE(IsNearly(a * b, Pose2D{Eigen::Vector2d(1, 2), M_PI}));
}

TEST(Pose2DTest, InverseAndIdentityAtRandomPoses) {
  std::mt19937 rng(2);
  const Pose2D identity;
  for (int i = 0; i < 1000; ++i) {
    const Pose2D a = RandomPose(rng), b = RandomPose(rng), c = RandomPose(rng);
    ASSERT_TRUE(IsNearly(a * a.Inverse(), identity, 1e-9));
    ASSERT_TRUE(IsNearly(a.Inverse() * a, identity, 1e-9));
    ASSERT_TRUE(IsNearly(a * identity, a, 1e-12));
    ASSERT_TRUE(IsNearly(identity * a, a, 1e-12));
    ASSERT_TRUE(IsNearly((a * b) * c, a * (b * c), 1e-9));
    ASSERT_TRUE(IsNearly((a * b).Inverse(), b.Inverse() * a.Inverse(), 1e-9));
    ASSERT_TRUE(IsNearly(a.Inverse().Inverse(), a, 1e-9));
    const Eigen::Vector2d p(5 * std::sin(i), 3 * std::cos(i));
    ASSERT_LE(((a * b) * p - a * (b * p)).norm(), 1e-9);
    ASSERT_LE((a.Inverse() * (a * p) - p).norm(), 1e-9);
    ASSERT_GT((a * b).yaw_rad, -M_PI);
    ASSERT_LE((a * b).yaw_rad, M_PI);
  }
}

TEST(RaySegmentDistanceTest, HitsASegmentAhead) {
  const Segment2D wall{Eigen::Vector2d(2, -1), Eigen::Vector2d(2, 1)};
  auto d = RaySegmentDistance(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), wall);
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR(*d, 2, kEps);
  // At 45 degrees the same wall is sqrt(2) * 2 away and hit at its end point.
  d = RaySegmentDistance(Eigen::Vector2d(0, -1), Eigen::Vector2d(1, 1).normalized(), wall);
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR(*d, 2 * std::sqrt(2.0), kEps);
  // Both end points count as hits.
  EXPECT_TRUE(RaySegmentDistance(Eigen::Vector2d(0, 1), Eigen::Vector2d(1, 0), wall).has_value());
  EXPECT_TRUE(RaySegmentDistance(Eigen::Vector2d(0, -1), Eigen::Vector2d(1, 0), wall).has_value());
  // Starting on the segment: distance zero.
  d = RaySegmentDistance(Eigen::Vector2d(2, 0), Eigen::Vector2d(1, 0), wall);
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR(*d, 0, kEps);
}

TEST(RaySegmentDistanceTest, MatchesAnOffsetObliqueGeometry) {
  // Ray from (1, 1) along +y meets the segment y = x + 2 (from (-1, 1) to (3, 5)) at (1, 3).
  const Segment2D s{Eigen::Vector2d(-1, 1), Eigen::Vector2d(3, 5)};
  auto d = RaySegmentDistance(Eigen::Vector2d(1, 1), Eigen::Vector2d(0, 1), s);
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR(*d, 2, kEps);
}

TEST(RaySegmentDistanceTest, MissesBesideBehindAndParallel) {
  const Segment2D wall{Eigen::Vector2d(2, -1), Eigen::Vector2d(2, 1)};
  EXPECT_FALSE(
      RaySegmentDistance(Eigen::Vector2d(0, 1.01), Eigen::Vector2d(1, 0), wall));  // beside
  EXPECT_FALSE(RaySegmentDistance(Eigen::Vector2d(0, -1.01), Eigen::Vector2d(1, 0), wall));
  EXPECT_FALSE(RaySegmentDistance(Eigen::Vector2d(0, 0), Eigen::Vector2d(-1, 0), wall));  // behind
  EXPECT_FALSE(
      RaySegmentDistance(Eigen::Vector2d(3, 0), Eigen::Vector2d(1, 0), wall));  // passed it
  EXPECT_FALSE(RaySegmentDistance(Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 1), wall));  // parallel
  const Segment2D along{Eigen::Vector2d(1, 0), Eigen::Vector2d(3, 0)};
  EXPECT_FALSE(
      RaySegmentDistance(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), along));  // collinear
}

TEST(RaySegmentDistanceTest, AgreesWithPointDistanceAtRandom) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-5, 5), angle(-M_PI, M_PI);
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    const Segment2D s{Eigen::Vector2d(u(rng), u(rng)), Eigen::Vector2d(u(rng), u(rng))};
    const Eigen::Vector2d origin(u(rng), u(rng));
    const double a = angle(rng);
    const Eigen::Vector2d dir(std::cos(a), std::sin(a));
    if (auto d = RaySegmentDistance(origin, dir, s)) {
      ++hits;
      ASSERT_GE(*d, 0);
      ASSERT_LE(PointSegmentDistance(origin + *d * dir, s), 1e-9);  // the hit lies on the segment
    }
  }
  EXPECT_GT(hits, 100);
}

TEST(PointSegmentDistanceTest, MeasuresToTheClosestPoint) {
  const Segment2D s{Eigen::Vector2d(0, 0), Eigen::Vector2d(4, 0)};
  EXPECT_NEAR(PointSegmentDistance(Eigen::Vector2d(2, 3), s), 3, kEps);  // foot inside
  EXPECT_NEAR(PointSegmentDistance(Eigen::Vector2d(2, -1.5), s), 1.5, kEps);
  EXPECT_NEAR(PointSegmentDistance(Eigen::Vector2d(-3, 4), s), 5, kEps);  // beyond a
  EXPECT_NEAR(PointSegmentDistance(Eigen::Vector2d(7, 4), s), 5, kEps);   // beyond b
  EXPECT_NEAR(PointSegmentDistance(Eigen::Vector2d(1, 0), s), 0, kEps);   // on it
  const Segment2D point{Eigen::Vector2d(1, 1), Eigen::Vector2d(1, 1)};
  EXPECT_NEAR(PointSegmentDistance(Eigen::Vector2d(4, 5), point), 5, kEps);  // degenerate
}

}  // namespace
}  // namespace kestrel::geometry
