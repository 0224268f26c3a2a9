#pragma once
// Correlation-based stabilization of the detail stream (single-camera-interleaved-inspection.md,
// section 3.5 "Image Stabilization", parameters in section 4: m_thresh = 0.95, b = 40 px).

#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "agent/camera/camera_frame.h"

namespace kestrel::agent::camera {

// How the sub-pixel shift is applied to the output image.
enum class ShiftInterpolation : uint8_t {
  // Shift by the nearest whole pixel: the inspector sees the camera's own pixels, unresampled
  // (a hairline crack is not blurred); the residual is within half a pixel per axis.
  kNearestPixel = 0,
  // Shift by the sub-pixel offset with bilinear interpolation: steadier, slightly softer.
  kBilinear = 1,
};

struct NccStabilizerOptions {
  // The paper's m_thresh: a best match scoring at or below it means the view changed too much to
  // shift (large viewpoint change, new AOI), so the frame restarts the stabilization as it is.
  double match_threshold = 0.95;
  // The paper's b: cropped from every side of the output, which must hide any applied shift, so
  // an accumulated shift beyond it per axis also restarts.
  int border_px = 40;
  // Largest frame-to-frame displacement searched, per axis. The paper's 6.43 px RMS jitter gives
  // consecutive differences of about 6.4 px RMS per axis; 40 px (the border) is over 6 sigma.
  int max_shift_px = 40;
  // The search runs on the gray pyramid's level pyramid_levels (1/2^levels resolution, cheap on a
  // 1 GHz ARM board) and is refined level by level within refine_radius_px of the estimate.
  int pyramid_levels = 2;
  int refine_radius_px = 1;
  // Below this standard deviation (gray levels, on the coarsest level, where sensor noise is
  // mostly averaged out) the new frame's template is featureless: NCC is undefined on it (OpenCV
  // reports 1 everywhere), so the frame restarts instead of shifting.
  double min_template_stddev = 2.0;
  // Fit a parabola through the NCC peak and its neighbours at full resolution, per axis.
  bool subpixel_peak = true;
  ShiftInterpolation interpolation = ShiftInterpolation::kNearestPixel;
};

// Returns "" when the options are usable, else what is wrong, prefixed with `where`.
std::string ValidateNccStabilizerOptions(const NccStabilizerOptions& options,
                                         const std::string& where = "ncc_stabilizer");

// Why a frame was not shifted against its predecessor.
enum class StabilizationReset : uint8_t {
  kNone = 0,         // stabilized: shifted by the best match
  kFirstFrame,       // nothing to compare with yet
  kRequested,        // Reset() was called (e.g. the AOI tracker chose a new AOI)
  kFormatChanged,    // a different size or channel count than the predecessor (new AOI)
  kLowScore,         // best match at or below match_threshold: the view changed
  kShiftOutOfRange,  // the peak lies at the search limit or the total shift exceeds the border
  kFeatureless,      // the template has no texture to correlate
};
const char* StabilizationResetName(StabilizationReset reset);

// What the caller knows about a frame before it is stabilized.
struct StabilizationHint {
  // The displacement r (cur(y) ≈ prev(y + r), input pixels) the predecessor's content is expected
  // at: when the detail AOI moved on the sensor by d between the two frames, r = d. The search
  // covers max_shift_px around it, so an AOI move continues the stabilization instead of
  // restarting it; the total shift then includes the move, and the content stays put in the
  // output.
  int expected_motion_x_px = 0;
  int expected_motion_y_px = 0;
  // The shift a restart applies, clamped to the border: 0 (the paper) shows the frame as it is; a
  // tracked object's offset from the frame's centre puts the object in the output's centre.
  double restart_shift_x_px = 0;
  double restart_shift_y_px = 0;
  // The caller located the frame itself (DetailTargetLock found the object in it): no match is
  // searched, the frame is placed at the restart shift, and it is the next frame's predecessor
  // with that total shift. Not a restart.
  bool located = false;
};

// One stabilized detail frame.
struct StabilizedFrame {
  // Non-empty when the input was refused: then nothing else is set and the stabilizer's state is
  // as before the call.
  std::string error;
  // The shifted frame, cropped by border_px on every side; same channel count as the input.
  Image image;
  // The shift applied, in input pixels: output(u) = input(u + border - shift), so +x moves the
  // content right. Whole pixels under kNearestPixel; the hint's restart shift after a reset.
  double shift_x_px = 0;
  double shift_y_px = 0;
  // The sub-pixel shift that would align the frame (what kBilinear applies); the restart shift
  // after a reset.
  double estimated_shift_x_px = 0;
  double estimated_shift_y_px = 0;
  // NCC (TM_CCOEFF_NORMED, -1..1) of the best full-resolution match against the predecessor; NaN
  // when no match was computed (first frame, format change, featureless template, Reset()).
  double score = std::numeric_limits<double>::quiet_NaN();
  bool reset = false;
  StabilizationReset reset_reason = StabilizationReset::kNone;
  bool located = false;  // placed where the hint said (StabilizationHint::located)

