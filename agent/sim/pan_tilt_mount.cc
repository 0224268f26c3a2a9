// The camera's tilt head: rate-limited toward the commanded angle (declared in camera_sim.h).
#include <algorithm>
#include <cmath>

#include "agent/sim/camera_sim.h"

namespace kestrel::agent::sim {

PanTiltMount::PanTiltMount(const CameraOptions& options)
    : options_(options),
      tilt_rad_(options.tilt_initial_rad),
      commanded_rad_(options.tilt_initial_rad) {}

bool PanTiltMount::CommandTilt(double tilt_rad) {
  if (!std::isfinite(tilt_rad)) return false;
  commanded_rad_ = std::clamp(tilt_rad, options_.tilt_min_rad, options_.tilt_max_rad);
  return true;
}

void PanTiltMount::Update(Time now) {
  if (!started_) {
    started_ = true;
    last_ = now;
    return;
  }
  const double dt = std::max(0.0, ToSeconds(now - last_));
  last_ = now;
  const double step = options_.tilt_rate_max_rad_s * dt;
  tilt_rad_ += std::clamp(commanded_rad_ - tilt_rad_, -step, step);
}

}  // namespace kestrel::agent::sim
