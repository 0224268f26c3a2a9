// The agent's glue to the map on the link: the localization's cloud and the latest scan's wall
// lines out to the OCUs as MapUpdate messages.

#include "agent/app/agent_map.h"

#include <sodium.h>

#include <algorithm>
#include <cmath>

#include "agent/app/agent.h"
#include "agent/slam/line_extraction.h"

namespace kestrel::agent::app {
namespace {

// The localization's voxel key: 21 bits per axis around the origin.
uint64_t VoxelKey(const Eigen::Vector3f& p, double inv_voxel_m) {
  auto key_of = [&](float c) {
    return static_cast<uint64_t>(static_cast<int64_t>(std::floor(c * inv_voxel_m)) + (1 << 20)) &
           0x1FFFFF;
  };
  return key_of(p.x()) | key_of(p.y()) << 21 | key_of(p.z()) << 42;
}

uint32_t RandomEpoch() {
  uint32_t epoch = 0;
  while (epoch == 0) epoch = randombytes_random();
  return epoch;
}

}  // namespace

MapStreamOptions MapStreamOptionsFor(const slam::LocalizationOptions& localization) {
  MapStreamOptions o;
  o.voxel_m = localization.cloud_voxel_m;
  o.laser_position_body_m = localization.laser_position_body_m.head<2>();
  return o;
}

MapStream::MapStream(const MapStreamOptions& options) : options_(options), epoch_(RandomEpoch()) {}

void MapStream::AddCloud(const std::vector<Eigen::Vector3f>& cloud_world_m) {
  const double inv_voxel_m = 1.0 / options_.voxel_m;
  for (const Eigen::Vector3f& p : cloud_world_m) {
    if (!logged_voxels_.insert(VoxelKey(p, inv_voxel_m)).second) continue;
    if (std::optional<protocol::MapPoint> q = protocol::MapPoint::FromMeters(p.x(), p.y(), p.z())) {
      log_.push_back(*q);
    } else {
      ++out_of_range_;
    }
  }
}

protocol::MapUpdate MapStream::TakeUpdate(Time now, Time scan_time,
                                          const std::vector<slam::LineFeature>& lines) {
  if (!started_) next_update_ = now;
  started_ = true;
  next_update_ += Seconds(options_.period_s);
  if (next_update_ <= now) next_update_ = now + Seconds(options_.period_s);  // after a stall

  protocol::MapUpdate m;
  m.time_us = ToMicros(scan_time);
  m.epoch = epoch_;
  m.update_id = ++update_id_;
  m.cloud_points = static_cast<uint32_t>(log_.size());
  const bool have_new = sent_end_ < log_.size();
  const bool have_old = sent_end_ > 0;
  const bool send_new = have_new && (!last_was_new_ || !have_old);
  size_t first = log_.size(), count = 0;
  if (send_new) {
    first = sent_end_;
    count = std::min(options_.max_points_per_update, log_.size() - sent_end_);
    sent_end_ += count;
  } else if (have_old) {
    // A cycle covers what had been sent when it began; later points wait for the next one.
    if (resend_cursor_ >= resend_end_) {
      resend_cursor_ = 0;
      resend_end_ = sent_end_;
    }
    first = resend_cursor_;
    count = std::min(options_.max_points_per_update, resend_end_ - resend_cursor_);
    resend_cursor_ += count;
  }
  last_was_new_ = send_new;
  m.first_index = static_cast<uint32_t>(first);
  m.points.assign(log_.begin() + static_cast<std::ptrdiff_t>(first),
                  log_.begin() + static_cast<std::ptrdiff_t>(first + count));

  const Eigen::Vector2f offset = options_.laser_position_body_m.cast<float>();
  for (size_t i = 0; i < std::min(lines.size(), options_.max_wall_lines); ++i) {
    const Eigen::Vector2f start = lines[i].start_m.cast<float>() + offset;
    const Eigen::Vector2f end = lines[i].end_m.cast<float>() + offset;
    protocol::WallLine w;
    w.start_m[0] = start.x();
    w.start_m[1] = start.y();
    w.end_m[0] = end.x();
    w.end_m[1] = end.y();
    m.walls.push_back(w);
  }
  return m;
}

void Agent::ServiceMap(Time now) {
  if (!map_stream_->Due(now)) return;
  // The cloud is copied and sorted only when it grew: a still map costs nothing.
  if (localization_->cloud_points() != map_cloud_points_seen_) {
    map_cloud_points_seen_ = localization_->cloud_points();
    map_stream_->AddCloud(localization_->Cloud());
  }
  // The SLAM's own lines of the latest scan: extracted once, for localization and the OCUs.
  const Time scan_time = latest_scan_time_ ? *latest_scan_time_ : now;
  const std::vector<slam::LineFeature>& lines = localization_->slam().last_lines();
  link_->Broadcast(map_stream_->TakeUpdate(now, scan_time, lines), now);
}

}  // namespace kestrel::agent::app
