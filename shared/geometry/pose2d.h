#pragma once
// Planar rigid transforms and the ray casting the laser needs. Frames in names: world_T_body maps
// body-frame points into the world frame.

#include <Eigen/Core>
#include <optional>

namespace kestrel::geometry {

// Wraps an angle to (-pi, pi].
double NormalizeAngle(double angle_rad);

// A rigid transform in the plane: rotation by yaw_rad, then translation.
struct Pose2D {
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();
  double yaw_rad = 0;

  // Maps a point from this pose's child frame into its parent frame.
  Eigen::Vector2d operator*(const Eigen::Vector2d& p_child) const;
  // Composes parent_T_child * child_T_grandchild.
  Pose2D operator*(const Pose2D& child_T_grandchild) const;
  // Returns child_T_parent.
  Pose2D Inverse() const;
};

// A line segment between two points.
struct Segment2D {
  Eigen::Vector2d a;
  Eigen::Vector2d b;
};

// Returns the distance along the ray origin + t * unit_direction to its first hit with the
// segment, for t >= 0; nothing when the ray misses or runs parallel to it.
std::optional<double> RaySegmentDistance(const Eigen::Vector2d& origin,
                                         const Eigen::Vector2d& unit_direction,
                                         const Segment2D& segment);

// Returns the distance from point p to the closest point of the segment.
double PointSegmentDistance(const Eigen::Vector2d& p, const Segment2D& segment);

}  // namespace kestrel::geometry
