#pragma once
// The agent's localization (confined-space-lrf-inspection, "SLAM", "Velocity estimation",
// "Altitude estimation"): the planar FastSLAM pose ⊕ the altitude filter ⊕ the flight
// controller's roll and pitch give world_T_body, published with its health; the laser's points,
// placed by that pose, make a bounded voxel cloud of the walls. Sensors come in as they arrive;
// time is passed in.

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "agent/drivers/imu.h"
#include "agent/drivers/laser_scanner.h"
#include "agent/drivers/range_sensor.h"
#include "agent/slam/altitude_estimator.h"
#include "agent/slam/planar_slam.h"
#include "agent/slam/range_surface.h"
#include "agent/slam/velocity_ekf.h"

namespace kestrel::agent::slam {

struct LocalizationOptions {
  PlanarSlamOptions slam;
  VelocityEkfOptions velocity;
  AltitudeEstimatorOptions altitude;
  RangeSurfaceOptions surface;
  // The motion prior of a scan: the velocity estimate and the gyro over the interval, with this
  // spread (a floor plus a fraction of the motion), per axis.
  double prior_sigma_m = 0.01;
  double prior_sigma_per_m = 0.2;
  double prior_sigma_rad = 0.004;
  double prior_sigma_per_rad = 0.1;
  // Floors under the SLAM covariance when it corrects the velocity EKF.
  double slam_sigma_m = 0.01;
  double slam_sigma_rad = 0.005;
  // Sensor mounts in the body frame (x forward, y left, z up).
  Eigen::Vector3d laser_position_body_m = Eigen::Vector3d(0, 0, 0.15);
  double range_down_offset_m = 0.10;  // the down sensor sits this far below the body centre
  double range_up_offset_m = 0.10;    // the up sensor this far above
  double rest_height_m = 0.10;        // the body centre above the surface it stands on when landed
  double bias_window_samples = 2000;  // the landed bias is a running mean over at most this many
  // The surface slope is measured against the accelerometer's track, drawn toward the altitude
  // filter's vertical speed with this time constant (longer than range_surface.slope_window_s).
  double slope_reference_tau_s = 3.0;
  // The wall cloud: voxel edge and the most voxels kept.
  double cloud_voxel_m = 0.10;
  int cloud_max_points = 200000;
};

// Loads resources/config/localization.yaml-style files (a `localization:` section); returns an
// empty string or every problem with file and line.
std::string LoadLocalizationOptions(const std::string& path, LocalizationOptions* out);

// The scan brought into the horizontal plane the SLAM maps: the laser sweeps a plane tilted with
// the vehicle, so a wall d ahead reads d / cos(pitch) (3.8 cm long at 10 m and 5°, as when the
// vehicle pitches to accelerate along a corridor). Each return's range becomes its horizontal
// extent under roll_rad and pitch_rad; its bearing, which moves by under 0.06° at 5°, is kept.
// Beams without a return (outside (range_min, range_max) or not finite) stay as they are.
drivers::RangeScan LevelScan(const drivers::RangeScan& scan, double roll_rad, double pitch_rad);

// The pose topic: what control, the camera pipeline and telemetry read.
struct PoseEstimate {
  Time time{};
  Eigen::Isometry3d world_T_body = Eigen::Isometry3d::Identity();
  Eigen::Vector3d velocity_world_mps = Eigen::Vector3d::Zero();
  double roll_rad = 0, pitch_rad = 0, yaw_rad = 0;
  double yaw_rate_radps = 0;
  Eigen::Matrix3d planar_covariance = Eigen::Matrix3d::Zero();  // of (x, y, yaw)
  double altitude_variance_m2 = 0;
  SlamHealth health;   // the state, and why when it is not ok
  bool valid = false;  // false until the first scan and range reading
};

// What became of the up and down range readings; each one is counted once.
struct RangeReadingCounts {
  uint64_t used = 0;        // matched a level or made a new one
  uint64_t no_surface = 0;  // no return, or no surface the segments agree on
  uint64_t sloped = 0;      // the surface is not level (a hopper, a ramp)
  uint64_t rejected = 0;    // the altitude filter refused it (outlier, too old)
};

// A start pose: where the map's origin lies in the world (the takeoff point) and the altitude.
struct LocalizationStart {
  double x_m = 0, y_m = 0, yaw_rad = 0;
  double z_m = 0;      // the body centre's altitude at rest
  bool landed = true;  // false: started in flight (a restart in the air; tests), no ground known
};

class Localization {
 public:
  Localization(const LocalizationOptions& options, const LocalizationStart& start, uint64_t seed);

  // Integrates one IMU sample (yaw increment for the next scan's prior, vertical acceleration for
  // the altitude filter). roll and pitch: the flight controller's attitude at that time; landed:
  // the vehicle stands on its gear, when the accelerometer's vertical bias is learnt.
  void AddImu(const drivers::ImuSample& sample, double roll_rad, double pitch_rad, bool landed);
  // Runs the planar SLAM on one scan and corrects the velocity estimate with it.
  void AddScan(const drivers::RangeScan& scan);
  // Updates the altitude with one up or down reading.
  void AddRange(const drivers::RangeReading& reading, double roll_rad, double pitch_rad);

  // The estimate predicted to now.
  PoseEstimate Estimate(Time now) const;
  // A state change since the last call (for an Event to the operator), or nothing.
  std::optional<SlamHealth> TakeStateChange();

  const PlanarSlam& slam() const { return slam_; }
  const AltitudeEstimator& altitude() const { return altitude_; }
  // The wall cloud, world frame, one point per voxel (the mean of the returns in it).
  std::vector<Eigen::Vector3f> Cloud() const;
  size_t cloud_points() const { return cloud_.size(); }
  uint64_t cloud_dropped() const { return cloud_dropped_; }
  uint64_t scans_used() const { return scans_used_; }
  const RangeReadingCounts& range_counts() const { return range_counts_; }

 private:
  geometry::Pose2D WorldFromMap(const geometry::Pose2D& map_T_body) const;
  void AddToCloud(const drivers::RangeScan& scan, const Eigen::Isometry3d& world_T_body);

  const LocalizationOptions options_;
  const LocalizationStart start_;
  PlanarSlam slam_;
  VelocityEkf velocity_;
  AltitudeEstimator altitude_;
  // Gyro yaw and time since the last scan.
  double yaw_since_scan_rad_ = 0;
  Time last_scan_time_{};
  Time last_imu_time_{};
  bool have_scan_ = false;
  double roll_rad_ = 0, pitch_rad_ = 0, yaw_rate_radps_ = 0;
  // The accelerometer's vertical bias, averaged while landed: the altitude filter has no bias
  // state, and 5 mg left in would hold its estimate centimetres behind a climb.
  double vertical_bias_mps2_ = 0;
  double bias_samples_ = 0;
  bool have_inertial_ = false;
  Time inertial_time_{};
  double inertial_z_m_ = 0, inertial_vz_mps_ = 0;
  LevelJudge level_judge_;
  RangeReadingCounts range_counts_;
  SlamHealth health_;
  LocalizationState reported_state_ = LocalizationState::kOk;
  bool state_changed_ = false;
  struct Voxel {
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    uint32_t count = 0;
  };
  std::unordered_map<uint64_t, Voxel> cloud_;
  uint64_t cloud_dropped_ = 0;
  uint64_t scans_used_ = 0;
};

}  // namespace kestrel::agent::slam
