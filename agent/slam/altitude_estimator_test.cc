#include "agent/slam/altitude_estimator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

namespace kestrel::agent::slam {
namespace {

constexpr double kImuRateHz = 200;
constexpr int kImuPerSonar = 20;  // sonar at 10 Hz
constexpr double kSonarNoiseM = 0.025;
constexpr double kAccelNoiseMps2 = 0.1;  // per 200 Hz sample: vibration included

// A quintic smoothstep from a to b over [t0, t1] and its first two derivatives.
struct Smooth {
  double t0, t1, a, b;
  double s(double t) const { return std::clamp((t - t0) / (t1 - t0), 0.0, 1.0); }
  double Value(double t) const {
    const double u = s(t);
    return a + (b - a) * u * u * u * (10 - 15 * u + 6 * u * u);
  }
  double Rate(double t) const {
    const double u = s(t);
    if (u <= 0 || u >= 1) return 0;
    return (b - a) / (t1 - t0) * 30 * u * u * (1 - u) * (1 - u);
  }
};

// A flight: altitude as a sum of smooth steps plus a sine, the path in the plane, and the world.
struct Flight {
  double z0_m = 0;
  std::vector<Smooth> z_steps;
  double sine_amplitude_m = 0;
  double sine_period_s = 1;
  std::vector<Smooth> x_steps;  // x(t) = sum of steps
  std::vector<Smooth> y_steps;  // y(t) likewise
  std::function<double(const Eigen::Vector2d&)> ground_m;
  std::function<double(const Eigen::Vector2d&)> ceiling_m;  // NaN: nothing above
  double duration_s = 0;
  double accel_bias_mps2 = 0;
  bool down_sensor = true;
  bool up_sensor = false;

