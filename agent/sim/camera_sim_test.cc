#include "agent/sim/camera_sim.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <optional>
#include <random>
#include <string>

#include "agent/sim/testing/fake_world_camera.h"
#include "agent/sim/world.h"
#include "shared/testing/test_files.h"

namespace kestrel::agent::sim {
namespace {

using testing::FakePatchWall;

constexpr double kDeg = M_PI / 180;

// A body hovering at (0, 0, 1) facing +x: its camera (mount offset 0.30 m ahead) looks at +x.
BodyState Hover(double roll = 0, double pitch = 0, double yaw = 0) {
  BodyState b;
  b.position_world = Eigen::Vector3d(0, 0, 1);
  b.world_R_body = RotationFromEuler(roll, pitch, yaw);
  b.roll_rad = roll;
  b.pitch_rad = pitch;
  b.yaw_rad = yaw;
  return b;
}

CameraFrameRequest Overview() {
  CameraFrameRequest r;
  r.readout = {0, 12, 3840, 2720, 4, 4};  // the paper's binned full frame: 960 × 680
  r.format = CameraPixelFormat::kMono8;
  r.exposure_us = 1000;
  return r;
}

CameraFrameRequest Detail(const geometry::SensorReadout& aoi) {
  CameraFrameRequest r;
  r.readout = aoi;
  r.format = CameraPixelFormat::kBayerRG8;
  r.exposure_us = 5000;
  r.gain_db = 6;
  return r;
}

// Centroid (readout pixels) of the pixels brighter than halfway between the image's extremes.
Eigen::Vector2d BrightCentroid(const std::vector<uint8_t>& img, int w, int h,
                               int* count = nullptr) {
  const auto [lo, hi] = std::minmax_element(img.begin(), img.end());
  const double thr = 0.5 * (*lo + *hi);
  double sx = 0, sy = 0;
  int n = 0;
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      if (img[static_cast<size_t>(j) * w + i] > thr) {
        sx += i;
        sy += j;
        ++n;
      }
    }
  }
  if (count) *count = n;
  return n ? Eigen::Vector2d(sx / n, sy / n) : Eigen::Vector2d::Constant(NAN);
}

double Mean(const std::vector<uint8_t>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}

TEST(CameraOptionsTest, ShippedConfigParses) {
  const std::string path =
      kestrel::testing::SourcePath("resources/config/sensors/camera_ids_ui1490.yaml");
  config::YamlChecker checker(path);
  const YAML::Node root = checker.Load();
  CameraOptions o;
  ASSERT_TRUE(ParseCameraOptions(root["camera"], &checker, &o)) << checker.errors();
  EXPECT_EQ(o.sensor_width_px, 3840);
  EXPECT_EQ(o.sensor_height_px, 2748);
  EXPECT_NEAR(o.pixel_pitch_m, 1.67e-6, 1e-12);
  EXPECT_NEAR(o.focal_length_m, 8e-3, 1e-12);
  EXPECT_DOUBLE_EQ(o.to_detail_s, 0.17);
  EXPECT_DOUBLE_EQ(o.to_overview_s, 0.19);
  EXPECT_EQ(o.led_positions_camera_m.size(), 2u);
  EXPECT_NEAR(o.tilt_min_rad, -M_PI / 2, 1e-12);
  EXPECT_NEAR(o.tilt_rate_max_rad_s, 60 * kDeg, 1e-12);
}

