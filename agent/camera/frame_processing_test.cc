#include "agent/camera/frame_processing.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <string>

#include "agent/camera/interleave_scheduler.h"

namespace kestrel::agent::camera {
namespace {

// Returns a frame with settings whose raw buffer is the readout filled by pixel(x, y).
template <typename Pixel>
CameraFrame FrameOf(const CameraSettings& settings, Pixel pixel) {
  CameraFrame f;
  f.frame_id = 7;
  f.settings = settings;
  f.raw.width = settings.readout.readout_width_px();
  f.raw.height = settings.readout.readout_height_px();
  f.raw.channels = BytesPerPixel(settings.format);
  f.raw.data.resize(f.raw.bytes());
  for (int y = 0; y < f.raw.height; ++y)
    for (int x = 0; x < f.raw.width; ++x)
      f.raw.data[static_cast<size_t>(y) * f.raw.width + x] = pixel(x, y);
  return f;
}

uint8_t At(const Image& image, int x, int y, int channel = 0) {
  return image.data[(static_cast<size_t>(y) * image.width + x) * image.channels + channel];
}

// The GenICam BayerRG8 mosaic of a uniform colour: R G R G on even rows, G B G B on odd rows.
CameraFrame UniformMosaic(const CameraSettings& settings, uint8_t r, uint8_t g, uint8_t b) {
  return FrameOf(settings, [&](int x, int y) -> uint8_t {
    if (y % 2 == 0) return x % 2 == 0 ? r : g;
    return x % 2 == 0 ? g : b;
  });
}

TEST(FrameProcessingTest, OverviewFromTheSchedulersSettingsIs480x340Gray) {
  InterleaveScheduler scheduler(InterleaveOptions{});
  const CameraSettings settings = scheduler.OverviewSettings();
  ASSERT_EQ(settings.readout.width_px, 3840);
  ASSERT_EQ(settings.readout.height_px, 2720);
  // A horizontal ramp: the pyramid halves it, so output column x sits near input column 2x.
  const CameraFrame frame =
      FrameOf(settings, [](int x, int) { return static_cast<uint8_t>(x / 4); });
  ASSERT_EQ(frame.raw.width, 960);
  ASSERT_EQ(frame.raw.height, 680);
  Image out;
  ASSERT_EQ(MakeOverviewImage(frame, &out), "");
  EXPECT_EQ(out.width, 480);
  EXPECT_EQ(out.height, 340);
  EXPECT_EQ(out.channels, 1);
  EXPECT_EQ(out.data.size(), 480u * 340u);
  for (int x : {10, 100, 240, 400}) {
    EXPECT_NEAR(At(out, x, 170), (2 * x) / 4.0, 1.0) << "column " << x;
  }
  // The buffer is reused for the next frame.
  const uint8_t* before = out.data.data();
  const CameraFrame flat = FrameOf(settings, [](int, int) -> uint8_t { return 100; });
  ASSERT_EQ(MakeOverviewImage(flat, &out), "");
  EXPECT_EQ(out.data.data(), before);
  for (int y : {0, 170, 339})
    for (int x : {0, 240, 479}) EXPECT_EQ(At(out, x, y), 100) << x << ", " << y;
}

TEST(FrameProcessingTest, OverviewRefusesOtherFrames) {
  InterleaveScheduler scheduler(InterleaveOptions{});
  const CameraSettings good = scheduler.OverviewSettings();
  Image out;
  const auto error = [&](const CameraFrame& f) {
    const std::string e = MakeOverviewImage(f, &out);
    EXPECT_TRUE(out.empty()) << "out written on error";
    return e;
  };
  CameraSettings bayer = good;
  bayer.format = PixelFormat::kBayerRG8;
  EXPECT_NE(error(FrameOf(bayer, [](int, int) -> uint8_t { return 0; })).find("Mono8"),
            std::string::npos);
  CameraSettings binned2 = good;
  binned2.readout = {0, 14, 1920, 1360, 2, 2};  // 960 × 680 too, but binned 2×
  EXPECT_NE(error(FrameOf(binned2, [](int, int) -> uint8_t { return 0; })).find("4 x 4"),
            std::string::npos);
  CameraSettings small = good;
  small.readout = {0, 0, 3840, 2000, 4, 4};
  EXPECT_NE(error(FrameOf(small, [](int, int) -> uint8_t { return 0; })).find("960 x 500"),
            std::string::npos);
  CameraFrame short_buffer = FrameOf(good, [](int, int) -> uint8_t { return 0; });
  short_buffer.raw.data.resize(1000);
  EXPECT_NE(error(short_buffer).find("1000 bytes"), std::string::npos);
  CameraFrame wrong_size = FrameOf(good, [](int, int) -> uint8_t { return 0; });
  wrong_size.raw.width = 961;
  EXPECT_NE(error(wrong_size).find("961 x 680"), std::string::npos);
}

TEST(FrameProcessingTest, DetailFromTheSchedulersAoiIsFullResolutionRgb) {
  InterleaveScheduler scheduler(InterleaveOptions{});
  ASSERT_EQ(scheduler.SetDetailAoi({1620, 1134, 600, 480, 1, 1}), "");
  const CameraSettings settings = *scheduler.DetailSettings();
  const CameraFrame frame = UniformMosaic(settings, 200, 100, 30);
  Image out;
  ASSERT_EQ(MakeDetailImage(frame, &out), "");
  EXPECT_EQ(out.width, 600);
  EXPECT_EQ(out.height, 480);
  EXPECT_EQ(out.channels, 3);
  EXPECT_EQ(out.data.size(), 600u * 480u * 3u);
}

// The orientation: a uniform colour's mosaic, read as GenICam BayerRG8, demosaics to that colour
// in R, G, B order (OpenCV's names for the same mosaic would give it swapped or shifted).
TEST(FrameProcessingTest, DemosaicOrientationOfBayerRG8) {
  const CameraSettings settings{{0, 0, 16, 12, 1, 1}, PixelFormat::kBayerRG8, 10000, 0};
  Image out;
  ASSERT_EQ(MakeDetailImage(UniformMosaic(settings, 200, 100, 30), &out), "");
  for (int y = 1; y < 11; ++y) {
    for (int x = 1; x < 15; ++x) {
      ASSERT_EQ(At(out, x, y, 0), 200) << x << ", " << y;
      ASSERT_EQ(At(out, x, y, 1), 100) << x << ", " << y;
      ASSERT_EQ(At(out, x, y, 2), 30) << x << ", " << y;
    }
  }
  // Red light only: the red sites are the first row's even pixels.
  ASSERT_EQ(MakeDetailImage(UniformMosaic(settings, 255, 0, 0), &out), "");
  EXPECT_EQ(At(out, 6, 6, 0), 255);
  EXPECT_EQ(At(out, 6, 6, 1), 0);
  EXPECT_EQ(At(out, 6, 6, 2), 0);
  // Blue light only.
  ASSERT_EQ(MakeDetailImage(UniformMosaic(settings, 0, 0, 255), &out), "");
  EXPECT_EQ(At(out, 6, 6, 0), 0);
  EXPECT_EQ(At(out, 6, 6, 2), 255);
}

TEST(FrameProcessingTest, DetailRefusesOtherFrames) {
  const CameraSettings good{{0, 0, 64, 48, 1, 1}, PixelFormat::kBayerRG8, 10000, 0};
  Image out;
  const auto zero = [](int, int) -> uint8_t { return 0; };
  CameraSettings mono = good;
  mono.format = PixelFormat::kMono8;
  EXPECT_NE(MakeDetailImage(FrameOf(mono, zero), &out).find("BayerRG8"), std::string::npos);
  CameraSettings binned = good;
  binned.readout = {0, 0, 128, 96, 2, 2};
  EXPECT_NE(MakeDetailImage(FrameOf(binned, zero), &out).find("full resolution"),
            std::string::npos);
  CameraFrame wrong = FrameOf(good, zero);
  wrong.raw.height = 47;
  EXPECT_NE(MakeDetailImage(wrong, &out).find("64 x 47"), std::string::npos);
  CameraFrame rgb_buffer = FrameOf(good, zero);
  rgb_buffer.raw.channels = 3;
  EXPECT_NE(MakeDetailImage(rgb_buffer, &out).find("channels"), std::string::npos);
  const CameraSettings tiny{{0, 0, 1, 1, 1, 1}, PixelFormat::kBayerRG8, 10000, 0};
  EXPECT_NE(MakeDetailImage(FrameOf(tiny, zero), &out).find("Bayer cell"), std::string::npos);
  EXPECT_TRUE(out.empty());
}

}  // namespace
}  // namespace kestrel::agent::camera
