#pragma once
// A vertical range sensor (a sonar or a multi-segment Leddar) looking up or down, real or simulated.

#include <optional>
#include <vector>

#include "shared/time/time.h"

namespace kestrel::agent::drivers {

enum class RangeDirection : uint8_t { kUp, kDown };

// One reading; a sonar has one segment, a Leddar M16 sixteen. NaN marks a segment without a return.
struct RangeReading {
  Time time{};
  RangeDirection direction = RangeDirection::kDown;
  float range_min_m = 0;
  float range_max_m = 0;
  float segment_width_rad = 0;      // angular width of one segment (a sonar: its whole beam)
  float segment_height_rad = 0;     // along the body's x axis (a sonar's round beam: 0)
  std::vector<float> ranges_m;      // segments side by side across the body's y axis
};

class RangeSensor {
 public:
  virtual ~RangeSensor() = default;
  // Returns the reading completed since the last call, if any.
  virtual std::optional<RangeReading> TakeReading() = 0;
};

}  // namespace kestrel::agent::drivers
