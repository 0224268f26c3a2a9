#include "agent/camera/frame_processing.h"

#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <utility>
#include <vector>

namespace kestrel::agent::camera {
namespace {

std::string Size(int width, int height) {
  return std::to_string(width) + " x " + std::to_string(height);
}

// Returns an empty string when the frame's buffer is what its settings say (readout size, one
// byte per pixel), else what differs; what names the image being made.
std::string CheckRaw(const CameraFrame& frame, const char* what) {
  const geometry::SensorReadout& r = frame.settings.readout;
  const Image& raw = frame.raw;
  if (raw.width != r.readout_width_px() || raw.height != r.readout_height_px()) {
    return std::string(what) + ": frame " + std::to_string(frame.frame_id) + " is " +
           Size(raw.width, raw.height) + " pixels but its readout is " +
           Size(r.readout_width_px(), r.readout_height_px());
  }
  if (raw.channels != 1) {
    return std::string(what) + ": frame " + std::to_string(frame.frame_id) + " has " +
           std::to_string(raw.channels) + " channels, " + PixelFormatName(frame.settings.format) +
           " has 1";
  }
  if (raw.data.size() != raw.bytes()) {
    return std::string(what) + ": frame " + std::to_string(frame.frame_id) + " holds " +
           std::to_string(raw.data.size()) + " bytes, " + Size(raw.width, raw.height) + " needs " +
           std::to_string(raw.bytes());
  }
  return "";
}

// Wraps the raw frame without copying (OpenCV only reads it).
cv::Mat Wrap(const Image& image) {
  return cv::Mat(image.height, image.width, CV_8UC(image.channels),
                 const_cast<uint8_t*>(image.data.data()));
}

// Runs op into a Mat over a buffer of width × height × channels and moves it to *out.
template <typename Op>
std::string RunInto(int width, int height, int channels, const char* what, Image* out, Op op) {
  const size_t old_size = out->data.size();
  std::vector<uint8_t> buffer = std::move(out->data);
  buffer.resize(static_cast<size_t>(width) * height * channels);
  cv::Mat dst(height, width, CV_8UC(channels), buffer.data());
  try {
    op(dst);
  } catch (const cv::Exception& e) {
    buffer.resize(old_size);
    out->data = std::move(buffer);
    return std::string(what) + ": OpenCV failed: " + e.what();
  }
  // OpenCV keeps a preallocated destination of the right size and type; copy if it did not.
  if (dst.data != buffer.data()) std::memcpy(buffer.data(), dst.data, buffer.size());
  out->width = width;
  out->height = height;
  out->channels = channels;
  out->data = std::move(buffer);
  return "";
}

}  // namespace

std::string MakeOverviewImage(const CameraFrame& frame, Image* out) {
  const CameraSettings& s = frame.settings;
  if (s.format != PixelFormat::kMono8) {
    return std::string("overview: frame ") + std::to_string(frame.frame_id) + " is " +
           PixelFormatName(s.format) + ", an overview is Mono8";
  }
  if (s.readout.binning_h != 4 || s.readout.binning_v != 4) {
    return "overview: frame " + std::to_string(frame.frame_id) + " is binned " +
           Size(s.readout.binning_h, s.readout.binning_v) + ", an overview is binned 4 x 4";
  }
  if (s.readout.readout_width_px() != 2 * kOverviewImageWidthPx ||
      s.readout.readout_height_px() != 2 * kOverviewImageHeightPx) {
    return "overview: frame " + std::to_string(frame.frame_id) + " reads out " +
           Size(s.readout.readout_width_px(), s.readout.readout_height_px()) +
           " pixels, an overview reads out " +
           Size(2 * kOverviewImageWidthPx, 2 * kOverviewImageHeightPx);
  }
  if (std::string e = CheckRaw(frame, "overview"); !e.empty()) return e;
  const cv::Mat src = Wrap(frame.raw);
  return RunInto(kOverviewImageWidthPx, kOverviewImageHeightPx, 1, "overview", out,
                 [&](cv::Mat& dst) {
                   cv::pyrDown(src, dst, cv::Size(kOverviewImageWidthPx, kOverviewImageHeightPx));
                 });
}

std::string MakeDetailImage(const CameraFrame& frame, Image* out) {
  const CameraSettings& s = frame.settings;
  if (s.format != PixelFormat::kBayerRG8) {
    return std::string("detail: frame ") + std::to_string(frame.frame_id) + " is " +
           PixelFormatName(s.format) + ", a detail is BayerRG8";
  }
  if (s.readout.binning_h != 1 || s.readout.binning_v != 1) {
    return "detail: frame " + std::to_string(frame.frame_id) + " is binned " +
           Size(s.readout.binning_h, s.readout.binning_v) + ", a detail is at full resolution";
  }
  if (std::string e = CheckRaw(frame, "detail"); !e.empty()) return e;
  if (frame.raw.width < 2 || frame.raw.height < 2) {
    return "detail: frame " + std::to_string(frame.frame_id) + " is " +
           Size(frame.raw.width, frame.raw.height) + ", smaller than one 2 x 2 Bayer cell";
  }
  const cv::Mat src = Wrap(frame.raw);
  // OpenCV names a mosaic by the second row's second and third pixels: GenICam's BayerRG8 (R G on
  // the first row, G B on the second) is OpenCV's BayerBG (checked in frame_processing_test).
  return RunInto(frame.raw.width, frame.raw.height, 3, "detail", out,
                 [&](cv::Mat& dst) { cv::cvtColor(src, dst, cv::COLOR_BayerBG2RGB); });
}

}  // namespace kestrel::agent::camera
