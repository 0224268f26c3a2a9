#include "agent/control/position_loop.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace kestrel::agent::control {
namespace {

double WrapAngle(double a) { return std::remainder(a, 2 * M_PI); }

PidGains Correction(double ki, double max_integral) {
  PidGains g;
  g.ki = ki;
  g.max_integral = max_integral;
  return g;
}

PidGains YawGains(const PositionLoopOptions& o) {
  PidGains g;
  g.kp = o.yaw_p_per_s;
  g.ki = o.yaw_i_per_s2;
  g.kd = o.yaw_d;
  g.max_integral = 0.5 * o.max_yaw_rate_radps;
  g.max_output = o.max_yaw_rate_radps;
  g.derivative_cutoff_hz = 10;
  return g;
}

const PositionLoopOptions& Checked(const PositionLoopOptions& o) {
  const std::string error = ValidatePositionLoopOptions(o);
  if (!error.empty()) throw std::invalid_argument(error);
  return o;
}

}  // namespace

std::string ValidatePositionLoopOptions(const PositionLoopOptions& o) {
  std::ostringstream out;
  auto positive = [&](double v, const char* name) {
    if (!(std::isfinite(v) && v > 0))
      out << "position loop: " << name << " = " << v << " must be > 0; ";
  };
  auto non_negative = [&](double v, const char* name) {
    if (!(std::isfinite(v) && v >= 0))
      out << "position loop: " << name << " = " << v << " must be >= 0; ";
  };
  positive(o.horizontal_p_per_s, "horizontal_p_per_s");
  positive(o.horizontal_brake_mps2, "horizontal_brake_mps2");
  non_negative(o.horizontal_i_per_s2, "horizontal_i_per_s2");
  non_negative(o.max_horizontal_integral_mps, "max_horizontal_integral_mps");
  positive(o.vertical_p_per_s, "vertical_p_per_s");
  positive(o.vertical_brake_mps2, "vertical_brake_mps2");
  non_negative(o.vertical_i_per_s2, "vertical_i_per_s2");
  non_negative(o.max_vertical_integral_mps, "max_vertical_integral_mps");
  positive(o.yaw_p_per_s, "yaw_p_per_s");
  non_negative(o.yaw_i_per_s2, "yaw_i_per_s2");
  non_negative(o.yaw_d, "yaw_d");
  positive(o.max_yaw_rate_radps, "max_yaw_rate_radps");
  std::string s = out.str();
  if (!s.empty()) s.resize(s.size() - 2);
  return s;
}

PositionLoop::PositionLoop(const PositionLoopOptions& options)
    : options_(Checked(options)),
      x_(Correction(options.horizontal_i_per_s2, options.max_horizontal_integral_mps)),
      y_(Correction(options.horizontal_i_per_s2, options.max_horizontal_integral_mps)),
      z_(Correction(options.vertical_i_per_s2, options.max_vertical_integral_mps)),
      yaw_(YawGains(options)) {}

void PositionLoop::Reset() {
  x_.Reset();
  y_.Reset();
  z_.Reset();
  yaw_.Reset();
  have_previous_yaw_ = false;
}

double PositionLoop::ShapedSpeed(double error, double gain_per_s, double brake_mps2,
                                 double max_speed_mps) {
  const double d = std::abs(error);
  const double speed = std::min({max_speed_mps, gain_per_s * d, std::sqrt(2 * brake_mps2 * d)});
  return std::copysign(std::max(0.0, speed), error);
}

double PositionLoop::Axis(Pid* correction, double target, double position, double gain,
                          double brake, double max_speed, double dt_s) {
  const double e = target - position;
  const double shaped = ShapedSpeed(e, gain, brake, max_speed);
  // Inside the linear zone only: far away the profile, not an error, sets the speed.
  correction->set_integrating(std::abs(shaped) < max_speed &&
                              std::abs(gain * e) <= std::sqrt(2 * brake * std::abs(e)));
  return shaped + correction->Update(target, position, dt_s);
}

double PositionLoop::YawRateToward(double target_yaw_rad, double yaw_rad, double dt_s) {
  if (!std::isfinite(target_yaw_rad) || !std::isfinite(yaw_rad) || !std::isfinite(dt_s) ||
      !(dt_s > 0)) {
    ++rejected_;
    return yaw_.last_output();
  }
  const double rate = have_previous_yaw_ ? WrapAngle(yaw_rad - previous_yaw_rad_) / dt_s : 0.0;
  previous_yaw_rad_ = yaw_rad;
  have_previous_yaw_ = true;
  return yaw_.UpdateWithRate(WrapAngle(target_yaw_rad - yaw_rad), rate, dt_s);
}

VelocityReference PositionLoop::Update(const PositionTarget& target, const VehicleState& state,
                                       double dt_s, double max_speed_mps, double max_climb_mps) {
  if (!target.position_world_m.allFinite() || !target.feed_forward_velocity_world_mps.allFinite() ||
      !std::isfinite(target.yaw_rad) || !state.position_m.allFinite() ||
      !std::isfinite(state.yaw_rad) || !std::isfinite(dt_s) || !(dt_s > 0) ||
      !std::isfinite(max_speed_mps) || !(max_speed_mps >= 0) || !std::isfinite(max_climb_mps) ||
      !(max_climb_mps >= 0)) {
    ++rejected_;
    return last_;
  }
  const PositionLoopOptions& o = options_;
  const Eigen::Vector3d& p = state.position_m;
  const Eigen::Vector3d& t = target.position_world_m;
  VelocityReference out;
  Eigen::Vector3d& v = out.velocity_world_mps;
  v.x() =
      Axis(&x_, t.x(), p.x(), o.horizontal_p_per_s, o.horizontal_brake_mps2, max_speed_mps, dt_s);
  v.y() =
      Axis(&y_, t.y(), p.y(), o.horizontal_p_per_s, o.horizontal_brake_mps2, max_speed_mps, dt_s);
  v.z() = Axis(&z_, t.z(), p.z(), o.vertical_p_per_s, o.vertical_brake_mps2, max_climb_mps, dt_s);
  v += target.feed_forward_velocity_world_mps;
  const double horizontal = v.head<2>().norm();
  if (horizontal > max_speed_mps) v.head<2>() *= max_speed_mps / horizontal;
  v.z() = std::clamp(v.z(), -max_climb_mps, max_climb_mps);
  out.yaw_rate_radps = YawRateToward(target.yaw_rad, state.yaw_rad, dt_s);
  last_ = out;
  return out;
}

}  // namespace kestrel::agent::control
