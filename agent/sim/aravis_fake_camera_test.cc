#include "agent/sim/aravis_fake_camera.h"

#include <arv.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "agent/sim/testing/fake_camera_clock.h"
#include "agent/sim/testing/fake_world_camera.h"

namespace kestrel::agent::sim {
namespace {

using testing::FakePatchWall;

constexpr double kDeg = M_PI / 180;

using testing::Hover;
using testing::SimClock;

// What an agent's driver does: its own stream and buffers on the bridge's camera.
class Grabber {
 public:
  explicit Grabber(ArvCamera* camera, size_t buffer_bytes, int buffers = 3) {
    GError* err = nullptr;
    stream_ = arv_camera_create_stream(camera, nullptr, nullptr, &err);
    EXPECT_NE(stream_, nullptr) << (err ? err->message : "");
    g_clear_error(&err);
    for (int i = 0; i < buffers && stream_; ++i)
      arv_stream_push_buffer(stream_, arv_buffer_new_allocate(buffer_bytes));
  }
  ~Grabber() {
    if (stream_) g_object_unref(stream_);
  }
  // Pops the next frame (null after the timeout); the caller gives it back with Push.
  ArvBuffer* Pop(double timeout_s = 3) {
    return stream_ ? arv_stream_timeout_pop_buffer(stream_, static_cast<guint64>(timeout_s * 1e6))
                   : nullptr;
  }
  void Push(ArvBuffer* b) { arv_stream_push_buffer(stream_, b); }

