#include "agent/camera/aravis_camera.h"

#include <arv.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include "agent/sim/aravis_fake_camera.h"
#include "agent/sim/testing/fake_camera_clock.h"
#include "agent/sim/testing/fake_world_camera.h"

namespace kestrel::agent::camera {
namespace {

using sim::AravisFakeCamera;
using sim::BodyState;
using sim::testing::FakePatchWall;

// Generous: the twin renders every frame on a shared CPU. On the twin's camera a Grab waits on the
// camera's clock, which SimClock runs about 5× faster than the wall clock: 20 s is about 4 s.
constexpr double kGrabTimeoutS = 20;

using sim::testing::Hover;
using sim::testing::SimClock;

CameraSettings Settings(geometry::SensorReadout readout, PixelFormat format, double exposure_us,
                        double gain_db = 0) {
  CameraSettings s;
  s.readout = readout;
  s.format = format;
  s.exposure_us = exposure_us;
  s.gain_db = gain_db;
  return s;
}

bool Blank(const CameraFrame& f) {
  return std::all_of(f.raw.data.begin(), f.raw.data.end(), [](uint8_t v) { return v == 0; });
}

// Grabs one frame, allowing a couple of timeouts.
std::optional<CameraFrame> GrabOne(CameraDevice* camera) {
  std::string error;
  for (int attempt = 0; attempt < 2; ++attempt) {
    std::optional<CameraFrame> f = camera->Grab(kGrabTimeoutS, &error);
    if (f) return f;
  }
  ADD_FAILURE() << "no frame: " << error;
  return std::nullopt;
}

// Expects f to be a rendered (not black) frame read out with settings s.
void ExpectTakenWith(const CameraFrame& f, const CameraSettings& s) {
  EXPECT_EQ(f.settings, s);
  EXPECT_EQ(f.raw.width, s.readout.readout_width_px());
  EXPECT_EQ(f.raw.height, s.readout.readout_height_px());
  EXPECT_EQ(f.raw.channels, BytesPerPixel(s.format));
  EXPECT_EQ(f.raw.data.size(), f.raw.bytes());
  EXPECT_FALSE(Blank(f)) << "a black frame: the twin serves those when settings were stale";
}

// The twin's camera (the in-process Aravis fake with the twin's renderer) and the driver on it.
class TwinCameraTest : public ::testing::Test {
 protected:
  void SetUp() override {
    wall_.AddPatch(target_.y(), target_.z(), 0.04, 0.04, Eigen::Vector3f::Constant(0.9f), 3);
    ASSERT_EQ(bridge_.Open("Fake_1"), "");
    clock_ = std::make_unique<SimClock>(&bridge_);
    ASSERT_NO_FATAL_FAILURE(OpenDriver(Duration{}));

    const geometry::PinholeCamera pinhole(
        geometry::IntrinsicsFromSensor(3840, 2748, 1.67e-6, 8e-3));
    const Eigen::Vector2d target_px =
        *pinhole.ProjectWorld(CameraPoseInWorld(bridge_.options(), Hover(Time{}), 0), target_);
    detail_ = Settings(geometry::AoiAround(target_px, 600, 480, 3840, 2748), PixelFormat::kBayerRG8,
                       5000, 6);
  }
  // Drives the bridge's camera with a camera clock reading sim time + clock_error.
  void OpenDriver(Duration clock_error) {
    camera_.reset();
    AravisCameraOptions options;
    options.frame_rate_hz = 50;
    // The fake stamps frames in sim time.
    options.camera_now = [this, clock_error] { return clock_->now() + clock_error; };
    std::string error;
    camera_ = AravisCamera::Adopt(bridge_.camera(), options, &error);
    ASSERT_NE(camera_, nullptr) << error;
  }

  void TearDown() override {
    camera_.reset();  // before the clock stops: a fill may be waiting for sim time
    clock_.reset();
  }

