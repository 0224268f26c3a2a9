#include "agent/camera/aoi_tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "agent/camera/aoi_selector.h"
#include "shared/geometry/camera_mount.h"
#include "shared/geometry/pinhole_camera.h"

namespace kestrel::agent::camera {
namespace {

using geometry::PinholeCamera;
using geometry::PinholeIntrinsics;
using geometry::SensorReadout;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;

PinholeIntrinsics Ui1490() { return geometry::IntrinsicsFromSensor(3840, 2748, 1.67e-6, 8e-3); }

Eigen::Vector2d Center(const SensorReadout& aoi) {
  return Eigen::Vector2d(aoi.offset_x_px + 0.5 * (aoi.width_px - 1),
                         aoi.offset_y_px + 0.5 * (aoi.height_px - 1));
}

Eigen::Isometry3d Body(const Eigen::Vector3d& position_world_m, double roll_rad, double pitch_rad,
                       double yaw_rad) {
  Eigen::Isometry3d world_T_body = Eigen::Isometry3d::Identity();
  world_T_body.linear() = (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
                           Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
                              .toRotationMatrix();
  world_T_body.translation() = position_world_m;
  return world_T_body;
}

// A camera at camera_world_m looking along the horizontal bearing yaw_rad, turned by extra_yaw_rad
// (level body, untilted head).
Eigen::Isometry3d CameraLooking(const Eigen::Vector3d& camera_world_m, double yaw_rad) {
  const geometry::CameraMount mount;
  const Eigen::Isometry3d body = Body(Eigen::Vector3d::Zero(), 0, 0, yaw_rad);
  Eigen::Isometry3d world_T_camera = geometry::CameraPoseInWorld(mount, body, 0.0);
  world_T_camera.translation() = camera_world_m;
  return world_T_camera;
}

// The wall y = 2 m (x from -3 to 3 m, z from 0 to 3 m) as the SLAM's cloud: one point per 10 cm
// voxel, jittered within the voxel.
std::vector<Eigen::Vector3f> Wall(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> jitter(-0.02, 0.02);
  std::vector<Eigen::Vector3f> cloud;
  for (double x = -2.95; x < 3.0; x += 0.1) {
    for (double z = 0.05; z < 3.0; z += 0.1) {
      cloud.push_back(Eigen::Vector3d(x + jitter(*rng), 2.0 + 0.5 * jitter(*rng), z + jitter(*rng))
                          .cast<float>());
    }
  }
  return cloud;
}

struct OrbitResult {
  double worst_error_px = 0;       // true projection of O_w to the detail AOI's centre
  double worst_pose_error_px = 0;  // estimated to true projection of O_w: the SLAM's share
  double worst_hold_drift_px = 0;  // estimated projection's drift while the AOI was held
  double worst_placement_px = 0;   // AOI centre to the estimated projection when placed
  int frames = 0;
  int placements = 0;
  int tracking_frames = 0;
  int frames_target_in_aoi = 0;  // the true target inside the detail image
};

// Flies a 90° arc of radius 1.5 m around a wall target (the camera 1.5 m from it, the body's yaw
// pointing the camera at it with a ±3° wobble, the altitude ±3 cm, roll and pitch ±4° that the head
// cancels), selects the target once beforehand, facing it, and tracks it with poses that carry
// pose_sigma_m / pose_sigma_rad white noise (the SLAM's error; 0 for the exact pose).
OrbitResult FlyOrbit(const AoiTrackerOptions& options, double pose_sigma_m, double pose_sigma_rad,
                     uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 1);
  const std::vector<Eigen::Vector3f> cloud = Wall(&rng);
  const PinholeIntrinsics k = Ui1490();
  const PinholeCamera camera(k);
  const geometry::CameraMount mount;
  const Eigen::Vector3d aim_world_m(0.0, 2.0, 1.5);
  const double radius_m = 1.5;
  const int frames = 181;  // every 0.5°, at 25 Hz: 0.33 m/s along the arc
  const double dt_s = 0.04;

  auto true_body = [&](int i) {
    const double t = i * dt_s;
    const double phi = (-45.0 + 90.0 * i / (frames - 1)) * kDeg;
    // The bearing from the camera to the aim point, and where the body is for the camera to be on
    // the arc (the head is 0.30 m ahead of the body's centre, 3 cm below it).
    const double bearing = std::atan2(std::cos(phi), -std::sin(phi));
    const double yaw = bearing + 3.0 * kDeg * std::sin(2 * kPi * t / 2.5);
    const Eigen::Vector3d camera_world_m =
        aim_world_m + radius_m * Eigen::Vector3d(std::sin(phi), -std::cos(phi), 0) +
        Eigen::Vector3d(0, 0, 0.03 * std::sin(2 * kPi * t / 1.7));
    const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return Body(camera_world_m - r * mount.offset_body_m, 4.0 * kDeg * std::sin(2 * kPi * t / 1.3),
                4.0 * kDeg * std::cos(2 * kPi * t / 1.1), yaw);
  };
  auto estimated_body = [&](const Eigen::Isometry3d& body) {
    const Eigen::Vector3d rpy(pose_sigma_rad * noise(rng), pose_sigma_rad * noise(rng),
                              pose_sigma_rad * noise(rng));
    Eigen::Isometry3d est = body;
    est.translation() += pose_sigma_m * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    est.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                       .toRotationMatrix() *
                   body.linear();
    return est;
  };

  // The operator, facing the wall 1.5 m from the aim point, frames 100 × 100 overview pixels (25 cm
  // on the wall) around it; the vehicle then flies to the arc's start.
  const Eigen::Matrix3d facing = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).matrix();
  const Eigen::Isometry3d select_body = Body(
      aim_world_m - Eigen::Vector3d(0, radius_m, 0) - facing * mount.offset_body_m, 0, 0, kPi / 2);
  const Eigen::Isometry3d select_pose =
      geometry::CameraPoseInWorld(mount, estimated_body(select_body), 0.0);
  const OverviewGeometry overview;
  const Eigen::Vector2d aim_overview_px =
      overview.SensorToOverview(*camera.ProjectWorld(select_pose, aim_world_m));
  const AoiSelection selection = AoiSelector(AoiSelectorOptions{})
                                     .Select({aim_overview_px - Eigen::Vector2d(50, 50),
                                              aim_overview_px + Eigen::Vector2d(50, 50)},
                                             overview, cloud, select_pose, k);
  EXPECT_TRUE(selection.ok()) << selection.error;
  const Eigen::Vector3d target_world_m = selection.target.center_world_m;

