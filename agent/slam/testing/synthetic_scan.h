#pragma once
// Test support: laser scans of a polygonal 2D world, with seeded range noise.

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "agent/drivers/laser_scanner.h"
#include "shared/geometry/pose2d.h"

namespace kestrel::agent::slam::testing {

// A planar pose from x, y and yaw.
inline geometry::Pose2D Pose(double x_m, double y_m, double yaw_rad) {
  geometry::Pose2D p;
  p.translation = Eigen::Vector2d(x_m, y_m);
  p.yaw_rad = yaw_rad;
  return p;
}

struct ScanGeometry {
  int beams = 361;
  double angle_min_rad = -M_PI / 2;
  double angle_increment_rad = M_PI / 360;
  float range_min_m = 0.1f;
  float range_max_m = 30.f;
};

// Walls of a rectangle [x0, x1] × [y0, y1], plus any extra segments.
inline std::vector<geometry::Segment2D> Room(double x0, double y0, double x1, double y1) {
  return {{{x0, y0}, {x1, y0}}, {{x1, y0}, {x1, y1}}, {{x1, y1}, {x0, y1}}, {{x0, y1}, {x0, y0}}};
}

// The scan seen from world_T_body; beams that meet nothing within range are NaN.
inline drivers::RangeScan Scan(const std::vector<geometry::Segment2D>& world,
                               const geometry::Pose2D& world_T_body, const ScanGeometry& g,
                               double noise_sigma_m, std::mt19937_64* rng) {
  drivers::RangeScan s;
  s.angle_min_rad = static_cast<float>(g.angle_min_rad);
  s.angle_increment_rad = static_cast<float>(g.angle_increment_rad);
  s.range_min_m = g.range_min_m;
  s.range_max_m = g.range_max_m;
  s.ranges_m.resize(static_cast<size_t>(g.beams));
  std::normal_distribution<double> noise(0.0, noise_sigma_m);
  for (int i = 0; i < g.beams; ++i) {
    const double a = world_T_body.yaw_rad + g.angle_min_rad + i * g.angle_increment_rad;
    const Eigen::Vector2d d(std::cos(a), std::sin(a));
    double best = std::numeric_limits<double>::infinity();
    for (const geometry::Segment2D& seg : world) {
      if (const auto t = geometry::RaySegmentDistance(world_T_body.translation, d, seg))
        best = std::min(best, *t);
    }
    const double r = best + (rng && noise_sigma_m > 0 ? noise(*rng) : 0.0);
    s.ranges_m[static_cast<size_t>(i)] = std::isfinite(best) && r <= g.range_max_m
                                             ? static_cast<float>(r)
                                             : std::numeric_limits<float>::quiet_NaN();
  }
  return s;
}

}  // namespace kestrel::agent::slam::testing
