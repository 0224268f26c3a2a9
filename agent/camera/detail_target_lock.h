#pragma once
// Locks the detail image on the tracked object by its appearance. The AOI tracker places the AOI
// where the pose says the object is, and the pose is off by the SLAM's error: at 1.5 m with this
// camera's 4790 px focal length, 1 cm or 0.2° of pose error is 32 px, and it changes by tens of
// pixels from one detail to the next. The image shows the object itself: each detail, a patch
// around the object in the previous detail is found again by normalized cross-correlation near
// where the pose (plus the last correction) predicts it. The patch is small, so the view may turn
// by several degrees between details (an orbit at 0.2 m/s turns 8° per detail at 1.5 m; the whole
// frame's NCC falls under the stabilizer's m_thresh there, a 128 px patch's stays near 0.9).
// The object's position found this way
// - centres the stabilized detail on it (the stabilizer places the frame there), and
// - minus o_c (equation 4) is the image correction the tracker adds to o_c when placing the AOI.
// Found nowhere, the pose's prediction stands in and the paper's stabilization takes over.
// Passive and thread-free.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "agent/camera/camera_frame.h"
#include "shared/geometry/pinhole_camera.h"

namespace kestrel::agent::camera {

struct DetailTargetLockOptions {
  // The side of the square patch around the object matched from detail to detail (sensor px).
  int patch_px = 128;
  // How far from the prediction the patch is searched, per axis (sensor px): the pose's error
  // changes by up to about 50 px between two details a second apart.
  int search_radius_px = 96;
  // The search runs at 1/2^level resolution and is refined at full resolution.
  int pyramid_level = 1;
  // The least NCC score (TM_CCOEFF_NORMED) of a match that locates the object.
  double min_score = 0.6;
  // Below this standard deviation (gray levels) the patch has no texture to match.
  double min_patch_stddev = 1.5;
  // A correction beyond this (sensor px) means the image and the pose disagree on the object (the
  // match found something else, or the localization jumped): the lock starts over on the pose's
  // word. 160 px is 5 cm at 1.5 m.
  double max_correction_px = 160;
};

// Returns "" when the options are usable, else what is wrong.
std::string ValidateDetailTargetLockOptions(const DetailTargetLockOptions& options);

// Where the object is in one detail image.
struct TargetLocation {
  // The object's position in the detail image (pixels of the AOI's readout): found by the match,
  // or the pose's prediction; none without a pose.
  std::optional<Eigen::Vector2d> object_px;
  bool matched = false;  // object_px came from the image
  double score = 0;      // the match's NCC, 0 when none was computed
  // Why the image did not locate it: "first detail", "no pose", "patch off the frame",
  // "featureless", "low score", "implausible correction"; empty when matched.
  std::string unmatched_reason;
};

struct DetailTargetLockCounters {
  uint64_t frames = 0;   // details located
  uint64_t matched = 0;  // of which by the image
  uint64_t dropped = 0;  // corrections refused as beyond max_correction_px
};

class DetailTargetLock {
 public:
  // Throws std::invalid_argument when ValidateDetailTargetLockOptions complains.
  explicit DetailTargetLock(const DetailTargetLockOptions& options = {});
  ~DetailTargetLock();
  DetailTargetLock(const DetailTargetLock&) = delete;
  DetailTargetLock& operator=(const DetailTargetLock&) = delete;

  // Locates the object in detail (gray or RGB, read from aoi on the sensor), whose pose at capture
  // projects the object to geometric_px on the sensor (o_c; none without a pose or object), and
  // updates the correction. An image that is empty or does not match aoi's size is not located.
  TargetLocation Locate(const Image& detail, const geometry::SensorReadout& aoi,
                        const std::optional<Eigen::Vector2d>& geometric_px);

  // The object's sensor position minus o_c, as last measured in the image; none until measured.
  const std::optional<Eigen::Vector2d>& correction_px() const { return correction_px_; }

  // Forgets the object's appearance and the correction (a new object, or it left the view).
  void Reset();

  const DetailTargetLockCounters& counters() const { return counters_; }
  const DetailTargetLockOptions& options() const { return options_; }

 private:
  struct Impl;

  const DetailTargetLockOptions options_;
  std::unique_ptr<Impl> impl_;  // OpenCV images stay out of this header
  std::optional<Eigen::Vector2d> correction_px_;
  DetailTargetLockCounters counters_;
};

}  // namespace kestrel::agent::camera