  AoiTracker tracker(options, k);
  EXPECT_EQ(tracker.SetTarget(selection.target), "");
  OrbitResult result;
  std::optional<Eigen::Vector2d> placed_px;
  for (int i = 0; i < frames; ++i) {
    const Eigen::Isometry3d body = true_body(i);
    const Eigen::Isometry3d true_camera = geometry::CameraPoseInWorld(mount, body, 0.0);
    const Eigen::Isometry3d est_camera =
        geometry::CameraPoseInWorld(mount, estimated_body(body), 0.0);
    const AoiTrackStatus& s = tracker.Update(est_camera, Seconds(i * dt_s));
    ++result.frames;
    if (s.state != AoiTrackState::kTracking) continue;
    ++result.tracking_frames;
    EXPECT_EQ(geometry::CheckReadout(s.aoi, k.width_px, k.height_px), "");
    const Eigen::Vector2d true_px = *camera.ProjectWorld(true_camera, target_world_m);
    const Eigen::Vector2d est_px = *s.target_sensor_px;
    if (s.aoi_placed) {
      ++result.placements;
      placed_px = est_px;
      result.worst_placement_px =
          std::max(result.worst_placement_px, (Center(s.aoi) - est_px).norm());
    }
    result.worst_hold_drift_px = std::max(result.worst_hold_drift_px, (est_px - *placed_px).norm());
    result.worst_pose_error_px = std::max(result.worst_pose_error_px, (est_px - true_px).norm());
    result.worst_error_px = std::max(result.worst_error_px, (Center(s.aoi) - true_px).norm());
    const Eigen::Vector2d in_aoi = s.aoi.SensorToReadout(true_px);
    if (in_aoi.x() >= -0.5 && in_aoi.y() >= -0.5 && in_aoi.x() <= s.aoi.width_px - 0.5 &&
        in_aoi.y() <= s.aoi.height_px - 0.5) {
      ++result.frames_target_in_aoi;
    }
  }
  return result;
}

void Report(const char* name, const OrbitResult& r) {
  ::testing::Test::RecordProperty(std::string(name) + "_worst_error_px",
                                  std::to_string(r.worst_error_px));
  ::testing::Test::RecordProperty(std::string(name) + "_worst_pose_error_px",
                                  std::to_string(r.worst_pose_error_px));
  ::testing::Test::RecordProperty(std::string(name) + "_placements", r.placements);
  std::printf(
      "%s: worst error %.2f px (SLAM's share up to %.2f px, drift while held up to %.2f px), "
      "%d placements in %d frames, the target in the detail image in %d\n",
      name, r.worst_error_px, r.worst_pose_error_px, r.worst_hold_drift_px, r.placements, r.frames,
      r.frames_target_in_aoi);
}

// The image shift d_thresh allows at the orbit's 1.5 m, with 15 % for the ±3 cm altitude, the
// off-axis target and the object's depth changing within the threshold.
double HoldBoundPx(const AoiTrackerOptions& options) {
  return 1.15 * Ui1490().fx_px * options.move_threshold_m / 1.5;
}

// The AOI offset's step of 2 px puts the centre within 1 px of the target on each axis.
constexpr double kStepPx = 1.5;

TEST(AoiTrackerTest, OrbitWithTheExactPoseKeepsTheTargetCentred) {
  // d_thresh = 2 mm is 6.4 px at 1.5 m; the paper's 10 mm would be 32 px (the next test).
  AoiTrackerOptions options;
  options.move_threshold_m = 0.002;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE(seed);
    const OrbitResult r = FlyOrbit(options, 0.0, 0.0, seed);
    Report(("exact_pose_2mm_seed" + std::to_string(seed)).c_str(), r);
    // Selected once, tracked over the whole 90° (Figure 8).
    EXPECT_EQ(r.tracking_frames, r.frames);
    EXPECT_LE(r.worst_placement_px, kStepPx);
    EXPECT_LE(r.worst_error_px, 10.0);
    EXPECT_LT(r.placements, r.frames);
  }
}

