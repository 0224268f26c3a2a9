#pragma once
// What the camera pipeline passes between its stages (single-camera-interleaved-inspection.md):
// the settings a frame is taken with, the raw frame off the camera, and 8-bit images.

#include <cstdint>
#include <string>
#include <vector>

#include "shared/geometry/pinhole_camera.h"
#include "shared/time/time.h"

namespace kestrel::agent::camera {

// The pixel formats the pipeline reads (the UI-1490SE's, through GenICam).
enum class PixelFormat : uint8_t { kMono8 = 0, kBayerRG8 = 1, kRgb8 = 2 };

// Returns 1 for Mono8 and BayerRG8, 3 for RGB8.
int BytesPerPixel(PixelFormat format);
// Returns the GenICam name: "Mono8", "BayerRG8", "RGB8".
const char* PixelFormatName(PixelFormat format);

// The paper's two camera modes.
enum class FrameMode : uint8_t { kOverview = 0, kDetail = 1 };
const char* FrameModeName(FrameMode mode);

// One frame's sensor settings: the AOI (sensor pixels) and binning, the format, exposure, gain.
struct CameraSettings {
  geometry::SensorReadout readout{0, 0, 3840, 2748, 1, 1};
  PixelFormat format = PixelFormat::kMono8;
  double exposure_us = 10000;
  double gain_db = 0;

  bool operator==(const CameraSettings& o) const {
    return readout == o.readout && format == o.format && exposure_us == o.exposure_us &&
           gain_db == o.gain_db;
  }
  bool operator!=(const CameraSettings& o) const { return !(*this == o); }
};

// An 8-bit image, rows top to bottom, channels interleaved (1: gray, 3: RGB).
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<uint8_t> data;  // width * height * channels bytes

  bool empty() const { return width <= 0 || height <= 0; }
  size_t bytes() const { return static_cast<size_t>(width) * height * channels; }
};

// A frame as the camera delivered it: readout width × height pixels in settings.format.
struct CameraFrame {
  uint64_t frame_id = 0;  // the camera's, increasing
  Time capture_time{};    // exposure start on the camera's clock (the twin: sim time)
  CameraSettings settings;
  Image raw;  // channels = BytesPerPixel(settings.format); Bayer stays one channel
};

}  // namespace kestrel::agent::camera