  const Eigen::Vector3d target_{1.6, -0.12, 1.05};
  FakePatchWall wall_{target_.x()};
  AravisFakeCamera bridge_{sim::CameraOptions{}, &wall_, 7};
  std::unique_ptr<SimClock> clock_;
  std::unique_ptr<AravisCamera> camera_;
  // The paper's overview: 3840 × 2720 binned 4× (960 × 680), centred: y offset 14 sensor rows.
  const CameraSettings overview_ = Settings({0, 14, 3840, 2720, 4, 4}, PixelFormat::kMono8, 1000);
  CameraSettings detail_;
};

TEST_F(TwinCameraTest, ReportsTheSensorAndNeedsSettingsFirst) {
  EXPECT_EQ(camera_->info().sensor_width_px, 3840);
  EXPECT_EQ(camera_->info().sensor_height_px, 2748);
  EXPECT_EQ(camera_->info().transport, "in-process fake");
  EXPECT_EQ(camera_->info().vendor, "Aravis");
  EXPECT_TRUE(camera_->connected());
  EXPECT_FALSE(camera_->settings());
  std::string error;
  EXPECT_FALSE(camera_->Grab(1, &error));
  EXPECT_NE(error.find("Apply"), std::string::npos) << error;
  EXPECT_FALSE(camera_->Grab(NAN, &error));
  EXPECT_NE(error.find("timeout"), std::string::npos) << error;
}

// Overview and detail alternate as in the paper's capture sequence; every frame delivered after a
// switch has the new geometry, was rendered (stale frames come black from the twin) and was
// exposed after the switch.
TEST_F(TwinCameraTest, SwitchesBetweenOverviewAndDetailWithoutStaleFrames) {
  ASSERT_EQ(camera_->Apply(overview_), "");
  // SFNC offsets count binned rows: 14 sensor rows go down to 3 binned rows = 12 sensor rows.
  CameraSettings overview = overview_;
  overview.readout.offset_y_px = 12;
  ASSERT_TRUE(camera_->settings());
  EXPECT_EQ(*camera_->settings(), overview);

  const sim::CameraOptions& profile = bridge_.options();
  uint64_t last_id = 0;
  uint64_t delivered = 0;
  for (int cycle = 0; cycle < 3; ++cycle) {
    for (int k = 0; k < 3; ++k) {
      std::optional<CameraFrame> f = GrabOne(camera_.get());
      ASSERT_TRUE(f);
      ExpectTakenWith(*f, overview);
      EXPECT_EQ(f->raw.width, 960);
      EXPECT_EQ(f->raw.height, 680);
      EXPECT_GT(f->frame_id, last_id);
      last_id = f->frame_id;
      ++delivered;
    }
    const Time to_detail = clock_->now();
    ASSERT_EQ(camera_->Apply(detail_), "");
    for (int k = 0; k < 2; ++k) {
      std::optional<CameraFrame> f = GrabOne(camera_.get());
      ASSERT_TRUE(f);
      ExpectTakenWith(*f, detail_);
      // The twin holds a switched frame for the camera's switch time: an earlier stamp would be a
      // frame exposed before (or while) the settings were written.
      EXPECT_GE(ToSeconds(f->capture_time - to_detail), profile.to_detail_s);
      EXPECT_GT(f->frame_id, last_id);
      last_id = f->frame_id;
      ++delivered;
    }
    const Time to_overview = clock_->now();
    ASSERT_EQ(camera_->Apply(overview_), "");
    std::optional<CameraFrame> f = GrabOne(camera_.get());
    ASSERT_TRUE(f);
    ExpectTakenWith(*f, overview);
    EXPECT_GE(ToSeconds(f->capture_time - to_overview), profile.to_overview_s);
    last_id = f->frame_id;
    ++delivered;
  }
  const CameraDeviceStats stats = camera_->stats();
  EXPECT_EQ(stats.frames_delivered, delivered);
  EXPECT_EQ(stats.settings_applied, 7u);
  EXPECT_EQ(stats.disconnects, 0u);
  EXPECT_GE(bridge_.stats().switches, 7u);
  // Every intermediate register state while switching was one the camera accepts.
  EXPECT_EQ(bridge_.last_error(), "");
  EXPECT_TRUE(camera_->TakeEvents().empty());
}

// A change of exposure alone (no geometry to tell frames apart) is still never delivered early.
TEST_F(TwinCameraTest, ExposureChangeDeliversOnlyLaterExposures) {
  ASSERT_EQ(camera_->Apply(detail_), "");
  ASSERT_TRUE(GrabOne(camera_.get()));
  CameraSettings brighter = detail_;
  brighter.exposure_us = 8000;
  const Time changed = clock_->now();
  ASSERT_EQ(camera_->Apply(brighter), "");
  for (int k = 0; k < 3; ++k) {
    std::optional<CameraFrame> f = GrabOne(camera_.get());
    ASSERT_TRUE(f);
    ExpectTakenWith(*f, brighter);
    EXPECT_GE(f->capture_time, changed);
  }
}

// The pipeline may change settings again before a frame of the last ones came (an AOI update right
// after a switch): the frame the twin was holding for the first change is never delivered.
TEST_F(TwinCameraTest, BackToBackChangesDeliverOnlyTheLast) {
  ASSERT_EQ(camera_->Apply(detail_), "");
  ASSERT_TRUE(GrabOne(camera_.get()));
  for (int k = 0; k < 8; ++k) {
    CameraSettings first = detail_, last = detail_;
    first.exposure_us = 8000 + k;
    last.exposure_us = 6000 + k;
    if (k % 2 == 1) {  // and with the AOI moving as well
      first.readout.offset_x_px += 8 * k;
      last.readout.offset_x_px += 16 * k;
    }
    ASSERT_EQ(camera_->Apply(first), "");
    std::this_thread::sleep_for(std::chrono::milliseconds(15));  // the twin starts a frame of it
    const Time changed = clock_->now();
    ASSERT_EQ(camera_->Apply(last), "");
    std::optional<CameraFrame> f = GrabOne(camera_.get());
    ASSERT_TRUE(f);
    ExpectTakenWith(*f, last);
    EXPECT_GE(f->capture_time, changed);
  }
  EXPECT_GT(bridge_.stats().frames_blank, 0u);  // there were stale frames to drop
  EXPECT_EQ(bridge_.last_error(), "");
}

// Frames left in the stream's queue when settings change are dropped, not delivered.
TEST_F(TwinCameraTest, QueuedFramesOfOldSettingsAreFlushed) {
  ASSERT_EQ(camera_->Apply(overview_), "");
  ASSERT_TRUE(GrabOne(camera_.get()));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the buffers fill and queue up
  ASSERT_EQ(camera_->Apply(detail_), "");
  EXPECT_GE(camera_->stats().dropped_flushed, 1u);
  std::optional<CameraFrame> f = GrabOne(camera_.get());
  ASSERT_TRUE(f);
  ExpectTakenWith(*f, detail_);
}

// With the camera's clock reading 100 s ahead, every exposure seems to predate the settings: all
// frames are dropped as stale and Grab says so.
TEST_F(TwinCameraTest, FramesExposedBeforeTheSettingsAreDropped) {
  ASSERT_NO_FATAL_FAILURE(OpenDriver(Seconds(100)));
  ASSERT_EQ(camera_->Apply(detail_), "");
  std::string error;
  EXPECT_FALSE(camera_->Grab(kGrabTimeoutS, &error));
  EXPECT_NE(error.find("stale frames dropped"), std::string::npos) << error;
  EXPECT_GE(camera_->stats().dropped_before_settings, 2u);
  EXPECT_EQ(camera_->stats().frames_delivered, 0u);
  EXPECT_TRUE(camera_->connected());  // one timeout is not a loss
}

TEST_F(TwinCameraTest, RefusedSettingsSayWhyAndKeepThePreviousOnes) {
  ASSERT_EQ(camera_->Apply(detail_), "");
  ASSERT_TRUE(GrabOne(camera_.get()));

  struct Case {
    CameraSettings settings;
    std::string says;
  };
  const std::vector<Case> cases = {
      // The camera's own limits (GenICam range checks).
      {Settings({0, 0, 3840, 2700, 3, 3}, PixelFormat::kMono8, 1000), "Value 3 not found"},
      {Settings({0, 0, 3840, 2700, 3, 3}, PixelFormat::kMono8, 1000), "binning 3 x 3"},
      {Settings({3500, 0, 600, 480, 1, 1}, PixelFormat::kBayerRG8, 5000),
       "greater than allowed maximum"},
      {Settings({0, 0, 4000, 480, 1, 1}, PixelFormat::kBayerRG8, 5000), "AOI 4000 x 480"},
      {Settings(detail_.readout, PixelFormat::kBayerRG8, 2e6), "exposure 2e+06 us"},
      // What the driver checks before writing anything.
      {Settings({0, 0, 0, 480, 1, 1}, PixelFormat::kMono8, 1000), "empty"},
      {Settings({-4, 0, 600, 480, 1, 1}, PixelFormat::kMono8, 1000), "negative"},
      {Settings({0, 0, 602, 480, 4, 4}, PixelFormat::kMono8, 1000), "not a multiple"},
      {Settings({0, 0, 600, 480, 0, 1}, PixelFormat::kMono8, 1000), "binning 0 x 1"},
      {Settings(detail_.readout, PixelFormat::kMono8, NAN), "not a positive number"},
      {Settings(detail_.readout, PixelFormat::kMono8, 1000, INFINITY), "gain"},
      {Settings(detail_.readout, static_cast<PixelFormat>(9), 1000), "pixel format 9"},
  };
  for (const Case& c : cases) {
    const std::string e = camera_->Apply(c.settings);
    EXPECT_NE(e.find(c.says), std::string::npos) << "'" << e << "' lacks '" << c.says << "'";
    ASSERT_TRUE(camera_->settings());
    EXPECT_EQ(*camera_->settings(), detail_);
  }
  EXPECT_EQ(camera_->stats().settings_refused, cases.size());
  EXPECT_EQ(camera_->stats().last_error.rfind("settings refused: ", 0), 0u)
      << camera_->stats().last_error;
  // The frames keep coming with the settings in force.
  for (int k = 0; k < 2; ++k) {
    std::optional<CameraFrame> f = GrabOne(camera_.get());
    ASSERT_TRUE(f);
    ExpectTakenWith(*f, detail_);
  }
  EXPECT_TRUE(camera_->connected());
  // None of the refused values reached the registers the twin renders from.
  EXPECT_EQ(bridge_.last_error(), "");
}

TEST(AravisCameraTest, BadArgumentsGiveErrors) {
  std::string error;
  EXPECT_EQ(AravisCamera::Adopt(nullptr, AravisCameraOptions{}, &error), nullptr);
  EXPECT_EQ(error, "no camera to adopt");
  AravisCameraOptions bad;
  bad.buffer_count = 1;
  EXPECT_EQ(AravisCamera::Open("Fake_1", bad, &error), nullptr);
  EXPECT_NE(error.find("buffer_count 1"), std::string::npos) << error;
  bad = AravisCameraOptions{};
  bad.retry_interval_s = NAN;
  EXPECT_NE(CheckOptions(bad).find("retry_interval_s"), std::string::npos);
  bad = AravisCameraOptions{};
  bad.max_retry_interval_s = 0.5;
  EXPECT_NE(CheckOptions(bad).find("max_retry_interval_s"), std::string::npos);
  EXPECT_EQ(CheckOptions(AravisCameraOptions{}), "");
  EXPECT_EQ(AravisCamera::Open("Kestrel-NoSuchCamera", AravisCameraOptions{}, &error), nullptr);
  EXPECT_NE(error.find("Kestrel-NoSuchCamera"), std::string::npos) << error;
}

// The GigE Vision fake on loopback, driven through Aravis's real GigE Vision stack: frames, then
// the camera vanishes (the fake is destroyed) and comes back (a new fake with the same serial).
TEST(AravisCameraGigETest, LosesAndRecoversTheCameraOnLoopback) {
  ArvGvFakeCamera* gv = arv_gv_fake_camera_new("127.0.0.1", "GV01");
  if (gv == nullptr || !arv_gv_fake_camera_is_running(gv)) {
    if (gv != nullptr) g_object_unref(gv);
    GTEST_SKIP() << "the GigE Vision fake cannot serve on 127.0.0.1 (GVCP port 3956 taken?)";
  }
  AravisCameraOptions options;
  options.frame_rate_hz = 20;
  options.lost_after_timeouts = 2;
  options.retry_interval_s = 0.5;
  options.max_retry_interval_s = 2;
  std::string error;
  std::unique_ptr<AravisCamera> camera = AravisCamera::Open("Aravis-Fake-GV01", options, &error);
  ASSERT_NE(camera, nullptr) << error;
  EXPECT_EQ(camera->info().transport, "GigE Vision");
  EXPECT_EQ(camera->info().serial, "GV01");
  EXPECT_EQ(camera->info().device_id, "Aravis-Fake-GV01");
  EXPECT_EQ(camera->info().sensor_width_px, 2048);  // the fake's own sensor

  // 1024 × 768 sensor pixels binned 2×: 512 × 384 at binned offset (128, 64).
  const CameraSettings settings = Settings({256, 128, 1024, 768, 2, 2}, PixelFormat::kMono8, 10000);
  ASSERT_EQ(camera->Apply(settings), "");
  uint64_t last_id = 0;
  for (int k = 0; k < 3; ++k) {
    std::optional<CameraFrame> f = GrabOne(camera.get());
    ASSERT_TRUE(f);
    ExpectTakenWith(*f, settings);
    EXPECT_GT(f->frame_id, last_id);
    last_id = f->frame_id;
  }
  EXPECT_TRUE(camera->TakeEvents().empty());

  g_object_unref(gv);  // the camera vanishes
  gv = nullptr;
  std::vector<std::string> errors;
  for (int k = 0; k < 10 && camera->connected(); ++k) {
    if (!camera->Grab(1.0, &error)) errors.push_back(error);
  }
  ASSERT_FALSE(camera->connected());
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(errors.back().rfind("camera lost: ", 0), 0u) << errors.back();
  std::vector<DeviceEvent> events = camera->TakeEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].severity, protocol::Severity::kError);
  EXPECT_EQ(events[0].text.rfind("camera lost: Aravis-Fake-GV01", 0), 0u) << events[0].text;
  EXPECT_NE(camera->Apply(settings).find("not connected"), std::string::npos);

