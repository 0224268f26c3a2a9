#pragma once
// The velocity EKF run on the planar SLAM's output: position and heading in the world, velocity in
// the body frame, so that the particles need not carry a velocity.

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>

#include "shared/config/yaml_checker.h"
#include "shared/geometry/pose2d.h"
#include "shared/time/time.h"

namespace kestrel::agent::slam {

using Vector5d = Eigen::Matrix<double, 5, 1>;
using Matrix5d = Eigen::Matrix<double, 5, 5>;

struct VelocityEkfOptions {
  // Process noise of the constant-velocity model, as random walks: the variance added by a
  // prediction over dt seconds is sigma^2 * dt, so the filter does not depend on the call rate.
  double x_noise_m_per_sqrt_s = 0.01;
  double y_noise_m_per_sqrt_s = 0.01;
  double heading_noise_rad_per_sqrt_s = 0.05;
  double vx_noise_mps_per_sqrt_s = 0.05;  // body x (forward)
  double vy_noise_mps_per_sqrt_s = 0.05;  // body y (left)
  // Uncertainty at Initialize(): the pose as given, the velocity taken as zero.
  double initial_position_stddev_m = 0.05;
  double initial_heading_stddev_rad = 0.05;
  double initial_velocity_stddev_mps = 0.5;
};

// Reads the `velocity_ekf:` section: absent keys keep the defaults, unknown keys and values out of
// range are errors with their line. Returns checker->ok().
bool ParseVelocityEkfOptions(const YAML::Node& section, config::YamlChecker* checker,
                             VelocityEkfOptions* out);

// The EKF of the paper's "Velocity estimation" section (prediction g-check, correction by the
// SLAM pose with noise Q_t) on the state (x, y, theta, xdot_b, ydot_b). The paper's y equation
// has a sign typo (xdot sin(theta) - ydot cos(theta)); this filter uses the body-to-world rotation
// y += (xdot sin(theta) + ydot cos(theta)) dt. Thread-free; time is passed in.
class VelocityEkf {
 public:
  explicit VelocityEkf(const VelocityEkfOptions& options);

  // Starts the filter at world_T_body with zero velocity at time now; false (and nothing changes)
  // when the pose is not finite.
  bool Initialize(const geometry::Pose2D& world_T_body, Time now);

  // Moves the state forward to now with the constant-velocity model; false (nothing changes) when
  // not initialized or now is earlier than the state's time.
  bool Predict(Time now);

  // Predicts to now and fuses the SLAM pose world_T_body with covariance covariance_xy_theta of
  // (x, y, theta); false (nothing changes) when not initialized, now is earlier than the state's
  // time, or an input is not finite or the covariance is not symmetric positive definite.
  bool Correct(const geometry::Pose2D& world_T_body, const Eigen::Matrix3d& covariance_xy_theta,
               Time now);

  // Returns the state (x, y, theta, xdot_b, ydot_b) predicted over dt_s seconds, without wrapping
  // theta (the prediction's f).
  static Vector5d PredictState(const Vector5d& state, double dt_s);
  // Returns J_predicted_state, the Jacobian of PredictState with respect to state.
  static Matrix5d PredictionJacobian(const Vector5d& state, double dt_s);

  // Returns whether Initialize() has succeeded.
  bool initialized() const { return initialized_; }
  // Returns the time of the state.
  Time time() const { return time_; }
  // Returns the estimated world_T_body.
  geometry::Pose2D pose() const;
  // Returns the estimated velocity in the body frame (x forward, y left), m/s.
  Eigen::Vector2d velocity_body_mps() const { return state_.tail<2>(); }
  // Returns the estimated velocity rotated into the world frame, m/s.
  Eigen::Vector2d velocity_world_mps() const;
  // Returns the full state (x, y, theta, xdot_b, ydot_b).
  const Vector5d& state() const { return state_; }
  // Returns the 5x5 covariance of the state.
  const Matrix5d& covariance() const { return covariance_; }

 private:
  const VelocityEkfOptions options_;
  bool initialized_ = false;
  Time time_{};
  Vector5d state_ = Vector5d::Zero();
  Matrix5d covariance_ = Matrix5d::Zero();
};

}  // namespace kestrel::agent::slam
