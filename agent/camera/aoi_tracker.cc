#include "agent/camera/aoi_tracker.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace kestrel::agent::camera {

namespace {

std::string CheckSize(const char* name, int width_px, int height_px, int step_px) {
  if (width_px < step_px || height_px < step_px || width_px % step_px != 0 ||
      height_px % step_px != 0) {
    return std::string(name) + " " + std::to_string(width_px) + " x " + std::to_string(height_px) +
           " must be positive multiples of aoi_step_px " + std::to_string(step_px);
  }
  return "";
}

// Rounds a size in pixels down to the step, at least one step and at most max_px.
int StepSize(double size_px, int step_px, int min_px, int max_px) {
  const double clamped =
      std::clamp(size_px, static_cast<double>(min_px), static_cast<double>(max_px));
  return std::max(step_px, static_cast<int>(std::floor(clamped / step_px)) * step_px);
}

// Returns the offset (a multiple of step_px, inside [0, sensor_px - size_px]) that centres an AOI
// of size_px on center_px; the AOI's centre is at offset + (size - 1) / 2.
int StepOffset(double center_px, int size_px, int sensor_px, int step_px) {
  const int max_offset = (sensor_px - size_px) / step_px * step_px;
  const double ideal = center_px - 0.5 * (size_px - 1);
  const double stepped = std::isfinite(ideal) ? std::round(ideal / step_px) * step_px : 0.0;
  return static_cast<int>(std::clamp(stepped, 0.0, static_cast<double>(max_offset)));
}

}  // namespace

std::string ValidateAoiTrackerOptions(const AoiTrackerOptions& o) {
  if (!(o.move_threshold_m >= 0 && std::isfinite(o.move_threshold_m))) {
    return "move_threshold_m " + std::to_string(o.move_threshold_m) +
           " must be finite and not negative";
  }
  if (o.aoi_step_px < 1 || o.aoi_step_px > 64) {
    return "aoi_step_px " + std::to_string(o.aoi_step_px) + " is outside 1..64";
  }
  for (const std::string& e :
       {CheckSize("detail size", o.detail_width_px, o.detail_height_px, o.aoi_step_px),
        CheckSize("min detail size", o.min_detail_width_px, o.min_detail_height_px, o.aoi_step_px),
        CheckSize("max detail size", o.max_detail_width_px, o.max_detail_height_px,
                  o.aoi_step_px)}) {
    if (!e.empty()) return e;
  }
  if (o.min_detail_width_px > o.max_detail_width_px ||
      o.min_detail_height_px > o.max_detail_height_px) {
    return "min detail size " + std::to_string(o.min_detail_width_px) + " x " +
           std::to_string(o.min_detail_height_px) + " exceeds max detail size " +
           std::to_string(o.max_detail_width_px) + " x " + std::to_string(o.max_detail_height_px);
  }
  if (!(o.zoom_margin > 0 && std::isfinite(o.zoom_margin))) {
    return "zoom_margin " + std::to_string(o.zoom_margin) + " must be positive and finite";
  }
  if (o.read_margin_px < 0 || o.read_margin_px % o.aoi_step_px != 0) {
    return "read_margin_px " + std::to_string(o.read_margin_px) +
           " must be a non-negative multiple of aoi_step_px " + std::to_string(o.aoi_step_px);
  }
  if (!(o.min_depth_m > 0 && std::isfinite(o.min_depth_m))) {
    return "min_depth_m " + std::to_string(o.min_depth_m) + " must be positive and finite";
  }
  return "";
}

const char* AoiTrackStateName(AoiTrackState state) {
  switch (state) {
    case AoiTrackState::kNone:
      return "none";
    case AoiTrackState::kTracking:
      return "tracking";
    case AoiTrackState::kOutOfView:
      return "out of view";
  }
  return "unknown";
}

AoiTracker::AoiTracker(const AoiTrackerOptions& options, const geometry::PinholeIntrinsics& sensor)
    : options_(options), camera_(sensor) {
  std::string error = ValidateAoiTrackerOptions(options_);
  if (error.empty()) error = CheckIntrinsics(sensor);
  if (error.empty() && options_.detail_width_px > sensor.width_px) {
    error = "detail_width_px " + std::to_string(options_.detail_width_px) +
            " exceeds the sensor's width " + std::to_string(sensor.width_px);
  }
  if (error.empty() && options_.detail_height_px > sensor.height_px) {
    error = "detail_height_px " + std::to_string(options_.detail_height_px) +
            " exceeds the sensor's height " + std::to_string(sensor.height_px);
  }
  if (!error.empty()) throw std::invalid_argument("AoiTracker: " + error);
}

std::string AoiTracker::SetTarget(const AoiTarget& target) {
  if (!target.center_world_m.allFinite() || !std::isfinite(target.width_m) ||
      !std::isfinite(target.height_m) || target.width_m < 0 || target.height_m < 0) {
    return "AOI target refused: its centre and size must be finite and the size not negative";
  }
  ClearTarget();
  target_ = target;
  return "";
}

void AoiTracker::ClearTarget() {
  target_.reset();
  placed_target_camera_m_.reset();
  correction_px_.reset();
  const Time time = status_.time;
  status_ = AoiTrackStatus{};
  status_.time = time;
}

