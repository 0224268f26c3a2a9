#pragma once
// The minimal simulation's world: a closed box-shaped room with box obstacles, loaded from a
// world file (resources/worlds/*.yaml, see docs/worlds.md). The digital twin replaces it.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "shared/geometry/pose2d.h"

namespace kestrel::agent::sim {

struct Obstacle {
  std::string name;
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d size_m = Eigen::Vector2d::Zero();
};

struct World {
  std::string name;
  Eigen::Vector2d room_size_m = Eigen::Vector2d::Zero();  // x, y; the room spans [0, size]
  double room_height_m = 0;
  std::vector<Obstacle> obstacles;
  Eigen::Vector3d start_position_m = Eigen::Vector3d::Zero();
  double start_yaw_rad = 0;
  // Every vertical face as a segment in the plane, with what it belongs to.
  std::vector<geometry::Segment2D> segments;
  std::vector<std::string> segment_owner;

  // Returns the distance from p to the nearest solid face, and its owner.
  double Clearance(const Eigen::Vector2d& p, std::string* nearest = nullptr) const;
  // Returns the distance along the ray to the nearest face, if any.
  std::optional<double> CastRay(const Eigen::Vector2d& origin, double bearing_rad) const;
  // True when p is inside an obstacle or outside the room.
  bool InsideSolid(const Eigen::Vector2d& p) const;
};

// Loads and validates a world file; returns an empty string or the problems, each naming the
// file, the line and the key. vehicle_radius_m checks that the start pose is free.
std::string LoadWorld(const std::string& path, double vehicle_radius_m, World* world);

}  // namespace kestrel::agent::sim
