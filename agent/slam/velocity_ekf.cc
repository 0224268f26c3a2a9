#include "agent/slam/velocity_ekf.h"

#include <Eigen/Cholesky>
#include <cmath>

namespace kestrel::agent::slam {

namespace {

// Wraps to (-pi, pi]; local so that the filters need only kestrel_config and Eigen.
double WrapAngle(double a) {
  a = std::remainder(a, 2 * M_PI);
  return a <= -M_PI ? a + 2 * M_PI : a;
}

bool Finite(const geometry::Pose2D& p) {
  return p.translation.allFinite() && std::isfinite(p.yaw_rad);
}

}  // namespace

bool ParseVelocityEkfOptions(const YAML::Node& section, config::YamlChecker* checker,
                             VelocityEkfOptions* out) {
  VelocityEkfOptions o = *out;
  const std::string w = "velocity_ekf";
  checker->OnlyKeys(
      section, w,
      {"x_noise_m_per_sqrt_s", "y_noise_m_per_sqrt_s", "heading_noise_rad_per_sqrt_s",
       "vx_noise_mps_per_sqrt_s", "vy_noise_mps_per_sqrt_s", "initial_position_stddev_m",
       "initial_heading_stddev_rad", "initial_velocity_stddev_mps"});
  // Zero process noise would let the covariance collapse and the filter stop listening.
  checker->NumberIn(section, "x_noise_m_per_sqrt_s", w, 1e-6, 10, &o.x_noise_m_per_sqrt_s);
  checker->NumberIn(section, "y_noise_m_per_sqrt_s", w, 1e-6, 10, &o.y_noise_m_per_sqrt_s);
  checker->NumberIn(section, "heading_noise_rad_per_sqrt_s", w, 1e-6, 10,
                    &o.heading_noise_rad_per_sqrt_s);
  checker->NumberIn(section, "vx_noise_mps_per_sqrt_s", w, 1e-6, 10, &o.vx_noise_mps_per_sqrt_s);
  checker->NumberIn(section, "vy_noise_mps_per_sqrt_s", w, 1e-6, 10, &o.vy_noise_mps_per_sqrt_s);
  checker->NumberIn(section, "initial_position_stddev_m", w, 1e-6, 100,
                    &o.initial_position_stddev_m);
  checker->NumberIn(section, "initial_heading_stddev_rad", w, 1e-6, 4,
                    &o.initial_heading_stddev_rad);
  checker->NumberIn(section, "initial_velocity_stddev_mps", w, 1e-6, 100,
                    &o.initial_velocity_stddev_mps);
  if (checker->ok()) *out = o;
  return checker->ok();
}

VelocityEkf::VelocityEkf(const VelocityEkfOptions& options) : options_(options) {}

bool VelocityEkf::Initialize(const geometry::Pose2D& world_T_body, Time now) {
  if (!Finite(world_T_body)) return false;
  state_ << world_T_body.translation, WrapAngle(world_T_body.yaw_rad), 0, 0;
  const double p = options_.initial_position_stddev_m * options_.initial_position_stddev_m;
  const double h = options_.initial_heading_stddev_rad * options_.initial_heading_stddev_rad;
  const double v = options_.initial_velocity_stddev_mps * options_.initial_velocity_stddev_mps;
  covariance_ = Vector5d(p, p, h, v, v).asDiagonal();
  time_ = now;
  initialized_ = true;
  return true;
}

Vector5d VelocityEkf::PredictState(const Vector5d& s, double dt_s) {
  const double c = std::cos(s[2]);
  const double n = std::sin(s[2]);
  Vector5d out = s;
  // Body-to-world rotation of the body velocity (the paper's y line has the sign of ydot wrong).
  out[0] += (s[3] * c - s[4] * n) * dt_s;
  out[1] += (s[3] * n + s[4] * c) * dt_s;
  return out;
}

Matrix5d VelocityEkf::PredictionJacobian(const Vector5d& s, double dt_s) {
  const double c = std::cos(s[2]);
  const double n = std::sin(s[2]);
  Matrix5d j = Matrix5d::Identity();
  j(0, 2) = (-s[3] * n - s[4] * c) * dt_s;
  j(0, 3) = c * dt_s;
  j(0, 4) = -n * dt_s;
  j(1, 2) = (s[3] * c - s[4] * n) * dt_s;
  j(1, 3) = n * dt_s;
  j(1, 4) = c * dt_s;
  return j;
}

bool VelocityEkf::Predict(Time now) {
  if (!initialized_ || now < time_) return false;
  const double dt = ToSeconds(now - time_);
  if (dt == 0) return true;
  const Matrix5d f = PredictionJacobian(state_, dt);
  state_ = PredictState(state_, dt);
  state_[2] = WrapAngle(state_[2]);
  const Vector5d sigma(options_.x_noise_m_per_sqrt_s, options_.y_noise_m_per_sqrt_s,
                       options_.heading_noise_rad_per_sqrt_s, options_.vx_noise_mps_per_sqrt_s,
                       options_.vy_noise_mps_per_sqrt_s);
  covariance_ = f * covariance_ * f.transpose();
  covariance_.diagonal() += sigma.cwiseProduct(sigma) * dt;
  covariance_ = 0.5 * (covariance_ + covariance_.transpose());
  time_ = now;
  return true;
}

bool VelocityEkf::Correct(const geometry::Pose2D& world_T_body,
                          const Eigen::Matrix3d& covariance_xy_theta, Time now) {
  if (!initialized_ || now < time_ || !Finite(world_T_body) || !covariance_xy_theta.allFinite()) {
    return false;
  }
  const Eigen::Matrix3d& q = covariance_xy_theta;
  if (!q.isApprox(q.transpose(), 1e-9) || q.llt().info() != Eigen::Success) return false;
  const Vector5d saved_state = state_;
  const Matrix5d saved_covariance = covariance_;
  const Time saved_time = time_;
  Predict(now);

  // H = [I3 0]: the SLAM measures the pose part of the state directly.
  Eigen::Vector3d innovation(world_T_body.translation.x() - state_[0],
                             world_T_body.translation.y() - state_[1],
                             WrapAngle(world_T_body.yaw_rad - state_[2]));
  const Eigen::Matrix3d s = covariance_.topLeftCorner<3, 3>() + q;
  const Eigen::LLT<Eigen::Matrix3d> llt(s);
  if (llt.info() != Eigen::Success) {
    state_ = saved_state;
    covariance_ = saved_covariance;
    time_ = saved_time;
    return false;
  }
  // K = P H^T S^-1, with P H^T the first three columns of P.
  const Eigen::Matrix<double, 5, 3> k =
      llt.solve(covariance_.leftCols<3>().transpose()).transpose();
  state_ += k * innovation;
  state_[2] = WrapAngle(state_[2]);
  // Joseph form keeps the covariance symmetric positive definite under rounding.
  Eigen::Matrix<double, 5, 5> i_kh = Matrix5d::Identity();
  i_kh.leftCols<3>() -= k;
  covariance_ = i_kh * covariance_ * i_kh.transpose() + k * q * k.transpose();
  covariance_ = 0.5 * (covariance_ + covariance_.transpose());
  return true;
}

geometry::Pose2D VelocityEkf::pose() const {
  geometry::Pose2D p;
  p.translation = state_.head<2>();
  p.yaw_rad = state_[2];
  return p;
}

Eigen::Vector2d VelocityEkf::velocity_world_mps() const {
  const double c = std::cos(state_[2]);
  const double n = std::sin(state_[2]);
  return Eigen::Vector2d(c * state_[3] - n * state_[4], n * state_[3] + c * state_[4]);
}

}  // namespace kestrel::agent::slam
