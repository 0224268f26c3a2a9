#include "agent/camera/frame_encoder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace kestrel::agent::camera {
namespace {

// A smooth scene with a few edges, like a wall with a fitting on it; channels differ, so a
// swapped colour order shows.
Image MakeScene(int width, int height, int channels) {
  Image image;
  image.width = width;
  image.height = height;
  image.channels = channels;
  image.data.resize(image.bytes());
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const bool fitting = x > width / 3 && x < width / 2 && y > height / 4 && y < height / 2;
      for (int c = 0; c < channels; ++c) {
        double v = 120 + 50 * std::sin(x / (15.0 + 5 * c)) * std::cos(y / 21.0) + 20 * c;
        if (fitting) v = 40 + 60 * c;
        image.data[(static_cast<size_t>(y) * width + x) * channels + c] =
            static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
      }
    }
  }
  return image;
}

FrameMetadata MetadataFor(const Image& image, FrameMode mode) {
  FrameMetadata m;
  m.frame_id = 42;
  m.mode = mode;
  m.width_px = image.width;
  m.height_px = image.height;
  m.channels = image.channels;
  return m;
}

cv::Mat View(const Image& image) {
  return cv::Mat(image.height, image.width, CV_8UC(image.channels),
                 const_cast<uint8_t*>(image.data.data()));
}

// Decodes bytes as stored (gray stays gray) and brings colour back to RGB.
cv::Mat DecodeToRgb(const std::vector<uint8_t>& bytes) {
  cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  if (decoded.channels() == 3) cv::cvtColor(decoded, decoded, cv::COLOR_BGR2RGB);
  return decoded;
}

TEST(FrameEncoderTest, GrayOverviewRoundTripKeepsSizeChannelsAndPixels) {
  const FrameEncoder encoder{FrameEncoderOptions()};
  const Image image = MakeScene(480, 340, 1);
  std::string error;
  const std::optional<EncodedFrame> frame =
      encoder.Encode(image, MetadataFor(image, FrameMode::kOverview), &error);
  ASSERT_TRUE(frame) << error;
  EXPECT_EQ(frame->metadata.frame_id, 42u);
  EXPECT_LT(frame->jpeg.size(), image.bytes() / 4);  // it compresses

  const cv::Mat decoded = DecodeToRgb(frame->jpeg);
  ASSERT_EQ(decoded.cols, 480);
  ASSERT_EQ(decoded.rows, 340);
  ASSERT_EQ(decoded.channels(), 1);
  EXPECT_GT(cv::PSNR(decoded, View(image)), 35.0);
}

TEST(FrameEncoderTest, RgbDetailRoundTripKeepsSizeChannelsAndPixels) {
  const FrameEncoder encoder{FrameEncoderOptions()};
  const Image image = MakeScene(600, 480, 3);
  std::string error;
  const std::optional<EncodedFrame> frame =
      encoder.Encode(image, MetadataFor(image, FrameMode::kDetail), &error);
  ASSERT_TRUE(frame) << error;

  const cv::Mat decoded = DecodeToRgb(frame->jpeg);
  ASSERT_EQ(decoded.cols, 600);
  ASSERT_EQ(decoded.rows, 480);
  ASSERT_EQ(decoded.channels(), 3);
  EXPECT_GT(cv::PSNR(decoded, View(image)), 35.0);
}

TEST(FrameEncoderTest, RedStaysRed) {
  const FrameEncoder encoder{FrameEncoderOptions()};
  Image red;
  red.width = 64;
  red.height = 48;
  red.channels = 3;
  for (int i = 0; i < red.width * red.height; ++i) red.data.insert(red.data.end(), {255, 0, 0});
  std::string error;
  const std::optional<std::vector<uint8_t>> jpeg =
      encoder.EncodeImage(red, FrameMode::kDetail, &error);
  ASSERT_TRUE(jpeg) << error;

  // OpenCV decodes to BGR: red must land in its third channel...
  const cv::Mat bgr = cv::imdecode(*jpeg, cv::IMREAD_COLOR);
  ASSERT_EQ(bgr.type(), CV_8UC3);
  const cv::Vec3b bgr_pixel = bgr.at<cv::Vec3b>(24, 32);
  EXPECT_LT(bgr_pixel[0], 10);
  EXPECT_LT(bgr_pixel[1], 10);
  EXPECT_GT(bgr_pixel[2], 245);
  // ...and be red again in RGB order.
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  const cv::Vec3b rgb_pixel = rgb.at<cv::Vec3b>(24, 32);
  EXPECT_GT(rgb_pixel[0], 245);
  EXPECT_LT(rgb_pixel[1], 10);
  EXPECT_LT(rgb_pixel[2], 10);
}

