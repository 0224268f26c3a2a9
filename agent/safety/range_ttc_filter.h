#pragma once
// The distance and approaching speed of the nearest obstacle in one direction, and its time to
// collision.

#include <Eigen/Core>

#include "agent/safety/collision_options.h"
#include "shared/time/time.h"

namespace kestrel::agent::safety {

// The EKF of the paper's "Collision avoidance" section (confined-space-lrf-inspection.md),
// one per sector, on the state (rho, v_rho): the prediction g-tilde
//   rho_t = rho_{t-1} + v_rho_{t-1} dt + N(0, sigma_rho),  v_rho_t = v_rho_{t-1} + N(0,
//   sigma_v_rho)
// (noises as random walks, variance sigma^2 dt), the correction by the sector's measured minimum
// rho with noise N(0, Q_t), and TTC_i = -rho_i / v_rho_i. The model is linear, so the EKF is a
// Kalman filter. Beyond the paper: a jump of the minimum (another object becomes the nearest)
// re-initialises rho instead of being read as a closing speed, v_rho is bounded, and a long gap
// restarts the filter. Thread-free; time is passed in.
class RangeTtcFilter {
 public:
  enum class Outcome { kStarted, kCorrected, kJumped, kRejected };

  explicit RangeTtcFilter(const RangeTtcFilterOptions& options);

  // Fuses the measured minimum rho_m taken at time: starts the filter on the first measurement
  // or after a gap longer than restart_after_gap_s, re-initialises rho on a jump beyond the gate,
  // else predicts to time and corrects. kRejected (nothing changes) when rho_m is not finite or
  // time is not after the last measurement.
  Outcome Update(double rho_m, Time time);

  // Forgets the state; the next Update starts again.
  void Reset() { initialized_ = false; }

  // Returns whether a measurement has been fused.
  bool initialized() const { return initialized_; }
  // Returns the time of the last fused measurement.
  Time time() const { return time_; }
  // Returns the filtered distance at time(), m.
  double rho_m() const { return state_(0); }
  // Returns the filtered rate of change of rho, m/s (negative: closing).
  double v_rho_mps() const { return state_(1); }
  // Returns rho predicted to now with the constant-velocity model, m (rho_m() when now is not
  // after time()).
  double RhoAt(Time now) const;
  // Returns the time to collision at time(), s.
  double ttc_s() const { return TimeToCollision(rho_m(), v_rho_mps()); }
  // Returns the covariance of (rho, v_rho).
  const Eigen::Matrix2d& covariance() const { return covariance_; }

  // Returns the paper's TTC = -rho_m / v_rho_mps, +infinity when v_rho_mps >= 0 (and 0 when
  // rho_m <= 0 while closing).
  static double TimeToCollision(double rho_m, double v_rho_mps);

 private:
  void Start(double rho_m, double v_rho_mps, Time time);

  const RangeTtcFilterOptions options_;
  bool initialized_ = false;
  Time time_{};
  Eigen::Vector2d state_ = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance_ = Eigen::Matrix2d::Identity();
};

}  // namespace kestrel::agent::safety
