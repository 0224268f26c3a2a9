#include "agent/slam/range_surface.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace kestrel::agent::slam {
namespace {

constexpr double kRadPerDeg = M_PI / 180;

// A segment's return in the fan's plane: u along the fan (world horizontal), v vertical.
struct FanPoint {
  double u = 0, v = 0;
  SurfacePoint point;
};

}  // namespace

bool ParseRangeSurfaceOptions(const YAML::Node& section, config::YamlChecker* checker,
                              RangeSurfaceOptions* out) {
  const std::string w = "range_surface";
  RangeSurfaceOptions o = *out;
  checker->OnlyKeys(
      section, w,
      {"segment_noise_m", "fit_noise_floor_m", "inlier_tolerance_m", "max_surface_slope_deg",
       "min_inliers", "slope_window_s", "slope_min_spread_m", "max_level_slope_deg"});
  checker->NumberIn(section, "segment_noise_m", w, 1e-4, 1, &o.segment_noise_m);
  checker->NumberIn(section, "fit_noise_floor_m", w, 0, 1, &o.fit_noise_floor_m);
  checker->NumberIn(section, "inlier_tolerance_m", w, 0.001, 1, &o.inlier_tolerance_m);
  checker->NumberIn(section, "max_surface_slope_deg", w, 1, 89, &o.max_surface_slope_deg);
  checker->IntegerIn(section, "min_inliers", w, 1, 256, &o.min_inliers);
  checker->NumberIn(section, "slope_window_s", w, 0.02, 10, &o.slope_window_s);
  checker->NumberIn(section, "slope_min_spread_m", w, 0.001, 10, &o.slope_min_spread_m);
  checker->NumberIn(section, "max_level_slope_deg", w, 0.1, 89, &o.max_level_slope_deg);
  checker->NumberIn(section, "pair_max_age_s", w, 0, 1, &o.pair_max_age_s);
  checker->NumberIn(section, "clearance_window_s", w, 0.02, 600, &o.clearance_window_s);
  if (!checker->ok()) return false;
  *out = o;
  return true;
}