TEST(CameraOptionsTest, BadValueAndUnknownKeyNameTheLine) {
  {
    const std::string path =
        kestrel::testing::WriteTempFile("camera:\n  sensor:\n    full_well_e: -5\n");
    config::YamlChecker checker(path);
    CameraOptions o;
    EXPECT_FALSE(ParseCameraOptions(checker.Load()["camera"], &checker, &o));
    EXPECT_NE(checker.errors().find(":3: camera.sensor.full_well_e = -5 is outside"),
              std::string::npos)
        << checker.errors();
    EXPECT_DOUBLE_EQ(o.full_well_e, CameraOptions().full_well_e);
  }
  {
    const std::string path =
        kestrel::testing::WriteTempFile("camera:\n  lens:\n    focal_length_mm: 8\n    zoom: 2\n");
    config::YamlChecker checker(path);
    CameraOptions o;
    EXPECT_FALSE(ParseCameraOptions(checker.Load()["camera"], &checker, &o));
    EXPECT_NE(checker.errors().find(":4: unknown key 'zoom' in camera.lens"), std::string::npos)
        << checker.errors();
  }
}

TEST(CameraSimTest, BadSettingsGetAClearError) {
  FakePatchWall wall(1.5);
  CameraSim cam(CameraOptions{}, &wall, 1);
  std::vector<uint8_t> out(4000 * 3000);
  CameraFrameRequest r = Overview();
  EXPECT_EQ(cam.CheckRequest(r), "");
  r.readout.binning_h = r.readout.binning_v = 3;
  r.readout.width_px = 3840 - 3840 % 3;
  r.readout.height_px = 2748 - 2748 % 3;
  EXPECT_NE(cam.Render(r, {Hover()}, {Hover()}, out.data(), out.size())
                .find("binning 3 x 3 is not supported"),
            std::string::npos);
  r = Detail({3400, 100, 600, 480, 1, 1});
  EXPECT_NE(cam.CheckRequest(r).find("reaches outside the 3840 x 2748 sensor"), std::string::npos);
  r = Overview();
  r.exposure_us = 5;
  EXPECT_NE(cam.CheckRequest(r).find("exposure"), std::string::npos);
  r = Overview();
  r.gain_db = 30;
  EXPECT_NE(cam.CheckRequest(r).find("gain"), std::string::npos);
  r = Overview();
  EXPECT_NE(cam.Render(r, {Hover()}, {Hover()}, out.data(), 1000).find("the frame needs 652800"),
            std::string::npos);
  BodyState nan = Hover();
  nan.position_world.x() = NAN;
  EXPECT_NE(cam.Render(r, {nan}, {Hover()}, out.data(), out.size()).find("not finite"),
            std::string::npos);
}

