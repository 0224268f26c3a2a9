#include "agent/camera/frame_encoder.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace kestrel::agent::camera {
namespace {

std::string QualityProblem(const char* name, int quality) {
  if (quality >= 1 && quality <= 100) return "";
  return std::string("frame encoder: ") + name + " is " + std::to_string(quality) +
         ", must be in 1..100";
}

// Wraps image without copying; OpenCV wants BGR, so RGB is converted into a new buffer.
cv::Mat ToOpenCv(const Image& image) {
  cv::Mat view(image.height, image.width, CV_8UC(image.channels),
               const_cast<uint8_t*>(image.data.data()));
  if (image.channels == 1) return view;
  cv::Mat bgr;
  cv::cvtColor(view, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

std::optional<std::vector<uint8_t>> Imencode(const char* ext, const Image& image,
                                             const std::vector<int>& params, std::string* error) {
  const std::string problem = CheckImage(image);
  if (!problem.empty()) {
    *error = problem;
    return std::nullopt;
  }
  std::vector<uint8_t> bytes;
  try {
    if (!cv::imencode(ext, ToOpenCv(image), bytes, params)) {
      *error = std::string("cv::imencode(") + ext + ") failed for a " +
               std::to_string(image.width) + "x" + std::to_string(image.height) + "x" +
               std::to_string(image.channels) + " image";
      return std::nullopt;
    }
  } catch (const cv::Exception& e) {
    *error = std::string("cv::imencode(") + ext + ") threw: " + e.what();
    return std::nullopt;
  }
  return bytes;
}

}  // namespace

std::string CheckFrameEncoderOptions(const FrameEncoderOptions& options) {
  std::string problem = QualityProblem("overview_jpeg_quality", options.overview_jpeg_quality);
  if (problem.empty()) {
    problem = QualityProblem("detail_jpeg_quality", options.detail_jpeg_quality);
  }
  return problem;
}

std::string CheckImage(const Image& image) {
  const std::string size = std::to_string(image.width) + "x" + std::to_string(image.height) + "x" +
                           std::to_string(image.channels);
  if (image.empty()) return "image " + size + " is empty";
  if (image.channels != 1 && image.channels != 3) {
    return "image " + size + " has " + std::to_string(image.channels) +
           " channels; only 1 (gray) and 3 (RGB) are supported";
  }
  if (image.data.size() != image.bytes()) {
    return "image " + size + " holds " + std::to_string(image.data.size()) + " bytes, expected " +
           std::to_string(image.bytes());
  }
  return "";
}

std::string CheckImageMatches(const Image& image, const FrameMetadata& metadata) {
  const std::string problem = CheckImage(image);
  if (!problem.empty()) return problem;
  if (image.width != metadata.width_px || image.height != metadata.height_px ||
      image.channels != metadata.channels) {
    return "image is " + std::to_string(image.width) + "x" + std::to_string(image.height) + "x" +
           std::to_string(image.channels) + " but its metadata says " +
           std::to_string(metadata.width_px) + "x" + std::to_string(metadata.height_px) + "x" +
           std::to_string(metadata.channels);
  }
  return "";
}

std::optional<std::vector<uint8_t>> EncodePng(const Image& image, int compression_level,
                                              std::string* error) {
  if (compression_level < 0 || compression_level > 9) {
    *error = "PNG compression level " + std::to_string(compression_level) + " is not in 0..9";
    return std::nullopt;
  }
  return Imencode(".png", image, {cv::IMWRITE_PNG_COMPRESSION, compression_level}, error);
}

FrameEncoder::FrameEncoder(const FrameEncoderOptions& options) : options_(options) {
  const std::string problem = CheckFrameEncoderOptions(options);
  if (!problem.empty()) throw std::invalid_argument(problem);
}

int FrameEncoder::QualityFor(FrameMode mode) const {
  return mode == FrameMode::kDetail ? options_.detail_jpeg_quality : options_.overview_jpeg_quality;
}

std::optional<std::vector<uint8_t>> FrameEncoder::EncodeImage(const Image& image, FrameMode mode,
                                                              std::string* error) const {
  return Imencode(".jpg", image, {cv::IMWRITE_JPEG_QUALITY, QualityFor(mode)}, error);
}

std::optional<EncodedFrame> FrameEncoder::Encode(const Image& image, const FrameMetadata& metadata,
                                                 std::string* error) const {
  const std::string problem = CheckImageMatches(image, metadata);
  if (!problem.empty()) {
    *error = "frame " + std::to_string(metadata.frame_id) + ": " + problem;
    return std::nullopt;
  }
  std::optional<std::vector<uint8_t>> jpeg = EncodeImage(image, metadata.mode, error);
  if (!jpeg) {
    *error = "frame " + std::to_string(metadata.frame_id) + ": " + *error;
    return std::nullopt;
  }
  return EncodedFrame{metadata, std::move(*jpeg)};
}

}  // namespace kestrel::agent::camera
