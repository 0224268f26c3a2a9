#include "agent/camera/aoi_selector.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace kestrel::agent::camera {

namespace {

int Halve(int n, int levels) {
  for (int i = 0; i < levels; ++i) n = (n + 1) / 2;  // cv::pyrDown's output size
  return n;
}

std::string Format(const Eigen::Vector2d& p) {
  std::ostringstream s;
  s << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}

}  // namespace

int OverviewGeometry::width_px() const { return Halve(readout.readout_width_px(), pyramid_levels); }

int OverviewGeometry::height_px() const {
  return Halve(readout.readout_height_px(), pyramid_levels);
}

Eigen::Vector2d OverviewGeometry::OverviewToSensor(const Eigen::Vector2d& overview_px) const {
  // Each pyrDown level centres output pixel i on input pixel 2 i.
  const double scale = std::ldexp(1.0, pyramid_levels);
  return readout.ReadoutToSensor(scale * overview_px);
}

Eigen::Vector2d OverviewGeometry::SensorToOverview(const Eigen::Vector2d& sensor_px) const {
  const double scale = std::ldexp(1.0, pyramid_levels);
  return readout.SensorToReadout(sensor_px) / scale;
}

std::string CheckOverviewGeometry(const OverviewGeometry& overview, int sensor_width_px,
                                  int sensor_height_px) {
  const std::string readout_error =
      geometry::CheckReadout(overview.readout, sensor_width_px, sensor_height_px);
  if (!readout_error.empty()) return "overview readout: " + readout_error;
  if (overview.pyramid_levels < 0 || overview.pyramid_levels > 4) {
    return "overview pyramid_levels " + std::to_string(overview.pyramid_levels) +
           " is outside 0..4";
  }
  return "";
}

std::string ValidateAoiSelectorOptions(const AoiSelectorOptions& o) {
  if (o.histogram_bins < 1 || o.histogram_bins > 1000) {
    return "histogram_bins " + std::to_string(o.histogram_bins) + " is outside 1..1000";
  }
  if (!(o.histogram_threshold >= 0 && o.histogram_threshold < 1)) {
    return "histogram_threshold " + std::to_string(o.histogram_threshold) +
           " is outside [0, 1) (a fraction of the histogram's total)";
  }
  if (!(o.min_bin_width_m > 0 && std::isfinite(o.min_bin_width_m))) {
    return "min_bin_width_m " + std::to_string(o.min_bin_width_m) + " must be positive and finite";
  }
  if (!(o.min_depth_m > 0 && std::isfinite(o.min_depth_m))) {
    return "min_depth_m " + std::to_string(o.min_depth_m) + " must be positive and finite";
  }
  return "";
}

