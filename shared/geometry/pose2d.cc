#include "shared/geometry/pose2d.h"

#include <algorithm>
#include <cmath>

namespace kestrel::geometry {

double NormalizeAngle(double angle_rad) {
  double a = std::fmod(angle_rad + M_PI, 2 * M_PI);
  if (a <= 0) a += 2 * M_PI;
  return a - M_PI;
}

Eigen::Vector2d Pose2D::operator*(const Eigen::Vector2d& p_child) const {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  return Eigen::Vector2d(c * p_child.x() - s * p_child.y(), s * p_child.x() + c * p_child.y()) +
         translation;
}

Pose2D Pose2D::operator*(const Pose2D& child_T_grandchild) const {
  return Pose2D{(*this) * child_T_grandchild.translation,
                NormalizeAngle(yaw_rad + child_T_grandchild.yaw_rad)};
}

Pose2D Pose2D::Inverse() const {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const Eigen::Vector2d t(-(c * translation.x() + s * translation.y()),
                          -(-s * translation.x() + c * translation.y()));
  return Pose2D{t, NormalizeAngle(-yaw_rad)};
}

std::optional<double> RaySegmentDistance(const Eigen::Vector2d& origin,
                                         const Eigen::Vector2d& unit_direction,
                                         const Segment2D& segment) {
  const Eigen::Vector2d e = segment.b - segment.a;
  const double denom = unit_direction.x() * e.y() - unit_direction.y() * e.x();
  if (std::abs(denom) < 1e-12) return std::nullopt;
  const Eigen::Vector2d w = segment.a - origin;
  const double t = (w.x() * e.y() - w.y() * e.x()) / denom;               // along the ray
  const double u = (w.x() * unit_direction.y() - w.y() * unit_direction.x()) / denom;  // along e
  if (t < 0 || u < 0 || u > 1) return std::nullopt;
  return t;
}

double PointSegmentDistance(const Eigen::Vector2d& p, const Segment2D& segment) {
  const Eigen::Vector2d e = segment.b - segment.a;
  const double len2 = e.squaredNorm();
  const double u = len2 > 0 ? std::clamp((p - segment.a).dot(e) / len2, 0.0, 1.0) : 0.0;
  return (segment.a + u * e - p).norm();
}

}  // namespace kestrel::geometry