std::optional<SurfaceMeasurement> MeasureSurface(const drivers::RangeReading& reading,
                                                 const Eigen::Matrix3d& world_R_body,
                                                 const RangeSurfaceOptions& options) {
  if (!world_R_body.allFinite()) return std::nullopt;
  const size_t n = reading.ranges_m.size();
  const double sign = reading.direction == drivers::RangeDirection::kDown ? -1 : 1;
  const double width =
      std::isfinite(reading.segment_width_rad) ? std::max(0.0f, reading.segment_width_rad) : 0.0;
  const double height =
      std::isfinite(reading.segment_height_rad) ? std::max(0.0f, reading.segment_height_rad) : 0.0;
  // The fan's direction on the ground: the body y axis, levelled.
  Eigen::Vector2d fan = (world_R_body * Eigen::Vector3d::UnitY()).head<2>();
  fan = fan.norm() > 1e-6 ? fan.normalized() : Eigen::Vector2d::UnitY();

  // A segment reports its nearest return (the Leddar's first echo, the sonar's first ping): on a
  // level surface that comes from the segment's direction closest to the vertical, not from its
  // centre (an outer Leddar segment's centre would read 1 % short of the vertical distance).
  const Eigen::Vector3d vertical_body = world_R_body.transpose() * Eigen::Vector3d(0, 0, sign);
  auto nearest_ray = [&](double phi) -> Eigen::Vector3d {
    if (n == 1) {  // a round beam of diameter segment_width_rad about the body's z axis
      const Eigen::Vector3d centre(0, 0, sign);
      const double off = std::acos(std::clamp(vertical_body.dot(centre), -1.0, 1.0));
      const double half = 0.5 * width;
      if (off <= half) return vertical_body;
      const Eigen::Vector3d toward =
          (vertical_body - vertical_body.dot(centre) * centre).normalized();
      return std::cos(half) * centre + std::sin(half) * toward;
    }
    // A Leddar segment spans [phi -+ width/2] across (about x) and [-+ height/2] along (about y).
    const double depth = sign * vertical_body.z();
    if (depth <= 1e-9) return Eigen::Vector3d(0, std::sin(phi), sign * std::cos(phi));
    const double across =
        std::clamp(std::atan(vertical_body.y() / depth), phi - 0.5 * width, phi + 0.5 * width);
    const double along =
        std::clamp(std::atan(vertical_body.x() / depth), -0.5 * height, 0.5 * height);
    return Eigen::Vector3d(std::tan(along), std::tan(across), sign).normalized();
  };

  std::vector<FanPoint> points;
  points.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const double r = reading.ranges_m[i];
    if (!std::isfinite(r) || r <= 0 || r < reading.range_min_m) continue;
    if (reading.range_max_m > 0 && r > reading.range_max_m) continue;
    const double phi = (static_cast<double>(i) - 0.5 * static_cast<double>(n - 1)) * width;
    const Eigen::Vector3d ray = world_R_body * nearest_ray(phi);
    const double vertical = sign * r * ray.z();
    if (vertical <= 0) continue;  // the segment looks sideways past the horizon
    FanPoint p;
    p.point.offset_xy_m = r * ray.head<2>();
    p.point.vertical_m = vertical;
    p.u = p.point.offset_xy_m.dot(fan);
    p.v = vertical;
    points.push_back(p);
  }
  if (points.empty()) return std::nullopt;
  SurfaceMeasurement m;
  m.segments_valid = static_cast<int>(points.size());
  if (n == 1) {  // a sonar: one nearest return in its cone, taken at the nadir (zenith)
    m.vertical_m = points[0].v;
    m.stddev_m = std::hypot(options.segment_noise_m, options.fit_noise_floor_m);
    m.points.push_back(points[0].point);
    return m;
  }

  // The largest set of segments on one line v = a + b u with |b| no steeper than a floor can be:
  // every pair proposes a line (16 segments: 120 pairs).
  const double max_b = std::tan(options.max_surface_slope_deg * kRadPerDeg);
  const double tol = options.inlier_tolerance_m;
  size_t best_count = 0;
  double best_residual = 0;
  double best_a = 0, best_b = 0;
  auto consider = [&](double a, double b) {
    size_t count = 0;
    double residual = 0;
    for (const FanPoint& p : points) {
      const double e = std::abs(p.v - (a + b * p.u));
      if (e <= tol) {
        ++count;
        residual += e;
      }
    }
    if (count > best_count || (count == best_count && residual < best_residual)) {
      best_count = count;
      best_residual = residual;
      best_a = a;
      best_b = b;
    }
  };
  if (points.size() == 1) consider(points[0].v, 0);
  for (size_t i = 0; i < points.size(); ++i) {
    for (size_t j = i + 1; j < points.size(); ++j) {
      const double du = points[j].u - points[i].u;
      if (std::abs(du) < 1e-6) continue;
      const double b = (points[j].v - points[i].v) / du;
      if (std::abs(b) > max_b) continue;
      consider(points[i].v - b * points[i].u, b);
    }
  }
  if (best_count < static_cast<size_t>(options.min_inliers)) return std::nullopt;

  // Least squares over the inliers, for the value at the sensor (u = 0).
  double su = 0, sv = 0, suu = 0, suv = 0;
  for (const FanPoint& p : points) {
    if (std::abs(p.v - (best_a + best_b * p.u)) > tol) continue;
    m.points.push_back(p.point);
    su += p.u;
    sv += p.v;
    suu += p.u * p.u;
    suv += p.u * p.v;
  }
  const double k = static_cast<double>(m.points.size());
  const double var_u = suu / k - (su / k) * (su / k);
  const double b = var_u > 1e-9 ? (suv / k - (su / k) * (sv / k)) / var_u : 0.0;
  m.vertical_m = sv / k - b * (su / k);
  m.stddev_m = std::hypot(options.segment_noise_m / std::sqrt(k), options.fit_noise_floor_m);
  m.across_slope_rad = std::atan(std::abs(b));
  m.segments_outliers = m.segments_valid - static_cast<int>(m.points.size());
  return m;
}

void GradientWindow::Add(Time time, const Eigen::Vector2d& xy, double value) {
  while (!samples_.empty() && time - samples_.front().time > window_) {
    moments_.Remove(samples_.front().xy, samples_.front().value);
    samples_.pop_front();
  }
  // Emptied, the sums restart from exact zeros: no rounding carried over hours of flight.
  if (samples_.empty()) moments_ = PlaneMoments();
  samples_.push_back({time, xy, value});
  moments_.Add(xy, value);
}

PlaneGradient FitPlaneGradient(const Eigen::Matrix2d& xy_covariance,
                               const Eigen::Vector2d& xy_value_covariance, double min_spread_m) {
  PlaneGradient fit;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(xy_covariance);
  const double min_var = min_spread_m * min_spread_m;
  for (int i = 0; i < 2; ++i) {
    const double lambda = eig.eigenvalues()(i);
    if (!(lambda >= min_var)) continue;
    const Eigen::Vector2d e = eig.eigenvectors().col(i);
    fit.gradient += e * (e.dot(xy_value_covariance) / lambda);
    ++fit.observed_directions;
  }
  return fit;
}