  // Reconnect attempts fail while it is away.
  EXPECT_FALSE(camera->Grab(1.5, &error));
  EXPECT_EQ(error.rfind("camera lost", 0), 0u) << error;
  EXPECT_FALSE(camera->connected());

  gv = arv_gv_fake_camera_new("127.0.0.1", "GV01");
  ASSERT_TRUE(gv != nullptr && arv_gv_fake_camera_is_running(gv));
  std::optional<CameraFrame> back;
  for (int k = 0; k < 15 && !back; ++k) back = camera->Grab(2.0, &error);
  ASSERT_TRUE(back) << error;
  EXPECT_TRUE(camera->connected());
  ExpectTakenWith(*back,
                  settings);  // the new fake starts at 512 × 512: the settings were re-applied
  EXPECT_GT(back->frame_id, last_id);
  events = camera->TakeEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].severity, protocol::Severity::kInfo);
  EXPECT_EQ(events[0].text.rfind("camera back: Aravis-Fake-GV01", 0), 0u) << events[0].text;
  const CameraDeviceStats stats = camera->stats();
  EXPECT_EQ(stats.disconnects, 1u);
  EXPECT_EQ(stats.reconnects, 1u);
  EXPECT_GE(stats.reconnect_failures, 1u);
  EXPECT_GE(stats.timeouts, 1u);

  // It vanishes again while settings are being written: Apply reports the loss, and the recovery
  // brings back the settings in force before it, not the ones that never got through.
  g_object_unref(gv);
  const std::string refused =
      camera->Apply(Settings({0, 0, 1024, 1024, 1, 1}, PixelFormat::kMono8, 10000));
  EXPECT_EQ(refused.rfind("camera lost: ", 0), 0u) << refused;
  EXPECT_FALSE(camera->connected());
  events = camera->TakeEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].severity, protocol::Severity::kError);
  gv = arv_gv_fake_camera_new("127.0.0.1", "GV01");
  ASSERT_TRUE(gv != nullptr && arv_gv_fake_camera_is_running(gv));
  back.reset();
  for (int k = 0; k < 15 && !back; ++k) back = camera->Grab(2.0, &error);
  ASSERT_TRUE(back) << error;
  ExpectTakenWith(*back, settings);
  EXPECT_EQ(camera->stats().disconnects, 2u);
  EXPECT_EQ(camera->stats().reconnects, 2u);

  camera.reset();  // stops the acquisition while the fake still answers
  g_object_unref(gv);
}

}  // namespace
}  // namespace kestrel::agent::camera
