#include "agent/safety/range_ttc_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace kestrel::agent::safety {
namespace {

constexpr double kDt = 0.025;  // the laser's 40 Hz

Time At(int step) { return Seconds(step * kDt); }

TEST(RangeTtcFilterTest, ConvergesToTheClosingSpeedAndItsTtc) {
  RangeTtcFilter filter{RangeTtcFilterOptions{}};
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  const double v_true = -0.8;
  for (int k = 0; k <= 160; ++k) {  // 4 s from 6 m
    filter.Update(6.0 + v_true * k * kDt + noise(rng), At(k));
  }
  const double rho_true = 6.0 + v_true * 160 * kDt;
  EXPECT_NEAR(filter.v_rho_mps(), v_true, 0.05);
  EXPECT_NEAR(filter.rho_m(), rho_true, 0.02);
  EXPECT_NEAR(filter.ttc_s(), rho_true / -v_true, 0.05 * rho_true / -v_true);
}

TEST(RangeTtcFilterTest, StationaryTargetWithNoiseReadsNoClosingSpeed) {
  RangeTtcFilter filter{RangeTtcFilterOptions{}};
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.02);
  double worst = 0;
  for (int k = 0; k < 2400; ++k) {
    filter.Update(1.0 + noise(rng), At(k));
    if (k >= 40) worst = std::max(worst, std::abs(filter.v_rho_mps()));
  }
  EXPECT_LT(worst, 0.15);  // CollisionOptions::closing_speed_min_mps
}

TEST(RangeTtcFilterTest, JumpOfTheMinimumReinitialisesRhoWithoutAClosingSpeed) {
  RangeTtcFilter filter{RangeTtcFilterOptions{}};
  int k = 0;
  for (; k < 80; ++k) filter.Update(3.0, At(k));
  // Another object, 2 m nearer, becomes the sector's minimum.
  EXPECT_EQ(filter.Update(1.0, At(k++)), RangeTtcFilter::Outcome::kJumped);
  EXPECT_DOUBLE_EQ(filter.rho_m(), 1.0);
  EXPECT_NEAR(filter.v_rho_mps(), 0.0, 1e-6);
  for (int i = 0; i < 40; ++i, ++k) {
    EXPECT_EQ(filter.Update(1.0, At(k)), RangeTtcFilter::Outcome::kCorrected);
    EXPECT_NEAR(filter.v_rho_mps(), 0.0, 1e-6);
  }
  EXPECT_TRUE(std::isinf(filter.ttc_s()));
}

TEST(RangeTtcFilterTest, JumpKeepsTheClosingSpeedBounded) {
  RangeTtcFilterOptions options;
  RangeTtcFilter filter{options};
  int k = 0;
  for (; k < 120; ++k) filter.Update(5.0 - 1.0 * k * kDt, At(k));
  const double v_before = filter.v_rho_mps();
  EXPECT_NEAR(v_before, -1.0, 0.02);
  filter.Update(0.5, At(k));  // nearer object
  EXPECT_DOUBLE_EQ(filter.rho_m(), 0.5);
  EXPECT_NEAR(filter.v_rho_mps(), v_before, 1e-9);
  EXPECT_LE(std::abs(filter.v_rho_mps()), options.max_abs_v_rho_mps);
}

TEST(RangeTtcFilterTest, TimeToCollisionIsThePapersRatio) {
  EXPECT_DOUBLE_EQ(RangeTtcFilter::TimeToCollision(2.0, -0.5), 4.0);
  EXPECT_TRUE(std::isinf(RangeTtcFilter::TimeToCollision(2.0, 0.0)));
  EXPECT_TRUE(std::isinf(RangeTtcFilter::TimeToCollision(2.0, 0.3)));
  EXPECT_DOUBLE_EQ(RangeTtcFilter::TimeToCollision(-0.1, -1.0), 0.0);
}

TEST(RangeTtcFilterTest, RefusesNonFiniteAndOutOfOrderMeasurements) {
  RangeTtcFilter filter{RangeTtcFilterOptions{}};
  EXPECT_EQ(filter.Update(std::numeric_limits<double>::quiet_NaN(), At(0)),
            RangeTtcFilter::Outcome::kRejected);
  EXPECT_FALSE(filter.initialized());
  EXPECT_EQ(filter.Update(2.0, At(1)), RangeTtcFilter::Outcome::kStarted);
  EXPECT_EQ(filter.Update(2.0, At(1)), RangeTtcFilter::Outcome::kRejected);
  EXPECT_EQ(filter.Update(2.0, At(0)), RangeTtcFilter::Outcome::kRejected);
  EXPECT_EQ(filter.Update(std::numeric_limits<double>::infinity(), At(2)),
            RangeTtcFilter::Outcome::kRejected);
  EXPECT_EQ(filter.time(), At(1));
}

TEST(RangeTtcFilterTest, RestartsAfterAGap) {
  RangeTtcFilter filter{RangeTtcFilterOptions{}};
  for (int k = 0; k < 80; ++k) filter.Update(5.0 - k * kDt, At(k));
  EXPECT_LT(filter.v_rho_mps(), -0.9);
  EXPECT_EQ(filter.Update(1.0, At(79) + Seconds(1.0)), RangeTtcFilter::Outcome::kStarted);
  EXPECT_DOUBLE_EQ(filter.v_rho_mps(), 0.0);
}

TEST(RangeTtcFilterTest, PredictsRhoForward) {
  RangeTtcFilter filter{RangeTtcFilterOptions{}};
  for (int k = 0; k < 200; ++k) filter.Update(5.0 - 0.5 * k * kDt, At(k));
  EXPECT_NEAR(filter.RhoAt(At(199) + Seconds(0.2)), filter.rho_m() - 0.5 * 0.2, 1e-3);
  EXPECT_DOUBLE_EQ(filter.RhoAt(At(100)), filter.rho_m());
}

TEST(RangeTtcFilterTest, CovarianceStaysSymmetricPositiveDefinite) {
  RangeTtcFilter filter{RangeTtcFilterOptions{}};
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.03);
  for (int k = 0; k < 4000; ++k) {
    filter.Update(2.0 + 0.5 * std::sin(k * 0.01) + noise(rng), At(k));
    const Eigen::Matrix2d& p = filter.covariance();
    ASSERT_NEAR(p(0, 1), p(1, 0), 1e-15);
    ASSERT_GT(p(0, 0), 0.0);
    ASSERT_GT(p(0, 0) * p(1, 1) - p(0, 1) * p(1, 0), 0.0);
  }
}

}  // namespace
}  // namespace kestrel::agent::safety
