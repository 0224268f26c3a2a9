#pragma once
// The paper's inner loops (confined-space LRF inspection, "Dynamic model and low-level control"):
// x and y decoupled, each a PID from the velocity error to the attitude angle that accelerates the
// vehicle (pitch for forward, roll for left, in the heading frame: the flight controller's pitch
// bias is fixed to the body, so the integrators absorb it and keep it across turns); a PID from the
// vertical velocity error to thrust around hover; the yaw rate passed through, limited.
//
// The pitch bias ("changes at each switching on/off of the vehicle ... the low-level control
// provides a compensation strategy in the first few seconds after takeoff"): after the vehicle
// leaves the ground, over bias_learning_s of hovering, the mean forward-loop output is the pitch
// the vehicle needs to stay put, i.e. minus the bias. That mean becomes the estimate, applied from
// then on as a fixed pitch feed-forward, and is moved out of the integrator (bumplessly). A
// configured manual value is applied from the start instead.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>

#include "agent/control/pid.h"
#include "agent/control/vehicle_state.h"
#include "agent/drivers/flight_controller.h"

namespace kestrel::agent::control {

// What the outer loops (or the agent, after the collision guard) ask of the inner loops.
struct VelocityReference {
  Eigen::Vector3d velocity_world_mps = Eigen::Vector3d::Zero();
  double yaw_rate_radps = 0;  // counter-clockwise seen from above
};

// Defaults tuned for the twin's CyberQuad MAXI (resources/config/vehicle/cyberquad_maxi.yaml:
// 2.2 kg, k1 = 0.5 N·s/m, attitude first order with τ = 0.15 s): the horizontal loop is
// τ s² + s + g·kp ≈ 0 with g·kp = 2.9 /s (damping 0.75, 4.4 rad/s); the integral is slow (its
// zero at 0.2 rad/s) as the bias goes to the feed-forward and only drag and slow disturbances are
// left to it: a faster one overshoots the velocity steps (kp 0.25, ki 0.12: 9 %) and, through
// the cascade, the position steps (8 %).
struct VelocityLoopOptions {
  // Horizontal, per axis of the heading frame: rad of tilt per m/s of velocity error, per m/s·s,
  // per m/s².
  double horizontal_p_rad_per_mps = 0.3;
  double horizontal_i_rad_per_m = 0.06;
  double horizontal_d_rad_per_mps2 = 0.0;
  double max_horizontal_integral_rad = 0.12;  // the bias (±0.03) and drag it may absorb
  double max_tilt_rad = 0.3;                  // roll and pitch each, feed-forward included
  // Vertical: m/s² of acceleration per m/s of climb-rate error and per m of it.
  double vertical_p_per_s = 3.0;
  double vertical_i_per_s2 = 2.0;
  double max_vertical_integral_mps2 = 2.0;
  double max_vertical_accel_mps2 = 4.0;
  double min_thrust_fraction = 0.3;  // of hover thrust, while airborne
  double max_yaw_rate_radps = 1.0;
  // Pitch bias: learned over this much hovering time after each takeoff (0 disables learning),
  // the mean taken over its second half; hovering means reference and velocity both under
  // bias_hover_speed_mps horizontally.
  double bias_learning_s = 4.0;
  double bias_hover_speed_mps = 0.3;
  // A manual compensation (rad, the board's bias as FlightControllerSim::pitch_bias_rad defines
  // it); NaN when not configured. When set it is applied from the start and nothing is learned.
  double manual_pitch_bias_rad = std::numeric_limits<double>::quiet_NaN();
};

// Returns "" when the options are usable, else what is wrong.
std::string ValidateVelocityLoopOptions(const VelocityLoopOptions& options);

class VelocityLoop {
 public:
  // Keeps a copy of options; throws std::invalid_argument when ValidateVelocityLoopOptions
  // complains.
  explicit VelocityLoop(const VelocityLoopOptions& options);

  // Returns the attitude command that drives the vehicle (state: velocity and yaw as estimated,
  // roll and pitch as the flight controller reports them) toward reference over the step dt_s;
  // status gives hover and maximum thrust. On the ground with no climb asked for it stops the
  // motors; leaving the ground starts the bias learning. Non-finite input repeats the last command
  // and is counted.
  drivers::AttitudeCommand Update(const VelocityReference& reference, const VehicleState& state,
                                  const drivers::FlightControllerStatus& status, double dt_s);

  // Starts (or restarts) learning the pitch bias from the coming seconds of hovering; the current
  // estimate stays applied meanwhile and is refined.
  void StartBiasLearning();
  // Forgets the learned bias (after the flight controller was switched off and on).
  void ForgetPitchBias();
  // Clears the integrators (after a landing); the bias estimate is kept.
  void Reset();

  // The bias estimate (rad, the board holds pitch = command + bias); 0 until learned.
  double pitch_bias_estimate_rad() const { return bias_rad_; }
  bool pitch_bias_learned() const { return bias_learned_; }
  bool learning_pitch_bias() const { return learning_; }
  // The integrators: forward and left tilt (rad, heading frame), vertical acceleration (m/s²).
  Eigen::Vector2d horizontal_integral_rad() const {
    return {forward_.integral(), left_.integral()};
  }
  double vertical_integral_mps2() const { return vertical_.integral(); }
  uint64_t rejected_inputs() const { return rejected_; }
  const VelocityLoopOptions& options() const { return options_; }

 private:
  void UpdateBiasLearning(double forward_output_rad, const Eigen::Vector2d& reference_h,
                          const Eigen::Vector2d& velocity_h, double dt_s);

  const VelocityLoopOptions options_;
  Pid forward_, left_, vertical_;
  drivers::AttitudeCommand last_;
  bool was_on_ground_ = false;
  bool have_ground_state_ = false;
  double bias_rad_ = 0;
  bool bias_learned_ = false;
  bool learning_ = false;
  double learning_time_s_ = 0;
  double sum_output_rad_s_ = 0;  // ∫ forward output dt over the averaging half
  double sum_time_s_ = 0;
  double window_start_forward_mps_ = 0;  // the forward velocity where the averaging began
  uint64_t rejected_ = 0;
};

}  // namespace kestrel::agent::control