TEST(AoiTrackerTest, OrbitWithThePapersThresholdStaysWithinItsImageShift) {
  const AoiTrackerOptions options;  // d_thresh = 10 mm
  const OrbitResult r = FlyOrbit(options, 0.0, 0.0, 4);
  Report("exact_pose_10mm", r);
  EXPECT_EQ(r.tracking_frames, r.frames);
  EXPECT_LE(r.worst_hold_drift_px, HoldBoundPx(options));
  EXPECT_LE(r.worst_error_px, HoldBoundPx(options) + kStepPx);
  // The threshold saves AOI changes: fewer than half the frames move it.
  EXPECT_LT(2 * r.placements, r.frames);
}

TEST(AoiTrackerTest, OrbitWithSlamNoiseAddsNothingToThePosesError) {
  // The SLAM's 2 cm / 0.5° (1 σ, per frame) moves o_c by about 0.02 m × f / 1.5 m = 64 px and
  // 0.5° × f = 42 px: the detail image cannot be closer to the true target than the pose allows.
  // The tracker adds at most the d_thresh shift and the AOI step, and the target stays inside the
  // 600 × 480 detail image.
  const AoiTrackerOptions options;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE(seed);
    const OrbitResult r = FlyOrbit(options, 0.02, 0.5 * kDeg, seed);
    Report(("slam_noise_seed" + std::to_string(seed)).c_str(), r);
    EXPECT_EQ(r.tracking_frames, r.frames);
    EXPECT_LE(r.worst_error_px, r.worst_pose_error_px + HoldBoundPx(options) + kStepPx);
    EXPECT_GE(r.frames_target_in_aoi, r.frames - 3);
  }
}

// A camera 1.5 m in front of a target on the wall y = 2 m, looking at it (+y).
struct Facing {
  Eigen::Vector3d target_world_m{0.2, 2.0, 1.4};
  Eigen::Isometry3d world_T_camera = CameraLooking(Eigen::Vector3d(0.2, 0.5, 1.4), kPi / 2);
};

Eigen::Isometry3d Moved(const Eigen::Isometry3d& world_T_camera, const Eigen::Vector3d& t_camera_m,
                        double yaw_rad = 0) {
  Eigen::Isometry3d moved = world_T_camera;
  moved.translation() += world_T_camera.linear() * t_camera_m;
  // Yaw about the camera's vertical (its -y axis, up).
  moved.linear() =
      world_T_camera.linear() * Eigen::AngleAxisd(-yaw_rad, Eigen::Vector3d::UnitY()).matrix();
  return moved;
}

