#pragma once
// The paper's outer loops (confined-space LRF inspection, "Dynamic model and low-level control"):
// "the outer loop is responsible for the regulation of the maximum velocity of the vehicle as a
// function of the distance from the reference input", x and y decoupled in the world frame, and a
// single loop turning the yaw-angle error into a yaw-rate command. Its output is a velocity
// reference, so the collision guard can limit it before the inner loops (VelocityLoop) fly it.
//
// Per axis (x, y and, with its own gains, z) the velocity reference for the error e is
//   v = v_ff + sign(e) · min(v_max, k·|e|, sqrt(2·a_brake·|e|)) + PI correction,
// the linear term near the target (where the loop is a plain P with the inner loop as its lag),
// the square root where a constant deceleration a_brake stops the vehicle on the target, v_max
// in between. The correction's integral runs only inside the linear zone (so a long transit does
// not wind it up) and is bounded; it takes up what the inner loops leave. The horizontal vector
// (feed-forward included) is then limited to max_speed, the vertical to max_climb.

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "agent/control/pid.h"
#include "agent/control/vehicle_state.h"
#include "agent/control/velocity_loop.h"

namespace kestrel::agent::control {

struct PositionTarget {
  Eigen::Vector3d position_world_m = Eigen::Vector3d::Zero();
  // The target's own velocity (a moving virtual point), added to the reference.
  Eigen::Vector3d feed_forward_velocity_world_mps = Eigen::Vector3d::Zero();
  double yaw_rad = 0;
};

// Defaults tuned for the twin's vehicle flown by VelocityLoop's defaults, whose closed velocity
// loop acts roughly as a first-order lag of 0.34 s: k = 1.2 /s keeps the cascade at damping ≈ 0.75
// (1 m step: 2 % overshoot, 1.6 s into ±5 cm).
// The yaw-rate response is first order with τ = 0.2 s: k = 1.5 /s gives damping ≈ 0.9.
struct PositionLoopOptions {
  double horizontal_p_per_s = 1.2;     // m/s per m of distance, near the target
  double horizontal_brake_mps2 = 1.0;  // the deceleration the approach is shaped for
  double horizontal_i_per_s2 = 0.05;   // m/s per m·s, inside the linear zone only
  double max_horizontal_integral_mps = 0.05;
  double vertical_p_per_s = 1.2;
  double vertical_brake_mps2 = 1.0;
  double vertical_i_per_s2 = 0.05;
  double max_vertical_integral_mps = 0.05;
  double yaw_p_per_s = 1.5;  // rad/s per rad of heading error
  double yaw_i_per_s2 = 0;
  double yaw_d = 0;  // rad/s per rad/s of yaw rate
  double max_yaw_rate_radps = 1.0;
};

// Returns "" when the options are usable, else what is wrong.
std::string ValidatePositionLoopOptions(const PositionLoopOptions& options);

class PositionLoop {
 public:
  // Keeps a copy of options; throws std::invalid_argument when ValidatePositionLoopOptions
  // complains.
  explicit PositionLoop(const PositionLoopOptions& options);

  // Returns the velocity reference (world frame) and yaw rate that bring the vehicle (state:
  // position and yaw as estimated) to target over the step dt_s, the horizontal speed limited to
  // max_speed_mps and the climb rate to max_climb_mps. Non-finite input returns the last reference
  // and is counted.
  VelocityReference Update(const PositionTarget& target, const VehicleState& state, double dt_s,
                           double max_speed_mps, double max_climb_mps);

  // Returns the yaw rate (limited) that turns the heading yaw_rad toward target_yaw_rad over dt_s
  // by the shortest way, usable alone (velocity mode with a heading hold); the derivative uses the
  // wrapped change of yaw_rad since the previous call. Non-finite input returns the last rate.
  double YawRateToward(double target_yaw_rad, double yaw_rad, double dt_s);

  // Returns sign(error) · min(max_speed, gain·|error|, sqrt(2·brake·|error|)), the shaped
  // speed toward the target for a distance error (the loop's profile, without the correction).
  static double ShapedSpeed(double error, double gain_per_s, double brake_mps2,
                            double max_speed_mps);

  // Clears the integrators and the derivative history.
  void Reset();

  // The corrections' integrals per axis, x, y, z (m/s).
  Eigen::Vector3d integral_mps() const { return {x_.integral(), y_.integral(), z_.integral()}; }
  uint64_t rejected_inputs() const { return rejected_; }
  const PositionLoopOptions& options() const { return options_; }

 private:
  // One axis: the shaped term plus the correction, which integrates only in the linear zone.
  double Axis(Pid* correction, double target, double position, double gain, double brake,
              double max_speed, double dt_s);

  const PositionLoopOptions options_;
  Pid x_, y_, z_, yaw_;
  VelocityReference last_;
  double previous_yaw_rad_ = 0;
  bool have_previous_yaw_ = false;
  uint64_t rejected_ = 0;
};

}  // namespace kestrel::agent::control