TEST(CameraSimTest, MountLevelsTheCameraAndFollowsYaw) {
  const CameraOptions o;
  const Eigen::Isometry3d level = CameraPoseInWorld(o, Hover(), 0);
  // Optical axis along the body's x, image x to the right (-y), image y down (-z).
  EXPECT_TRUE(level.linear().col(2).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  EXPECT_TRUE(level.linear().col(0).isApprox(-Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE(level.linear().col(1).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE(level.translation().isApprox(Eigen::Vector3d(0.30, 0, 0.97), 1e-12));
  // Roll and pitch within the limit are cancelled; the head rides on the body at the mount offset.
  const Eigen::Isometry3d rolled = CameraPoseInWorld(o, Hover(20 * kDeg, -15 * kDeg, 0), 0);
  EXPECT_TRUE(rolled.linear().isApprox(level.linear(), 1e-12));
  EXPECT_FALSE(rolled.translation().isApprox(level.translation(), 1e-3));
  // Heading follows yaw; positive tilt looks up.
  const Eigen::Isometry3d yawed = CameraPoseInWorld(o, Hover(0, 0, 30 * kDeg), 10 * kDeg);
  EXPECT_TRUE(yawed.linear().col(2).isApprox(
      Eigen::Vector3d(std::cos(30 * kDeg) * std::cos(10 * kDeg),
                      std::sin(30 * kDeg) * std::cos(10 * kDeg), std::sin(10 * kDeg)),
      1e-12));
  // Beyond the stabilization limit (30°) the rest of the roll reaches the camera.
  const Eigen::Isometry3d over = CameraPoseInWorld(o, Hover(40 * kDeg, 0, 0), 0);
  EXPECT_NEAR(Eigen::AngleAxisd(level.linear().transpose() * over.linear()).angle(), 10 * kDeg,
              1e-9);
}

TEST(CameraSimTest, TiltFollowsCommandsAtTheRateLimit) {
  CameraOptions o;
  PanTiltMount mount(o);
  EXPECT_DOUBLE_EQ(mount.tilt_rad(), 0);
  EXPECT_FALSE(mount.CommandTilt(NAN));
  EXPECT_TRUE(mount.CommandTilt(-200 * kDeg));
  EXPECT_NEAR(mount.commanded_tilt_rad(), -90 * kDeg, 1e-12);  // clamped to the limit
  EXPECT_TRUE(mount.CommandTilt(-30 * kDeg));
  for (int i = 0; i <= 1000; ++i) {
    mount.Update(Seconds(i * 0.001));
    if (i == 250) {
      EXPECT_NEAR(mount.tilt_rad(), -15 * kDeg, 1e-9);  // 60°/s for 0.25 s
    }
  }
  EXPECT_NEAR(mount.tilt_rad(), -30 * kDeg, 1e-12);
}

TEST(CameraSimTest, SwitchTimeFollowsTheProfile) {
  const CameraOptions o;
  const CameraFrameRequest overview = Overview();
  const CameraFrameRequest detail = Detail({1620, 1134, 600, 480, 1, 1});
  EXPECT_EQ(ProfileOf(overview), CameraProfile::kOverview);
  EXPECT_EQ(ProfileOf(detail), CameraProfile::kDetail);
  EXPECT_DOUBLE_EQ(SwitchTimeS(o, overview, detail), 0.17);
  EXPECT_DOUBLE_EQ(SwitchTimeS(o, detail, overview), 0.19);
  EXPECT_DOUBLE_EQ(SwitchTimeS(o, overview, overview), 0.0);
  CameraFrameRequest brighter = overview;
  brighter.gain_db = 8;
  EXPECT_DOUBLE_EQ(SwitchTimeS(o, overview, brighter), 0.0);  // gain applies from the next frame
  CameraFrameRequest moved = detail;
  moved.readout.offset_x_px += 40;
  EXPECT_DOUBLE_EQ(SwitchTimeS(o, detail, moved), 0.17);
}

// A bright patch on a dark wall appears where the pinhole model puts it, within 1 px, in the binned
// overview and in a full-resolution detail AOI.
TEST(CameraSimTest, TargetAppearsWherePinholePredicts) {
  const Eigen::Vector3d target(1.5, -0.12, 1.05);  // right of and above the optical axis
  FakePatchWall wall(target.x());
  wall.AddPatch(target.y(), target.z(), 0.04, 0.04, Eigen::Vector3f::Constant(0.9f), 7);
  CameraSim cam(CameraOptions{}, &wall, 11);
  const Eigen::Isometry3d pose = CameraPoseInWorld(cam.options(), Hover(), 0);
  const Eigen::Vector2d sensor_px = *cam.pinhole().ProjectWorld(pose, target);

  const CameraFrameRequest overview = Overview();
  std::vector<uint8_t> img(overview.bytes());
  ASSERT_EQ(cam.Render(overview, {Hover()}, {Hover()}, img.data(), img.size()), "");
  int n = 0;
  const Eigen::Vector2d c = BrightCentroid(img, 960, 680, &n);
  EXPECT_GT(n, 500);  // about 32 × 32 binned pixels
  EXPECT_LT((c - overview.readout.SensorToReadout(sensor_px)).norm(), 1.0)
      << c.transpose() << " vs " << overview.readout.SensorToReadout(sensor_px).transpose();

  // A detail AOI deliberately off-centre from the target.
  geometry::SensorReadout aoi =
      geometry::AoiAround(sensor_px + Eigen::Vector2d(37, -21), 600, 480, 3840, 2748);
  const CameraFrameRequest detail = Detail(aoi);
  std::vector<uint8_t> d(detail.bytes());
  ASSERT_EQ(cam.Render(detail, {Hover()}, {Hover()}, d.data(), d.size()), "");
  const Eigen::Vector2d cd = BrightCentroid(d, 600, 480, &n);
  EXPECT_GT(n, 10000);
  EXPECT_LT((cd - aoi.SensorToReadout(sensor_px)).norm(), 1.0)
      << cd.transpose() << " vs " << aoi.SensorToReadout(sensor_px).transpose();
}

TEST(CameraSimTest, LedLightFallsOffWithDistanceSquared) {
  double mean[2];
  for (int k = 0; k < 2; ++k) {
    const double distance = k == 0 ? 1.0 : 2.0;
    FakePatchWall wall(0.30 + distance, Eigen::Vector3f::Constant(0.5f));
    CameraSim cam(CameraOptions{}, &wall, 5);
    CameraFrameRequest r;
    r.readout = geometry::AoiAround({1919.5, 1373.5}, 64, 64, 3840, 2748);
    r.exposure_us = 20000;
    std::vector<uint8_t> img(r.bytes());
    ASSERT_EQ(cam.Render(r, {Hover()}, {Hover()}, img.data(), img.size()), "");
    mean[k] = Mean(img);
  }
  EXPECT_LT(mean[0], 250);  // not clipped
  EXPECT_NEAR(mean[0] / mean[1], 4.0, 0.2) << mean[0] << " " << mean[1];
}

TEST(CameraSimTest, NoiseMatchesTheConfiguredSensor) {
  FakePatchWall wall(1.8, Eigen::Vector3f::Constant(0.5f));
  const CameraOptions o;
  CameraSim cam(o, &wall, 9);
  CameraFrameRequest r;
  r.readout = geometry::AoiAround({1919.5, 1373.5}, 128, 128, 3840, 2748);
  r.exposure_us = 12000;
  r.gain_db = 10;
  std::vector<uint8_t> img(r.bytes());
  ASSERT_EQ(cam.Render(r, {Hover()}, {Hover()}, img.data(), img.size()), "");
  // Expected signal on axis: two LEDs 6 cm either side of the lens, 1.5 m from the wall.
  const double d = 1.5;
  const double irradiance = 2 * o.led_intensity_w_per_sr * d / std::pow(d * d + 0.06 * 0.06, 1.5);
  const double electrons =
      cam.electrons_per_irradiance_s() * irradiance * 0.5 * r.exposure_us * 1e-6;
  const double dn_per_e = cam.dn_per_electron() * std::pow(10, 10 / 20.0);
  const double mean = Mean(img);
  double var = 0;
  for (uint8_t v : img) var += (v - mean) * (v - mean);
  var /= img.size() - 1;
  EXPECT_GT(electrons, 500);
  EXPECT_NEAR(mean, electrons * dn_per_e, 0.02 * electrons * dn_per_e);
  const double expected_sd =
      std::sqrt((electrons + o.read_noise_e * o.read_noise_e) * dn_per_e * dn_per_e + 1 / 12.0);
  EXPECT_NEAR(std::sqrt(var), expected_sd, 0.08 * expected_sd)
      << "mean " << mean << " e " << electrons;
  // Normal: the kurtosis of a Gaussian (3; the 8-bit rounding lowers it by under 0.01), not of a
  // sum of a few uniform draws (2.4 for two) nor of a heavy-tailed law.
  double m4 = 0;
  for (uint8_t v : img) m4 += std::pow(v - mean, 4);
  m4 /= img.size();
  EXPECT_NEAR(m4 / (var * var), 3.0, 0.25);
  // Independent from pixel to pixel, across and down: the difference of two neighbours has twice
  // the variance of one.
  const int side = 128;
  for (const int step : {1, side}) {
    double diff_var = 0;
    int n = 0;
    for (int j = 0; j + (step == side) < side; ++j) {
      for (int i = 0; i + (step == 1) < side; ++i) {
        const int p = j * side + i;
        diff_var += std::pow(img[p] - img[p + step], 2);
        ++n;
      }
    }
    diff_var /= n;
    EXPECT_NEAR(std::sqrt(diff_var / 2), expected_sd, 0.08 * expected_sd) << "step " << step;
  }
}

// Width of the bright stripe's column profile, as its standard deviation in pixels.
double ProfileSpread(const std::vector<uint8_t>& img, int w, int h) {
  std::vector<double> col(w, 0);
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) col[i] += img[static_cast<size_t>(j) * w + i];
  }
  // Background from the outer columns; the moments over the columns near the stripe only.
  double bg = 0;
  for (int i = 0; i < 50; ++i) bg += (col[i] + col[w - 1 - i]) / 100;
  const int peak = static_cast<int>(std::max_element(col.begin(), col.end()) - col.begin());
  double s = 0, sx = 0, sxx = 0;
  for (int i = std::max(0, peak - 100); i < std::min(w, peak + 100); ++i) {
    const double v = std::max(0.0, col[i] - bg);
    s += v;
    sx += v * i;
    sxx += v * i * i;
  }
  const double m = sx / s;
  return std::sqrt(sxx / s - m * m);
}

TEST(CameraSimTest, MotionBlurGrowsWithExposureTimesSpeed) {
  FakePatchWall wall(1.8, Eigen::Vector3f::Constant(0.0f));  // black: only the stripe is lit
  wall.AddPatch(0, 0.97, 0.01, 1.0,
                Eigen::Vector3f::Constant(0.9f));  // a vertical stripe 1 cm wide
  CameraSim cam(CameraOptions{}, &wall, 3);
  const Eigen::Isometry3d pose = CameraPoseInWorld(cam.options(), Hover(), 0);
  CameraFrameRequest r;
  r.readout = geometry::AoiAround({1919.5, 1373.5}, 400, 60, 3840, 2748);
  r.gain_db = 10;
  const double f_px = cam.pinhole().intrinsics().fx_px;
  auto blur_px = [&](double speed_m_s, double exposure_s) {
    r.exposure_us = exposure_s * 1e6;
    // Sideways along the camera's x axis, centred on the pose.
    const Eigen::Vector3d half = 0.5 * speed_m_s * exposure_s * pose.linear().col(0);
    Eigen::Isometry3d a = pose, b = pose;
    a.translation() -= half;
    b.translation() += half;
    std::vector<uint8_t> img(r.bytes());
    EXPECT_EQ(cam.RenderFromPoses(r, a, b, img.data(), img.size()), "");
    return ProfileSpread(img, 400, 60);
  };
  const double sharp = blur_px(0, 0.004);
  const double stripe_px = 0.01 * f_px / 1.5;
  EXPECT_NEAR(sharp, stripe_px / std::sqrt(12.0), 1.0);
  // A box of width w smeared by m has variance (w² + m²) / 12.
  auto smear = [&](double spread) {
    return std::sqrt(std::max(0.0, 12 * (spread * spread - sharp * sharp)));
  };
  const double m1 = smear(blur_px(0.5, 0.004));
  const double m2 = smear(blur_px(0.5, 0.008));
  const double m3 = smear(blur_px(1.0, 0.004));
  const double expected = 0.5 * 0.004 * f_px / 1.5;  // 6.4 px
  EXPECT_NEAR(m1, expected, 0.2 * expected);
  EXPECT_NEAR(m2, 2 * expected, 0.2 * 2 * expected);
  EXPECT_NEAR(m3, 2 * expected, 0.2 * 2 * expected);
  EXPECT_GT(m2, m1 + 3);
}

TEST(CameraSimTest, RollingTheBodyDoesNotRollTheImage) {
  FakePatchWall wall(1.8);
  wall.AddPatch(-0.15, 0.97, 0.03, 0.03, Eigen::Vector3f::Constant(0.9f));
  wall.AddPatch(0.15, 0.97, 0.03, 0.03, Eigen::Vector3f::Constant(0.9f));
  CameraSim cam(CameraOptions{}, &wall, 4);
  const CameraFrameRequest r = Overview();
  auto tilt_of_line = [&](double roll) {
    std::vector<uint8_t> img(r.bytes());
    EXPECT_EQ(cam.Render(r, {Hover(roll)}, {Hover(roll)}, img.data(), img.size()), "");
    // Centroids of the left and right halves' bright pixels.
    std::vector<uint8_t> left(img), right(img);
    for (int j = 0; j < 680; ++j) {
      for (int i = 0; i < 960; ++i) (i < 480 ? right : left)[static_cast<size_t>(j) * 960 + i] = 0;
    }
    const Eigen::Vector2d a = BrightCentroid(left, 960, 680), b = BrightCentroid(right, 960, 680);
    return std::atan2(b.y() - a.y(), b.x() - a.x());
  };
  EXPECT_NEAR(tilt_of_line(0), 0, 0.2 * kDeg);
  EXPECT_NEAR(tilt_of_line(20 * kDeg), 0, 0.2 * kDeg);
  EXPECT_NEAR(tilt_of_line(-25 * kDeg), 0, 0.2 * kDeg);
  EXPECT_NEAR(std::abs(tilt_of_line(40 * kDeg)), 10 * kDeg, 0.5 * kDeg);  // beyond the head's 30°
}

TEST(CameraSimTest, ColourFormatsCarryTheAlbedo) {
  FakePatchWall wall(1.5, Eigen::Vector3f::Constant(0.0f));
  wall.AddPatch(0, 0.97, 1.0, 1.0, Eigen::Vector3f(0.9f, 0.1f, 0.05f));  // red, filling the view
  CameraSim cam(CameraOptions{}, &wall, 2);
  CameraFrameRequest r;
  r.readout = geometry::AoiAround({1919.5, 1373.5}, 8, 8, 3840, 2748);
  r.exposure_us = 8000;
  r.gain_db = 6;
  r.format = CameraPixelFormat::kRgb8;
  std::vector<uint8_t> rgb(r.bytes());
  ASSERT_EQ(rgb.size(), 8u * 8 * 3);
  ASSERT_EQ(cam.Render(r, {Hover()}, {Hover()}, rgb.data(), rgb.size()), "");
  EXPECT_GT(rgb[0], 5 * rgb[1]);
  EXPECT_GT(rgb[0], 5 * rgb[2]);
  r.format = CameraPixelFormat::kBayerRG8;
  std::vector<uint8_t> bayer(r.bytes());
  ASSERT_EQ(cam.Render(r, {Hover()}, {Hover()}, bayer.data(), bayer.size()), "");
  // RG / GB: red sites at even rows and columns.
  EXPECT_GT(bayer[0], 5 * bayer[1]);
  EXPECT_GT(bayer[0], 5 * bayer[8]);
  EXPECT_GT(bayer[2 * 8 + 2], 5 * bayer[9]);
}

TEST(CameraSimTest, SaturatesAtFullScale) {
  FakePatchWall wall(0.6, Eigen::Vector3f::Constant(0.9f));
  CameraSim cam(CameraOptions{}, &wall, 2);
  CameraFrameRequest r = Overview();
  r.exposure_us = 200000;
  r.gain_db = 10;
  std::vector<uint8_t> img(r.bytes());
  ASSERT_EQ(cam.Render(r, {Hover()}, {Hover()}, img.data(), img.size()), "");
  EXPECT_EQ(img[680 / 2 * 960 + 480], 255);
}

TEST(CameraSimTest, SameSeedSameFrame) {
  testing::FakeTubeWall wall(1.6);
  CameraFrameRequest r = Detail({1620, 1134, 600, 480, 1, 1});
  std::vector<uint8_t> a(r.bytes()), b(r.bytes()), c(r.bytes());
  CameraSim cam_a(CameraOptions{}, &wall, 42), cam_b(CameraOptions{}, &wall, 42),
      cam_c(CameraOptions{}, &wall, 43);
  ASSERT_EQ(cam_a.Render(r, {Hover()}, {Hover()}, a.data(), a.size()), "");
  ASSERT_EQ(cam_b.Render(r, {Hover()}, {Hover()}, b.data(), b.size()), "");
  ASSERT_EQ(cam_c.Render(r, {Hover()}, {Hover()}, c.data(), c.size()), "");
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_GT(Mean(a), 5);  // the tubes are lit
}

// The overview's interpolation between rays 2 px apart changes the image little: the same frame
// with one ray per pixel differs by well under a digital number on average.
TEST(CameraSimTest, InterpolatedOverviewMatchesOneRayPerPixel) {
  testing::FakeTubeWall wall(1.8);
  CameraOptions exact_options;
  exact_options.interpolate_binned = false;
  CameraSim fast(CameraOptions{}, &wall, 8), exact(exact_options, &wall, 8);
  CameraFrameRequest r = Overview();
  r.exposure_us = 4000;
  std::vector<uint8_t> a(r.bytes()), b(r.bytes());
  ASSERT_EQ(fast.Render(r, {Hover()}, {Hover()}, a.data(), a.size()), "");
  ASSERT_EQ(exact.Render(r, {Hover()}, {Hover()}, b.data(), b.size()), "");
  double sum = 0;
  size_t off = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const int d = std::abs(a[i] - b[i]);
    sum += d;
    off += d > 3;
  }
  EXPECT_GT(Mean(b), 20);
  EXPECT_LT(sum / a.size(), 0.5);
  EXPECT_LT(static_cast<double>(off) / a.size(), 0.02);
}

// The same in the shipped boiler, where tubes, fins, texture and a corrosion target make the
// coherence test fall back to single rays often: the interpolated overview stays within noise of
// one ray per pixel (today: 0.32 DN mean absolute difference, 99.95 % of pixels within 8 DN), and
// the same seed renders the same frame.
TEST(CameraSimTest, InterpolatedBoilerOverviewMatchesOneRayPerPixel) {
  World world;
  ASSERT_EQ(LoadWorld(kestrel::testing::SourcePath("resources/worlds/boiler.yaml"), &world), "");
  CameraOptions exact_options;
  exact_options.interpolate_binned = false;
  CameraSim fast(CameraOptions{}, &world, 5), again(CameraOptions{}, &world, 5),
      exact(exact_options, &world, 5);
  CameraFrameRequest r = Overview();
  r.exposure_us = 2000;
  // 1.5 m in front of the y_min wall's corrosion patch (target 1 at x 2.0 m, z 6.0 m).
  CameraMountState s;
  s.body.position_world =
      Eigen::Vector3d(2.0, 1.5 + 0.03 + fast.options().mount_offset_body_m.x(), 6.0);
  s.body.yaw_rad = -M_PI / 2;
  s.body.world_R_body = RotationFromEuler(0, 0, s.body.yaw_rad);
  std::vector<uint8_t> a(r.bytes()), b(r.bytes()), c(r.bytes());
  ASSERT_EQ(fast.Render(r, s, s, a.data(), a.size()), "");
  ASSERT_EQ(exact.Render(r, s, s, b.data(), b.size()), "");
  ASSERT_EQ(again.Render(r, s, s, c.data(), c.size()), "");
  EXPECT_EQ(a, c);
  double sum = 0;
  size_t within = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const int d = std::abs(a[i] - b[i]);
    sum += d;
    within += d <= 8;
  }
  EXPECT_GT(Mean(b), 20);
  EXPECT_LT(sum / a.size(), 0.6);
  EXPECT_GT(static_cast<double>(within) / a.size(), 0.995);
}