void PlaneMoments::Add(const Eigen::Vector2d& xy, double value) {
  const Eigen::Vector3d p(xy.x(), xy.y(), value);
  n_ += 1;
  sum_ += p;
  sum_sq_ += p * p.transpose();
}

void PlaneMoments::Remove(const Eigen::Vector2d& xy, double value) {
  const Eigen::Vector3d p(xy.x(), xy.y(), value);
  n_ -= 1;
  sum_ -= p;
  sum_sq_ -= p * p.transpose();
}

void PlaneMoments::Merge(const PlaneMoments& other) {
  n_ += other.n_;
  sum_ += other.sum_;
  sum_sq_ += other.sum_sq_;
}

bool PlaneMoments::Spread(Eigen::Vector2d* mean, Eigen::Matrix2d* covariance) const {
  if (n_ < 1) return false;
  const Eigen::Vector2d m = sum_.head<2>() / n_;
  *mean = m;
  *covariance = sum_sq_.topLeftCorner<2, 2>() / n_ - m * m.transpose();
  return true;
}

PlaneGradient PlaneMoments::Fit(double min_spread_m) const {
  if (n_ < 3) return {};
  // Levels lie within a few hundred metres of the origin: plain sums keep millimetres.
  const Eigen::Vector3d mean = sum_ / n_;
  const Eigen::Matrix3d cov = sum_sq_ / n_ - mean * mean.transpose();
  return FitPlaneGradient(cov.topLeftCorner<2, 2>(), cov.topRightCorner<2, 1>(), min_spread_m);
}

const char* SurfaceVerdictName(SurfaceVerdict verdict) {
  switch (verdict) {
    case SurfaceVerdict::kLevel:
      return "level";
    case SurfaceVerdict::kSlopedAcrossFan:
      return "sloped across the fan";
    case SurfaceVerdict::kSloped:
      return "sloped along the flight";
  }
  return "?";
}

LevelJudge::LevelJudge(const RangeSurfaceOptions& options)
    : options_(options),
      max_gradient_(std::tan(options.max_level_slope_deg * kRadPerDeg)),
      down_(options),
      up_(options),
      clearance_(options.clearance_window_s, options.slope_min_spread_m) {}

double LevelJudge::slope_rad(drivers::RangeDirection direction) const {
  const Side& side = direction == drivers::RangeDirection::kDown ? down_ : up_;
  return std::atan(side.window.gradient().norm());
}

double LevelJudge::clearance_slope_rad() const { return std::atan(clearance_.gradient().norm()); }

SurfaceVerdict LevelJudge::Add(drivers::RangeDirection direction, Time time,
                               const Eigen::Vector2d& sensor_xy_m, double inertial_z_m,
                               const SurfaceMeasurement& m) {
  const bool down = direction == drivers::RangeDirection::kDown;
  Side& self = down ? down_ : up_;
  const Side& other = down ? up_ : down_;
  const double sign = down ? -1 : 1;
  for (const SurfacePoint& p : m.points) {
    self.window.Add(time, sensor_xy_m + p.offset_xy_m, inertial_z_m + sign * p.vertical_m);
  }
  self.last_time = time;
  self.last_vertical_m = m.vertical_m;
  self.have_last = true;
  if (other.have_last && time - other.last_time <= Seconds(options_.pair_max_age_s) &&
      other.last_time - time <= Seconds(options_.pair_max_age_s)) {
    clearance_.Add(time, sensor_xy_m, m.vertical_m + other.last_vertical_m);
  }

  if (std::tan(m.across_slope_rad) > max_gradient_) return SurfaceVerdict::kSlopedAcrossFan;
  if (clearance_.observed()) {
    if (clearance_.gradient().norm() <= max_gradient_) return SurfaceVerdict::kLevel;
    // At least one of the two slopes: the one whose own gradient is clearly the larger (the
    // other's is the inertial altitude's drift). When neither is, the levels' own uncertainties
    // decide. But when both look steeper than a level can be, both slope (a hopper under a
    // sloped roof): the inertial track is good to a few cm/s, and taking the less steep for a
    // level would pull the altitude along it.
    const double own = self.window.gradient().norm(), others = other.window.gradient().norm();
    if (own > max_gradient_ && others > max_gradient_) return SurfaceVerdict::kSloped;
    return own - others > 0.5 * max_gradient_ ? SurfaceVerdict::kSloped : SurfaceVerdict::kLevel;
  }
  return self.window.gradient().norm() <= max_gradient_ ? SurfaceVerdict::kLevel
                                                        : SurfaceVerdict::kSloped;
}

}  // namespace kestrel::agent::slam
