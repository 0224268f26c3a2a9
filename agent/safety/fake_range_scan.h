#pragma once
// Test support: synthetic scans of the twin's laser (a Hokuyo UTM-30LX, 1081 beams over 270°) and
// vertical readings, from walls given as segments in the levelled body frame.

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "agent/drivers/laser_scanner.h"
#include "agent/drivers/range_sensor.h"
#include "shared/time/time.h"

namespace kestrel::agent::safety::testing {

constexpr double kPi = 3.14159265358979323846;
constexpr int kHokuyoBeams = 1081;
constexpr float kHokuyoAngleMinRad = static_cast<float>(-135.0 * kPi / 180.0);
constexpr float kHokuyoIncrementRad = static_cast<float>(0.25 * kPi / 180.0);
constexpr double kHokuyoPeriodS = 0.025;

// A wall or an obstacle's face from a to b, in the body frame (x forward, y left), m.
struct Segment {
  Eigen::Vector2d a;
  Eigen::Vector2d b;
};

// Returns a straight wall (200 m long) whose nearest point is distance_m along normal_rad.
inline Segment Wall(double distance_m, double normal_rad) {
  const Eigen::Vector2d n(std::cos(normal_rad), std::sin(normal_rad));
  const Eigen::Vector2d t(-n.y(), n.x());
  return {distance_m * n - 100.0 * t, distance_m * n + 100.0 * t};
}

// Returns the four walls of a rectangular room: front, left, back and right walls at these
// distances from the body centre.
inline std::vector<Segment> Room(double front_m, double left_m, double back_m, double right_m) {
  return {Wall(front_m, 0.0), Wall(left_m, 0.5 * kPi), Wall(back_m, kPi),
          Wall(right_m, -0.5 * kPi)};
}

// Appends the four faces of an axis-aligned square obstacle centred at centre, side side_m.
inline void AddBox(const Eigen::Vector2d& centre, double side_m, std::vector<Segment>* walls) {
  const double h = 0.5 * side_m;
  const Eigen::Vector2d c[4] = {centre + Eigen::Vector2d(h, h), centre + Eigen::Vector2d(-h, h),
                                centre + Eigen::Vector2d(-h, -h), centre + Eigen::Vector2d(h, -h)};
  for (int i = 0; i < 4; ++i) walls->push_back({c[i], c[(i + 1) % 4]});
}

// Returns the range along bearing angle_rad from the body centre to the nearest segment, or
// +infinity.
inline double CastRay(double angle_rad, const std::vector<Segment>& walls) {
  const Eigen::Vector2d d(std::cos(angle_rad), std::sin(angle_rad));
  auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
    return u.x() * v.y() - u.y() * v.x();
  };
  double best = std::numeric_limits<double>::infinity();
  for (const Segment& w : walls) {
    const Eigen::Vector2d e = w.b - w.a;
    const double den = cross(d, e);
    if (std::abs(den) < 1e-12) continue;
    const double t = cross(w.a, e) / den;
    const double s = cross(w.a, d) / den;
    if (t > 0 && s >= 0 && s <= 1) best = std::min(best, t);
  }
  return best;
}

// Returns the twin's scan at time of walls, with Gaussian range noise noise_m drawn from rng
// (none when rng is null); beyond 30 m or under 0.1 m a beam has no return (NaN).
inline drivers::RangeScan HokuyoScan(Time time, const std::vector<Segment>& walls,
                                     double noise_m = 0.0, std::mt19937* rng = nullptr,
                                     uint32_t scan_id = 0) {
  drivers::RangeScan scan;
  scan.time = time;
  scan.scan_id = scan_id;
  scan.angle_min_rad = kHokuyoAngleMinRad;
  scan.angle_increment_rad = kHokuyoIncrementRad;
  scan.range_min_m = 0.1f;
  scan.range_max_m = 30.0f;
  scan.ranges_m.resize(kHokuyoBeams);
  std::normal_distribution<double> noise(0.0, noise_m);
  for (int k = 0; k < kHokuyoBeams; ++k) {
    const double angle =
        static_cast<double>(kHokuyoAngleMinRad) + k * static_cast<double>(kHokuyoIncrementRad);
    double r = CastRay(angle, walls);
    if (rng != nullptr && std::isfinite(r)) r += noise(*rng);
    scan.ranges_m[k] = (r >= scan.range_min_m && r <= scan.range_max_m)
                           ? static_cast<float>(r)
                           : std::numeric_limits<float>::quiet_NaN();
  }
  return scan;
}

// Returns a one-segment (sonar) reading of range_m in direction at time (NaN: no return).
inline drivers::RangeReading SonarReading(drivers::RangeDirection direction, double range_m,
                                          Time time) {
  drivers::RangeReading reading;
  reading.time = time;
  reading.direction = direction;
  reading.range_min_m = 0.2f;
  reading.range_max_m = 7.65f;
  reading.segment_width_rad = 0.35f;
  reading.ranges_m = {static_cast<float>(range_m)};
  return reading;
}

}  // namespace kestrel::agent::safety::testing