  double Z(double t) const {
    double z = z0_m + sine_amplitude_m * std::sin(2 * M_PI * t / sine_period_s);
    for (const auto& s : z_steps) z += s.Value(t) - s.a;
    return z;
  }
  double Vz(double t) const {
    double v = sine_amplitude_m * 2 * M_PI / sine_period_s * std::cos(2 * M_PI * t / sine_period_s);
    for (const auto& s : z_steps) v += s.Rate(t);
    return v;
  }
  Eigen::Vector2d Xy(double t) const {
    double x = 0, y = 0;
    for (const auto& s : x_steps) x += s.Value(t) - s.a;
    for (const auto& s : y_steps) y += s.Value(t) - s.a;
    return Eigen::Vector2d(x, y);
  }
};

struct FlightLog {
  std::vector<double> t_s;
  std::vector<double> error_m;  // estimate - truth, after each sonar cycle
  std::vector<RangeUpdateResult> down;
  std::vector<RangeUpdateResult> up;
};

// Feeds the estimator a noisy accelerometer at 200 Hz (the exact mean acceleration of each
// interval plus noise and bias) and noisy sonars at 10 Hz.
FlightLog Fly(const Flight& f, AltitudeEstimator* est, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  EXPECT_TRUE(est->Initialize(f.Z(0), f.Vz(0), f.ground_m(f.Xy(0)), f.Xy(0), Time(0)));
  FlightLog log;
  const double dt = 1 / kImuRateHz;
  for (int k = 1; k * dt <= f.duration_s + 1e-9; ++k) {
    const double t = k * dt;
    const double a = (f.Vz(t) - f.Vz(t - dt)) / dt + f.accel_bias_mps2 + kAccelNoiseMps2 * n(rng);
    EXPECT_TRUE(est->Predict(a, Seconds(t)));
    if (k % kImuPerSonar != 0) continue;
    const Eigen::Vector2d xy = f.Xy(t);
    const double z = f.Z(t);
    const double down = f.down_sensor ? z - f.ground_m(xy) + kSonarNoiseM * n(rng) : NAN;
    log.down.push_back(est->UpdateDown(down, xy, Seconds(t)));
    if (f.up_sensor) {
      const double c = f.ceiling_m(xy);
      log.up.push_back(est->UpdateUp(c - z + kSonarNoiseM * n(rng), xy, Seconds(t)));
    }
    EXPECT_TRUE(std::isfinite(est->z_m()) && std::isfinite(est->vz_mps()));
    log.t_s.push_back(t);
    log.error_m.push_back(est->z_m() - z);
  }
  return log;
}

double MaxAbsError(const FlightLog& log, double from_s) {
  double m = 0;
  for (size_t i = 0; i < log.t_s.size(); ++i) {
    if (log.t_s[i] >= from_s) m = std::max(m, std::abs(log.error_m[i]));
  }
  return m;
}

// Returns the RMS and the mean of the error from from_s on.
std::pair<double, double> RmsAndMeanError(const FlightLog& log, double from_s) {
  double sum = 0;
  double sum_sq = 0;
  int n = 0;
  for (size_t i = 0; i < log.t_s.size(); ++i) {
    if (log.t_s[i] < from_s) continue;
    sum += log.error_m[i];
    sum_sq += log.error_m[i] * log.error_m[i];
    ++n;
  }
  return {std::sqrt(sum_sq / n), sum / n};
}

double MaxErrorJump(const FlightLog& log) {
  double m = 0;
  for (size_t i = 1; i < log.error_m.size(); ++i) {
    m = std::max(m, std::abs(log.error_m[i] - log.error_m[i - 1]));
  }
  return m;
}

std::vector<const Level*> LevelsOf(const AltitudeEstimator& est, LevelKind kind) {
  std::vector<const Level*> out;
  for (const Level& l : est.levels()) {
    if (l.kind == kind) out.push_back(&l);
  }
  return out;
}

// Returns the one level of kind within tol of elevation_m, or nullptr if none or several.
const Level* OnlyLevelNear(const AltitudeEstimator& est, LevelKind kind, double elevation_m,
                           double tol) {
  const Level* found = nullptr;
  for (const Level* l : LevelsOf(est, kind)) {
    if (std::abs(l->elevation_m - elevation_m) > tol) continue;
    if (found) return nullptr;
    found = l;
  }
  return found;
}

double Flat(const Eigen::Vector2d&) { return 0; }

TEST(AltitudeEstimatorTest, HoverOverFlatGroundConverges) {
  Flight f;
  f.z0_m = 1.0;
  f.ground_m = Flat;
  f.duration_s = 60;
  f.accel_bias_mps2 = 0.005;
  AltitudeEstimator est{AltitudeEstimatorOptions{}};
  const FlightLog log = Fly(f, &est, 11);
  // One reading is 2.5 cm (1 sigma) noisy: the filter averages to ~1 cm RMS, not 1 cm at every
  // sample.
  const auto [rms, mean] = RmsAndMeanError(log, 5);
  EXPECT_LT(rms, 0.012);
  EXPECT_LT(std::abs(mean), 0.006);
  EXPECT_LT(MaxAbsError(log, 5), 0.035);
  EXPECT_EQ(est.levels().size(), 1u);
  for (const auto& r : log.down) EXPECT_EQ(r.status, RangeUpdateStatus::kMatched);
  EXPECT_NEAR(est.vz_mps(), 0, 0.02);
}

// The accelerometer's bias wanders after the rest calibration (8 mg after 20 minutes in the twin):
// the bias state learns it from the ranges, where the paper's two-state filter keeps a standing
// error in the vertical speed, which is what lets a slope pull the altitude along.
TEST(AltitudeEstimatorTest, AccelerometerBiasIsLearnedFromTheRanges) {
  Flight f;
  f.z0_m = 3.0;
  f.ground_m = Flat;
  f.duration_s = 120;
  f.accel_bias_mps2 = 0.08;
  AltitudeEstimator with_bias{AltitudeEstimatorOptions{}};
  const FlightLog log = Fly(f, &with_bias, 21);
  AltitudeEstimatorOptions paper;
  paper.accel_bias_random_walk_mps2_per_sqrt_s = 0;
  paper.initial_accel_bias_stddev_mps2 = 0;
  AltitudeEstimator two_state{paper};
  const FlightLog paper_log = Fly(f, &two_state, 21);
  EXPECT_NEAR(with_bias.accel_bias_mps2(), 0.08, 0.01);
  EXPECT_EQ(two_state.accel_bias_mps2(), 0);
  const auto [rms, mean] = RmsAndMeanError(log, 60);
  const auto [paper_rms, paper_mean] = RmsAndMeanError(paper_log, 60);
  // Measured: bias 0.081; mean error 2.4 cm and vz 0.006 m/s, the paper's 9.6 cm and 0.061 m/s.
  // What remains was taken into the ground level while the bias was being learned.
  EXPECT_LT(std::abs(mean), 0.035);
  EXPECT_GT(std::abs(paper_mean), 2 * std::abs(mean));
  EXPECT_LT(rms, 0.04);
  EXPECT_NEAR(with_bias.vz_mps(), 0, 0.015);
  EXPECT_GT(std::abs(two_state.vz_mps()), 0.04);
}

TEST(AltitudeEstimatorTest, FlyingOverATableDoesNotMoveTheAltitude) {
  Flight f;
  f.z0_m = 0.25;  // landed: the sonar 25 cm above the floor
  f.z_steps = {{0, 4, 0.25, 1.6}};
  f.sine_amplitude_m = 0.05;
  f.sine_period_s = 7;
  f.x_steps = {{5, 15, 0, 7}};  // crosses the table at up to 1.3 m/s
  f.ground_m = [](const Eigen::Vector2d& p) { return p.x() >= 3 && p.x() < 4 ? 1.0 : 0.0; };
  f.duration_s = 18;
  f.accel_bias_mps2 = 0.01;
  AltitudeEstimator est{AltitudeEstimatorOptions{}};
  const FlightLog log = Fly(f, &est, 12);
  EXPECT_LT(MaxAbsError(log, 0), 0.05);
  EXPECT_LT(MaxErrorJump(log), 0.05);
  ASSERT_EQ(LevelsOf(est, LevelKind::kGround).size(), 2u);
  const Level* table = OnlyLevelNear(est, LevelKind::kGround, 1.0, 0.03);
  ASSERT_NE(table, nullptr);
  EXPECT_NE(table->id, 0);
  EXPECT_GT(table->observations, 3);
  int new_levels = 0;
  for (const auto& r : log.down) new_levels += r.status == RangeUpdateStatus::kNewLevel;
  EXPECT_EQ(new_levels, 1);
  // Back on the floor, the first level is matched again.
  ASSERT_EQ(log.down.back().status, RangeUpdateStatus::kMatched);
  EXPECT_EQ(log.down.back().matched_level_ids, std::vector<int>{0});
  EXPECT_NEAR(est.FindLevel(0)->elevation_m, 0, 0.02);
}

TEST(AltitudeEstimatorTest, TwoFloorFlightMapsBothFloors) {
  // Floor 0: ground 0, ceiling (slab underside) 3.0; an opening in the slab for 3 <= x < 4.5;
  // floor 1: ground (slab top) 3.2, ceiling 6.2.
  Flight f;
  f.z0_m = 0.25;
  f.z_steps = {{0, 4, 0.25, 1.5}, {12, 22, 1.5, 4.5}};
  f.x_steps = {{4, 12, 0, 3.75}, {22, 30, 3.75, 8}};
  f.ground_m = [](const Eigen::Vector2d& p) { return p.x() >= 4.5 ? 3.2 : 0.0; };
  f.ceiling_m = [](const Eigen::Vector2d& p) { return p.x() >= 3 ? 6.2 : 3.0; };
  f.duration_s = 35;
  f.accel_bias_mps2 = 0.01;
  f.up_sensor = true;
  AltitudeEstimator est{AltitudeEstimatorOptions{}};
  // The flight starts landed on floor 0 and must stay under the slab at first.
  ASSERT_LT(f.Z(12), 3.0);
  const FlightLog log = Fly(f, &est, 13);
  EXPECT_LT(std::abs(log.error_m.back()), 0.05);
  EXPECT_LT(MaxAbsError(log, 0), 0.08);
  EXPECT_EQ(LevelsOf(est, LevelKind::kGround).size(), 2u);
  EXPECT_EQ(LevelsOf(est, LevelKind::kCeiling).size(), 2u);
  EXPECT_NE(OnlyLevelNear(est, LevelKind::kGround, 0.0, 0.05), nullptr);
  EXPECT_NE(OnlyLevelNear(est, LevelKind::kGround, 3.2, 0.05), nullptr);
  EXPECT_NE(OnlyLevelNear(est, LevelKind::kCeiling, 3.0, 0.05), nullptr);
  EXPECT_NE(OnlyLevelNear(est, LevelKind::kCeiling, 6.2, 0.05), nullptr);
  // Upstairs, the ground below is the slab and the ceiling above the roof; downstairs, away from
  // the opening, the floor and the slab's underside; beyond every observation, nothing.
  const Level* ground_up = est.LevelAround(LevelKind::kGround, Eigen::Vector2d(8, 0), 4.5);
  const Level* ceiling_up = est.LevelAround(LevelKind::kCeiling, Eigen::Vector2d(8, 0), 4.5);
  ASSERT_NE(ground_up, nullptr);
  ASSERT_NE(ceiling_up, nullptr);
  EXPECT_NEAR(ground_up->elevation_m, 3.2, 0.05);
  EXPECT_NEAR(ceiling_up->elevation_m, 6.2, 0.05);
  const Level* ground_down = est.LevelAround(LevelKind::kGround, Eigen::Vector2d(1, 0), 1.5);
  const Level* ceiling_down = est.LevelAround(LevelKind::kCeiling, Eigen::Vector2d(1, 0), 1.5);
  ASSERT_NE(ground_down, nullptr);
  ASSERT_NE(ceiling_down, nullptr);
  EXPECT_NEAR(ground_down->elevation_m, 0.0, 0.05);
  EXPECT_NEAR(ceiling_down->elevation_m, 3.0, 0.05);
  EXPECT_EQ(est.LevelAround(LevelKind::kGround, Eigen::Vector2d(30, 0), 1.5), nullptr);
}

TEST(AltitudeEstimatorTest, CeilingAloneKeepsTheAltitude) {
  Flight f;
  f.z0_m = 0.25;
  f.z_steps = {{0, 4, 0.25, 1.2}};
  f.sine_amplitude_m = 0.4;
  f.sine_period_s = 10;
  // Across the room both ways, which shows the ceiling flat (seen along one line only, it could
  // be the contour of a slope and would count for less).
  f.x_steps = {{5, 25, 0, 2}};
  f.y_steps = {{6, 12, 0, 1}, {25, 40, 0, -1.5}};
  f.ground_m = Flat;
  f.ceiling_m = [](const Eigen::Vector2d&) { return 2.5; };
  f.duration_s = 60;
  f.accel_bias_mps2 = 0.02;  // 36 m of drift in 60 s on the accelerometer alone
  f.down_sensor = false;
  f.up_sensor = true;
  AltitudeEstimator est{AltitudeEstimatorOptions{}};
  const FlightLog log = Fly(f, &est, 14);
  for (const auto& r : log.down) EXPECT_EQ(r.status, RangeUpdateStatus::kNonFinite);
  EXPECT_EQ(log.up.front().status, RangeUpdateStatus::kNewLevel);
  // Until the flight has shown the ceiling flat both ways (by 10 s), it counts for less, and the
  // level learns some of the bias's pull then (measured: 3 cm at 15 s, 5.7 cm at worst).
  EXPECT_LT(MaxAbsError(log, 0), 0.065);
  ASSERT_EQ(LevelsOf(est, LevelKind::kCeiling).size(), 1u);
  EXPECT_NEAR(LevelsOf(est, LevelKind::kCeiling)[0]->elevation_m, 2.5, 0.04);
}

TEST(AltitudeEstimatorTest, DelayedReadingsAreFusedAtTheirTime) {
  // Climbing at 1 m/s with sonar readings stamped 60 ms before the latest accelerometer sample.
  AltitudeEstimator est{AltitudeEstimatorOptions{}};
  ASSERT_TRUE(est.Initialize(0.5, 1.0, 0, Eigen::Vector2d::Zero(), Time(0)));
  std::mt19937_64 rng(15);
  std::normal_distribution<double> n(0, kSonarNoiseM);
  for (int k = 1; k <= 400; ++k) {
    const double t = k / kImuRateHz;
    ASSERT_TRUE(est.Predict(0, Seconds(t)));
    if (k % kImuPerSonar) continue;
    const double t_reading = t - 0.06;
    const RangeUpdateResult r =
        est.UpdateDown(0.5 + t_reading + n(rng), Eigen::Vector2d::Zero(), Seconds(t_reading));
    EXPECT_EQ(r.status, RangeUpdateStatus::kMatched);
    EXPECT_NEAR(est.z_m(), 0.5 + t, 0.02);
  }
  EXPECT_EQ(est.UpdateDown(2, Eigen::Vector2d::Zero(), est.time() - Seconds(0.2)).status,
            RangeUpdateStatus::kTooOld);
}

TEST(AltitudeEstimatorTest, LevelsCloserThanDelta2Merge) {
  AltitudeEstimatorOptions o;
  AltitudeEstimator est{o};
  ASSERT_TRUE(est.Initialize(1.5, 0, 0, Eigen::Vector2d::Zero(), Time(0)));
  // A surveyed level 3 cm above the first ground level, and one 8 cm above (beyond delta_2).
  const int near_id = est.AddLevel(LevelKind::kGround, 0.03, 4e-4, Eigen::Vector2d(0.5, 0));
  const int far_id = est.AddLevel(LevelKind::kGround, 0.08 + 0.03, 1e-4, Eigen::Vector2d(0.5, 0));
  ASSERT_GE(near_id, 0);
  ASSERT_GE(far_id, 0);
  ASSERT_EQ(est.levels().size(), 3u);
  const Level first = *est.FindLevel(0);
  const Level near = *est.FindLevel(near_id);
  // A reading over a 1 m table: a new level, which leaves the others' estimates alone, then the
  // merge step folds the close pair.
  const RangeUpdateResult r = est.UpdateDown(0.5, Eigen::Vector2d::Zero(), Time(0));
  EXPECT_EQ(r.status, RangeUpdateStatus::kNewLevel);
  EXPECT_EQ(r.levels_merged, 1);
  ASSERT_EQ(LevelsOf(est, LevelKind::kGround).size(), 3u);  // merged, far, table
  EXPECT_EQ(est.FindLevel(near_id), nullptr);
  const Level* merged = est.FindLevel(0);
  ASSERT_NE(merged, nullptr);
  const double w0 = 1 / first.variance_m2;
  const double w1 = 1 / near.variance_m2;
  EXPECT_NEAR(merged->elevation_m, (w0 * first.elevation_m + w1 * near.elevation_m) / (w0 + w1),
              1e-12);
  EXPECT_NEAR(merged->variance_m2, 1 / (w0 + w1), 1e-15);
  EXPECT_EQ(merged->observations, 2);
  EXPECT_NEAR(merged->max_xy_m.x(), 0.5, 1e-12);
  ASSERT_NE(est.FindLevel(far_id), nullptr);
  EXPECT_DOUBLE_EQ(est.FindLevel(far_id)->elevation_m, 0.11);
}

TEST(AltitudeEstimatorTest, ReadingOutsideTheMahalanobisGateIsRejected) {
  AltitudeEstimatorOptions o;
  o.level_match_gate_m = 0.2;
  AltitudeEstimator est{o};
  ASSERT_TRUE(est.Initialize(1.0, 0, 0, Eigen::Vector2d::Zero(), Time(0)));
  const Eigen::Vector2d z_vz(est.z_m(), est.vz_mps());
  const Eigen::Matrix2d cov = est.covariance();
  // 15 cm off: within delta_1 of the floor but ~5.2 sigma (sqrt(1e-4 + 1e-4 + 0.025^2) = 2.9 cm).
  const RangeUpdateResult r = est.UpdateDown(0.85, Eigen::Vector2d::Zero(), Time(0));
  EXPECT_EQ(r.status, RangeUpdateStatus::kOutsideMahalanobis) << RangeUpdateStatusName(r.status);
  EXPECT_GT(r.mahalanobis, 4);
  EXPECT_EQ(r.matched_level_ids, std::vector<int>{0});
  EXPECT_FALSE(r.accepted());
  EXPECT_EQ(Eigen::Vector2d(est.z_m(), est.vz_mps()), z_vz);
  EXPECT_EQ(est.covariance(), cov);
  EXPECT_EQ(est.levels().size(), 1u);
}

TEST(AltitudeEstimatorTest, NonFiniteInputsAreRejected) {
  AltitudeEstimator est{AltitudeEstimatorOptions{}};
  EXPECT_EQ(est.UpdateDown(1, Eigen::Vector2d::Zero(), Time(0)).status,
            RangeUpdateStatus::kNotInitialized);
  EXPECT_FALSE(est.Predict(0, Time(0)));
  EXPECT_FALSE(est.Initialize(NAN, 0, 0, Eigen::Vector2d::Zero(), Time(0)));
  EXPECT_FALSE(est.Initialize(1, INFINITY, 0, Eigen::Vector2d::Zero(), Time(0)));
  EXPECT_FALSE(est.Initialize(1, 0, NAN, Eigen::Vector2d::Zero(), Time(0)));
  EXPECT_FALSE(est.Initialize(1, 0, 0, Eigen::Vector2d(NAN, 0), Time(0)));
  EXPECT_FALSE(est.initialized());
  // Started in flight: no ground known, no level.
  ASSERT_TRUE(est.Initialize(5, 0, std::nullopt, Eigen::Vector2d::Zero(), Seconds(1.0)));
  EXPECT_TRUE(est.levels().empty());
  ASSERT_TRUE(est.Initialize(1, 0, 0, Eigen::Vector2d::Zero(), Seconds(1.0)));
  EXPECT_EQ(est.levels().size(), 1u);
  const double z = est.z_m();
  const Eigen::Matrix2d cov = est.covariance();
  EXPECT_FALSE(est.Predict(NAN, Seconds(2.0)));
  EXPECT_FALSE(est.Predict(INFINITY, Seconds(2.0)));
  EXPECT_FALSE(est.Predict(0, Seconds(0.5)));
  EXPECT_EQ(est.time(), Seconds(1.0));
  for (const double bad : {NAN, INFINITY, -INFINITY}) {
    const RangeUpdateResult d = est.UpdateDown(bad, Eigen::Vector2d::Zero(), Seconds(1.0));
    EXPECT_EQ(d.status, RangeUpdateStatus::kNonFinite);
    EXPECT_FALSE(d.accepted());
    EXPECT_EQ(est.UpdateUp(bad, Eigen::Vector2d::Zero(), Seconds(1.0)).status,
              RangeUpdateStatus::kNonFinite);
    EXPECT_EQ(est.UpdateDown(1, Eigen::Vector2d(bad, 0), Seconds(1.0)).status,
              RangeUpdateStatus::kNonFinite);
  }
  EXPECT_EQ(est.UpdateDown(-0.5, Eigen::Vector2d::Zero(), Seconds(1.0)).status,
            RangeUpdateStatus::kOutOfRange);
  EXPECT_EQ(est.AddLevel(LevelKind::kCeiling, NAN, 1e-4, Eigen::Vector2d::Zero()), -1);
  EXPECT_EQ(est.AddLevel(LevelKind::kCeiling, 3, 0, Eigen::Vector2d::Zero()), -1);
  EXPECT_EQ(est.z_m(), z);
  EXPECT_EQ(est.covariance(), cov);
  EXPECT_EQ(est.levels().size(), 1u);
  EXPECT_TRUE(std::isfinite(est.vz_mps()));
}

TEST(MergeLevelsTest, EqualsInverseVarianceWeighting) {
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> mean(-1, 4);
  std::uniform_real_distribution<double> log_var(std::log(1e-6), std::log(1e-1));
  for (int n = 1; n <= 8; ++n) {
    for (int trial = 0; trial < 10; ++trial) {
      std::vector<ElevationEstimate> levels;
      double w = 0;
      double wm = 0;
      for (int k = 0; k < n; ++k) {
        levels.push_back({mean(rng), std::exp(log_var(rng))});
        w += 1 / levels.back().variance_m2;
        wm += levels.back().mean_m / levels.back().variance_m2;
      }
      const std::optional<ElevationEstimate> m = MergeLevels(levels);
      ASSERT_TRUE(m.has_value());
      EXPECT_NEAR(m->mean_m, wm / w, 1e-9);
      EXPECT_NEAR(m->variance_m2 * w, 1, 1e-9);
    }
  }
}

TEST(MergeLevelsTest, ManySmallVariancesDoNotUnderflow) {
  std::vector<ElevationEstimate> levels(80, {2.0, 1e-6});
  levels[3].mean_m = 2.08;
  const std::optional<ElevationEstimate> m = MergeLevels(levels);
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->mean_m, 2.001, 1e-9);
  EXPECT_NEAR(m->variance_m2, 1e-6 / 80, 1e-15);
}

TEST(MergeLevelsTest, RejectsBadInput) {
  EXPECT_FALSE(MergeLevels({}).has_value());
  EXPECT_FALSE(MergeLevels({{0, 1e-4}, {0, 0}}).has_value());
  EXPECT_FALSE(MergeLevels({{0, 1e-4}, {NAN, 1e-4}}).has_value());
  EXPECT_FALSE(MergeLevels({{0, -1e-4}}).has_value());
}

TEST(AltitudeEstimatorOptionsTest, ParsesAndNamesBadKeys) {
  {
    config::YamlChecker checker("altitude.yaml");
    const YAML::Node root = YAML::Load(
        "altitude_estimator:\n  range_noise_m: 0.01\n  level_match_gate_m: 0.2\n"
        "  accel_bias_random_walk_mps2_per_sqrt_s: 0\n");
    AltitudeEstimatorOptions o;
    ASSERT_TRUE(ParseAltitudeEstimatorOptions(root["altitude_estimator"], &checker, &o))
        << checker.errors();
    EXPECT_DOUBLE_EQ(o.range_noise_m, 0.01);
    EXPECT_DOUBLE_EQ(o.accel_bias_random_walk_mps2_per_sqrt_s, 0);
    EXPECT_DOUBLE_EQ(o.level_match_gate_m, 0.2);
    EXPECT_DOUBLE_EQ(o.level_merge_threshold_m, AltitudeEstimatorOptions().level_merge_threshold_m);
  }
  {
    config::YamlChecker checker("altitude.yaml");
    const YAML::Node root =
        YAML::Load("altitude_estimator:\n  range_noise_m: 0.01\n  level_match_gate_m: -3\n");
    AltitudeEstimatorOptions o;
    EXPECT_FALSE(ParseAltitudeEstimatorOptions(root["altitude_estimator"], &checker, &o));
    EXPECT_NE(checker.errors().find(":3: altitude_estimator.level_match_gate_m = -3 is outside"),
              std::string::npos)
        << checker.errors();
    EXPECT_DOUBLE_EQ(o.range_noise_m, AltitudeEstimatorOptions().range_noise_m);  // untouched
  }
  {
    config::YamlChecker checker("altitude.yaml");
    const YAML::Node root = YAML::Load("altitude_estimator:\n  delta1: 0.1\n");
    AltitudeEstimatorOptions o;
    EXPECT_FALSE(ParseAltitudeEstimatorOptions(root["altitude_estimator"], &checker, &o));
    EXPECT_NE(checker.errors().find(":2: unknown key 'delta1' in altitude_estimator"),
              std::string::npos)
        << checker.errors();
  }
}

}  // namespace
}  // namespace kestrel::agent::slam