void AoiTracker::SetImageCorrection(const std::optional<Eigen::Vector2d>& correction_px) {
  correction_px_ = correction_px && correction_px->allFinite() ? correction_px : std::nullopt;
}

std::optional<Eigen::Vector2d> AoiTracker::Project(const Eigen::Isometry3d& world_T_camera) const {
  if (!target_ || !CheckRigidTransform(world_T_camera).empty()) return std::nullopt;
  const Eigen::Vector3d target_camera_m = world_T_camera.inverse() * target_->center_world_m;
  if (target_camera_m.z() < options_.min_depth_m) return std::nullopt;
  return camera_.Project(target_camera_m);
}

geometry::SensorReadout AoiTracker::AoiAt(const Eigen::Vector2d& center_px, double depth_m) const {
  const geometry::PinholeIntrinsics& k = camera_.intrinsics();
  const int step = options_.aoi_step_px;
  geometry::SensorReadout aoi;
  aoi.width_px = options_.detail_width_px;
  aoi.height_px = options_.detail_height_px;
  if (options_.zoom_to_object && target_ && depth_m > 0) {
    // The object's metric size seen from depth_m, in sensor pixels (pinhole: f × size / depth).
    const int max_w = std::min(options_.max_detail_width_px, k.width_px / step * step);
    const int max_h = std::min(options_.max_detail_height_px, k.height_px / step * step);
    aoi.width_px = StepSize(options_.zoom_margin * target_->width_m * k.fx_px / depth_m, step,
                            std::min(options_.min_detail_width_px, max_w), max_w);
    aoi.height_px = StepSize(options_.zoom_margin * target_->height_m * k.fy_px / depth_m, step,
                             std::min(options_.min_detail_height_px, max_h), max_h);
  }
  aoi.width_px = std::min(aoi.width_px + 2 * options_.read_margin_px, k.width_px / step * step);
  aoi.height_px = std::min(aoi.height_px + 2 * options_.read_margin_px, k.height_px / step * step);
  aoi.offset_x_px = StepOffset(center_px.x(), aoi.width_px, k.width_px, step);
  aoi.offset_y_px = StepOffset(center_px.y(), aoi.height_px, k.height_px, step);
  return aoi;
}

const AoiTrackStatus& AoiTracker::Update(const Eigen::Isometry3d& world_T_camera, Time now,
                                         bool place_anyway) {
  if (const std::string e = CheckRigidTransform(world_T_camera); !e.empty()) {
    ++counters_.rejected_poses;
    counters_.last_error = "AOI tracker ignored a pose: " + e;
    return status_;
  }
  ++counters_.updates;
  status_.time = now;
  status_.aoi_placed = false;
  if (!target_) {
    status_.state = AoiTrackState::kNone;
    return status_;
  }

  // Equation 4: o_c = P_c H_c^w O_w.
  const Eigen::Vector3d target_camera_m = world_T_camera.inverse() * target_->center_world_m;
  status_.distance_m = target_camera_m.norm();
  status_.depth_m = target_camera_m.z();
  status_.target_sensor_px.reset();
  status_.out_of_view_reason.clear();
  if (target_camera_m.z() < options_.min_depth_m) {
    status_.out_of_view_reason = "behind the camera";
  } else {
    status_.target_sensor_px = camera_.Project(target_camera_m);
    if (!status_.target_sensor_px || !camera_.InImage(*status_.target_sensor_px)) {
      status_.out_of_view_reason = "off the sensor";
    }
  }
  if (!status_.out_of_view_reason.empty()) {
    if (status_.state != AoiTrackState::kOutOfView) ++counters_.out_of_view;
    status_.state = AoiTrackState::kOutOfView;
    status_.moved_m = 0;
    // Coming back places the AOI anew, however little the object moved meanwhile; the image
    // no longer shows it, so its correction is gone.
    placed_target_camera_m_.reset();
    correction_px_.reset();
    return status_;
  }

  status_.state = AoiTrackState::kTracking;
  const Eigen::Vector2d correction = correction_px_.value_or(Eigen::Vector2d::Zero());
  status_.image_correction_px = correction;
  if (placed_target_camera_m_) {
    // A change of the correction by c px is the object seen c px elsewhere: c × depth / f sideways.
    const geometry::PinholeIntrinsics& k = camera_.intrinsics();
    const Eigen::Vector2d dc = correction - placed_correction_px_;
    const Eigen::Vector3d seen_moved(dc.x() * target_camera_m.z() / k.fx_px,
                                     dc.y() * target_camera_m.z() / k.fy_px, 0);
    status_.moved_m = (target_camera_m - *placed_target_camera_m_ + seen_moved).norm();
  } else {
    status_.moved_m = 0;
  }
  // The paper updates the AOI only beyond d_thresh, to save bandwidth and reduce jitter.
  if (!placed_target_camera_m_ || status_.moved_m > options_.move_threshold_m || place_anyway) {
    status_.aoi = AoiAt(*status_.target_sensor_px + correction, target_camera_m.z());
    status_.aoi_placed = true;
    placed_target_camera_m_ = target_camera_m;
    placed_correction_px_ = correction;
    ++counters_.placements;
  }
  return status_;
}

}  // namespace kestrel::agent::camera
