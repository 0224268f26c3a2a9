#include "agent/safety/range_ttc_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kestrel::agent::safety {

RangeTtcFilter::RangeTtcFilter(const RangeTtcFilterOptions& options) : options_(options) {}

void RangeTtcFilter::Start(double rho_m, double v_rho_mps, Time time) {
  const double r = options_.measurement_noise_m;
  const double v = options_.initial_v_rho_stddev_mps;
  state_ << rho_m, v_rho_mps;
  covariance_ << r * r, 0.0, 0.0, v * v;
  time_ = time;
  initialized_ = true;
}

RangeTtcFilter::Outcome RangeTtcFilter::Update(double rho_m, Time time) {
  if (!std::isfinite(rho_m)) return Outcome::kRejected;
  if (!initialized_) {
    Start(rho_m, 0.0, time);
    return Outcome::kStarted;
  }
  if (time <= time_) return Outcome::kRejected;
  const double dt = ToSeconds(time - time_);
  if (dt > options_.restart_after_gap_s) {
    Start(rho_m, 0.0, time);
    return Outcome::kStarted;
  }

  // Prediction: F = [1 dt; 0 1], Q = diag(sigma_rho^2 dt, sigma_v^2 dt).
  Eigen::Matrix2d f;
  f << 1.0, dt, 0.0, 1.0;
  Eigen::Vector2d x = f * state_;
  Eigen::Matrix2d p = f * covariance_ * f.transpose();
  p(0, 0) += options_.rho_noise_m_per_sqrt_s * options_.rho_noise_m_per_sqrt_s * dt;
  p(1, 1) += options_.v_rho_noise_mps_per_sqrt_s * options_.v_rho_noise_mps_per_sqrt_s * dt;

  // Correction by rho: H = [1 0].
  const double r2 = options_.measurement_noise_m * options_.measurement_noise_m;
  const double s = p(0, 0) + r2;
  const double innovation = rho_m - x(0);
  const double gate = std::max(options_.gate_jump_m, options_.gate_sigmas * std::sqrt(s));
  const double v_max = options_.max_abs_v_rho_mps;
  if (std::abs(innovation) > gate) {
    // Another object is now the nearest: its distance is the measurement, the vehicle's motion
    // (hence v_rho) carries over; the jump itself says nothing about the speed.
    state_ << rho_m, std::clamp(state_(1), -v_max, v_max);
    covariance_(0, 0) = r2;
    covariance_(0, 1) = covariance_(1, 0) = 0.0;
    covariance_(1, 1) = p(1, 1);
    time_ = time;
    return Outcome::kJumped;
  }
  const Eigen::Vector2d k = p.col(0) / s;
  x += k * innovation;
  x(1) = std::clamp(x(1), -v_max, v_max);
  // Joseph form keeps the covariance symmetric positive definite.
  Eigen::Matrix2d i_kh = Eigen::Matrix2d::Identity();
  i_kh(0, 0) -= k(0);
  i_kh(1, 0) -= k(1);
  covariance_ = i_kh * p * i_kh.transpose() + k * r2 * k.transpose();
  state_ = x;
  time_ = time;
  return Outcome::kCorrected;
}

double RangeTtcFilter::RhoAt(Time now) const {
  if (now <= time_) return rho_m();
  return rho_m() + v_rho_mps() * ToSeconds(now - time_);
}

double RangeTtcFilter::TimeToCollision(double rho_m, double v_rho_mps) {
  if (!(v_rho_mps < 0.0)) return std::numeric_limits<double>::infinity();
  return std::max(0.0, -rho_m / v_rho_mps);
}

}  // namespace kestrel::agent::safety