  // True when the input was accepted.
  bool ok() const { return error.empty(); }
};

// Counters for the status command.
struct NccStabilizerCounters {
  uint64_t frames = 0;    // frames accepted
  uint64_t resets = 0;    // of which restarted (any reason)
  uint64_t rejected = 0;  // frames refused as bad input
};

// Stabilizes each detail frame against its stabilized predecessor by normalized cross-correlation
// (paper section 3.5): the central part of the new frame (inside max_shift_px) is matched, gray,
// coarse to fine, against the predecessor; the frame is shifted by the best match only when its
// score exceeds m_thresh, otherwise placed at its original position (a restart); the result is
// cropped by b. The stabilized predecessor is kept as the raw predecessor plus its total shift
// (matching one is matching the other): the same pixels without the uncovered border or any
// resampling, so interpolation errors do not compound from frame to frame. A total shift beyond
// b (intended motion) restarts too, as the crop could not hide it. Passive and thread-free.
class NccStabilizer {
 public:
  // Keeps a copy of options; throws std::invalid_argument when ValidateNccStabilizerOptions
  // complains.
  explicit NccStabilizer(const NccStabilizerOptions& options = {});
  ~NccStabilizer();
  NccStabilizer(const NccStabilizer&) = delete;
  NccStabilizer& operator=(const NccStabilizer&) = delete;

  // Returns detail (1 = gray or 3 = RGB channels) shifted onto its stabilized predecessor and
  // cropped, or a restart of it; returns only an error for an empty or inconsistent image or one
  // too small for the border and search range.
  StabilizedFrame Stabilize(const Image& detail);

  // Does the same into *result, reusing its image buffer (no allocation per frame in the loop).
  void Stabilize(const Image& detail, StabilizedFrame* result);
  // Does the same with what the caller knows of the frame (an AOI move, a target to centre).
  void Stabilize(const Image& detail, const StabilizationHint& hint, StabilizedFrame* result);

  // Forgets the predecessor, so the next frame restarts (call it when the AOI changes).
  void Reset();

  // The total shift of the last accepted frame, per axis, in input pixels (sub-pixel estimate).
  double total_shift_x_px() const { return total_shift_x_px_; }
  double total_shift_y_px() const { return total_shift_y_px_; }
  // The frames accepted, restarted and refused so far.
  const NccStabilizerCounters& counters() const { return counters_; }
  // The options it was built with.
  const NccStabilizerOptions& options() const { return options_; }

 private:
  struct Impl;

  const NccStabilizerOptions options_;
  std::unique_ptr<Impl> impl_;  // the OpenCV buffers stay out of this header
  double total_shift_x_px_ = 0;
  double total_shift_y_px_ = 0;
  NccStabilizerCounters counters_;
};

}  // namespace kestrel::agent::camera
