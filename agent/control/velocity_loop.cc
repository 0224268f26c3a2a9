#include "agent/control/velocity_loop.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace kestrel::agent::control {
namespace {

constexpr double kGravityMps2 = 9.81;

PidGains HorizontalGains(const VelocityLoopOptions& o) {
  PidGains g;
  g.kp = o.horizontal_p_rad_per_mps;
  g.ki = o.horizontal_i_rad_per_m;
  g.kd = o.horizontal_d_rad_per_mps2;
  g.max_integral = o.max_horizontal_integral_rad;
  g.max_output = o.max_tilt_rad;
  g.derivative_cutoff_hz = 10;
  return g;
}

PidGains VerticalGains(const VelocityLoopOptions& o) {
  PidGains g;
  g.kp = o.vertical_p_per_s;
  g.ki = o.vertical_i_per_s2;
  g.max_integral = o.max_vertical_integral_mps2;
  g.max_output = o.max_vertical_accel_mps2;
  return g;
}

}  // namespace

std::string ValidateVelocityLoopOptions(const VelocityLoopOptions& o) {
  std::ostringstream out;
  auto check = [&](bool ok, const char* what, double value) {
    if (!ok) out << "velocity loop: " << what << " (got " << value << "); ";
  };
  check(std::isfinite(o.horizontal_p_rad_per_mps) && o.horizontal_p_rad_per_mps > 0,
        "horizontal_p_rad_per_mps must be > 0", o.horizontal_p_rad_per_mps);
  check(std::isfinite(o.horizontal_i_rad_per_m) && o.horizontal_i_rad_per_m >= 0,
        "horizontal_i_rad_per_m must be >= 0", o.horizontal_i_rad_per_m);
  check(std::isfinite(o.horizontal_d_rad_per_mps2) && o.horizontal_d_rad_per_mps2 >= 0,
        "horizontal_d_rad_per_mps2 must be >= 0", o.horizontal_d_rad_per_mps2);
  check(std::isfinite(o.max_horizontal_integral_rad) && o.max_horizontal_integral_rad >= 0,
        "max_horizontal_integral_rad must be >= 0", o.max_horizontal_integral_rad);
  check(o.max_tilt_rad > 0 && o.max_tilt_rad < 1.2, "max_tilt_rad must be in (0, 1.2)",
        o.max_tilt_rad);
  check(std::isfinite(o.vertical_p_per_s) && o.vertical_p_per_s > 0, "vertical_p_per_s must be > 0",
        o.vertical_p_per_s);
  check(std::isfinite(o.vertical_i_per_s2) && o.vertical_i_per_s2 >= 0,
        "vertical_i_per_s2 must be >= 0", o.vertical_i_per_s2);
  check(std::isfinite(o.max_vertical_integral_mps2) && o.max_vertical_integral_mps2 >= 0,
        "max_vertical_integral_mps2 must be >= 0", o.max_vertical_integral_mps2);
  check(o.max_vertical_accel_mps2 > 0 && o.max_vertical_accel_mps2 < kGravityMps2,
        "max_vertical_accel_mps2 must be in (0, g)", o.max_vertical_accel_mps2);
  check(o.min_thrust_fraction >= 0 && o.min_thrust_fraction < 1,
        "min_thrust_fraction must be in [0, 1)", o.min_thrust_fraction);
  check(std::isfinite(o.max_yaw_rate_radps) && o.max_yaw_rate_radps > 0,
        "max_yaw_rate_radps must be > 0", o.max_yaw_rate_radps);
  check(std::isfinite(o.bias_learning_s) && o.bias_learning_s >= 0, "bias_learning_s must be >= 0",
        o.bias_learning_s);
  check(std::isfinite(o.bias_hover_speed_mps) && o.bias_hover_speed_mps > 0,
        "bias_hover_speed_mps must be > 0", o.bias_hover_speed_mps);
  check(std::isnan(o.manual_pitch_bias_rad) || std::abs(o.manual_pitch_bias_rad) < o.max_tilt_rad,
        "manual_pitch_bias_rad must be NaN (none) or within ±max_tilt_rad",
        o.manual_pitch_bias_rad);
  std::string s = out.str();
  if (!s.empty()) s.resize(s.size() - 2);
  return s;
}

namespace {
const VelocityLoopOptions& Checked(const VelocityLoopOptions& o) {
  const std::string error = ValidateVelocityLoopOptions(o);
  if (!error.empty()) throw std::invalid_argument(error);
  return o;
}
}  // namespace

VelocityLoop::VelocityLoop(const VelocityLoopOptions& options)
    : options_(Checked(options)),
      forward_(HorizontalGains(options)),
      left_(HorizontalGains(options)),
      vertical_(VerticalGains(options)) {
  ForgetPitchBias();
}

void VelocityLoop::Reset() {
  forward_.Reset();
  left_.Reset();
  vertical_.Reset();
}

void VelocityLoop::ForgetPitchBias() {
  learning_ = false;
  if (std::isfinite(options_.manual_pitch_bias_rad)) {
    bias_rad_ = options_.manual_pitch_bias_rad;
    bias_learned_ = true;
  } else {
    bias_rad_ = 0;
    bias_learned_ = false;
  }
}

