#include "agent/sim/laser_sim.h"

#include <cmath>
#include <limits>

namespace kestrel::agent::sim {

LaserSim::LaserSim(const LaserSimOptions& options, const World* world, uint64_t seed)
    : options_(options), world_(world), rng_(seed) {}

void LaserSim::Sample(Time now, const Eigen::Vector2d& position_m, double yaw_rad) {
  drivers::RangeScan scan;
  scan.time = now;
  scan.scan_id = next_scan_id_++;
  scan.angle_increment_rad = static_cast<float>(options_.field_of_view_rad / (options_.beams - 1));
  scan.angle_min_rad = static_cast<float>(-options_.field_of_view_rad / 2);
  scan.range_min_m = static_cast<float>(options_.range_min_m);
  scan.range_max_m = static_cast<float>(options_.range_max_m);
  scan.ranges_m.resize(options_.beams);
  std::normal_distribution<double> noise(0.0, options_.noise_stddev_m);
  for (int i = 0; i < options_.beams; ++i) {
    const double bearing = yaw_rad + scan.angle_min_rad + i * static_cast<double>(scan.angle_increment_rad);
    const std::optional<double> hit = world_->CastRay(position_m, bearing);
    const double n = options_.noise_stddev_m > 0 ? noise(rng_) : 0.0;  // drawn for every beam: stable sequence
    float r = std::numeric_limits<float>::quiet_NaN();
    if (hit && *hit + n > options_.range_max_m) {
      r = std::numeric_limits<float>::infinity();  // beyond range, reported as such
    } else if (hit && *hit + n >= options_.range_min_m) {
      r = static_cast<float>(*hit + n);
    }
    scan.ranges_m[i] = r;
  }
  pending_ = std::move(scan);
}

std::optional<drivers::RangeScan> LaserSim::TakeScan() {
  std::optional<drivers::RangeScan> out;
  out.swap(pending_);
  return out;
}

}  // namespace kestrel::agent::sim