TEST(AoiTrackerTest, TheAoiHoldsWhileTheObjectMovesLessThanTheThreshold) {
  const Facing f;
  AoiTracker tracker(AoiTrackerOptions{}, Ui1490());
  ASSERT_EQ(tracker.SetTarget({f.target_world_m, 0.3, 0.2}), "");
  const AoiTrackStatus first = tracker.Update(f.world_T_camera, Seconds(0));
  ASSERT_EQ(first.state, AoiTrackState::kTracking);
  ASSERT_TRUE(first.aoi_placed);
  EXPECT_EQ(first.aoi.width_px, 600);
  EXPECT_EQ(first.aoi.height_px, 480);
  EXPECT_LE((Center(first.aoi) - *first.target_sensor_px).norm(), kStepPx);
  EXPECT_NEAR(first.distance_m, 1.5, 1e-9);

  // Sideways by 4 and 9 mm, then a 0.3° turn (7.9 mm at 1.5 m): the AOI stays.
  int time_s = 1;
  for (const Eigen::Isometry3d& pose :
       {Moved(f.world_T_camera, {0.004, 0, 0}), Moved(f.world_T_camera, {0.009, 0, 0}),
        Moved(f.world_T_camera, {0, -0.009, 0}), Moved(f.world_T_camera, {0, 0, 0.009}),
        Moved(f.world_T_camera, {0, 0, 0}, 0.3 * kDeg)}) {
    const AoiTrackStatus& s = tracker.Update(pose, Seconds(time_s++));
    EXPECT_EQ(s.state, AoiTrackState::kTracking);
    EXPECT_FALSE(s.aoi_placed);
    EXPECT_LT(s.moved_m, 0.010);
    EXPECT_EQ(s.aoi, first.aoi);
  }
  EXPECT_NEAR(tracker.Update(Moved(f.world_T_camera, {0.009, 0, 0}), Seconds(time_s++)).moved_m,
              0.009, 1e-9);
  // 11 mm: the AOI follows, by 11 mm × f / 1.5 m = 35 px (to the left: the camera went right).
  const AoiTrackStatus moved = tracker.Update(Moved(f.world_T_camera, {0.011, 0, 0}), Seconds(10));
  EXPECT_TRUE(moved.aoi_placed);
  EXPECT_NEAR(moved.moved_m, 0.011, 1e-9);
  EXPECT_NEAR(moved.aoi.offset_x_px - first.aoi.offset_x_px, -0.011 * Ui1490().fx_px / 1.5, 2.0);
  EXPECT_EQ(moved.aoi.offset_y_px, first.aoi.offset_y_px);
  // Measured from the new placement: 5 mm back holds, 0.45° (11.8 mm) moves it.
  EXPECT_FALSE(tracker.Update(Moved(f.world_T_camera, {0.006, 0, 0}), Seconds(11)).aoi_placed);
  EXPECT_TRUE(
      tracker.Update(Moved(f.world_T_camera, {0.011, 0, 0}, 0.45 * kDeg), Seconds(12)).aoi_placed);
  EXPECT_EQ(tracker.counters().placements, 3u);
}

// The image's correction (DetailTargetLock) moves the AOI's centre off o_c by itself, and its
// change counts toward d_thresh as a sideways displacement of the object at its depth.
TEST(AoiTrackerTest, TheImageCorrectionCentresTheAoiAndCountsTowardTheThreshold) {
  const Facing f;
  AoiTracker tracker(AoiTrackerOptions{}, Ui1490());
  ASSERT_EQ(tracker.SetTarget({f.target_world_m, 0.3, 0.2}), "");
  const AoiTrackStatus first = tracker.Update(f.world_T_camera, Seconds(0));
  ASSERT_TRUE(first.aoi_placed);
  EXPECT_EQ(tracker.Project(f.world_T_camera), first.target_sensor_px);
  // 20 px is 20 × 1.5 m / 4790 px = 6.3 mm: the AOI holds; 40 px (12.5 mm) moves it by 40 px.
  tracker.SetImageCorrection(Eigen::Vector2d(20, 0));
  const AoiTrackStatus held = tracker.Update(f.world_T_camera, Seconds(1));
  EXPECT_FALSE(held.aoi_placed);
  EXPECT_NEAR(held.moved_m, 20 * 1.5 / Ui1490().fx_px, 1e-9);
  tracker.SetImageCorrection(Eigen::Vector2d(0, -40));
  const AoiTrackStatus moved = tracker.Update(f.world_T_camera, Seconds(2));
  ASSERT_TRUE(moved.aoi_placed);
  EXPECT_EQ(moved.image_correction_px, Eigen::Vector2d(0, -40));
  EXPECT_EQ(moved.target_sensor_px, first.target_sensor_px);  // o_c itself is the pose's
  EXPECT_LE((Center(moved.aoi) - (*moved.target_sensor_px + Eigen::Vector2d(0, -40))).norm(),
            kStepPx);
  // A correction cancelling a camera motion holds the AOI: the image says the object stayed put.
  tracker.SetImageCorrection(Eigen::Vector2d(0.011 * Ui1490().fx_px / 1.5, -40));
  EXPECT_FALSE(tracker.Update(Moved(f.world_T_camera, {0.011, 0, 0}), Seconds(3)).aoi_placed);
  // Out of view clears it; so does a non-finite value.
  tracker.Update(Moved(f.world_T_camera, {0, 0, 0}, 30 * kDeg), Seconds(4));
  EXPECT_FALSE(tracker.image_correction_px());
  tracker.SetImageCorrection(Eigen::Vector2d(std::nan(""), 0));
  EXPECT_FALSE(tracker.image_correction_px());
  EXPECT_FALSE(tracker.Project(Moved(f.world_T_camera, {0, 0, 0}, kPi)));  // behind
}

