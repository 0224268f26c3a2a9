#include "agent/control/velocity_loop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "agent/control/testing/flight_rig.h"

namespace kestrel::agent::control {
namespace {

using testing::FlightRig;
using testing::SeedWithBias;
using testing::StepRecorder;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr uint64_t kSeeds[] = {1, 2, 3, 4, 5};

VelocityReference Velocity(double x, double y, double z, double yaw_rate = 0) {
  VelocityReference r;
  r.velocity_world_mps = Eigen::Vector3d(x, y, z);
  r.yaw_rate_radps = yaw_rate;
  return r;
}

// Holds still at 3 m through the bias learning (the inner loops alone, zero velocity).
FlightRig Hovering(uint64_t seed, double yaw_rad = 0) {
  FlightRig f;
  f.Start(Eigen::Vector3d(0, 0, 3), yaw_rad, seed);
  f.velocity->StartBiasLearning();
  f.Fly(6, [](const VehicleState&) { return Velocity(0, 0, 0); });
  return f;
}

// The step limits, from the model: tilt → acceleration g·θ through the board's 0.15 s lag, a
// P of g·0.3 = 2.9 /s: τ s² + s + 2.9 = 0, damping 0.75, 4.4 rad/s, the slow integral adding
// little: the 90 % point at ≈ 0.65 s, overshoot ≈ 2 % (a linear model of the same loop). Limits:
// 90 % within 1.5 s, overshoot ≤ 15 %, in x and in y (the heading frame at 0.5 rad), over seeds.
TEST(VelocityLoopTest, OneMetrePerSecondStepReachesNinetyPercentWithinOneAndAHalfSeconds) {
  for (const uint64_t seed : kSeeds) {
    for (int axis = 0; axis < 2; ++axis) {
      FlightRig f = Hovering(seed, 0.5);
      const double z0 = f.truth().position_world.z();
      StepRecorder step(1.0, 0.05);
      const double t0 = f.time_s;
      double max_dz = 0, max_cross = 0;
      const VelocityReference r = axis == 0 ? Velocity(1, 0, 0) : Velocity(0, 1, 0);
      f.Fly(
          6, [&](const VehicleState&) { return r; },
          [&] {
            const Eigen::Vector3d& v = f.truth().velocity_world;
            step.Sample(f.time_s - t0, v[axis]);
            max_cross = std::max(max_cross, std::abs(v[1 - axis]));
            max_dz = std::max(max_dz, std::abs(f.truth().position_world.z() - z0));
          });
      std::printf(
          "seed %lu v%c step: 90 %% at %.2f s, overshoot %.1f %%, settled (5 cm/s) %.2f s\n",
          static_cast<unsigned long>(seed), "xy"[axis], step.reached_90_s(), 100 * step.overshoot(),
          step.settling_s());
      EXPECT_GT(step.reached_90_s(), 0);
      EXPECT_LE(step.reached_90_s(), 1.5) << "seed " << seed << " axis " << axis;
      EXPECT_LE(step.overshoot(), 0.15) << "seed " << seed << " axis " << axis;
      EXPECT_NEAR(step.last(), 1.0, 0.03);
      EXPECT_LT(max_cross, 0.1);
      EXPECT_LT(max_dz, 0.1);
    }
  }
}

// A takeoff from the floor into each seed's bias: the estimate after the learning seconds within
// 5 mrad of the truth, then the vehicle holds its position.
TEST(VelocityLoopTest, LearnsThePitchBiasInTheFirstSecondsAfterTakeoff) {
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    FlightRig f;
    f.Start(Eigen::Vector3d(0, 0, 0.1), 0, seed);
    ASSERT_TRUE(f.truth().on_ground);
    PositionTarget hover;
    hover.position_world_m = Eigen::Vector3d(0, 0, 1.5);
    double learned_at_s = -1;
    f.FlyTo(hover, 8, 1.0, 0.5, [&] {
      if (learned_at_s < 0 && f.velocity->pitch_bias_learned()) learned_at_s = f.time_s;
    });
    const double truth = f.rig.fc->pitch_bias_rad();
    std::printf("seed %lu bias %+.4f estimate %+.4f (error %.4f) learned at %.2f s\n",
                static_cast<unsigned long>(seed), truth, f.velocity->pitch_bias_estimate_rad(),
                f.velocity->pitch_bias_estimate_rad() - truth, learned_at_s);
    ASSERT_TRUE(f.velocity->pitch_bias_learned()) << "seed " << seed;
    EXPECT_LT(learned_at_s, 6.0);
    EXPECT_NEAR(f.velocity->pitch_bias_estimate_rad(), truth, 0.005) << "seed " << seed;
    // The integrator keeps only what the feed-forward left.
    EXPECT_LT(std::abs(f.velocity->horizontal_integral_rad().x()), 0.006);
    // Holding position for 5 s after the learning.
    double max_error = 0;
    f.FlyTo(hover, 5, 1.0, 0.5, [&] {
      max_error =
          std::max(max_error, (f.truth().position_world - hover.position_world_m).head<2>().norm());
    });
    EXPECT_LT(max_error, 0.03) << "seed " << seed;
    EXPECT_TRUE(f.rig.dynamics->contacts().empty());
  }
}

// After a landing the integrators are cleared (as on the vehicle); the learned bias stays and
// the next takeoff drifts less than without compensation.
TEST(VelocityLoopTest, TheLearnedBiasMakesTheNextTakeoffDriftLess) {
  const uint64_t seed = SeedWithBias(0.025);
  auto drift_after_second_takeoff = [&](bool learn) {
    FlightRig f;
    f.velocity_options.bias_learning_s = learn ? 4.0 : 0.0;
    f.Start(Eigen::Vector3d(0, 0, 0.1), 0, seed);
    PositionTarget target;
    target.position_world_m = Eigen::Vector3d(0, 0, 1.5);
    f.FlyTo(target, 8, 1.0, 0.5);
    EXPECT_EQ(f.velocity->pitch_bias_learned(), learn);
    target.position_world_m = f.truth().position_world;
    target.position_world_m.z() = -1;  // down onto the floor
    f.FlyTo(target, 8, 1.0, 0.5);
    EXPECT_TRUE(f.truth().on_ground);
    EXPECT_FALSE(f.rig.fc->motors_on());
    target.position_world_m = f.truth().position_world;
    target.position_world_m.z() = 1.5;
    const Eigen::Vector2d spot = target.position_world_m.head<2>();
    double max_drift = 0;
    f.FlyTo(target, 5, 1.0, 0.5, [&] {
      max_drift = std::max(max_drift, (f.truth().position_world.head<2>() - spot).norm());
    });
    EXPECT_TRUE(f.rig.dynamics->contacts().empty());
    return max_drift;
  };
  const double with = drift_after_second_takeoff(true);
  const double without = drift_after_second_takeoff(false);
  std::printf("second takeoff, bias %+.4f: drift %.3f m compensated, %.3f m not\n",
              sim::FlightControllerSim(sim::FlightControllerOptions{}, sim::VehicleOptions{}, seed)
                  .pitch_bias_rad(),
              with, without);
  EXPECT_LT(with, 0.5 * without);
  EXPECT_LT(with, 0.03);
}

TEST(VelocityLoopTest, AManualCompensationIsAppliedFromTheStart) {
  const uint64_t seed = SeedWithBias(0.025);
  FlightRig f;
  f.velocity_options.manual_pitch_bias_rad =
      sim::FlightControllerSim(f.rig.fc_options, f.rig.vehicle, seed).pitch_bias_rad();
  f.Start(Eigen::Vector3d(0, 0, 0.1), 0, seed);
  EXPECT_TRUE(f.velocity->pitch_bias_learned());
  EXPECT_DOUBLE_EQ(f.velocity->pitch_bias_estimate_rad(), f.rig.fc->pitch_bias_rad());
  PositionTarget target;
  target.position_world_m = Eigen::Vector3d(0, 0, 1.5);
  double max_drift = 0;
  f.FlyTo(target, 5, 1.0, 0.5,
          [&] { max_drift = std::max(max_drift, f.truth().position_world.head<2>().norm()); });
  EXPECT_FALSE(f.velocity->learning_pitch_bias());
  EXPECT_LT(max_drift, 0.03);
}

TEST(VelocityLoopTest, OnTheGroundWithoutAClimbTheMotorsStop) {
  VelocityLoop loop{VelocityLoopOptions{}};
  drivers::FlightControllerStatus status;
  status.hover_thrust_n = 21.6;
  status.max_thrust_n = 44;
  VehicleState state;
  state.on_ground = true;
  drivers::AttitudeCommand c = loop.Update(Velocity(0.5, 0, 0, 0.3), state, status, 0.005);
  EXPECT_EQ(c.thrust_n, 0);
  EXPECT_EQ(c.pitch_rad, 0);
  EXPECT_EQ(c.yaw_rate_radps, 0);
  c = loop.Update(Velocity(0.5, 0, 0.5), state, status, 0.005);
  EXPECT_GT(c.thrust_n, status.hover_thrust_n);  // asked to climb: lift off, level
  EXPECT_EQ(c.pitch_rad, 0);
  EXPECT_EQ(loop.horizontal_integral_rad().norm(), 0);
}

TEST(VelocityLoopTest, TiltIsLimitedAndTheIntegratorsDoNotWindUp) {
  const VelocityLoopOptions o;
  VelocityLoop loop(o);
  drivers::FlightControllerStatus status;
  status.hover_thrust_n = 21.6;
  status.max_thrust_n = 44;
  VehicleState state;
  drivers::AttitudeCommand c;
  for (int i = 0; i < 2000; ++i) c = loop.Update(Velocity(10, -10, 0), state, status, 0.005);
  EXPECT_DOUBLE_EQ(c.pitch_rad, o.max_tilt_rad);
  EXPECT_DOUBLE_EQ(c.roll_rad, o.max_tilt_rad);  // −y: roll right side down
  EXPECT_LT(loop.horizontal_integral_rad().norm(), 0.01);
  // The heading frame: at 90° of yaw a world +x error is the vehicle's right (negative left).
  VelocityLoop turned(o);
  state.yaw_rad = M_PI / 2;
  c = turned.Update(Velocity(0.2, 0, 0), state, status, 0.005);
  EXPECT_NEAR(c.pitch_rad, 0, 1e-12);
  EXPECT_GT(c.roll_rad, 0);
  // Climb saturation: thrust at hover plus the acceleration limit, the integral held there.
  for (int i = 0; i < 2000; ++i) c = turned.Update(Velocity(0, 0, 50), state, status, 0.005);
  EXPECT_NEAR(c.thrust_n, status.hover_thrust_n * (1 + o.max_vertical_accel_mps2 / 9.81), 1e-9);
  EXPECT_LT(turned.vertical_integral_mps2(), 0.1);
}

TEST(VelocityLoopTest, NonFiniteInputRepeatsTheLastCommand) {
  VelocityLoop loop{VelocityLoopOptions{}};
  drivers::FlightControllerStatus status;
  status.hover_thrust_n = 21.6;
  VehicleState state;
  const drivers::AttitudeCommand good = loop.Update(Velocity(0.5, 0, 0), state, status, 0.005);
  auto same = [&](const drivers::AttitudeCommand& c) {
    return c.roll_rad == good.roll_rad && c.pitch_rad == good.pitch_rad &&
           c.yaw_rate_radps == good.yaw_rate_radps && c.thrust_n == good.thrust_n;
  };
  EXPECT_TRUE(same(loop.Update(Velocity(kNaN, 0, 0), state, status, 0.005)));
  EXPECT_TRUE(same(loop.Update(Velocity(0, 0, 0, kNaN), state, status, 0.005)));
  VehicleState bad = state;
  bad.velocity_mps.z() = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(same(loop.Update(Velocity(0.5, 0, 0), bad, status, 0.005)));
  bad = state;
  bad.pitch_rad = kNaN;
  EXPECT_TRUE(same(loop.Update(Velocity(0.5, 0, 0), bad, status, 0.005)));
  EXPECT_TRUE(same(loop.Update(Velocity(0.5, 0, 0), state, status, kNaN)));
  drivers::FlightControllerStatus bad_status = status;
  bad_status.hover_thrust_n = kNaN;
  EXPECT_TRUE(same(loop.Update(Velocity(0.5, 0, 0), state, bad_status, 0.005)));
  EXPECT_EQ(loop.rejected_inputs(), 6u);
}

// Non-finite estimates for a while in flight (a lost localization): the commands stay finite and
// the vehicle carries on hovering.
TEST(VelocityLoopTest, NonFiniteStatesInFlightGiveFiniteCommands) {
  FlightRig f = Hovering(3);
  PositionTarget target;
  target.position_world_m = Eigen::Vector3d(0, 0, 3);
  bool all_finite = true;
  const double dt = f.control_dt_s();
  for (int tick = 1; tick <= 800; ++tick) {
    VehicleState state = f.Estimate();
    PositionTarget t = target;
    if (tick % 7 == 0) state.position_m.x() = kNaN;
    if (tick % 11 == 0) state.velocity_mps.y() = kNaN;
    if (tick % 13 == 0) t.yaw_rad = kNaN;
    const VelocityReference r = f.position->Update(t, state, dt, 1.0, 0.5);
    const drivers::AttitudeCommand c = f.velocity->Update(r, state, f.rig.fc->Status(), dt);
    all_finite &= r.velocity_world_mps.allFinite() && std::isfinite(r.yaw_rate_radps) &&
                  std::isfinite(c.roll_rad) && std::isfinite(c.pitch_rad) &&
                  std::isfinite(c.thrust_n) && std::isfinite(c.yaw_rate_radps);
    f.rig.fc->Command(c);
    for (int i = 0; i < f.decimation; ++i) f.rig.Step();
  }
  EXPECT_TRUE(all_finite);
  EXPECT_EQ(f.rig.fc->rejected_commands(), 0u);
  EXPECT_GT(f.position->rejected_inputs(), 0u);
  EXPECT_GT(f.velocity->rejected_inputs(), 0u);
  EXPECT_LT((f.truth().position_world - target.position_world_m).norm(), 0.05);
}

TEST(VelocityLoopTest, ValidateNamesTheBadOption) {
  EXPECT_EQ(ValidateVelocityLoopOptions(VelocityLoopOptions{}), "");
  VelocityLoopOptions o;
  o.max_tilt_rad = 0;
  o.bias_learning_s = -1;
  const std::string error = ValidateVelocityLoopOptions(o);
  EXPECT_NE(error.find("max_tilt_rad"), std::string::npos) << error;
  EXPECT_NE(error.find("bias_learning_s"), std::string::npos) << error;
  EXPECT_THROW(VelocityLoop{o}, std::invalid_argument);
}

}  // namespace
}  // namespace kestrel::agent::control
