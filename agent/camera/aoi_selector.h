#pragma once
// The 3D object of interest from the operator's rectangle on the overview image
// (single-camera-interleaved-inspection.md, section 3.3 and Figure 3): map points inside the
// rectangle, a depth histogram of them, its first peak over a noise threshold, O_c = the mean of
// that bin's points, O_w = H_w^c O_c (equations 1 to 3).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "shared/geometry/pinhole_camera.h"

namespace kestrel::agent::camera {

// Where the overview image's pixels lie on the sensor: the readout (a sensor region, binned) is
// reduced by pyramid_levels 2× Gaussian pyramid steps (cv::pyrDown: output pixel i is the
// Gaussian-weighted sum centred on input pixel 2 i, output size (n + 1) / 2). The default is the
// paper's overview (section 4): sensor x 0..3840, y 12..2732 binned 4 × 4 (960 × 680) reduced
// once to 480 × 340, so one overview pixel spans 8 × 8 sensor pixels and overview pixel (0, 0) is
// centred on sensor pixel (1.5, 15.5).
struct OverviewGeometry {
  geometry::SensorReadout readout{0, 12, 3840, 2720, 4, 4};  // OverviewReadout()
  int pyramid_levels = 1;

  // Returns the overview image's width in pixels (the readout width halved pyramid_levels times).
  int width_px() const;
  // Returns the overview image's height in pixels (the readout height halved pyramid_levels times).
  int height_px() const;
  // Returns the sensor-pixel coordinates of a point given in overview-pixel coordinates.
  Eigen::Vector2d OverviewToSensor(const Eigen::Vector2d& overview_px) const;
  // Returns the overview-pixel coordinates of a point given in sensor-pixel coordinates.
  Eigen::Vector2d SensorToOverview(const Eigen::Vector2d& sensor_px) const;
};

// Returns an empty string when overview describes an overview of a sensor of sensor_width_px ×
// sensor_height_px pixels, else what is wrong (a bad readout, pyramid_levels outside 0..4).
std::string CheckOverviewGeometry(const OverviewGeometry& overview, int sensor_width_px,
                                  int sensor_height_px);

// The operator's rectangle: its upper-left and lower-right corners in overview-pixel coordinates
// (pixel centres at integers, so the whole 480 × 340 image is [-0.5, 479.5] × [-0.5, 339.5]).
struct OverviewRect {
  Eigen::Vector2d top_left_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d bottom_right_px = Eigen::Vector2d::Zero();
};

struct AoiSelectorOptions {
  // h_bins: bins of the depth histogram over the inliers' depth range (paper: 10).
  int histogram_bins = 10;
  // The histogram spans max(the inliers' depth range, histogram_bins × min_bin_width_m) from the
  // nearest inlier: depths closer than about a voxel of the cloud are one surface, and without a
  // floor a single wall's few centimetres of noise would spread evenly over all bins, none over
  // the threshold.
  double min_bin_width_m = 0.1;
  // h_thresh: a bin is a surface, not noise, when it holds more than this fraction of the
  // histogram's total (the histogram is normalised to sum 1; paper: 0.2).
  double histogram_threshold = 0.2;
  // Weight each point by (1 m / depth)², the image area one voxel of the cloud covers: the paper's
  // PTAM map points are image features (about uniform per image area), the SLAM's wall cloud has
  // one point per voxel, so a surface at depth z puts z² times more points on each pixel and a wall
  // 3 m behind an object at 1.2 m would outvote it 6 to 1. Weighted, a bin's share is the share of
  // the rectangle its depth covers. false counts points as the paper does.
  bool weight_by_image_area = true;
  // Map points nearer to the camera than this (along its axis) are not used: behind the camera or
  // inside the lens's blur; they would also dominate a (1 / depth)² weight.
  double min_depth_m = 0.05;
};

// Returns an empty string when options are usable, else what is wrong.
std::string ValidateAoiSelectorOptions(const AoiSelectorOptions& options);

// The object of interest as the tracker needs it: its centre in the world and its size.
struct AoiTarget {
  Eigen::Vector3d center_world_m = Eigen::Vector3d::Zero();  // O_w
  // The rectangle's extent at the object's depth (the paper's O_width, O_height, made metric so
  // the detail AOI can keep the object's size from other distances).
  double width_m = 0;
  double height_m = 0;
};

// The outcome of one selection: the target, or why there is none, and what it was found from.
struct AoiSelection {
  std::string error;  // empty when a target was selected
  AoiTarget target;
  Eigen::Vector3d center_camera_m = Eigen::Vector3d::Zero();     // O_c
  Eigen::Vector2d rect_min_sensor_px = Eigen::Vector2d::Zero();  // the rectangle on the sensor
  Eigen::Vector2d rect_max_sensor_px = Eigen::Vector2d::Zero();
  int inlier_points = 0;  // map points projecting inside the rectangle, in front
  int selected_bin = -1;  // the histogram bin the object was taken from
  int selected_bin_points = 0;
  double min_depth_m = 0;  // the inliers' depth range
  double max_depth_m = 0;
  double bin_width_m = 0;         // the histogram's bins, from min_depth_m
  std::vector<double> histogram;  // per bin, normalised to sum 1 (weighted when so configured)

  // Returns whether a target was selected.
  bool ok() const { return error.empty(); }
};

// Selects the object of interest the operator framed on an overview image (section 3.3, equations
// 1 to 3): the inliers' depth histogram, normalised to sum 1; its first peak over h_thresh (the
// nearest bin over it, then uphill while the next bin is higher); O_c the mean of that bin's
// points. Departures from the paper, for a voxel cloud instead of PTAM's feature map: points
// weighted by the image area they cover, and a floor on the bin width (see the options). Passive,
// thread-free, one call per operator selection.
class AoiSelector {
 public:
  // Keeps a copy of options; throws std::invalid_argument with ValidateAoiSelectorOptions' message
  // when they are bad.
  explicit AoiSelector(const AoiSelectorOptions& options);

  // Returns the object inside rect (overview pixels of an image taken with overview, from the
  // camera at world_T_camera with the full sensor's intrinsics sensor) found among cloud_world (the
  // SLAM's map points, world frame), or an error saying why there is none: a bad rectangle, pose,
  // intrinsics or overview geometry, no map points inside the rectangle, or no depth over the
  // threshold. world_T_camera should be the pose at the overview image's exposure.
  AoiSelection Select(const OverviewRect& rect, const OverviewGeometry& overview,
                      const std::vector<Eigen::Vector3f>& cloud_world,
                      const Eigen::Isometry3d& world_T_camera,
                      const geometry::PinholeIntrinsics& sensor) const;

  // Returns the options the selector was built with.
  const AoiSelectorOptions& options() const { return options_; }

 private:
  const AoiSelectorOptions options_;
};

// Returns an empty string when world_T_camera is a finite rigid transform, else what is wrong.
std::string CheckRigidTransform(const Eigen::Isometry3d& world_T_camera);

// Returns an empty string when sensor has a positive size and finite, positive focal lengths.
std::string CheckIntrinsics(const geometry::PinholeIntrinsics& sensor);

}  // namespace kestrel::agent::camera
