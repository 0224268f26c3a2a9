#include "agent/slam/wall_landmark.h"

#include <cmath>

namespace kestrel::agent::slam {
namespace {

double WrapTwoPi(double a) {
  a = std::fmod(a, 2 * M_PI);
  return a < 0 ? a + 2 * M_PI : a;
}

}  // namespace

Eigen::Vector2d PredictMeasurement(const WallLandmark& wall, const geometry::Pose2D& world_T_body) {
  const double r = wall.mean.x(), alpha = wall.mean.y();
  const double x = world_T_body.translation.x(), y = world_T_body.translation.y();
  const double r_hat = wall.v * (r - x * std::cos(alpha) - y * std::sin(alpha));
  const double alpha_hat = alpha - world_T_body.yaw_rad + (wall.v < 0 ? M_PI : 0.0);
  return Eigen::Vector2d(r_hat, WrapTwoPi(alpha_hat));
}

Eigen::Matrix2d MeasurementJacobianWall(const WallLandmark& wall,
                                        const geometry::Pose2D& world_T_body) {
  const double alpha = wall.mean.y();
  const double x = world_T_body.translation.x(), y = world_T_body.translation.y();
  Eigen::Matrix2d h;
  h << wall.v, wall.v * (x * std::sin(alpha) - y * std::cos(alpha)), 0, 1;
  return h;
}

Eigen::Matrix<double, 2, 3> MeasurementJacobianPose(const WallLandmark& wall,
                                                    const geometry::Pose2D& world_T_body) {
  (void)world_T_body;
  const double alpha = wall.mean.y();
  Eigen::Matrix<double, 2, 3> h;
  h << -wall.v * std::cos(alpha), -wall.v * std::sin(alpha), 0, 0, 0, -1;
  return h;
}

Eigen::Vector2d Innovation(const Eigen::Vector2d& z, const Eigen::Vector2d& z_hat) {
  return Eigen::Vector2d(z.x() - z_hat.x(), geometry::NormalizeAngle(z.y() - z_hat.y()));
}

WallLandmark WallFromLine(const LineFeature& line, const geometry::Pose2D& world_T_body,
                          const WallLandmarkOptions& options) {
  const double beta = line.alpha_rad + world_T_body.yaw_rad;  // the normal toward the wall, world
  const Eigen::Vector2d n(std::cos(beta), std::sin(beta));
  const Eigen::Vector2d& t = world_T_body.translation;
  const double c = n.dot(t) + line.r_m;  // the line is n · p = c
  // ∂(c, β)/∂(ρ, φ): c moves with ρ one for one and with φ by n'(β) · t.
  Eigen::Matrix2d j;
  j << 1, -t.x() * std::sin(beta) + t.y() * std::cos(beta), 0, 1;
  WallLandmark wall;
  wall.mean = Eigen::Vector2d(c, beta);
  wall.v = 1;
  if (c < 0) {
    // The world origin is behind the wall: store the normal from the origin's side.
    wall.mean = Eigen::Vector2d(-c, beta + M_PI);
    wall.v = -1;
    j.row(0) *= -1;
  }
  wall.mean.y() = WrapTwoPi(wall.mean.y());
  wall.covariance = j * InflatedCovariance(line, options) * j.transpose();
  wall.visibility = options.initial_visibility;
  // The seen extent along the wall's tangent (−sin α, cos α).
  const Eigen::Vector2d tangent(-std::sin(wall.mean.y()), std::cos(wall.mean.y()));
  const double a = tangent.dot(world_T_body * line.start_m);
  const double b = tangent.dot(world_T_body * line.end_m);
  wall.extent_min_m = std::min(a, b);
  wall.extent_max_m = std::max(a, b);
  return wall;
}

Eigen::Matrix2d InflatedCovariance(const LineFeature& line, const WallLandmarkOptions& options) {
  Eigen::Matrix2d c = line.covariance;
  c(0, 0) += options.min_line_sigma_m * options.min_line_sigma_m;
  c(1, 1) += options.min_line_sigma_rad * options.min_line_sigma_rad;
  return c;
}

void Normalize(WallLandmark* wall) {
  if (wall->mean.x() < 0) {
    wall->mean.x() = -wall->mean.x();
    wall->mean.y() += M_PI;
    wall->v = -wall->v;
    // (r, α) → (−r, α + π): the covariance's off-diagonal changes sign.
    wall->covariance(0, 1) = -wall->covariance(0, 1);
    wall->covariance(1, 0) = -wall->covariance(1, 0);
    std::swap(wall->extent_min_m, wall->extent_max_m);
    wall->extent_min_m = -wall->extent_min_m;
    wall->extent_max_m = -wall->extent_max_m;
  }
  wall->mean.y() = WrapTwoPi(wall->mean.y());
}

}  // namespace kestrel::agent::slam
