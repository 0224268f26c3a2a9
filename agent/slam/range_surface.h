#pragma once
// What a vertical range reading says about the surface below or above: the level's distance at
// the sensor, found among the segments that see it (a Leddar's outer segments often hit a wall
// instead), and whether that surface is level at all. The altitude's levels map holds flat
// levels; a sloped surface (the boiler's hopper, at 50°) read as one would drag the altitude
// along its slope, so it is recognised and left out.

#include <Eigen/Core>
#include <deque>
#include <optional>
#include <vector>

#include "agent/drivers/range_sensor.h"
#include "shared/config/yaml_checker.h"
#include "shared/time/time.h"

namespace kestrel::agent::slam {

struct RangeSurfaceOptions {
  // One segment's range noise (Leddar M16: ±5 cm at 2σ), and a floor under the fit's standard
  // deviation for what averaging does not remove (calibration, the surface's own roughness).
  double segment_noise_m = 0.025;
  double fit_noise_floor_m = 0.005;
  // A segment belongs to the surface when its vertical distance is this close to the fitted line.
  double inlier_tolerance_m = 0.08;
  // A line steeper than this is a wall, not a floor or a ceiling.
  double max_surface_slope_deg = 60;
  // Fewest segments of a multi-segment reading that must agree on one surface.
  int min_inliers = 3;
  // The slope along the flight is measured over this much recent time ...
  double slope_window_s = 1.0;
  // ... along the directions in which the points spread over at least this extent (a standard
  // deviation; along others the slope is unknown).
  double slope_min_spread_m = 0.02;
  // A surface steeper than this is not a level.
  double max_level_slope_deg = 8;
  // An up and a down reading at most this far apart in time give one clearance sample; the
  // clearance needs no altitude, so its slope is measured over a longer window, which also
  // catches a slow creep across a slope.
  double pair_max_age_s = 0.05;
  double clearance_window_s = 10;
};

// Reads the `range_surface:` section: absent keys keep the defaults, unknown keys and values out
// of range are errors with their line. Returns checker->ok().
bool ParseRangeSurfaceOptions(const YAML::Node& section, config::YamlChecker* checker,
                              RangeSurfaceOptions* out);

// One segment on the surface: where its return lies from the sensor, world-aligned axes.
struct SurfacePoint {
  Eigen::Vector2d offset_xy_m = Eigen::Vector2d::Zero();
  double vertical_m = 0;  // > 0, down or up as the sensor looks
};

struct SurfaceMeasurement {
  double vertical_m = 0;        // the surface's vertical distance at the sensor
  double stddev_m = 0;          // its standard deviation: the segments' noise over their number
  double across_slope_rad = 0;  // the slope along the fan (0 for a sonar)
  std::vector<SurfacePoint> points;
  int segments_valid = 0;     // segments with a return in range
  int segments_outliers = 0;  // of those, the ones off the surface (walls, clutter)
};

// Fits the surface a reading sees, given the body attitude world_R_body (yaw included, so that
// the points are world-aligned). Segments lie across the body y axis at (i - (n-1)/2) *
// segment_width_rad, positive toward +y, each segment_height_rad long along x; a sonar's one
// segment is a round beam segment_width_rad wide. Each range is the segment's nearest return,
// taken along the segment's direction closest to the vertical (exact on a level surface).
// Among the segments, the largest set on one line no steeper than max_surface_slope_deg is the
// surface; its fit at the sensor is vertical_m. Nothing when no segment has a return, or fewer
// than min_inliers of a multi-segment reading agree.
std::optional<SurfaceMeasurement> MeasureSurface(const drivers::RangeReading& reading,
                                                 const Eigen::Matrix3d& world_R_body,
                                                 const RangeSurfaceOptions& options);

// The gradient of a plane value = c + g . (xy - mean) fitted by least squares, from the samples'
// covariance of xy and of xy with the value, along the principal directions of xy whose standard
// deviation is at least min_spread_m; observed_directions counts them (0, 1 or 2).
struct PlaneGradient {
  Eigen::Vector2d gradient = Eigen::Vector2d::Zero();
  int observed_directions = 0;
};
PlaneGradient FitPlaneGradient(const Eigen::Matrix2d& xy_covariance,
                               const Eigen::Vector2d& xy_value_covariance, double min_spread_m);

// Running moments of (x, y, value) points, for a plane fitted to all of them.
class PlaneMoments {
 public:
  void Add(const Eigen::Vector2d& xy, double value);
  // Takes back a point added earlier (a sliding window's oldest).
  void Remove(const Eigen::Vector2d& xy, double value);
  void Merge(const PlaneMoments& other);
  PlaneGradient Fit(double min_spread_m) const;
  double count() const { return n_; }
  // The mean and covariance of the points' xy; false when there are none.
  bool Spread(Eigen::Vector2d* mean, Eigen::Matrix2d* covariance) const;

