#include "agent/slam/localization.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "agent/control/velocity_loop.h"
#include "agent/sim/twin.h"
#include "agent/sim/twin_config.h"
#include "shared/geometry/camera_mount.h"
#include "shared/testing/test_files.h"

namespace kestrel::agent::slam {
namespace {

TEST(LocalizationTest, TheShippedConfigLoadsAndABadKeyIsAnError) {
  LocalizationOptions o;
  EXPECT_EQ(LoadLocalizationOptions(testing::SourcePath("resources/config/localization.yaml"), &o),
            "");
  EXPECT_EQ(o.slam.particles, 10);
  LocalizationOptions bad;
  const std::string e =
      LoadLocalizationOptions(testing::WriteTempFile("localization:\n  particles: 3\n"), &bad);
  EXPECT_NE(e.find("particles"), std::string::npos) << e;
  EXPECT_NE(e.find(":2"), std::string::npos) << e;
  const std::string offset = LoadLocalizationOptions(
      testing::WriteTempFile("localization:\n  laser_position_body_m: [0.1, 0, 0.1]\n"), &bad);
  EXPECT_NE(offset.find("vertical axis"), std::string::npos) << offset;
  LocalizationOptions tau;
  EXPECT_EQ(LoadLocalizationOptions(
                testing::WriteTempFile("localization:\n  slope_reference_tau_s: 5\n"), &tau),
            "");
  EXPECT_DOUBLE_EQ(tau.slope_reference_tau_s, 5);
}

struct Errors {
  double planar_rms_m = 0, yaw_rms_rad = 0, altitude_rms_m = 0, planar_max_m = 0;
  double altitude_max_m = 0;
  int samples = 0;
  size_t cloud = 0;
  int levels = 0;
  std::vector<double> ceilings_m;
  uint64_t sloped_readings = 0;
  // The camera's pose from the estimate against the twin's: position, and the angle between the
  // optical axes, worst over the flight (the head tilted 20° down).
  double camera_position_max_m = 0, camera_axis_max_rad = 0;
};

// A velocity setpoint (world) and yaw rate at time t.
using Setpoint = std::function<void(double t, Eigen::Vector3d* v, double* yaw_rate)>;

// Climb 1.5 m, then along the chamber and back while climbing, turning a little: over the
// platform all the way.
void ClimbOverThePlatform(double t, Eigen::Vector3d* v, double* yaw_rate) {
  *yaw_rate = 0;
  if (t < 1.0)
    *v = Eigen::Vector3d::Zero();
  else if (t < 4.0)
    *v = Eigen::Vector3d(0, 0, 0.5);
  else if (t < 10.0)
    *v = Eigen::Vector3d(0.3, 0.25, 0.2), *yaw_rate = 0.1;
  else if (t < 16.0)
    *v = Eigen::Vector3d(-0.3, -0.1, 0.1), *yaw_rate = -0.1;
  else
    *v = Eigen::Vector3d::Zero();
}

// Climb 1.4 m, then off the platform toward the y_min wall and into its corner with x_min: the
// Leddar below sees the platform's edge and then the hopper's 50° sides, across and along its fan.
void OffThePlatformOverTheHopper(double t, Eigen::Vector3d* v, double* yaw_rate) {
  *yaw_rate = 0;
  if (t < 1.0)
    *v = Eigen::Vector3d::Zero();
  else if (t < 3.8)
    *v = Eigen::Vector3d(0, 0, 0.5);
  else if (t < 11.8)
    *v = Eigen::Vector3d(0, -0.4, 0);
  else if (t < 15.8)
    *v = Eigen::Vector3d(-0.3, -0.2, 0), *yaw_rate = -0.2;
  else
    *v = Eigen::Vector3d::Zero();
}

// Flies the twin's boiler on truth-driven velocity control (so that the test exercises
// localization alone) along setpoint for duration_s and compares the estimate with the truth.
Errors FlyBoiler(uint64_t seed, int particles, const Setpoint& setpoint = ClimbOverThePlatform,
                 double duration_s = 20.0) {
  sim::TwinConfig config;
  EXPECT_EQ(sim::LoadTwinConfig(testing::SourcePath("resources/config/twin.yaml"), &config), "");
  std::string error;
  auto twin =
      sim::Twin::Create(testing::SourcePath("resources/worlds/boiler.yaml"), config, seed, &error);
  EXPECT_TRUE(twin) << error;
  if (!twin) return {};
  LocalizationOptions options;
  EXPECT_EQ(
      LoadLocalizationOptions(testing::SourcePath("resources/config/localization.yaml"), &options),
      "");
  options.slam.particles = particles;
  const sim::BodyState& t0 = twin->truth();
  LocalizationStart start;
  start.x_m = t0.position_world.x();
  start.y_m = t0.position_world.y();
  start.yaw_rad = t0.yaw_rad;
  start.z_m = t0.position_world.z();
  Localization loc(options, start, seed);
  control::VelocityLoop controller{control::VelocityLoopOptions()};

  Errors e;
  const Duration dt = Seconds(0.005);
  double sum_p = 0, sum_y = 0, sum_z = 0;
  for (Time now = dt; now <= Seconds(duration_s); now += dt) {
    twin->AdvanceTo(now);
    const drivers::FlightControllerStatus fc = twin->flight_controller().Status();
    for (const drivers::ImuSample& s : twin->imu().TakeSamples()) {
      loc.AddImu(s, fc.roll_rad, fc.pitch_rad, fc.on_ground);
    }
    while (auto r = twin->range_down().TakeReading()) loc.AddRange(*r, fc.roll_rad, fc.pitch_rad);
    while (auto r = twin->range_up().TakeReading()) loc.AddRange(*r, fc.roll_rad, fc.pitch_rad);
    while (auto s = twin->laser().TakeScan()) loc.AddScan(*s);
    const sim::BodyState& truth = twin->truth();
    Eigen::Vector3d v;
    double yaw_rate;
    setpoint(ToSeconds(now), &v, &yaw_rate);
    control::VehicleState state;  // the truth: this test scores the localization, not the control
    state.velocity_mps = truth.velocity_world;
    state.yaw_rad = truth.yaw_rad;
    state.roll_rad = fc.roll_rad;
    state.pitch_rad = fc.pitch_rad;
    state.on_ground = fc.on_ground;
    twin->flight_controller().Command(controller.Update({v, yaw_rate}, state, fc, ToSeconds(dt)));
    const PoseEstimate est = loc.Estimate(now);
    if (!est.valid || now < Seconds(0.5)) continue;
    const double ep =
        (est.world_T_body.translation().head<2>() - truth.position_world.head<2>()).norm();
    const double ey = std::remainder(est.yaw_rad - truth.yaw_rad, 2 * M_PI);
    const double ez = est.world_T_body.translation().z() - truth.position_world.z();
    sum_p += ep * ep;
    sum_y += ey * ey;
    sum_z += ez * ez;
    e.planar_max_m = std::max(e.planar_max_m, ep);
    e.altitude_max_m = std::max(e.altitude_max_m, std::abs(ez));
    geometry::CameraMount mount;
    mount.offset_body_m = config.camera.mount_offset_body_m;
    mount.stabilization_limit_rad = config.camera.stabilization_limit_rad;
    const double tilt = -20 * M_PI / 180;
    const Eigen::Isometry3d cam = geometry::CameraPoseInWorld(mount, est.world_T_body, tilt);
    const Eigen::Isometry3d cam_truth = sim::CameraPoseInWorld(config.camera, truth, tilt);
    e.camera_position_max_m =
        std::max(e.camera_position_max_m, (cam.translation() - cam_truth.translation()).norm());
    e.camera_axis_max_rad = std::max(
        e.camera_axis_max_rad,
        std::acos(std::clamp(cam.linear().col(2).dot(cam_truth.linear().col(2)), -1.0, 1.0)));
    ++e.samples;
  }
  e.planar_rms_m = std::sqrt(sum_p / std::max(1, e.samples));
  e.yaw_rms_rad = std::sqrt(sum_y / std::max(1, e.samples));
  e.altitude_rms_m = std::sqrt(sum_z / std::max(1, e.samples));
  e.cloud = loc.cloud_points();
  e.levels = static_cast<int>(loc.altitude().levels().size());
  for (const Level& l : loc.altitude().levels()) {
    if (l.kind == LevelKind::kCeiling) e.ceilings_m.push_back(l.elevation_m);
  }
  e.sloped_readings = loc.range_counts().sloped;
  return e;
}

TEST(LocalizationTest, ATiltedScanIsLevelled) {
  // A wall 5 m ahead (x = 5) and one 4 m to the left (y = 4), seen pitched 10° and rolled 6°.
  drivers::RangeScan s;
  s.angle_min_rad = 0;
  s.angle_increment_rad = static_cast<float>(M_PI / 2);
  s.range_min_m = 0.1f;
  s.range_max_m = 30;
  const double pitch = 10 * M_PI / 180, roll = 6 * M_PI / 180;
  s.ranges_m = {static_cast<float>(5 / std::cos(pitch)), static_cast<float>(4 / std::cos(roll)),
                30.0f, NAN};
  const drivers::RangeScan level = LevelScan(s, roll, pitch);
  EXPECT_NEAR(level.ranges_m[0], 5.0, 1e-3);
  EXPECT_NEAR(level.ranges_m[1], 4.0, 1e-3);
  EXPECT_EQ(level.ranges_m[2], 30.0f);  // no return stays no return
  EXPECT_TRUE(std::isnan(level.ranges_m[3]));
  // Level, nothing changes.
  EXPECT_EQ(LevelScan(s, 0, 0).ranges_m[0], s.ranges_m[0]);
}

TEST(LocalizationTest, TracksTheTruthInTheBoilerWhileClimbingAlongAWall) {
  const Errors e = FlyBoiler(3, 10);
  ASSERT_GT(e.samples, 3000);
  EXPECT_LT(e.planar_rms_m, 0.05) << "max " << e.planar_max_m;
  EXPECT_LT(e.yaw_rms_rad, 1.0 * M_PI / 180);
  EXPECT_LT(e.altitude_rms_m, 0.03);
  EXPECT_GT(e.cloud, 1000u);  // the walls, voxelized
  // world_T_camera from the estimate: where the camera pipeline projects the map from.
  EXPECT_LT(e.camera_position_max_m, 0.10);
  EXPECT_LT(e.camera_axis_max_rad, 1.5 * M_PI / 180);
  EXPECT_GE(e.levels, 1);
}

TEST(LocalizationTest, TheHoppersSlopeDoesNotDragTheAltitude) {
  // Read as a level, the hopper's side would pull the altitude down by a metre over this flight.
  const Errors e = FlyBoiler(2, 10, OffThePlatformOverTheHopper, 18.0);
  ASSERT_GT(e.samples, 3000);
  EXPECT_LT(e.altitude_rms_m, 0.03);
  EXPECT_LT(e.altitude_max_m, 0.10);
  EXPECT_LT(e.planar_rms_m, 0.05) << "max " << e.planar_max_m;
  EXPECT_GT(e.sloped_readings, 100u);  // the slope was seen, and left out
  // One ceiling, where it is: the flat top of the chamber at 21 m.
  ASSERT_EQ(e.ceilings_m.size(), 1u);
  EXPECT_NEAR(e.ceilings_m[0], 21.0, 0.05);
}

}  // namespace
}  // namespace kestrel::agent::slam
