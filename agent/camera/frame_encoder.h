#pragma once
// JPEG encoding of the frames streamed to the operator (single-camera-interleaved-inspection.md,
// §2.2: a standard codec, because the board has no power to spare for a special one). Overviews and
// details get their own quality: overviews are many and small, details are the inspection product.
// Passive and clock-free: whoever wants the encode time measures around Encode().

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "agent/camera/camera_frame.h"
#include "agent/camera/frame_metadata.h"

namespace kestrel::agent::camera {

struct FrameEncoderOptions {
  int overview_jpeg_quality = 80;  // libjpeg quality, 1..100
  int detail_jpeg_quality = 90;
};

// Returns an empty string when options are usable, else what is wrong.
std::string CheckFrameEncoderOptions(const FrameEncoderOptions& options);

// Returns an empty string when image is a well-formed 8-bit image the encoders take (non-empty,
// 1 or 3 channels, width × height × channels bytes of data), else what is wrong.
std::string CheckImage(const Image& image);

// Returns an empty string when image is well-formed and has the size and channels metadata
// announces, else what is wrong.
std::string CheckImageMatches(const Image& image, const FrameMetadata& metadata);

// Returns the lossless PNG bytes of image (gray, or RGB stored as RGB) at zlib compression_level
// 0..9; on bad input or an encoder failure returns nothing and sets *error.
std::optional<std::vector<uint8_t>> EncodePng(const Image& image, int compression_level,
                                              std::string* error);

// Encodes 8-bit gray or RGB images (camera::Image) to baseline JPEG with cv::imencode. Stateless
// after construction, so one instance may be shared by threads.
class FrameEncoder {
 public:
  // Keeps a copy of options; throws std::invalid_argument with CheckFrameEncoderOptions' message
  // when they are invalid.
  explicit FrameEncoder(const FrameEncoderOptions& options);

  const FrameEncoderOptions& options() const { return options_; }

  // Returns the JPEG quality used for frames of mode.
  int QualityFor(FrameMode mode) const;

  // Returns the JPEG bytes of image at the quality of mode; on bad input (empty image, channels
  // other than 1 or 3, data size not width × height × channels) or an encoder failure returns
  // nothing and sets *error to what was wrong.
  std::optional<std::vector<uint8_t>> EncodeImage(const Image& image, FrameMode mode,
                                                  std::string* error) const;

  // Returns metadata with image encoded at the quality of metadata.mode; fails like EncodeImage,
  // and also when the image size or channels differ from the metadata's.
  std::optional<EncodedFrame> Encode(const Image& image, const FrameMetadata& metadata,
                                     std::string* error) const;

 private:
  const FrameEncoderOptions options_;
};

}  // namespace kestrel::agent::camera