// While the camera moves, the interpolated overview's motion blur matches one ray per pixel's: each
// interpolated pixel's motion is its neighbours' mean.
TEST(CameraSimTest, InterpolatedOverviewBlursLikeOneRayPerPixel) {
  testing::FakeTubeWall wall(1.8);
  CameraOptions exact_options;
  exact_options.interpolate_binned = false;
  CameraSim fast(CameraOptions{}, &wall, 6), exact(exact_options, &wall, 6);
  CameraFrameRequest r = Overview();
  r.exposure_us = 8000;
  const Eigen::Isometry3d pose = CameraPoseInWorld(fast.options(), Hover(), 0);
  Eigen::Isometry3d start = pose, end = pose;
  start.translation() -= 0.004 * pose.linear().col(0);  // 1 m/s sideways: 6 binned pixels
  end.translation() += 0.004 * pose.linear().col(0);
  std::vector<uint8_t> a(r.bytes()), b(r.bytes()), sharp(r.bytes());
  ASSERT_EQ(fast.RenderFromPoses(r, start, end, a.data(), a.size()), "");
  ASSERT_EQ(exact.RenderFromPoses(r, start, end, b.data(), b.size()), "");
  ASSERT_EQ(exact.RenderFromPoses(r, pose, pose, sharp.data(), sharp.size()), "");
  double sum = 0, blurred = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sum += std::abs(a[i] - b[i]);
    blurred += std::abs(b[i] - sharp[i]);
  }
  EXPECT_GT(blurred / a.size(), 2.0);  // the motion shows
  EXPECT_LT(sum / a.size(), 0.5);
}

