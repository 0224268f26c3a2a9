#include "agent/slam/localization.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "shared/config/yaml_checker.h"

namespace kestrel::agent::slam {
namespace {

constexpr double kGravity = 9.80665;

Eigen::Quaterniond FromEuler(double roll, double pitch, double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
}

}  // namespace

std::string LoadLocalizationOptions(const std::string& path, LocalizationOptions* out) {
  config::YamlChecker checker(path);
  const YAML::Node root = checker.Load();
  if (!checker.ok()) return checker.errors();
  checker.OnlyKeys(root, "", {"localization"});
  const YAML::Node l = root["localization"];
  if (!l || !l.IsMap()) {
    checker.Error(root, "a `localization:` section is required");
    return checker.errors();
  }
  LocalizationOptions o = *out;
  const std::string w = "localization";
  checker.OnlyKeys(l, w,
                   {"slam", "velocity_ekf", "altitude_estimator", "range_surface", "prior_sigma_m",
                    "prior_sigma_per_m", "prior_sigma_deg", "prior_sigma_per_rad", "slam_sigma_m",
                    "slam_sigma_deg", "laser_position_body_m", "range_down_offset_m",
                    "range_up_offset_m", "rest_height_m", "bias_window_samples",
                    "slope_reference_tau_s", "cloud_voxel_m", "cloud_max_points"});
  if (const YAML::Node s = l["slam"]) ParsePlanarSlamOptions(s, &checker, &o.slam);
  if (const YAML::Node s = l["velocity_ekf"]) ParseVelocityEkfOptions(s, &checker, &o.velocity);
  if (const YAML::Node s = l["altitude_estimator"])
    ParseAltitudeEstimatorOptions(s, &checker, &o.altitude);
  if (const YAML::Node s = l["range_surface"]) ParseRangeSurfaceOptions(s, &checker, &o.surface);
  checker.NumberIn(l, "prior_sigma_m", w, 0, 10, &o.prior_sigma_m);
  checker.NumberIn(l, "prior_sigma_per_m", w, 0, 10, &o.prior_sigma_per_m);
  double deg = o.prior_sigma_rad * 180 / M_PI;
  if (checker.NumberIn(l, "prior_sigma_deg", w, 0, 180, &deg)) o.prior_sigma_rad = deg * M_PI / 180;
  checker.NumberIn(l, "prior_sigma_per_rad", w, 0, 10, &o.prior_sigma_per_rad);
  checker.NumberIn(l, "slam_sigma_m", w, 0, 10, &o.slam_sigma_m);
  deg = o.slam_sigma_rad * 180 / M_PI;
  if (checker.NumberIn(l, "slam_sigma_deg", w, 0, 180, &deg)) o.slam_sigma_rad = deg * M_PI / 180;
  double v[3] = {o.laser_position_body_m.x(), o.laser_position_body_m.y(),
                 o.laser_position_body_m.z()};
  if (checker.Vector(l, "laser_position_body_m", w, 3, v, false)) {
    if (std::abs(v[0]) > 1e-9 || std::abs(v[1]) > 1e-9) {
      checker.Error(l["laser_position_body_m"],
                    w + ".laser_position_body_m: the planar SLAM assumes the laser on the body's "
                        "vertical axis (x = y = 0)");
    }
    o.laser_position_body_m = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  checker.NumberIn(l, "range_down_offset_m", w, 0, 2, &o.range_down_offset_m);
  checker.NumberIn(l, "range_up_offset_m", w, 0, 2, &o.range_up_offset_m);
  checker.NumberIn(l, "rest_height_m", w, 0, 5, &o.rest_height_m);
  checker.NumberIn(l, "bias_window_samples", w, 1, 1e7, &o.bias_window_samples);
  checker.NumberIn(l, "slope_reference_tau_s", w, 0.1, 1000, &o.slope_reference_tau_s);
  checker.NumberIn(l, "cloud_voxel_m", w, 0.01, 10, &o.cloud_voxel_m);
  checker.IntegerIn(l, "cloud_max_points", w, 1, 10000000, &o.cloud_max_points);
  if (!checker.ok()) return checker.errors();
  *out = o;
  return "";
}

Localization::Localization(const LocalizationOptions& options, const LocalizationStart& start,
                           uint64_t seed)
    : options_(options),
      start_(start),
      slam_(options.slam, seed),
      velocity_(options.velocity),
      altitude_(options.altitude),
      level_judge_(options.surface) {}

geometry::Pose2D Localization::WorldFromMap(const geometry::Pose2D& map_T_body) const {
  geometry::Pose2D world_T_map;
  world_T_map.translation = Eigen::Vector2d(start_.x_m, start_.y_m);
  world_T_map.yaw_rad = start_.yaw_rad;
  return world_T_map * map_T_body;
}

void Localization::AddImu(const drivers::ImuSample& sample, double roll_rad, double pitch_rad,
                          bool landed) {
  roll_rad_ = roll_rad;
  pitch_rad_ = pitch_rad;
  if (!sample.angular_velocity_radps.allFinite() || !sample.acceleration_mps2.allFinite()) return;
  // The yaw rate about the world vertical, from the body rates (ZYX Euler kinematics).
  const Eigen::Vector3d& w = sample.angular_velocity_radps;
  const double c = std::cos(pitch_rad);
  yaw_rate_radps_ =
      std::abs(c) > 1e-3 ? (std::sin(roll_rad) * w.y() + std::cos(roll_rad) * w.z()) / c : w.z();
  if (have_scan_ && sample.time > last_imu_time_ && last_imu_time_ >= last_scan_time_) {
    yaw_since_scan_rad_ += yaw_rate_radps_ * ToSeconds(sample.time - last_imu_time_);
  }
  last_imu_time_ = sample.time;
  if (!altitude_.initialized()) {
    // Landed, the surface under the vehicle is the first level; in flight nothing is known yet.
    const Eigen::Vector2d xy(start_.x_m, start_.y_m);
    altitude_.Initialize(
        start_.z_m, 0,
        start_.landed ? std::optional<double>(start_.z_m - options_.rest_height_m) : std::nullopt,
        xy, sample.time);
  } else {
    // The accelerometer reads a − R⁻¹ g (about (0, 0, −g) at rest): the world vertical
    // acceleration is the z row of R times the reading, plus g.
    const Eigen::Vector3d a_world = FromEuler(roll_rad, pitch_rad, 0) * sample.acceleration_mps2;
    const double az = a_world.z() + kGravity;
    if (landed) {
      bias_samples_ = std::min(bias_samples_ + 1, options_.bias_window_samples);
      vertical_bias_mps2_ += (az - vertical_bias_mps2_) / bias_samples_;
    }
    altitude_.Predict(az - vertical_bias_mps2_, sample.time);
    // The inertial track the slope is judged against: the accelerometer alone over seconds (less
    // the filter's bias), held to the filter's vertical speed only over slope_reference_tau_s, so
    // that a surface the filter starts to follow still shows its slope.
    if (have_inertial_) {
      const double dt = std::max(0.0, ToSeconds(sample.time - inertial_time_));
      inertial_vz_mps_ += (az - vertical_bias_mps2_ - altitude_.accel_bias_mps2()) * dt +
                          (altitude_.vz_mps() - inertial_vz_mps_) *
                              std::min(1.0, dt / options_.slope_reference_tau_s);
      inertial_z_m_ += inertial_vz_mps_ * dt;
    } else {
      have_inertial_ = true;
      inertial_z_m_ = altitude_.z_m();
      inertial_vz_mps_ = altitude_.vz_mps();
    }
    inertial_time_ = sample.time;
  }
}

void Localization::AddRange(const drivers::RangeReading& reading, double roll_rad,
                            double pitch_rad) {
  if (!altitude_.initialized()) {  // before the first IMU sample there is no time base
    ++range_counts_.rejected;
    return;
  }
  // A sonar reads its minimum for anything closer (the EZ4: under 20 cm reads 20 cm): such a
  // reading says only "closer than that", so it is not a range.
  drivers::RangeReading usable = reading;
  for (float& r : usable.ranges_m) {
    if (r <= reading.range_min_m + 0.005f) r = std::numeric_limits<float>::quiet_NaN();
  }
  geometry::Pose2D planar = WorldFromMap(geometry::Pose2D());
  if (velocity_.initialized()) planar = velocity_.pose();
  const Eigen::Matrix3d world_R_body =
      FromEuler(roll_rad, pitch_rad, planar.yaw_rad).toRotationMatrix();
  const std::optional<SurfaceMeasurement> surface =
      MeasureSurface(usable, world_R_body, options_.surface);
  if (!surface) {
    ++range_counts_.no_surface;  // no return in any segment, or no surface they agree on
    return;
  }
  const bool down = reading.direction == drivers::RangeDirection::kDown;
  const double offset = down ? options_.range_down_offset_m : options_.range_up_offset_m;
  // The levels map holds flat levels: a sloped surface would drag the altitude along its slope.
  const SurfaceVerdict verdict = level_judge_.Add(reading.direction, reading.time,
                                                  planar.translation, inertial_z_m_, *surface);
  if (verdict != SurfaceVerdict::kLevel) {
    ++range_counts_.sloped;
    return;
  }
  const double range = surface->vertical_m + offset;
  std::vector<SurfacePoint> footprint = surface->points;  // on the scale of range
  for (SurfacePoint& p : footprint) p.vertical_m += offset;
  const RangeUpdateResult r = down ? altitude_.UpdateDown(range, planar.translation, reading.time,
                                                          surface->stddev_m, footprint)
                                   : altitude_.UpdateUp(range, planar.translation, reading.time,
                                                        surface->stddev_m, footprint);
  ++(r.accepted() ? range_counts_.used : range_counts_.rejected);
}

drivers::RangeScan LevelScan(const drivers::RangeScan& scan, double roll_rad, double pitch_rad) {
  drivers::RangeScan level = scan;
  const Eigen::Matrix3d r = FromEuler(roll_rad, pitch_rad, 0).toRotationMatrix();
  for (size_t i = 0; i < level.ranges_m.size(); ++i) {
    float& range = level.ranges_m[i];
    if (!(range > scan.range_min_m && range < scan.range_max_m)) continue;
    const double a = scan.angle_min_rad + static_cast<double>(i) * scan.angle_increment_rad;
    const Eigen::Vector3d d = r * Eigen::Vector3d(std::cos(a), std::sin(a), 0);
    range = static_cast<float>(range * d.head<2>().norm());
  }
  return level;
}

void Localization::AddScan(const drivers::RangeScan& raw_scan) {
  const drivers::RangeScan scan = LevelScan(raw_scan, roll_rad_, pitch_rad_);
  MotionPrior prior;
  if (have_scan_) {
    const double dt = std::max(0.0, ToSeconds(scan.time - last_scan_time_));
    // The prior: the velocity estimate over the interval and the gyro's yaw (the paper's ĝ).
    VelocityEkf predicted = velocity_;
    if (predicted.initialized()) predicted.Predict(scan.time);
    const Eigen::Vector2d v =
        predicted.initialized() ? predicted.velocity_body_mps() : Eigen::Vector2d::Zero();
    prior.delta.translation = v * dt;
    prior.delta.yaw_rad = yaw_since_scan_rad_;
    const double st =
        options_.prior_sigma_m + options_.prior_sigma_per_m * prior.delta.translation.norm();
    const double sr =
        options_.prior_sigma_rad + options_.prior_sigma_per_rad * std::abs(prior.delta.yaw_rad);
    prior.covariance = Eigen::Vector3d(st * st, st * st, sr * sr).asDiagonal();
  }
  const SlamUpdate u = slam_.Update(scan, prior, altitude_.initialized() ? altitude_.z_m() : NAN);
  have_scan_ = true;
  last_scan_time_ = scan.time;
  yaw_since_scan_rad_ = 0;
  health_ = u.health;
  if (health_.state != reported_state_) {
    reported_state_ = health_.state;
    state_changed_ = true;
  }
  if (!u.used) return;
  ++scans_used_;
  const geometry::Pose2D world_T_body = WorldFromMap(u.world_T_body);
  // The particle spread, in the world frame, with floors: after resampling it can be zero.
  Eigen::Matrix3d cov = RotateCovariance(u.covariance, start_.yaw_rad);
  cov(0, 0) += options_.slam_sigma_m * options_.slam_sigma_m;
  cov(1, 1) += options_.slam_sigma_m * options_.slam_sigma_m;
  cov(2, 2) += options_.slam_sigma_rad * options_.slam_sigma_rad;
  if (!velocity_.initialized()) {
    velocity_.Initialize(world_T_body, scan.time);
  } else {
    velocity_.Predict(scan.time);
    velocity_.Correct(world_T_body, cov, scan.time);
  }
  AddToCloud(raw_scan, Estimate(scan.time).world_T_body);  // placed in 3-D with the attitude
}

PoseEstimate Localization::Estimate(Time now) const {
  PoseEstimate e;
  e.time = now;
  e.health = health_;
  e.roll_rad = roll_rad_;
  e.pitch_rad = pitch_rad_;
  e.yaw_rate_radps = yaw_rate_radps_;
  geometry::Pose2D planar = WorldFromMap(geometry::Pose2D());
  Eigen::Vector2d v_world = Eigen::Vector2d::Zero();
  if (velocity_.initialized()) {
    VelocityEkf predicted = velocity_;
    predicted.Predict(now);
    planar = predicted.pose();
    v_world = predicted.velocity_world_mps();
    e.planar_covariance = predicted.covariance().topLeftCorner<3, 3>();
  }
  double z = start_.z_m, vz = 0;
  if (altitude_.initialized()) {
    const double dt = std::max(0.0, ToSeconds(now - altitude_.time()));
    z = altitude_.z_m() + altitude_.vz_mps() * dt;
    vz = altitude_.vz_mps();
    e.altitude_variance_m2 = altitude_.covariance()(0, 0);
  }
  e.yaw_rad = planar.yaw_rad;
  e.world_T_body.linear() = FromEuler(roll_rad_, pitch_rad_, planar.yaw_rad).toRotationMatrix();
  e.world_T_body.translation() = Eigen::Vector3d(planar.translation.x(), planar.translation.y(), z);
  e.velocity_world_mps = Eigen::Vector3d(v_world.x(), v_world.y(), vz);
  e.valid = velocity_.initialized() && altitude_.initialized();
  return e;
}

std::optional<SlamHealth> Localization::TakeStateChange() {
  if (!state_changed_) return std::nullopt;
  state_changed_ = false;
  return health_;
}

void Localization::AddToCloud(const drivers::RangeScan& scan,
                              const Eigen::Isometry3d& world_T_body) {
  const double inv = 1.0 / options_.cloud_voxel_m;
  for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const float r = scan.ranges_m[i];
    if (!std::isfinite(r) || r < scan.range_min_m || r > scan.range_max_m) continue;
    const double a = scan.angle_min_rad + static_cast<double>(i) * scan.angle_increment_rad;
    const Eigen::Vector3d p = world_T_body * (options_.laser_position_body_m +
                                              Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0));
    // 21 bits per axis around the origin: ±100 km at 10 cm.
    auto key_of = [&](double c) {
      return static_cast<uint64_t>(static_cast<int64_t>(std::floor(c * inv)) + (1 << 20)) &
             0x1FFFFF;
    };
    const uint64_t key = key_of(p.x()) | key_of(p.y()) << 21 | key_of(p.z()) << 42;
    auto it = cloud_.find(key);
    if (it == cloud_.end()) {
      if (cloud_.size() >= static_cast<size_t>(options_.cloud_max_points)) {
        ++cloud_dropped_;  // full: counted, reported, never silently lost
        continue;
      }
      it = cloud_.emplace(key, Voxel()).first;
    }
    it->second.sum += p.cast<float>();
    ++it->second.count;
  }
}

std::vector<Eigen::Vector3f> Localization::Cloud() const {
  std::vector<Eigen::Vector3f> points;
  points.reserve(cloud_.size());
  for (const auto& [key, voxel] : cloud_)
    points.push_back(voxel.sum / static_cast<float>(voxel.count));
  // Deterministic order for callers that compare runs.
  std::sort(points.begin(), points.end(), [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  return points;
}

}  // namespace kestrel::agent::slam