 private:
  double n_ = 0;
  Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_sq_ = Eigen::Matrix3d::Zero();
};

// A plane fitted to (x, y, value) samples of the last window_s: its gradient, along the
// directions in which the samples spread over at least min_spread_m (a standard deviation); along
// the others the gradient cannot be told and is left at 0.
class GradientWindow {
 public:
  GradientWindow(double window_s, double min_spread_m)
      : window_(Seconds(window_s)), min_spread_m_(min_spread_m) {}

  void Add(Time time, const Eigen::Vector2d& xy, double value);
  // The gradient over the samples kept (from running moments: a reading adds a footprint of
  // points, and refitting them all at each would cost the window's size per point).
  Eigen::Vector2d gradient() const { return moments_.Fit(min_spread_m_).gradient; }
  // Whether any direction was spread enough.
  bool observed() const { return moments_.Fit(min_spread_m_).observed_directions > 0; }

 private:
  struct Sample {
    Time time{};
    Eigen::Vector2d xy = Eigen::Vector2d::Zero();
    double value = 0;
  };

  const Duration window_;
  const double min_spread_m_;
  std::deque<Sample> samples_;
  PlaneMoments moments_;
};

// Why a surface may or may not serve as a level.
enum class SurfaceVerdict : uint8_t {
  kLevel,
  kSlopedAcrossFan,  // the segments of this one reading lie on a slope
  kSloped,           // the surface's elevation changes along the flight
};

const char* SurfaceVerdictName(SurfaceVerdict verdict);

// Judges whether the surfaces below and above are level, over the flight's last seconds.
//
// The elevations of the surface points are placed with an inertial altitude (the accelerometer
// over seconds), so a slope shows as a gradient even while the altitude filter is being pulled
// along it; but that altitude drifts, and over slow flight a small vertical speed error looks
// like a steep slope. The clearance between floor and ceiling, down plus up range, needs no
// altitude at all: when it does not change, both surfaces are taken as level (or both share a
// slope, which the fans would show); when it does, one of them slopes, and it is the one whose
// own gradient is clearly the larger: the other's is then the drift alone. When neither's is,
// both pass and the levels' variances (AltitudeEstimator) weigh them.
class LevelJudge {
 public:
  explicit LevelJudge(const RangeSurfaceOptions& options);

  // Adds a measurement taken at time by the sensor looking direction, at sensor_xy_m, with the
  // inertial altitude of the sensor inertial_z_m, and returns whether its surface is a level.
  SurfaceVerdict Add(drivers::RangeDirection direction, Time time,
                     const Eigen::Vector2d& sensor_xy_m, double inertial_z_m,
                     const SurfaceMeasurement& m);

  // The slope (rad) of each surface by its own window, and of the clearance between them.
  double slope_rad(drivers::RangeDirection direction) const;
  double clearance_slope_rad() const;

 private:
  struct Side {
    explicit Side(const RangeSurfaceOptions& o) : window(o.slope_window_s, o.slope_min_spread_m) {}
    GradientWindow window;
    Time last_time{};
    double last_vertical_m = 0;
    bool have_last = false;
  };
  const RangeSurfaceOptions options_;
  const double max_gradient_;
  Side down_, up_;
  GradientWindow clearance_;
};

}  // namespace kestrel::agent::slam
