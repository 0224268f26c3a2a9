#include "agent/slam/velocity_ekf.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <functional>
#include <random>

namespace kestrel::agent::slam {
namespace {

constexpr double kSlamPositionNoiseM = 0.01;
constexpr double kSlamHeadingNoiseRad = 0.0087;  // 0.5°
constexpr double kSlamRateHz = 40;

double Wrap(double a) {
  a = std::remainder(a, 2 * M_PI);
  return a <= -M_PI ? a + 2 * M_PI : a;
}

geometry::Pose2D MakePose(double x, double y, double yaw) {
  geometry::Pose2D p;
  p.translation = Eigen::Vector2d(x, y);
  p.yaw_rad = yaw;
  return p;
}

Eigen::Matrix3d SlamCovariance() {
  return Eigen::Vector3d(kSlamPositionNoiseM * kSlamPositionNoiseM,
                         kSlamPositionNoiseM * kSlamPositionNoiseM,
                         kSlamHeadingNoiseRad * kSlamHeadingNoiseRad)
      .asDiagonal();
}

bool SymmetricPositiveDefinite(const Matrix5d& p) {
  if (!p.isApprox(p.transpose(), 1e-12)) return false;
  Eigen::SelfAdjointEigenSolver<Matrix5d> es(p);
  return es.eigenvalues().minCoeff() > 0;
}

struct RunStats {
  double rms_error_mps = 0;
  double max_window_error_mps = 0;  // largest error of the 1 s mean of the estimate
  double max_heading_error_rad = 0;
  bool always_spd = true;
};

// Flies a constant body velocity at a constant yaw rate (a circle; a straight line at zero rate)
// and corrects the filter with noisy SLAM poses; statistics over everything after settle_s.
RunStats Fly(const Eigen::Vector2d& v_body, double yaw_rate_rad_s, double yaw0_rad,
             double duration_s, double settle_s, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  VelocityEkf ekf{VelocityEkfOptions{}};
  EXPECT_TRUE(ekf.Initialize(MakePose(0, 0, yaw0_rad), Time(0)));
  Eigen::Vector2d p(0, 0);
  double yaw = yaw0_rad;
  const double dt = 1 / kSlamRateHz;
  const int substeps = 10;
  RunStats stats;
  double sum_sq = 0;
  int count = 0;
  std::vector<Eigen::Vector2d> window;
  const int window_n = static_cast<int>(kSlamRateHz);
  for (int k = 1; k * dt <= duration_s; ++k) {
    // Exact integration of the truth in small steps.
    for (int s = 0; s < substeps; ++s) {
      const double h = dt / substeps;
      const double mid_yaw = yaw + 0.5 * yaw_rate_rad_s * h;
      p += Eigen::Rotation2Dd(mid_yaw) * v_body * h;
      yaw += yaw_rate_rad_s * h;
    }
    const Time now = Seconds(k * dt);
    const geometry::Pose2D measured =
        MakePose(p.x() + kSlamPositionNoiseM * n(rng), p.y() + kSlamPositionNoiseM * n(rng),
                 Wrap(yaw + kSlamHeadingNoiseRad * n(rng)));
    EXPECT_TRUE(ekf.Correct(measured, SlamCovariance(), now));
    if (!SymmetricPositiveDefinite(ekf.covariance())) stats.always_spd = false;
    EXPECT_TRUE(ekf.state().allFinite());
    if (k * dt < settle_s) continue;
    const Eigen::Vector2d e = ekf.velocity_body_mps() - v_body;
    sum_sq += e.squaredNorm();
    ++count;
    window.push_back(e);
    if (static_cast<int>(window.size()) > window_n) window.erase(window.begin());
    if (static_cast<int>(window.size()) == window_n) {
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (const auto& w : window) mean += w / window_n;
      stats.max_window_error_mps = std::max(stats.max_window_error_mps, mean.norm());
    }
    stats.max_heading_error_rad =
        std::max(stats.max_heading_error_rad, std::abs(Wrap(ekf.pose().yaw_rad - yaw)));
    EXPECT_GT(ekf.pose().yaw_rad, -M_PI - 1e-12);
    EXPECT_LE(ekf.pose().yaw_rad, M_PI + 1e-12);
  }
  stats.rms_error_mps = std::sqrt(sum_sq / count);
  return stats;
}

TEST(VelocityEkfTest, StraightLineRecoversBodyVelocity) {
  const RunStats s = Fly(Eigen::Vector2d(0.8, -0.2), 0, 0.3, 30, 5, 1);
  EXPECT_LT(s.rms_error_mps, 0.03);
  EXPECT_LT(s.max_window_error_mps, 0.03);
  EXPECT_TRUE(s.always_spd);
}

TEST(VelocityEkfTest, CircleRecoversBodyVelocityAcrossTheHeadingWrap) {
  // 0.5 m/s forward and 0.1 m/s left while turning at 0.25 rad/s: heading crosses ±pi ~once a lap.
  const RunStats s = Fly(Eigen::Vector2d(0.5, 0.1), 0.25, 3.0, 60, 5, 2);
  EXPECT_LT(s.rms_error_mps, 0.03);
  EXPECT_LT(s.max_window_error_mps, 0.03);
  EXPECT_LT(s.max_heading_error_rad, 0.04);  // 4.6 sigma of one SLAM heading
  EXPECT_TRUE(s.always_spd);
}

TEST(VelocityEkfTest, StraightLineAlongTheHeadingWrap) {
  // Heading pi: the noisy measured heading flips between +pi and -pi every few samples.
  const RunStats s = Fly(Eigen::Vector2d(0.6, 0), 0, M_PI, 20, 5, 3);
  EXPECT_LT(s.rms_error_mps, 0.03);
  EXPECT_LT(s.max_heading_error_rad, 0.04);  // 4.6 sigma of one SLAM heading
  EXPECT_TRUE(s.always_spd);
}

TEST(VelocityEkfTest, WorldVelocityIsTheRotatedBodyVelocity) {
  VelocityEkf ekf{VelocityEkfOptions{}};
  ASSERT_TRUE(ekf.Initialize(MakePose(0, 0, M_PI / 2), Time(0)));
  // Fly +y in the world (forward at heading pi/2) at 1 m/s.
  for (int k = 1; k <= 400; ++k) {
    ASSERT_TRUE(ekf.Correct(MakePose(0, k / kSlamRateHz, M_PI / 2), SlamCovariance(),
                            Seconds(k / kSlamRateHz)));
  }
  EXPECT_NEAR(ekf.velocity_body_mps().x(), 1, 0.01);
  EXPECT_NEAR(ekf.velocity_body_mps().y(), 0, 0.01);
  EXPECT_NEAR(ekf.velocity_world_mps().x(), 0, 0.01);
  EXPECT_NEAR(ekf.velocity_world_mps().y(), 1, 0.01);
}

Matrix5d NumericJacobian(const std::function<Vector5d(const Vector5d&)>& f, const Vector5d& x) {
  Matrix5d j;
  const double h = 1e-6;
  for (int i = 0; i < 5; ++i) {
    Vector5d d = Vector5d::Zero();
    d[i] = h;
    j.col(i) = (f(x + d) - f(x - d)) / (2 * h);
  }
  return j;
}

TEST(VelocityEkfTest, PredictionJacobianMatchesNumeric) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vector5d> states = {Vector5d::Zero(),
                                  (Vector5d() << 1e-3, -2e-3, 1e-3, 2e-3, -1e-3).finished()};
  for (int i = 0; i < 20; ++i) {
    Vector5d s;
    s << 10 * u(rng), 10 * u(rng), M_PI * u(rng), 2 * u(rng), 2 * u(rng);
    states.push_back(s);
  }
  for (const double dt : {0.025, 0.1, 1.0}) {
    for (const Vector5d& s : states) {
      const Matrix5d analytic = VelocityEkf::PredictionJacobian(s, dt);
      const Matrix5d numeric =
          NumericJacobian([dt](const Vector5d& x) { return VelocityEkf::PredictState(x, dt); }, s);
      EXPECT_LT((analytic - numeric).cwiseAbs().maxCoeff(), 1e-8)
          << "state " << s.transpose() << " dt " << dt;
    }
  }
}

TEST(VelocityEkfTest, PredictionUsesTheBodyToWorldRotation) {
  // Heading pi/2, body velocity (0, 1) (left) is world -x; the paper's typo would give -y too.
  Vector5d s;
  s << 0, 0, M_PI / 2, 0, 1;
  const Vector5d out = VelocityEkf::PredictState(s, 1);
  EXPECT_NEAR(out[0], -1, 1e-12);
  EXPECT_NEAR(out[1], 0, 1e-12);
  s << 0, 0, M_PI / 2, 1, 0;
  const Vector5d out2 = VelocityEkf::PredictState(s, 1);
  EXPECT_NEAR(out2[0], 0, 1e-12);
  EXPECT_NEAR(out2[1], 1, 1e-12);
}

TEST(VelocityEkfTest, ProcessNoiseScalesWithDt) {
  VelocityEkf a{VelocityEkfOptions{}};
  VelocityEkf b{VelocityEkfOptions{}};
  ASSERT_TRUE(a.Initialize(MakePose(0, 0, 0), Time(0)));
  ASSERT_TRUE(b.Initialize(MakePose(0, 0, 0), Time(0)));
  ASSERT_TRUE(a.Predict(Seconds(1.0)));
  for (int k = 1; k <= 100; ++k) ASSERT_TRUE(b.Predict(Seconds(k * 0.01)));
  // With zero velocity the Jacobian cross terms only move covariance between x and v, which the
  // two paths do alike up to O(dt); the velocity variances must agree exactly.
  EXPECT_NEAR(a.covariance()(3, 3), b.covariance()(3, 3), 1e-12);
  EXPECT_NEAR(a.covariance()(2, 2), b.covariance()(2, 2), 1e-12);
}

TEST(VelocityEkfTest, EarlierTimeAndNonFiniteInputsAreRejected) {
  VelocityEkf ekf{VelocityEkfOptions{}};
  EXPECT_FALSE(ekf.Predict(Seconds(1.0)));  // not initialized
  EXPECT_FALSE(ekf.Correct(MakePose(0, 0, 0), SlamCovariance(), Seconds(1.0)));
  EXPECT_FALSE(ekf.Initialize(MakePose(NAN, 0, 0), Time(0)));
  EXPECT_FALSE(ekf.initialized());
  ASSERT_TRUE(ekf.Initialize(MakePose(1, 2, 0.5), Seconds(1.0)));
  const Vector5d state = ekf.state();
  const Matrix5d cov = ekf.covariance();
  EXPECT_FALSE(ekf.Predict(Seconds(0.5)));
  EXPECT_FALSE(ekf.Correct(MakePose(1, 2, 0.5), SlamCovariance(), Seconds(0.5)));
  EXPECT_FALSE(ekf.Correct(MakePose(NAN, 2, 0.5), SlamCovariance(), Seconds(2.0)));
  EXPECT_FALSE(ekf.Correct(MakePose(1, INFINITY, 0.5), SlamCovariance(), Seconds(2.0)));
  EXPECT_FALSE(ekf.Correct(MakePose(1, 2, NAN), SlamCovariance(), Seconds(2.0)));
  Eigen::Matrix3d bad = SlamCovariance();
  bad(0, 1) = NAN;
  EXPECT_FALSE(ekf.Correct(MakePose(1, 2, 0.5), bad, Seconds(2.0)));
  EXPECT_FALSE(ekf.Correct(MakePose(1, 2, 0.5), -SlamCovariance(), Seconds(2.0)));
  bad = SlamCovariance();
  bad(0, 1) = 1;  // not symmetric
  EXPECT_FALSE(ekf.Correct(MakePose(1, 2, 0.5), bad, Seconds(2.0)));
  EXPECT_EQ(ekf.state(), state);
  EXPECT_EQ(ekf.covariance(), cov);
  EXPECT_EQ(ekf.time(), Seconds(1.0));
  EXPECT_TRUE(ekf.Predict(Seconds(1.0)));  // same time: nothing to do
  EXPECT_EQ(ekf.state(), state);
}

TEST(VelocityEkfOptionsTest, ParsesAndNamesBadKeys) {
  {
    config::YamlChecker checker("velocity.yaml");
    const YAML::Node root = YAML::Load(
        "velocity_ekf:\n  vx_noise_mps_per_sqrt_s: 0.2\n  heading_noise_rad_per_sqrt_s: 0.01\n");
    VelocityEkfOptions o;
    ASSERT_TRUE(ParseVelocityEkfOptions(root["velocity_ekf"], &checker, &o)) << checker.errors();
    EXPECT_DOUBLE_EQ(o.vx_noise_mps_per_sqrt_s, 0.2);
    EXPECT_DOUBLE_EQ(o.heading_noise_rad_per_sqrt_s, 0.01);
    EXPECT_DOUBLE_EQ(o.vy_noise_mps_per_sqrt_s, VelocityEkfOptions().vy_noise_mps_per_sqrt_s);
  }
  {
    config::YamlChecker checker("velocity.yaml");
    const YAML::Node root = YAML::Load("velocity_ekf:\n  x_noise_m_per_sqrt_s: -1\n");
    VelocityEkfOptions o;
    EXPECT_FALSE(ParseVelocityEkfOptions(root["velocity_ekf"], &checker, &o));
    EXPECT_NE(checker.errors().find(":2: velocity_ekf.x_noise_m_per_sqrt_s = -1 is outside"),
              std::string::npos)
        << checker.errors();
    EXPECT_DOUBLE_EQ(o.x_noise_m_per_sqrt_s, VelocityEkfOptions().x_noise_m_per_sqrt_s);
  }
  {
    config::YamlChecker checker("velocity.yaml");
    const YAML::Node root = YAML::Load("velocity_ekf:\n  v_noise: 1\n");
    VelocityEkfOptions o;
    EXPECT_FALSE(ParseVelocityEkfOptions(root["velocity_ekf"], &checker, &o));
    EXPECT_NE(checker.errors().find(":2: unknown key 'v_noise' in velocity_ekf"), std::string::npos)
        << checker.errors();
  }
}

}  // namespace
}  // namespace kestrel::agent::slam