TEST(FrameEncoderTest, EachModeUsesItsQuality) {
  FrameEncoderOptions options;
  options.overview_jpeg_quality = 50;
  options.detail_jpeg_quality = 95;
  const FrameEncoder encoder(options);
  EXPECT_EQ(encoder.QualityFor(FrameMode::kOverview), 50);
  EXPECT_EQ(encoder.QualityFor(FrameMode::kDetail), 95);

  const Image image = MakeScene(320, 240, 3);
  std::string error;
  const auto overview = encoder.EncodeImage(image, FrameMode::kOverview, &error);
  const auto detail = encoder.EncodeImage(image, FrameMode::kDetail, &error);
  ASSERT_TRUE(overview && detail) << error;
  EXPECT_GT(detail->size(), overview->size());
  EXPECT_GT(cv::PSNR(DecodeToRgb(*detail), View(image)),
            cv::PSNR(DecodeToRgb(*overview), View(image)));
}

TEST(FrameEncoderTest, PngIsLossless) {
  for (int channels : {1, 3}) {
    Image image = MakeScene(97, 61, channels);  // odd sizes: no row padding assumed
    for (size_t i = 0; i < image.data.size(); i += 7) image.data[i] ^= 0x5a;  // fine detail
    std::string error;
    const std::optional<std::vector<uint8_t>> png = EncodePng(image, 1, &error);
    ASSERT_TRUE(png) << error;
    const cv::Mat decoded = DecodeToRgb(*png);
    ASSERT_EQ(decoded.channels(), channels);
    ASSERT_TRUE(decoded.isContinuous());
    const std::vector<uint8_t> pixels(decoded.data, decoded.data + decoded.total() * channels);
    EXPECT_EQ(pixels, image.data) << channels << " channels";
  }
  std::string error;
  EXPECT_FALSE(EncodePng(MakeScene(8, 8, 1), 10, &error));
  EXPECT_NE(error.find("compression level 10"), std::string::npos) << error;
}

TEST(FrameEncoderTest, BadInputIsAnErrorWithAReason) {
  const FrameEncoder encoder{FrameEncoderOptions()};
  std::string error;

  EXPECT_FALSE(encoder.EncodeImage(Image(), FrameMode::kOverview, &error));
  EXPECT_NE(error.find("empty"), std::string::npos) << error;

  Image two_channels = MakeScene(8, 8, 1);
  two_channels.channels = 2;
  two_channels.data.resize(two_channels.bytes());
  EXPECT_FALSE(encoder.EncodeImage(two_channels, FrameMode::kOverview, &error));
  EXPECT_NE(error.find("2 channels"), std::string::npos) << error;

  Image short_data = MakeScene(8, 8, 3);
  short_data.data.pop_back();
  EXPECT_FALSE(encoder.EncodeImage(short_data, FrameMode::kDetail, &error));
  EXPECT_NE(error.find("191 bytes, expected 192"), std::string::npos) << error;

  const Image image = MakeScene(16, 8, 3);
  FrameMetadata wrong = MetadataFor(image, FrameMode::kDetail);
  wrong.channels = 1;
  EXPECT_FALSE(encoder.Encode(image, wrong, &error));
  EXPECT_NE(error.find("frame 42"), std::string::npos) << error;
  EXPECT_NE(error.find("16x8x3 but its metadata says 16x8x1"), std::string::npos) << error;
}

TEST(FrameEncoderTest, InvalidOptionsThrowNamingTheOption) {
  FrameEncoderOptions options;
  options.detail_jpeg_quality = 101;
  EXPECT_NE(CheckFrameEncoderOptions(options).find("detail_jpeg_quality is 101"),
            std::string::npos);
  EXPECT_THROW(FrameEncoder{options}, std::invalid_argument);
  options = FrameEncoderOptions();
  options.overview_jpeg_quality = 0;
  EXPECT_THROW(FrameEncoder{options}, std::invalid_argument);
  EXPECT_EQ(CheckFrameEncoderOptions(FrameEncoderOptions()), "");
}

}  // namespace
}  // namespace kestrel::agent::camera
