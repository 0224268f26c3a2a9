#include "agent/camera/camera_frame.h"

namespace kestrel::agent::camera {

int BytesPerPixel(PixelFormat format) { return format == PixelFormat::kRgb8 ? 3 : 1; }

const char* PixelFormatName(PixelFormat format) {
  switch (format) {
    case PixelFormat::kMono8:
      return "Mono8";
    case PixelFormat::kBayerRG8:
      return "BayerRG8";
    case PixelFormat::kRgb8:
      return "RGB8";
  }
  return "unknown";
}

const char* FrameModeName(FrameMode mode) {
  return mode == FrameMode::kDetail ? "detail" : "overview";
}

}  // namespace kestrel::agent::camera
