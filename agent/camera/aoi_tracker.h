#pragma once
// Keeps the detail AOI on the selected object as the vehicle moves
// (single-camera-interleaved-inspection.md, section 3.4, Figure 4): every pose, o_c = P_c H_c^w O_w
// (equation 4); the AOI is moved only when the object moved more than d_thresh relative to the
// camera since the AOI was last placed. The object is defined in 3D, so one selection serves every
// viewpoint (section 4.5, Figure 8).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>

#include "agent/camera/aoi_selector.h"
#include "shared/geometry/pinhole_camera.h"
#include "shared/time/time.h"

namespace kestrel::agent::camera {

struct AoiTrackerOptions {
  // d_thresh (paper: 10 mm). "Moved" is the object's displacement in the camera frame since the
  // AOI was placed, |H_c^w(now) O_w - H_c^w(placed) O_w|: a sideways camera translation t moves it
  // by t, a rotation by θ by about θ × distance, an approach by the change of distance. It shifts
  // the image by at most about d_thresh × f / depth (at 1.5 m, 10 mm is 32 px of this camera).
  double move_threshold_m = 0.010;
  // The detail AOI's size in sensor pixels when it does not follow the object (paper: 600 × 480).
  int detail_width_px = 600;
  int detail_height_px = 480;
  // AOI zoom: size the AOI to the object's metric size at its current distance (× zoom_margin),
  // clamped to [min_detail_*, max_detail_*], instead of the fixed detail size.
  bool zoom_to_object = false;
  double zoom_margin = 1.2;  // the stabilizer crops a border off the detail image
  int min_detail_width_px = 160;
  int min_detail_height_px = 128;
  int max_detail_width_px = 1920;
  int max_detail_height_px = 1536;
  // The AOI is read this much larger on every side than the size above (sensor px, a multiple of
  // aoi_step_px), clamped to the sensor: room for the stabilized crop to centre the object when
  // the pose's error changed since the AOI was placed
  // (CameraPipelineOptions::object_lock_margin_px).
  int read_margin_px = 0;
  // AOI offsets and sizes are multiples of this (2 keeps the Bayer phase of colour detail images).
  int aoi_step_px = 2;
  // The object counts as behind the camera when nearer than this along the camera's axis.
  double min_depth_m = 0.05;
};

// Returns an empty string when options are usable, else what is wrong.
std::string ValidateAoiTrackerOptions(const AoiTrackerOptions& options);

enum class AoiTrackState : uint8_t {
  kNone = 0,       // no object selected
  kTracking = 1,   // the object is on the sensor; aoi is where the detail image is read
  kOutOfView = 2,  // the object is behind the camera or off the sensor; aoi is the last one
};

// Returns "none", "tracking" or "out of view".
const char* AoiTrackStateName(AoiTrackState state);

// What the tracker did with the latest pose, for the camera scheduler and telemetry.
struct AoiTrackStatus {
  Time time{};  // of the pose that produced this status
  AoiTrackState state = AoiTrackState::kNone;
  // The detail readout (sensor pixels, unbinned, inside the sensor); meaningful once placed.
  geometry::SensorReadout aoi{0, 0, 0, 0, 1, 1};
  bool aoi_placed = false;  // this pose placed the AOI (moved beyond d_thresh, or (re)acquired)
  std::optional<Eigen::Vector2d> target_sensor_px;  // o_c, when the object is in front
  Eigen::Vector2d image_correction_px = Eigen::Vector2d::Zero();  // added to o_c for the AOI
  double distance_m = 0;                                          // |O_c|, camera centre to object
  double depth_m = 0;                                             // O_c along the camera's axis
  double moved_m = 0;  // the object's displacement since the AOI was placed (see options)
  std::string out_of_view_reason;  // "behind the camera" or "off the sensor" when out of view
};

struct AoiTrackerCounters {
  uint64_t updates = 0;         // accepted poses
  uint64_t placements = 0;      // AOI placements (each a camera AOI change)
  uint64_t out_of_view = 0;     // transitions into out of view
  uint64_t rejected_poses = 0;  // not a finite rigid transform
  std::string last_error;
};

// Tracks one object of interest on the sensor (section 3.4). Passive and thread-free: poses and
// their time are passed in.
class AoiTracker {
 public:
  // Keeps a copy of options and the sensor's intrinsics; throws std::invalid_argument when either
  // is bad.
  AoiTracker(const AoiTrackerOptions& options, const geometry::PinholeIntrinsics& sensor);

  // Starts tracking target; returns an error (and keeps the previous target) when it is not finite
  // or has a negative size. The next Update places the AOI.
  std::string SetTarget(const AoiTarget& target);
  // Stops tracking: the state becomes none.
  void ClearTarget();

  // The object's sensor position as the detail image shows it, minus o_c (DetailTargetLock): the
  // pose's error at the object. The AOI is centred on o_c plus it, and a change of it counts
  // toward d_thresh like the object's motion (as a sideways displacement at its depth). Cleared by
  // SetTarget, ClearTarget and the object leaving the view; a non-finite value clears it.
  void SetImageCorrection(const std::optional<Eigen::Vector2d>& correction_px);
  const std::optional<Eigen::Vector2d>& image_correction_px() const { return correction_px_; }

  // Returns o_c (equation 4) for the camera at world_T_camera, or nothing without an object in
  // front of the camera.
  std::optional<Eigen::Vector2d> Project(const Eigen::Isometry3d& world_T_camera) const;

  // Projects the target with the camera at world_T_camera (the SLAM's estimate at time now),
  // moves the AOI when the target moved more than d_thresh since its last placement or came back
  // into view, and returns the status; a pose that is not a rigid transform is counted and
  // ignored (the status stays as it was).
  // place_anyway places the AOI however little the object moved: the camera is about to switch
  // to the detail anyway (interleaving), so a new AOI costs nothing then.
  const AoiTrackStatus& Update(const Eigen::Isometry3d& world_T_camera, Time now,
                               bool place_anyway = false);

  // Returns the status of the latest accepted pose (or of SetTarget / ClearTarget since).
  const AoiTrackStatus& status() const { return status_; }
  // Returns the counters since construction, for the camera's status command.
  const AoiTrackerCounters& counters() const { return counters_; }
  // Returns the object being tracked, or nothing.
  const std::optional<AoiTarget>& target() const { return target_; }
  // Returns the options the tracker was built with.
  const AoiTrackerOptions& options() const { return options_; }

  // Returns the AOI of the configured size (or zoomed size for the object at depth_m) centred as
  // closely as the AOI step allows on the sensor point center_px and shifted inside the sensor.
  geometry::SensorReadout AoiAt(const Eigen::Vector2d& center_px, double depth_m) const;

 private:
  const AoiTrackerOptions options_;
  const geometry::PinholeCamera camera_;
  std::optional<AoiTarget> target_;
  // O_c when the AOI was last placed; none until placed, and cleared when the object leaves view.
  std::optional<Eigen::Vector3d> placed_target_camera_m_;
  std::optional<Eigen::Vector2d> correction_px_;
  Eigen::Vector2d placed_correction_px_ = Eigen::Vector2d::Zero();
  AoiTrackStatus status_;
  AoiTrackerCounters counters_;
};

}  // namespace kestrel::agent::camera
