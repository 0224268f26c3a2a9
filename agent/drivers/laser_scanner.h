#pragma once
// A planar laser range finder as the agent sees it, real or simulated.

#include <optional>
#include <vector>

#include "shared/time/time.h"

namespace kestrel::agent::drivers {

// One scan; NaN marks a beam without a return.
struct RangeScan {
  Time time{};
  uint32_t scan_id = 0;
  float angle_min_rad = 0;       // bearing of beam 0 in the vehicle frame, counter-clockwise from forward
  float angle_increment_rad = 0;
  float range_min_m = 0;
  float range_max_m = 0;
  std::vector<float> ranges_m;
};

class LaserScanner {
 public:
  virtual ~LaserScanner() = default;
  // Returns the scan completed since the last call, if any.
  virtual std::optional<RangeScan> TakeScan() = 0;
};

}  // namespace kestrel::agent::drivers
