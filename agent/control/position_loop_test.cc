#include "agent/control/position_loop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "agent/control/testing/flight_rig.h"

namespace kestrel::agent::control {
namespace {

using testing::FlightRig;
using testing::StepRecorder;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr uint64_t kSeeds[] = {1, 2, 3, 4, 5};

// A rig hovering at 3 m that took off into the given seed's pitch bias: it holds its position
// through the bias learning (as after a takeoff), so the steps start from a settled hover.
FlightRig Hovering(uint64_t seed, double yaw_rad = 0) {
  FlightRig f;
  f.Start(Eigen::Vector3d(0, 0, 3), yaw_rad, seed);
  f.velocity->StartBiasLearning();
  PositionTarget hold;
  hold.position_world_m = Eigen::Vector3d(0, 0, 3);
  hold.yaw_rad = yaw_rad;
  f.FlyTo(hold, 6, 1.0, 0.5);
  return f;
}

TEST(PositionLoopTest, ShapedSpeedIsLinearNearTheTargetThenBrakingLimitedThenCapped) {
  // k = 1.2 /s, a = 1 m/s², v_max = 2 m/s: linear below 2a/k² = 1.39 m, the square root up to
  // v_max²/2a = 2 m, capped beyond.
  EXPECT_DOUBLE_EQ(PositionLoop::ShapedSpeed(0.5, 1.2, 1.0, 2.0), 0.6);
  EXPECT_DOUBLE_EQ(PositionLoop::ShapedSpeed(-0.5, 1.2, 1.0, 2.0), -0.6);
  EXPECT_DOUBLE_EQ(PositionLoop::ShapedSpeed(1.62, 1.2, 1.0, 2.0), std::sqrt(2 * 1.62));
  EXPECT_DOUBLE_EQ(PositionLoop::ShapedSpeed(5, 1.2, 1.0, 2.0), 2.0);
  EXPECT_DOUBLE_EQ(PositionLoop::ShapedSpeed(0, 1.2, 1.0, 2.0), 0.0);
  EXPECT_DOUBLE_EQ(PositionLoop::ShapedSpeed(3, 1.2, 1.0, 0.0), 0.0);
}

// The step limits, from the model: the cascade is a P (1.2 /s) around a velocity loop that acts
// as a lag of ≈ 1 / (g·0.3) = 0.34 s, damping ≈ 0.75 (overshoot ≈ 1–3 %); a 1 m step at 1 m/s
// starts speed-limited for ≈ 0.2 m, so settling into ±5 cm takes ≈ 1.6 s. Limits: overshoot
// ≤ 10 %, settling ≤ 4 s.
TEST(PositionLoopTest, OneMetreStepsInXAndYSettleWithinFourSeconds) {
  for (const uint64_t seed : kSeeds) {
    for (int axis = 0; axis < 2; ++axis) {
      FlightRig f = Hovering(seed);
      const Eigen::Vector3d start = f.truth().position_world;
      PositionTarget target;
      target.position_world_m = start + Eigen::Vector3d::Unit(axis);
      target.position_world_m.z() = 3;
      StepRecorder step(1.0, 0.05);
      const double t0 = f.time_s;
      double max_off_axis = 0;
      f.FlyTo(target, 8, 1.0, 0.5, [&] {
        const Eigen::Vector3d d = f.truth().position_world - start;
        step.Sample(f.time_s - t0, d[axis]);
        max_off_axis = std::max(max_off_axis, std::abs(d[1 - axis]));
      });
      std::printf("seed %lu bias %+.4f %c step: overshoot %.1f %%, settling (5 cm) %.2f s\n",
                  static_cast<unsigned long>(seed), f.rig.fc->pitch_bias_rad(), "xy"[axis],
                  100 * step.overshoot(), step.settling_s());
      EXPECT_LE(step.overshoot(), 0.10) << "seed " << seed << " axis " << axis;
      EXPECT_LE(step.settling_s(), 4.0) << "seed " << seed << " axis " << axis;
      EXPECT_NEAR(step.last(), 1.0, 0.02);
      EXPECT_LT(max_off_axis, 0.05);
      EXPECT_TRUE(f.rig.dynamics->contacts().empty());
    }
  }
}

// The vertical loop is faster (thrust acts at once, only the 20 ms motor lag): a P of 1.2 /s
// around a ≈ 0.33 s velocity loop, damping ≈ 0.8; 0.5 m at ≤ 0.5 m/s: overshoot ≤ 10 %, settling
// into ±2.5 cm (5 % of the step) ≤ 3 s.
TEST(PositionLoopTest, HalfMetreAltitudeStepSettlesWithinThreeSeconds) {
  for (const uint64_t seed : kSeeds) {
    FlightRig f = Hovering(seed);
    const Eigen::Vector3d start = f.truth().position_world;
    PositionTarget target;
    target.position_world_m = Eigen::Vector3d(0, 0, 3.5);
    StepRecorder step(0.5, 0.025);
    const double t0 = f.time_s;
    double max_horizontal = 0;
    f.FlyTo(target, 6, 1.0, 0.5, [&] {
      const Eigen::Vector3d d = f.truth().position_world - start;
      step.Sample(f.time_s - t0, d.z());
      max_horizontal = std::max(max_horizontal, d.head<2>().norm());
    });
    std::printf("seed %lu z step: overshoot %.1f %%, settling (2.5 cm) %.2f s\n",
                static_cast<unsigned long>(seed), 100 * step.overshoot(), step.settling_s());
    EXPECT_LE(step.overshoot(), 0.10) << "seed " << seed;
    EXPECT_LE(step.settling_s(), 3.0) << "seed " << seed;
    EXPECT_LT(max_horizontal, 0.05);
  }
}

// Yaw: P of 1.5 /s on the angle around the board's first-order yaw rate (τ = 0.2 s), damping
// ≈ 0.9, the rate limited to 1 rad/s: 90° takes ≥ 1.6 s at the limit; settling into ±2° ≤ 3 s,
// overshoot ≤ 10 %.
TEST(PositionLoopTest, NinetyDegreeYawStepSettlesWithinThreeSeconds) {
  for (const uint64_t seed : kSeeds) {
    FlightRig f = Hovering(seed, 0.3);
    const double yaw0 = f.truth().yaw_rad;
    PositionTarget target;
    target.position_world_m = Eigen::Vector3d(0, 0, 3);
    target.yaw_rad = 0.3 + M_PI / 2;
    StepRecorder step(M_PI / 2, 2 * M_PI / 180);
    const double t0 = f.time_s;
    double max_drift = 0;
    f.FlyTo(target, 6, 1.0, 0.5, [&] {
      step.Sample(f.time_s - t0, std::remainder(f.truth().yaw_rad - yaw0, 2 * M_PI));
      max_drift = std::max(max_drift, (f.truth().position_world - target.position_world_m).norm());
    });
    std::printf("seed %lu yaw step: overshoot %.1f %%, settling (2 deg) %.2f s\n",
                static_cast<unsigned long>(seed), 100 * step.overshoot(), step.settling_s());
    EXPECT_LE(step.overshoot(), 0.10) << "seed " << seed;
    EXPECT_LE(step.settling_s(), 3.0) << "seed " << seed;
    // The bias turns with the body, the integrators in the heading frame keep it.
    EXPECT_LT(max_drift, 0.05);
  }
}

TEST(PositionLoopTest, FarFromTheTargetTheSpeedIsCappedAndNearItTheReferenceShrinks) {
  FlightRig f = Hovering(testing::SeedWithBias(0.025));
  PositionTarget target;
  target.position_world_m = Eigen::Vector3d(8, 0, 3);
  const double max_speed = 1.5;
  double peak_speed = 0, peak_reference = 0, overshoot = 0;
  bool shrank = true;
  VelocityReference reference;
  f.Fly(12, [&](const VehicleState& s) {
    reference = f.position->Update(target, s, f.control_dt_s(), max_speed, 0.5);
    const double e = (target.position_world_m - s.position_m).head<2>().norm();
    peak_reference = std::max(peak_reference, reference.velocity_world_mps.head<2>().norm());
    // Within reach of the braking profile the reference is no faster than it (plus the small
    // bounded correction).
    const double profile = std::min(1.2 * e, std::sqrt(2 * 1.0 * e));
    if (reference.velocity_world_mps.head<2>().norm() > profile + 0.05 + 1e-9) shrank = false;
    peak_speed = std::max(peak_speed, s.velocity_mps.head<2>().norm());
    overshoot = std::max(overshoot, s.position_m.x() - 8);
    return reference;
  });
  std::printf("8 m at 1.5 m/s: peak speed %.3f m/s, overshoot %.3f m, final error %.3f m\n",
              peak_speed, overshoot, (f.truth().position_world - target.position_world_m).norm());
  EXPECT_LE(peak_reference, max_speed + 1e-9);
  EXPECT_GT(peak_speed, 0.95 * max_speed);  // it does cruise at the cap
  EXPECT_LT(peak_speed, 1.1 * max_speed);
  EXPECT_TRUE(shrank);
  EXPECT_LT(overshoot, 0.05);
  EXPECT_LT((f.truth().position_world - target.position_world_m).norm(), 0.03);
}

TEST(PositionLoopTest, FollowsAMovingPointWithTheFeedForward) {
  FlightRig f = Hovering(2);
  PositionTarget target;
  target.feed_forward_velocity_world_mps = Eigen::Vector3d(0.5, -0.3, 0);
  const Eigen::Vector3d start(0, 0, 3);
  double max_error_late = 0;
  double t = 0;
  f.Fly(10, [&](const VehicleState& s) {
    target.position_world_m = start + t * target.feed_forward_velocity_world_mps;
    t += f.control_dt_s();
    const VelocityReference r = f.position->Update(target, s, f.control_dt_s(), 1.0, 0.5);
    if (t > 5)
      max_error_late = std::max(max_error_late, (s.position_m - target.position_world_m).norm());
    return r;
  });
  EXPECT_LT(max_error_late, 0.05);
}

TEST(PositionLoopTest, YawRateTowardTakesTheShortWayAndIsLimited) {
  PositionLoop loop{PositionLoopOptions{}};
  // From 170° to −170° is +20°, not −340°.
  const double r = loop.YawRateToward(-170 * M_PI / 180, 170 * M_PI / 180, 0.005);
  EXPECT_NEAR(r, 1.5 * 20 * M_PI / 180, 1e-9);
  loop.Reset();
  EXPECT_DOUBLE_EQ(loop.YawRateToward(3, 0, 0.005), 1.0);
  EXPECT_DOUBLE_EQ(loop.YawRateToward(-3, 0, 0.005), -1.0);
  // Crossing ±π between two calls is no jump in the derivative.
  PositionLoopOptions o;
  o.yaw_d = 0.2;
  PositionLoop damped(o);
  damped.YawRateToward(M_PI, M_PI - 0.001, 0.005);
  const double across = damped.YawRateToward(M_PI, -M_PI + 0.001, 0.005);
  EXPECT_TRUE(std::isfinite(across));
  EXPECT_LT(std::abs(across), 0.1);  // a raw difference would be 2π/5 ms, the rate saturated
}

TEST(PositionLoopTest, NonFiniteInputRepeatsTheLastReference) {
  PositionLoop loop{PositionLoopOptions{}};
  VehicleState state;
  PositionTarget target;
  target.position_world_m = Eigen::Vector3d(1, 0, 0.5);
  target.yaw_rad = 0.2;
  const VelocityReference good = loop.Update(target, state, 0.005, 1.0, 0.5);
  ASSERT_GT(good.velocity_world_mps.x(), 0);
  auto same = [&](const VelocityReference& r) {
    return r.velocity_world_mps == good.velocity_world_mps &&
           r.yaw_rate_radps == good.yaw_rate_radps;
  };
  PositionTarget bad = target;
  bad.position_world_m.y() = kNaN;
  EXPECT_TRUE(same(loop.Update(bad, state, 0.005, 1.0, 0.5)));
  bad = target;
  bad.feed_forward_velocity_world_mps.z() = kNaN;
  EXPECT_TRUE(same(loop.Update(bad, state, 0.005, 1.0, 0.5)));
  bad = target;
  bad.yaw_rad = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(same(loop.Update(bad, state, 0.005, 1.0, 0.5)));
  VehicleState bad_state = state;
  bad_state.position_m.x() = kNaN;
  EXPECT_TRUE(same(loop.Update(target, bad_state, 0.005, 1.0, 0.5)));
  bad_state = state;
  bad_state.yaw_rad = kNaN;
  EXPECT_TRUE(same(loop.Update(target, bad_state, 0.005, 1.0, 0.5)));
  EXPECT_TRUE(same(loop.Update(target, state, kNaN, 1.0, 0.5)));
  EXPECT_TRUE(same(loop.Update(target, state, 0.005, kNaN, 0.5)));
  EXPECT_EQ(loop.rejected_inputs(), 7u);
  EXPECT_TRUE(std::isfinite(loop.YawRateToward(kNaN, 0, 0.005)));
  EXPECT_TRUE(loop.integral_mps().allFinite());
  // And it carries on.
  EXPECT_TRUE(loop.Update(target, state, 0.005, 1.0, 0.5).velocity_world_mps.allFinite());
}

TEST(PositionLoopTest, ValidateNamesTheBadOption) {
  EXPECT_EQ(ValidatePositionLoopOptions(PositionLoopOptions{}), "");
  PositionLoopOptions o;
  o.horizontal_brake_mps2 = 0;
  o.yaw_d = kNaN;
  const std::string error = ValidatePositionLoopOptions(o);
  EXPECT_NE(error.find("horizontal_brake_mps2 = 0"), std::string::npos) << error;
  EXPECT_NE(error.find("yaw_d"), std::string::npos) << error;
  EXPECT_THROW(PositionLoop{o}, std::invalid_argument);
}

}  // namespace
}  // namespace kestrel::agent::control