std::string CheckRigidTransform(const Eigen::Isometry3d& world_T_camera) {
  if (!world_T_camera.matrix().allFinite()) return "the camera pose is not finite";
  const Eigen::Matrix3d r = world_T_camera.linear();
  if (!(r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || r.determinant() < 0) {
    return "the camera pose's rotation is not a rotation (not orthonormal or reflected)";
  }
  return "";
}

std::string CheckIntrinsics(const geometry::PinholeIntrinsics& k) {
  if (k.width_px <= 0 || k.height_px <= 0) {
    return "sensor intrinsics have an empty image (" + std::to_string(k.width_px) + " x " +
           std::to_string(k.height_px) + ")";
  }
  if (!(k.fx_px > 0 && k.fy_px > 0 && std::isfinite(k.fx_px) && std::isfinite(k.fy_px) &&
        std::isfinite(k.cx_px) && std::isfinite(k.cy_px))) {
    return "sensor intrinsics need finite, positive focal lengths and a finite principal point";
  }
  return "";
}

AoiSelector::AoiSelector(const AoiSelectorOptions& options) : options_(options) {
  const std::string error = ValidateAoiSelectorOptions(options_);
  if (!error.empty()) throw std::invalid_argument("AoiSelectorOptions: " + error);
}

AoiSelection AoiSelector::Select(const OverviewRect& rect, const OverviewGeometry& overview,
                                 const std::vector<Eigen::Vector3f>& cloud_world,
                                 const Eigen::Isometry3d& world_T_camera,
                                 const geometry::PinholeIntrinsics& sensor) const {
  AoiSelection out;
  auto refuse = [&out](const std::string& why) {
    out.error = "AOI selection refused: " + why;
    return out;
  };
  if (std::string e = CheckIntrinsics(sensor); !e.empty()) return refuse(e);
  if (std::string e = CheckOverviewGeometry(overview, sensor.width_px, sensor.height_px);
      !e.empty()) {
    return refuse(e);
  }
  if (std::string e = CheckRigidTransform(world_T_camera); !e.empty()) {
    return refuse("no valid pose: " + e);
  }
  if (!rect.top_left_px.allFinite() || !rect.bottom_right_px.allFinite()) {
    return refuse("the rectangle's corners are not finite");
  }
  if (!(rect.top_left_px.array() < rect.bottom_right_px.array()).all()) {
    return refuse("the rectangle from " + Format(rect.top_left_px) + " to " +
                  Format(rect.bottom_right_px) +
                  " is empty or inverted (the upper-left corner must be left of and above the "
                  "lower-right one)");
  }
  const Eigen::Vector2d image_min(-0.5, -0.5);
  const Eigen::Vector2d image_max(overview.width_px() - 0.5, overview.height_px() - 0.5);
  if ((rect.top_left_px.array() < image_min.array()).any() ||
      (rect.bottom_right_px.array() > image_max.array()).any()) {
    return refuse("the rectangle from " + Format(rect.top_left_px) + " to " +
                  Format(rect.bottom_right_px) + " reaches outside the " +
                  std::to_string(overview.width_px()) + " x " +
                  std::to_string(overview.height_px()) + " overview image");
  }
  out.rect_min_sensor_px = overview.OverviewToSensor(rect.top_left_px);
  out.rect_max_sensor_px = overview.OverviewToSensor(rect.bottom_right_px);

  // Equations 1 and 2: X_c = H_c^w X_w, x_c = P_c X_c; inliers project inside the rectangle.
  const geometry::PinholeCamera camera(sensor);
  const Eigen::Isometry3d camera_T_world = world_T_camera.inverse();
  std::vector<Eigen::Vector3d> inliers_camera;
  int non_finite = 0;
  for (const Eigen::Vector3f& p_world : cloud_world) {
    if (!p_world.allFinite()) {
      ++non_finite;
      continue;
    }
    const Eigen::Vector3d p_camera = camera_T_world * p_world.cast<double>();
    if (!(p_camera.z() >= options_.min_depth_m)) continue;
    const std::optional<Eigen::Vector2d> px = camera.Project(p_camera);
    if (!px || (px->array() < out.rect_min_sensor_px.array()).any() ||
        (px->array() > out.rect_max_sensor_px.array()).any()) {
      continue;
    }
    inliers_camera.push_back(p_camera);
  }
  out.inlier_points = static_cast<int>(inliers_camera.size());
  if (inliers_camera.empty()) {
    std::string why = "no map points inside the rectangle (of " +
                      std::to_string(cloud_world.size()) + " map points";
    if (non_finite > 0) why += ", " + std::to_string(non_finite) + " not finite";
    return refuse(why + ")");
  }

  // The depth histogram over the inliers' depth range.
  const int bins = options_.histogram_bins;
  out.min_depth_m = out.max_depth_m = inliers_camera.front().z();
  for (const Eigen::Vector3d& p : inliers_camera) {
    out.min_depth_m = std::min(out.min_depth_m, p.z());
    out.max_depth_m = std::max(out.max_depth_m, p.z());
  }
  out.bin_width_m = std::max((out.max_depth_m - out.min_depth_m) / bins, options_.min_bin_width_m);
  auto bin_of = [&](double z) {
    return std::clamp(static_cast<int>((z - out.min_depth_m) / out.bin_width_m), 0, bins - 1);
  };
  out.histogram.assign(bins, 0.0);
  double total = 0;
  for (const Eigen::Vector3d& p : inliers_camera) {
    const double w = options_.weight_by_image_area ? 1.0 / (p.z() * p.z()) : 1.0;
    out.histogram[bin_of(p.z())] += w;
    total += w;
  }
  for (double& h : out.histogram) h /= total;

  // The first peak over h_thresh: the first bin over it, then uphill while the next bin is higher
  // (the object's depth may straddle a bin edge; its peak is the bin holding most of it).
  int bin = -1;
  for (int i = 0; i < bins; ++i) {
    if (out.histogram[i] > options_.histogram_threshold) {
      bin = i;
      break;
    }
  }
  if (bin < 0) {
    std::ostringstream why;
    why << "no depth holds more than " << options_.histogram_threshold << " of the selection (the "
        << out.inlier_points << " map points inside spread over " << out.min_depth_m << " to "
        << out.max_depth_m << " m); frame the object more tightly";
    return refuse(why.str());
  }
  while (bin + 1 < bins && out.histogram[bin + 1] > out.histogram[bin]) ++bin;
  out.selected_bin = bin;

  // O_c: the mean of the bin's points (section 3.3); O_w = H_w^c O_c (equation 3).
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : inliers_camera) {
    if (bin_of(p.z()) != bin) continue;
    sum += p;
    ++out.selected_bin_points;
  }
  out.center_camera_m = sum / out.selected_bin_points;
  out.target.center_world_m = world_T_camera * out.center_camera_m;
  // The rectangle defines the object's size (section 3.3), here at the object's depth.
  const Eigen::Vector2d rect_size_px = out.rect_max_sensor_px - out.rect_min_sensor_px;
  out.target.width_m = rect_size_px.x() * out.center_camera_m.z() / sensor.fx_px;
  out.target.height_m = rect_size_px.y() * out.center_camera_m.z() / sensor.fy_px;
  return out;
}

}  // namespace kestrel::agent::camera