 private:
  ArvStream* stream_ = nullptr;
};

struct Frame {
  gint x = 0, y = 0, w = 0, h = 0;
  ArvPixelFormat format = 0;
  ArvBufferStatus status = ARV_BUFFER_STATUS_UNKNOWN;
  Time stamp{};
  std::vector<uint8_t> pixels;
  bool blank() const {
    return std::all_of(pixels.begin(), pixels.end(), [](uint8_t v) { return v == 0; });
  }
};

Frame Copy(ArvBuffer* b) {
  Frame f;
  f.status = arv_buffer_get_status(b);
  arv_buffer_get_image_region(b, &f.x, &f.y, &f.w, &f.h);
  f.format = arv_buffer_get_image_pixel_format(b);
  f.stamp = Time(static_cast<int64_t>(arv_buffer_get_timestamp(b)));
  // The in-process fake reports size 0 with a custom fill: the size is W × H × bytes per pixel.
  const size_t bytes =
      static_cast<size_t>(f.w) * f.h * (ARV_PIXEL_FORMAT_BIT_PER_PIXEL(f.format) / 8);
  const uint8_t* data = static_cast<const uint8_t*>(arv_buffer_get_data(b, nullptr));
  f.pixels.assign(data, data + bytes);
  return f;
}

// Pops frames until one is a rendered (not blank) frame of region (x, y, w, h); fails after a few
// seconds.
Frame GrabRendered(Grabber* g, gint x, gint y, gint w, gint h,
                   std::vector<Frame>* others = nullptr) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (std::chrono::steady_clock::now() < deadline) {
    ArvBuffer* b = g->Pop();
    if (b == nullptr) break;
    Frame f = Copy(b);
    g->Push(b);
    if (f.status == ARV_BUFFER_STATUS_SUCCESS && f.x == x && f.y == y && f.w == w && f.h == h &&
        !f.blank())
      return f;
    if (others) others->push_back(std::move(f));
  }
  ADD_FAILURE() << "no rendered frame of region " << x << "," << y << " " << w << "x" << h;
  return {};
}

Eigen::Vector2d BrightCentroid(const Frame& f) {
  const auto [lo, hi] = std::minmax_element(f.pixels.begin(), f.pixels.end());
  const double thr = 0.5 * (*lo + *hi);
  double sx = 0, sy = 0;
  int n = 0;
  for (int j = 0; j < f.h; ++j) {
    for (int i = 0; i < f.w; ++i) {
      if (f.pixels[static_cast<size_t>(j) * f.w + i] > thr) {
        sx += i;
        sy += j;
        ++n;
      }
    }
  }
  return Eigen::Vector2d(sx / n, sy / n);
}

void Check(GError** err) {
  EXPECT_EQ(*err, nullptr) << (*err)->message;
  g_clear_error(err);
}

TEST(AravisFakeCameraTest, SensorGeometryIsTheUi1490s) {
  FakePatchWall wall(1.5);
  AravisFakeCamera bridge(CameraOptions{}, &wall, 1);
  ASSERT_EQ(bridge.Open("Fake_1"), "");
  ArvCamera* cam = bridge.camera();
  GError* err = nullptr;
  gint w = 0, h = 0;
  arv_camera_get_sensor_size(cam, &w, &h, &err);
  Check(&err);
  EXPECT_EQ(w, 3840);
  EXPECT_EQ(h, 2748);
  arv_camera_set_binning(cam, 4, 4, &err);
  Check(&err);
  EXPECT_EQ(arv_camera_get_integer(cam, "WidthMax", &err), 960);
  EXPECT_EQ(arv_camera_get_integer(cam, "HeightMax", &err), 687);
  Check(&err);
  gint min = 0, max = 0;
  arv_camera_get_width_bounds(cam, &min, &max, &err);
  Check(&err);
  EXPECT_EQ(max, 960);
  guint n = 0;
  const char** formats = arv_camera_dup_available_pixel_formats_as_strings(cam, &n, &err);
  Check(&err);
  std::vector<std::string> names(formats, formats + n);
  g_free(formats);
  EXPECT_EQ(names.size(), 3u);
  EXPECT_NE(std::find(names.begin(), names.end(), "BayerRG8"), names.end());
}

TEST(AravisFakeCameraTest, BadSettingsGetAClearError) {
  FakePatchWall wall(1.5);
  AravisFakeCamera bridge(CameraOptions{}, &wall, 1);
  ASSERT_EQ(bridge.Open(), "");
  ArvCamera* cam = bridge.camera();
  arv_device_set_range_check_policy(arv_camera_get_device(cam), ARV_RANGE_CHECK_POLICY_ENABLE);
  GError* err = nullptr;
  arv_camera_set_binning(cam, 3, 3, &err);
  ASSERT_NE(err, nullptr);
  EXPECT_NE(std::string(err->message).find("Value 3 not found"), std::string::npos) << err->message;
  g_clear_error(&err);
  arv_camera_set_region(cam, 3500, 0, 600, 480, &err);  // the AOI would leave the sensor
  ASSERT_NE(err, nullptr);
  EXPECT_NE(std::string(err->message).find("greater than allowed maximum"), std::string::npos)
      << err->message;
  g_clear_error(&err);
  arv_camera_set_pixel_format(cam, ARV_PIXEL_FORMAT_MONO_16, &err);
  EXPECT_NE(err, nullptr);
  g_clear_error(&err);

  // Without range checks the registers take it; the frames come black and the bridge says why.
  arv_device_set_range_check_policy(arv_camera_get_device(cam), ARV_RANGE_CHECK_POLICY_DISABLE);
  arv_camera_set_region(cam, 3500, 0, 600, 480, &err);
  Check(&err);
  arv_camera_set_frame_rate(cam, 100, &err);
  Check(&err);
  SimClock clock(&bridge);
  Grabber grab(cam, static_cast<size_t>(arv_camera_get_payload(cam, &err)));
  ArvBuffer* b = grab.Pop();
  ASSERT_NE(b, nullptr);
  EXPECT_TRUE(Copy(b).blank());
  grab.Push(b);
  EXPECT_NE(bridge.last_error().find("reaches outside the 3840 x 2748 sensor"), std::string::npos)
      << bridge.last_error();
  EXPECT_GT(bridge.stats().frames_blank, 0u);
}

// A bright patch on a dark wall appears where the pinhole model puts it (within 1 px) in the
// overview (4× binned full frame, 960 × 680) and a detail AOI (600 × 480, full resolution, Bayer),
// both read through Aravis; the detail's first frame comes no earlier than the profile's switch
// time.
TEST(AravisFakeCameraTest, TargetAppearsWherePinholePredictsThroughAravis) {
  const Eigen::Vector3d target(1.6, -0.12, 1.05);
  FakePatchWall wall(target.x());
  wall.AddPatch(target.y(), target.z(), 0.04, 0.04, Eigen::Vector3f::Constant(0.9f), 3);
  const CameraOptions options;
  AravisFakeCamera bridge(options, &wall, 2);
  ASSERT_EQ(bridge.Open(), "");
  ArvCamera* cam = bridge.camera();
  arv_device_set_range_check_policy(arv_camera_get_device(cam), ARV_RANGE_CHECK_POLICY_ENABLE);
  const geometry::PinholeCamera pinhole(geometry::IntrinsicsFromSensor(3840, 2748, 1.67e-6, 8e-3));
  const Eigen::Vector2d sensor_px =
      *pinhole.ProjectWorld(CameraPoseInWorld(options, Hover(Time{}), 0), target);

  GError* err = nullptr;
  // Overview: the paper's 3840 × 2720 binned 4×: 960 × 680 read-out pixels, offset 3 binned rows.
  arv_camera_set_binning(cam, 4, 4, &err);
  Check(&err);
  arv_camera_set_region(cam, 0, 3, 960, 680, &err);
  Check(&err);
  arv_camera_set_pixel_format(cam, ARV_PIXEL_FORMAT_MONO_8, &err);
  Check(&err);
  arv_camera_set_exposure_time(cam, 1000, &err);
  Check(&err);
  arv_camera_set_frame_rate(cam, 100, &err);
  Check(&err);
  SimClock clock(&bridge);
  const size_t payload = static_cast<size_t>(arv_camera_get_payload(cam, &err));
  EXPECT_EQ(payload, 960u * 680);
  Grabber grab(cam, payload);
  const Frame overview = GrabRendered(&grab, 0, 3, 960, 680);
  ASSERT_EQ(overview.pixels.size(), 960u * 680);
  const geometry::SensorReadout overview_readout{0, 12, 3840, 2720, 4, 4};
  const Eigen::Vector2d expected_overview = overview_readout.SensorToReadout(sensor_px);
  EXPECT_LT((BrightCentroid(overview) - expected_overview).norm(), 1.0)
      << BrightCentroid(overview).transpose() << " vs " << expected_overview.transpose();

  // Detail: a 600 × 480 AOI at full resolution, off-centre from the target, in Bayer RG.
  const geometry::SensorReadout aoi =
      geometry::AoiAround(sensor_px + Eigen::Vector2d(-41, 27), 600, 480, 3840, 2748);
  const Time switch_at = clock.now();
  arv_camera_set_binning(cam, 1, 1, &err);
  Check(&err);
  arv_camera_set_region(cam, aoi.offset_x_px, aoi.offset_y_px, 600, 480, &err);
  Check(&err);
  arv_camera_set_pixel_format(cam, ARV_PIXEL_FORMAT_BAYER_RG_8, &err);
  Check(&err);
  arv_camera_set_exposure_time(cam, 5000, &err);
  Check(&err);
  arv_camera_set_gain(cam, 6, &err);
  Check(&err);
  std::vector<Frame> skipped;
  const Frame detail = GrabRendered(&grab, aoi.offset_x_px, aoi.offset_y_px, 600, 480, &skipped);
  ASSERT_EQ(detail.pixels.size(), 600u * 480);
  EXPECT_EQ(detail.format, ARV_PIXEL_FORMAT_BAYER_RG_8);
  EXPECT_LT((BrightCentroid(detail) - aoi.SensorToReadout(sensor_px)).norm(), 1.0)
      << BrightCentroid(detail).transpose() << " vs " << aoi.SensorToReadout(sensor_px).transpose();
  // The profile: no exposure with the detail settings starts before 0.17 s of sim time after the
  // change.
  EXPECT_GE(ToSeconds(detail.stamp - switch_at), options.to_detail_s);
  for (const Frame& f : skipped) {
    if (f.w == 600 && f.h == 480) {
      EXPECT_TRUE(f.blank());  // only intermediate frames, black
    }
  }
  EXPECT_GE(bridge.stats().switches, 2u);
  EXPECT_GT(bridge.stats().frames_rendered, 1u);
  EXPECT_EQ(bridge.last_error(), "");

  // Back to the overview: 0.19 s.
  const Time back_at = clock.now();
  arv_camera_set_binning(cam, 4, 4, &err);
  Check(&err);
  arv_camera_set_region(cam, 0, 3, 960, 680, &err);
  Check(&err);
  arv_camera_set_pixel_format(cam, ARV_PIXEL_FORMAT_MONO_8, &err);
  Check(&err);
  arv_camera_set_exposure_time(cam, 1000, &err);
  Check(&err);
  const Frame again = GrabRendered(&grab, 0, 3, 960, 680);
  EXPECT_GE(ToSeconds(again.stamp - back_at), options.to_overview_s);
}

TEST(AravisFakeCameraTest, TiltCommandsReachTheMount) {
  FakePatchWall wall(1.5);
  AravisFakeCamera bridge(CameraOptions{}, &wall, 1);
  EXPECT_FALSE(bridge.CommandTilt(NAN));
  EXPECT_TRUE(bridge.CommandTilt(-20 * kDeg));
  for (int i = 0; i <= 100; ++i) bridge.Update(Hover(Seconds(i * 0.01)));
  EXPECT_NEAR(bridge.tilt_rad(), -20 * kDeg, 1e-9);
}

}  // namespace
}  // namespace kestrel::agent::sim