TEST(AoiTrackerTest, ReportsOutOfViewAndPicksTheObjectUpAgain) {
  const Facing f;
  AoiTracker tracker(AoiTrackerOptions{}, Ui1490());
  ASSERT_EQ(tracker.SetTarget({f.target_world_m, 0.3, 0.2}), "");
  const SensorReadout first = tracker.Update(f.world_T_camera, Seconds(0)).aoi;

  // The sensor's half width is atan(1920 / 4790) = 21.8°: turned 30°, the object is off it.
  const AoiTrackStatus& off =
      tracker.Update(Moved(f.world_T_camera, {0, 0, 0}, 30 * kDeg), Seconds(1));
  EXPECT_EQ(off.state, AoiTrackState::kOutOfView);
  EXPECT_EQ(off.out_of_view_reason, "off the sensor");
  EXPECT_STREQ(AoiTrackStateName(off.state), "out of view");
  EXPECT_FALSE(off.aoi_placed);
  EXPECT_EQ(off.aoi, first);  // the last AOI, for whoever still reads it
  EXPECT_NEAR(off.distance_m, 1.5, 1e-9);

  // Turned away: behind the camera.
  const AoiTrackStatus& behind =
      tracker.Update(Moved(f.world_T_camera, {0, 0, 0}, kPi), Seconds(2));
  EXPECT_EQ(behind.state, AoiTrackState::kOutOfView);
  EXPECT_EQ(behind.out_of_view_reason, "behind the camera");
  EXPECT_FALSE(behind.target_sensor_px.has_value());
  EXPECT_EQ(tracker.counters().out_of_view, 1u);  // one transition

  // Back, 3 mm from where the AOI was placed: picked up and placed anew at once.
  const AoiTrackStatus& back = tracker.Update(Moved(f.world_T_camera, {0.003, 0, 0}), Seconds(3));
  EXPECT_EQ(back.state, AoiTrackState::kTracking);
  EXPECT_TRUE(back.aoi_placed);
  EXPECT_TRUE(back.out_of_view_reason.empty());
  EXPECT_LE((Center(back.aoi) - *back.target_sensor_px).norm(), kStepPx);
  EXPECT_EQ(tracker.counters().placements, 2u);

  // Near the sensor's corner the AOI is clamped inside the sensor.
  const PinholeIntrinsics k = Ui1490();
  const Eigen::Vector3d corner_ray = PinholeCamera(k).Ray(Eigen::Vector2d(5, 5));
  const Eigen::Isometry3d corner_pose =
      Moved(f.world_T_camera, Eigen::Vector3d(0, 0, 1.5) - 1.5 / corner_ray.z() * corner_ray);
  const AoiTrackStatus& corner = tracker.Update(corner_pose, Seconds(4));
  EXPECT_EQ(corner.state, AoiTrackState::kTracking);
  EXPECT_TRUE(corner.aoi_placed);
  EXPECT_LT((*corner.target_sensor_px - Eigen::Vector2d(5, 5)).norm(), 1e-6);
  EXPECT_EQ(corner.aoi.offset_x_px, 0);
  EXPECT_EQ(corner.aoi.offset_y_px, 0);
  EXPECT_EQ(geometry::CheckReadout(corner.aoi, k.width_px, k.height_px), "");
}

