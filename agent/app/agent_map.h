#pragma once
// The map on the link (MapUpdate, docs/protocol.md): the localization's wall cloud as a log that
// only grows, sent to the OCUs a range at a time with the latest scan's wall lines.

#include <Eigen/Core>
#include <cstdint>
#include <unordered_set>
#include <vector>

#include "agent/slam/line_feature.h"
#include "agent/slam/localization.h"
#include "shared/protocol/messages.h"
#include "shared/time/time.h"

namespace kestrel::agent::app {

struct MapStreamOptions {
  double voxel_m = 0.10;  // the localization's cloud_voxel_m: each of its voxels is logged once
  double period_s = 0.5;  // one MapUpdate per period
  // 24.6 KB of points, 22 fragments: at 2 Hz at most 50 KB/s with the lines.
  size_t max_points_per_update = 4096;
  size_t max_wall_lines = 64;
  // The laser in the body frame (x forward, y left): moves the lines from its frame to the
  // vehicle's.
  Eigen::Vector2d laser_position_body_m = Eigen::Vector2d::Zero();
};

// The defaults with the localization's voxel and laser mount.
MapStreamOptions MapStreamOptionsFor(const slam::LocalizationOptions& localization);

// The wall cloud as the OCUs receive it. Each voxel is logged when first seen, at its mean then
// (quantized to cm), and keeps its place in the log; the log is sent once as new points, and resent
// in turn, a slice in every other update, so that an OCU that joined late or lost an update fills
// its gaps without asking. New points go first but never twice in a row while there is anything to
// resend: a full 200 000-point log is resent within 50 s, while up to 4096 new points a second
// get through.
class MapStream {
 public:
  // A new log with a random non-zero epoch.
  explicit MapStream(const MapStreamOptions& options);

  // Logs the points of cloud_world_m whose voxel is not in the log yet (a voxel's mean always lies
  // in its voxel, so the voxel is found again as the mean moves). Points beyond the ±327 m of the
  // wire are counted in out_of_range().
  void AddCloud(const std::vector<Eigen::Vector3f>& cloud_world_m);
  // True when the period has passed since the last update taken (and at the first call).
  bool Due(Time now) const { return !started_ || now >= next_update_; }
  // Returns the next update with the lines of the scan taken at scan_time (laser frame, levelled),
  // sent in the vehicle frame; at most max_wall_lines of them.
  protocol::MapUpdate TakeUpdate(Time now, Time scan_time,
                                 const std::vector<slam::LineFeature>& lines);

  uint32_t epoch() const { return epoch_; }
  const std::vector<protocol::MapPoint>& log() const { return log_; }
  uint64_t out_of_range() const { return out_of_range_; }

 private:
  const MapStreamOptions options_;
  const uint32_t epoch_;
  uint32_t update_id_ = 0;
  std::vector<protocol::MapPoint> log_;
  std::unordered_set<uint64_t> logged_voxels_;
  size_t sent_end_ = 0;       // log_[0, sent_end_) went out as new points
  size_t resend_cursor_ = 0;  // where the next resent slice starts
  size_t resend_end_ = 0;     // the end of this resend cycle
  bool last_was_new_ = false;
  uint64_t out_of_range_ = 0;
  bool started_ = false;
  Time next_update_{};
};

}  // namespace kestrel::agent::app