void VelocityLoop::StartBiasLearning() {
  if (!(options_.bias_learning_s > 0)) return;
  learning_ = true;
  learning_time_s_ = 0;
  sum_output_rad_s_ = 0;
  sum_time_s_ = 0;
}

void VelocityLoop::UpdateBiasLearning(double forward_output_rad, const Eigen::Vector2d& reference_h,
                                      const Eigen::Vector2d& velocity_h, double dt_s) {
  if (!learning_) return;
  const double hover = options_.bias_hover_speed_mps;
  const double half = 0.5 * options_.bias_learning_s;
  if (reference_h.norm() > hover || velocity_h.norm() > hover) {
    // Not hovering: the time counts no further, and an averaging window begun starts again.
    if (learning_time_s_ > half) learning_time_s_ = half;
    sum_output_rad_s_ = sum_time_s_ = 0;
    return;
  }
  learning_time_s_ += dt_s;
  // The first half lets the integrator settle after takeoff; the mean is taken over the second.
  if (learning_time_s_ <= half) return;
  if (!(sum_time_s_ > 0)) window_start_forward_mps_ = velocity_h.x();
  sum_output_rad_s_ += forward_output_rad * dt_s;
  sum_time_s_ += dt_s;
  if (learning_time_s_ < options_.bias_learning_s) return;
  // Holding still takes a mean output of (estimate − bias); what the vehicle accelerated meanwhile
  // the output did not yet supply.
  const double mean_output = sum_output_rad_s_ / sum_time_s_;
  const double mean_accel_rad =
      std::atan((velocity_h.x() - window_start_forward_mps_) / sum_time_s_ / kGravityMps2);
  const double correction = mean_accel_rad - mean_output;
  bias_rad_ += correction;
  // The feed-forward −bias changes by −correction: the integrator takes it back, the command
  // stays.
  forward_.set_integral(forward_.integral() + correction);
  bias_learned_ = true;
  learning_ = false;
}

drivers::AttitudeCommand VelocityLoop::Update(const VelocityReference& reference,
                                              const VehicleState& state,
                                              const drivers::FlightControllerStatus& status,
                                              double dt_s) {
  if (!reference.velocity_world_mps.allFinite() || !std::isfinite(reference.yaw_rate_radps) ||
      !state.velocity_mps.allFinite() || !std::isfinite(state.yaw_rad) ||
      !std::isfinite(state.roll_rad) || !std::isfinite(state.pitch_rad) || !std::isfinite(dt_s) ||
      !(dt_s > 0) || !std::isfinite(status.hover_thrust_n) || !(status.hover_thrust_n > 0)) {
    ++rejected_;
    return last_;
  }
  const VelocityLoopOptions& o = options_;
  const bool on_ground = state.on_ground;
  if (have_ground_state_ && was_on_ground_ && !on_ground && !std::isfinite(o.manual_pitch_bias_rad))
    StartBiasLearning();
  was_on_ground_ = on_ground;
  have_ground_state_ = true;

  drivers::AttitudeCommand out;
  if (on_ground && reference.velocity_world_mps.z() <= 0) {
    // Landed and not asked to climb: motors off, nothing to integrate.
    Reset();
    last_ = out;
    return out;
  }
  out.yaw_rate_radps =
      std::clamp(reference.yaw_rate_radps, -o.max_yaw_rate_radps, o.max_yaw_rate_radps);

  // Horizontal, in the heading frame (x forward, y left).
  const double c = std::cos(state.yaw_rad), s = std::sin(state.yaw_rad);
  auto to_heading = [&](const Eigen::Vector3d& w) {
    return Eigen::Vector2d(c * w.x() + s * w.y(), -s * w.x() + c * w.y());
  };
  const Eigen::Vector2d reference_h = to_heading(reference.velocity_world_mps);
  const Eigen::Vector2d velocity_h = to_heading(state.velocity_mps);
  const double bias_feed_forward = -bias_rad_;
  if (on_ground) {
    // Taking off: level (as far as the bias is known), no horizontal integration on the gear.
    forward_.Reset();
    left_.Reset();
    out.pitch_rad = std::clamp(bias_feed_forward, -o.max_tilt_rad, o.max_tilt_rad);
  } else {
    out.pitch_rad = forward_.Update(reference_h.x(), velocity_h.x(), dt_s, bias_feed_forward);
    // Positive roll accelerates toward −y: to the left takes a negative roll.
    out.roll_rad = -left_.Update(reference_h.y(), velocity_h.y(), dt_s);
    UpdateBiasLearning(out.pitch_rad - bias_feed_forward, reference_h, velocity_h, dt_s);
  }

  // Vertical: thrust around hover, divided by the tilt the board reports.
  const double accel =
      vertical_.Update(reference.velocity_world_mps.z(), state.velocity_mps.z(), dt_s);
  const double tilt = std::max(0.5, std::cos(state.roll_rad) * std::cos(state.pitch_rad));
  const double min_thrust = on_ground ? 0.0 : o.min_thrust_fraction * status.hover_thrust_n;
  const double max_thrust =
      status.max_thrust_n > 0 ? status.max_thrust_n : 2 * status.hover_thrust_n;
  out.thrust_n =
      std::clamp(status.hover_thrust_n * (1 + accel / kGravityMps2) / tilt, min_thrust, max_thrust);
  last_ = out;
  return out;
}

}  // namespace kestrel::agent::control