TEST(AoiTrackerTest, ZoomSizesTheAoiToTheObjectAtItsDistance) {
  AoiTrackerOptions options;
  options.zoom_to_object = true;
  const PinholeIntrinsics k = Ui1490();
  AoiTracker tracker(options, k);
  const Facing f;
  ASSERT_EQ(tracker.SetTarget({f.target_world_m, 0.3, 0.2}), "");
  // At 1.5 m: 1.2 × 0.3 m × f / 1.5 m = 1149.7 px wide, 766.5 tall, rounded down to even.
  SensorReadout aoi = tracker.Update(f.world_T_camera, Seconds(0)).aoi;
  EXPECT_EQ(aoi.width_px, 1148);
  EXPECT_EQ(aoi.height_px, 766);
  // Backed off to 3 m: half the size.
  aoi = tracker.Update(Moved(f.world_T_camera, {0, 0, -1.5}), Seconds(1)).aoi;
  EXPECT_EQ(aoi.width_px, 574);
  EXPECT_EQ(aoi.height_px, 382);
  // At 0.3 m it would exceed the largest detail size, at 20 m fall under the smallest.
  aoi = tracker.Update(Moved(f.world_T_camera, {0, 0, 1.2}), Seconds(2)).aoi;
  EXPECT_EQ(aoi.width_px, 1920);
  EXPECT_EQ(aoi.height_px, 1536);
  aoi = tracker.Update(Moved(f.world_T_camera, {0, 0, -18.5}), Seconds(3)).aoi;
  EXPECT_EQ(aoi.width_px, 160);
  EXPECT_EQ(aoi.height_px, 128);
  EXPECT_EQ(geometry::CheckReadout(aoi, k.width_px, k.height_px), "");
}

TEST(AoiTrackerTest, StatesAndBadInput) {
  const Facing f;
  AoiTracker tracker(AoiTrackerOptions{}, Ui1490());
  EXPECT_EQ(tracker.Update(f.world_T_camera, Seconds(0)).state, AoiTrackState::kNone);
  EXPECT_STREQ(AoiTrackStateName(AoiTrackState::kNone), "none");
  EXPECT_NE(tracker.SetTarget({Eigen::Vector3d(NAN, 0, 0), 0.3, 0.2}), "");
  EXPECT_NE(tracker.SetTarget({f.target_world_m, -0.3, 0.2}), "");
  EXPECT_FALSE(tracker.target().has_value());
  ASSERT_EQ(tracker.SetTarget({f.target_world_m, 0.3, 0.2}), "");
  const AoiTrackStatus& s = tracker.Update(f.world_T_camera, Seconds(1));
  EXPECT_EQ(s.state, AoiTrackState::kTracking);
  EXPECT_EQ(s.time, Seconds(1));
  EXPECT_STREQ(AoiTrackStateName(s.state), "tracking");

  // A pose that is not a rigid transform is counted and ignored.
  Eigen::Isometry3d bad = f.world_T_camera;
  bad.translation().y() = NAN;
  const SensorReadout before = tracker.status().aoi;
  EXPECT_EQ(tracker.Update(bad, Seconds(2)).time, Seconds(1));
  EXPECT_EQ(tracker.status().aoi, before);
  EXPECT_EQ(tracker.counters().rejected_poses, 1u);
  EXPECT_NE(tracker.counters().last_error.find("not finite"), std::string::npos);

  tracker.ClearTarget();
  EXPECT_EQ(tracker.status().state, AoiTrackState::kNone);
  EXPECT_EQ(tracker.Update(f.world_T_camera, Seconds(3)).state, AoiTrackState::kNone);
}

TEST(AoiTrackerTest, ValidatesOptions) {
  EXPECT_EQ(ValidateAoiTrackerOptions(AoiTrackerOptions{}), "");
  AoiTrackerOptions o;
  o.move_threshold_m = -0.01;
  EXPECT_NE(ValidateAoiTrackerOptions(o).find("move_threshold_m"), std::string::npos);
  o = AoiTrackerOptions{};
  o.detail_width_px = 601;
  EXPECT_NE(ValidateAoiTrackerOptions(o).find("multiples of aoi_step_px"), std::string::npos);
  o = AoiTrackerOptions{};
  o.min_detail_width_px = 4000;
  EXPECT_NE(ValidateAoiTrackerOptions(o).find("exceeds max detail size"), std::string::npos);
  o = AoiTrackerOptions{};
  o.detail_width_px = 4000;
  EXPECT_THROW(AoiTracker(o, Ui1490()), std::invalid_argument);
  EXPECT_THROW(AoiTracker(AoiTrackerOptions{}, PinholeIntrinsics{}), std::invalid_argument);
}

}  // namespace
}  // namespace kestrel::agent::camera
