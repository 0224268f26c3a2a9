#pragma once
// The minimal simulation's planar laser (270°, 1081 beams, 40 Hz by default): ray casting against
// the world with Gaussian range noise from a seeded generator, so a run is reproducible.

#include <optional>
#include <random>

#include "agent/drivers/laser_scanner.h"
#include "agent/sim/world.h"

namespace kestrel::agent::sim {

struct LaserSimOptions {
  int beams = 1081;
  double field_of_view_rad = 4.71238898038469;
  double range_min_m = 0.1;
  double range_max_m = 30.0;
  double noise_stddev_m = 0.01;
};

class LaserSim : public drivers::LaserScanner {
 public:
  LaserSim(const LaserSimOptions& options, const World* world, uint64_t seed);

  // Takes a scan from the given planar pose at time now; it is returned by the next TakeScan.
  void Sample(Time now, const Eigen::Vector2d& position_m, double yaw_rad);

  std::optional<drivers::RangeScan> TakeScan() override;

 private:
  const LaserSimOptions options_;
  const World* world_;
  std::mt19937_64 rng_;
  uint32_t next_scan_id_ = 1;
  std::optional<drivers::RangeScan> pending_;
};

}  // namespace kestrel::agent::sim
