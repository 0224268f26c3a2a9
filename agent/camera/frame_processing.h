#pragma once
// The overview and detail images made from the camera's frames
// (single-camera-interleaved-inspection.md, sections 3.2 and 4): the overview is the 4× binned
// gray frame reduced once more by a 2× Gaussian pyramid, the detail the AOI demosaiced to colour at
// full resolution. OpenCV stays inside the .cc.

#include <string>

#include "agent/camera/camera_frame.h"

namespace kestrel::agent::camera {

// The overview image of section 4: 3840 × 2720 sensor pixels, binned 4× and pyramid-reduced 2×.
constexpr int kOverviewImageWidthPx = 480;
constexpr int kOverviewImageHeightPx = 340;

// Writes the 480 × 340 gray overview made from frame (Mono8, binned 4 × 4 to 960 × 680) by one
// level of a Gaussian pyramid (section 4: "4× binning and 2× Gaussian pyramid down-sampling") into
// out, reusing its buffer. Returns an empty string, or what is wrong with the frame (then out keeps
// its size).
std::string MakeOverviewImage(const CameraFrame& frame, Image* out);

// Writes the RGB detail made from frame (a BayerRG8 AOI at full resolution, no binning) into out,
// same size, demosaiced bilinearly, reusing its buffer. The mosaic's first row is R G R G (GenICam
// BayerRG8). Returns an empty string, or what is wrong with the frame (then out keeps its size).
std::string MakeDetailImage(const CameraFrame& frame, Image* out);

}  // namespace kestrel::agent::camera