// The camera casts the pixels it cannot interpolate one at a time as grids of one ray, the path a
// world makes fast for it (World's is faster than its CastRay): they must meet what CastRay meets.
TEST(CameraSimTest, GridsOfOneRayMeetWhatCastRayMeets) {
  for (const std::string name : {"boiler", "multifloor", "room"}) {
    World world;
    ASSERT_EQ(LoadWorld(kestrel::testing::SourcePath("resources/worlds/" + name + ".yaml"), &world),
              "");
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> unit(0, 1), signed_unit(-1, 1);
    int hits = 0;
    for (int k = 0; k < 3000; ++k) {
      const Eigen::Vector3d o =
          world.shell.size_m.cwiseProduct(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
      const Eigen::Vector3d dir =
          Eigen::Vector3d(signed_unit(rng), signed_unit(rng), signed_unit(rng)).normalized();
      const std::optional<SurfaceHit> expected = world.CastRay(o, dir, 30);
      SurfaceHit got;
      uint8_t met = 0;
      world.CastGrid(o, dir, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 1, 1, 30, &got, &met,
                     0);
      ASSERT_EQ(met != 0, expected.has_value()) << name << " ray " << k;
      if (!expected) continue;
      ++hits;
      // The grid normalizes the direction again, which can move its last bits, and a ray grazing
      // a tube magnifies that: hits agree to far below a millimetre.
      EXPECT_EQ(got.surface_id, expected->surface_id) << name << " ray " << k;
      EXPECT_NEAR(got.distance_m, expected->distance_m, 1e-9) << name << " ray " << k;
      EXPECT_LT((got.normal_world - expected->normal_world).norm(), 1e-6) << name << " ray " << k;
      EXPECT_LT((got.albedo_rgb - expected->albedo_rgb).norm(), 1e-6) << name << " ray " << k;
      EXPECT_EQ(got.material, expected->material) << name << " ray " << k;
      EXPECT_EQ(got.target_id, expected->target_id) << name << " ray " << k;
      EXPECT_EQ(got.what, expected->what) << name << " ray " << k;
    }
    EXPECT_GT(hits, 2000) << name;
  }
}

}  // namespace
}  // namespace kestrel::agent::sim
