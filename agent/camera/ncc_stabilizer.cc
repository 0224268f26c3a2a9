#include "agent/camera/ncc_stabilizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace kestrel::agent::camera {
namespace {

constexpr int kMaxPyramidLevels = 4;
// The coarsest template must keep this many pixels per axis to say anything about the view.
constexpr int kMinTemplatePx = 8;
// Re-centrings of a refinement whose peak lands on its window's edge (the coarse estimate was off
// by more than refine_radius_px).
constexpr int kMaxRecentrings = 3;

// Search radius at a pyramid level: the full-resolution radius scaled down, plus one pixel at the
// reduced levels for the rounding of pyrDown's odd sizes.
int RadiusAtLevel(int max_shift_px, int level) {
  if (level == 0) return max_shift_px;
  const int scale = 1 << level;
  return (max_shift_px + scale - 1) / scale + 1;
}

int LevelSize(int size_px, int level) {
  for (int l = 0; l < level; ++l) size_px = (size_px + 1) / 2;  // pyrDown's rounding
  return size_px;
}

// The best match of the new frame's template over the displacements
// [lo, hi] per axis in prev: a displacement r means cur(y) ≈ prev(y + r).
struct Match {
  int x = 0;  // displacement of the best match
  int y = 0;
  double score = -1;
  cv::Mat surface;  // scores, row (r_y - lo_y), column (r_x - lo_x)
  cv::Point lo;
  cv::Point hi;
};

void FindPeak(Match* match) {
  double max_score = 0;
  cv::Point max_loc;
  cv::minMaxLoc(match->surface, nullptr, &max_score, nullptr, &max_loc);
  match->x = match->lo.x + max_loc.x;
  match->y = match->lo.y + max_loc.y;
  match->score = max_score;
}

// The template (a rectangle of the new frame) and the displacements [lo, hi] searched at one
// pyramid level: every displacement keeps the template's match inside the predecessor.
struct SearchWindow {
  cv::Rect templ;
  cv::Point lo;
  cv::Point hi;
};

// The window for displacements within radius of expected on frames of size; false when the frames
// overlap too little for a template of kMinTemplatePx per axis.
bool WindowAt(cv::Size size, cv::Point expected, int radius, SearchWindow* window) {
  window->lo = {expected.x - radius, expected.y - radius};
  window->hi = {expected.x + radius, expected.y + radius};
  // prev(y + r) must exist for every r in [lo, hi]: y in [-lo, size - 1 - hi].
  const int x0 = std::max(0, -window->lo.x), x1 = std::min(size.width, size.width - window->hi.x);
  const int y0 = std::max(0, -window->lo.y), y1 = std::min(size.height, size.height - window->hi.y);
  window->templ = cv::Rect(x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0));
  return window->templ.width >= kMinTemplatePx && window->templ.height >= kMinTemplatePx;
}

// The exhaustive search: cv::matchTemplate goes through the DFT, which pays off for many
// displacements on a small (coarse) image.
void SearchAll(const cv::Mat& prev, const cv::Mat& cur, const SearchWindow& window, Match* match) {
  const cv::Rect& t = window.templ;
  const cv::Rect searched(t.x + window.lo.x, t.y + window.lo.y, t.width + window.hi.x - window.lo.x,
                          t.height + window.hi.y - window.lo.y);
  cv::matchTemplate(prev(searched), cur(t), match->surface, cv::TM_CCOEFF_NORMED);
  match->lo = window.lo;
  match->hi = window.hi;
  FindPeak(match);
}

// Adds Σ t·w, Σ w and Σ w² over n pixels of one row. 32-bit lanes hold a row of up to 260k pixels.
inline void AddRowSums(const uint8_t* t, const uint8_t* w, int n, uint64_t* sum_tw, uint64_t* sum_w,
                       uint64_t* sum_ww) {
  int x = 0;
  uint32_t tw = 0, sw = 0, ww = 0;
#if CV_SIMD128
  // OpenCV's universal intrinsics: SSE2 here, NEON on the board.
  const cv::v_uint8x16 ones = cv::v_setall_u8(1);
  cv::v_uint32x4 acc_tw = cv::v_setzero_u32(), acc_w = cv::v_setzero_u32(),
                 acc_ww = cv::v_setzero_u32();
  for (; x + 16 <= n; x += 16) {
    const cv::v_uint8x16 vt = cv::v_load(t + x);
    const cv::v_uint8x16 vw = cv::v_load(w + x);
    acc_tw = cv::v_dotprod_expand(vt, vw, acc_tw);
    acc_w = cv::v_dotprod_expand(vw, ones, acc_w);
    acc_ww = cv::v_dotprod_expand(vw, vw, acc_ww);
  }
  tw = cv::v_reduce_sum(acc_tw);
  sw = cv::v_reduce_sum(acc_w);
  ww = cv::v_reduce_sum(acc_ww);
#endif
  for (; x < n; ++x) {
    tw += static_cast<uint32_t>(t[x]) * w[x];
    sw += w[x];
    ww += static_cast<uint32_t>(w[x]) * w[x];
  }
  *sum_tw += tw;
  *sum_w += sw;
  *sum_ww += ww;
}

// The same score (TM_CCOEFF_NORMED) for a few displacements around an estimate, directly from the
// sums: the DFT would cost about 10 ms for a 3x3 window at full resolution, this 0.3 ms.
void SearchAround(const cv::Mat& prev, const cv::Mat& cur, const cv::Rect& templ, cv::Point lo,
                  cv::Point hi, Match* match) {
  const int width = templ.width;
  const int height = templ.height;
  const double n = static_cast<double>(width) * height;
  uint64_t sum_t = 0, sum_tt = 0, unused = 0;
  for (int y = 0; y < height; ++y) {
    const uint8_t* t = cur.ptr<uint8_t>(templ.y + y) + templ.x;
    AddRowSums(t, t, width, &sum_tt, &sum_t, &unused);
  }
  const double var_t = sum_tt - static_cast<double>(sum_t) * sum_t / n;  // n times the variance
  match->surface.create(hi.y - lo.y + 1, hi.x - lo.x + 1, CV_32F);
  for (int dy = lo.y; dy <= hi.y; ++dy) {
    for (int dx = lo.x; dx <= hi.x; ++dx) {
      uint64_t sum_tw = 0, sum_w = 0, sum_ww = 0;
      for (int y = 0; y < height; ++y) {
        AddRowSums(cur.ptr<uint8_t>(templ.y + y) + templ.x,
                   prev.ptr<uint8_t>(templ.y + dy + y) + templ.x + dx, width, &sum_tw, &sum_w,
                   &sum_ww);
      }
      const double var_w = sum_ww - static_cast<double>(sum_w) * sum_w / n;
      const double cov = sum_tw - static_cast<double>(sum_t) * sum_w / n;
      // A flat window or template correlates with nothing.
      const double score = var_t > 0 && var_w > 0 ? cov / std::sqrt(var_t * var_w) : 0.0;
      match->surface.at<float>(dy - lo.y, dx - lo.x) = static_cast<float>(score);
    }
  }
  match->lo = lo;
  match->hi = hi;
  FindPeak(match);
}

// The offset (-0.5..0.5) of the maximum of the parabola through three scores around a peak.
double ParabolaPeakOffset(double before, double at, double after) {
  const double curvature = before - 2 * at + after;
  if (!(curvature < 0)) return 0;  // flat or not a maximum: keep the whole-pixel peak
  return std::clamp(0.5 * (before - after) / curvature, -0.5, 0.5);
}

}  // namespace

const char* StabilizationResetName(StabilizationReset reset) {
  switch (reset) {
    case StabilizationReset::kNone:
      return "none";
    case StabilizationReset::kFirstFrame:
      return "first_frame";
    case StabilizationReset::kRequested:
      return "requested";
    case StabilizationReset::kFormatChanged:
      return "format_changed";
    case StabilizationReset::kLowScore:
      return "low_score";
    case StabilizationReset::kShiftOutOfRange:
      return "shift_out_of_range";
    case StabilizationReset::kFeatureless:
      return "featureless";
  }
  return "unknown";
}

std::string ValidateNccStabilizerOptions(const NccStabilizerOptions& o, const std::string& where) {
  std::ostringstream error;
  if (!(o.match_threshold > -1 && o.match_threshold < 1)) {
    error << where << ": match_threshold " << o.match_threshold << " must lie in (-1, 1)";
  } else if (o.border_px < 0) {
    error << where << ": border_px " << o.border_px << " must be >= 0";
  } else if (o.max_shift_px < 1) {
    error << where << ": max_shift_px " << o.max_shift_px << " must be >= 1";
  } else if (o.pyramid_levels < 0 || o.pyramid_levels > kMaxPyramidLevels) {
    error << where << ": pyramid_levels " << o.pyramid_levels << " must lie in [0, "
          << kMaxPyramidLevels << "]";
  } else if (o.refine_radius_px < 1) {
    error << where << ": refine_radius_px " << o.refine_radius_px
          << " must be >= 1 (a level halves the resolution, so its estimate is off by one)";
  } else if (!(o.min_template_stddev >= 0) || !std::isfinite(o.min_template_stddev)) {
    error << where << ": min_template_stddev " << o.min_template_stddev << " must be >= 0";
  } else if (o.interpolation != ShiftInterpolation::kNearestPixel &&
             o.interpolation != ShiftInterpolation::kBilinear) {
    error << where << ": unknown interpolation " << static_cast<int>(o.interpolation);
  }
  return error.str();
}

struct NccStabilizer::Impl {
  // Gray pyramids, level 0 full resolution: the predecessor's (raw, unshifted) and the new one's.
  cv::Mat previous[kMaxPyramidLevels + 1];
  cv::Mat current[kMaxPyramidLevels + 1];
  bool have_previous = false;
  bool reset_requested = false;
  int previous_width = 0;
  int previous_height = 0;
  int previous_channels = 0;
  Match match;
};

NccStabilizer::NccStabilizer(const NccStabilizerOptions& options)
    : options_(options), impl_(std::make_unique<Impl>()) {
  const std::string error = ValidateNccStabilizerOptions(options_);
  if (!error.empty()) throw std::invalid_argument(error);
}

NccStabilizer::~NccStabilizer() = default;

void NccStabilizer::Reset() {
  impl_->have_previous = false;
  impl_->reset_requested = true;
  total_shift_x_px_ = 0;
  total_shift_y_px_ = 0;
}

StabilizedFrame NccStabilizer::Stabilize(const Image& detail) {
  StabilizedFrame out;
  Stabilize(detail, &out);
  return out;
}

void NccStabilizer::Stabilize(const Image& detail, StabilizedFrame* result) {
  Stabilize(detail, StabilizationHint{}, result);
}

void NccStabilizer::Stabilize(const Image& detail, const StabilizationHint& hint,
                              StabilizedFrame* result) {
  StabilizedFrame& out = *result;
  out.error.clear();
  out.shift_x_px = out.shift_y_px = 0;
  out.estimated_shift_x_px = out.estimated_shift_y_px = 0;
  out.score = std::numeric_limits<double>::quiet_NaN();
  out.reset = false;
  out.reset_reason = StabilizationReset::kNone;
  out.located = false;
  const int levels = options_.pyramid_levels;
  const int border = options_.border_px;
  const int radius = options_.max_shift_px;
  {
    std::ostringstream error;
    if (detail.empty()) {
      error << "NccStabilizer::Stabilize: empty detail image (" << detail.width << "x"
            << detail.height << ")";
    } else if (detail.channels != 1 && detail.channels != 3) {
      error << "NccStabilizer::Stabilize: detail image has " << detail.channels
            << " channels; 1 (gray) or 3 (RGB) expected";
    } else if (detail.data.size() != detail.bytes()) {
      error << "NccStabilizer::Stabilize: detail image " << detail.width << "x" << detail.height
            << "x" << detail.channels << " holds " << detail.data.size() << " bytes, "
            << detail.bytes() << " expected";
    } else if (detail.width <= 2 * border || detail.height <= 2 * border) {
      error << "NccStabilizer::Stabilize: detail image " << detail.width << "x" << detail.height
            << " leaves nothing inside the " << border << " px border";
    } else {
      const int coarse_radius = RadiusAtLevel(radius, levels);
      const int coarse_w = LevelSize(detail.width, levels) - 2 * coarse_radius;
      const int coarse_h = LevelSize(detail.height, levels) - 2 * coarse_radius;
      if (coarse_w < kMinTemplatePx || coarse_h < kMinTemplatePx) {
        error << "NccStabilizer::Stabilize: detail image " << detail.width << "x" << detail.height
              << " too small for a " << radius << " px search at pyramid level " << levels
              << " (template " << coarse_w << "x" << coarse_h << ", at least " << kMinTemplatePx
              << " px per axis needed)";
      }
    }
    out.error = error.str();
    if (!out.ok()) {
      out.image = Image{};
      ++counters_.rejected;
      return;
    }
  }

  // The caller's buffer is only read; the gray copy becomes the next frame's predecessor.
  const int type = detail.channels == 3 ? CV_8UC3 : CV_8UC1;
  const cv::Mat input(detail.height, detail.width, type, const_cast<uint8_t*>(detail.data.data()));
  Impl& s = *impl_;
  if (detail.channels == 3) {
    cv::cvtColor(input, s.current[0], cv::COLOR_RGB2GRAY);
  } else {
    input.copyTo(s.current[0]);
  }
  for (int l = 1; l <= levels; ++l) cv::pyrDown(s.current[l - 1], s.current[l]);

  const double kNoScore = std::numeric_limits<double>::quiet_NaN();
  StabilizationReset reason = StabilizationReset::kNone;
  double score = kNoScore;
  double relative_x_px = 0;
  double relative_y_px = 0;
  if (hint.located) {
    // Placed below, where the caller found the content.
  } else if (!s.have_previous) {
    reason = s.reset_requested ? StabilizationReset::kRequested : StabilizationReset::kFirstFrame;
  } else if (detail.width != s.previous_width || detail.height != s.previous_height ||
             detail.channels != s.previous_channels) {
    reason = StabilizationReset::kFormatChanged;
  } else {
    const cv::Point expected(hint.expected_motion_x_px, hint.expected_motion_y_px);
    // The expected displacement at a level, rounded like the level's coordinates.
    auto expected_at = [&](int level) {
      const double scale = 1.0 / (1 << level);
      return cv::Point(static_cast<int>(std::lround(expected.x * scale)),
                       static_cast<int>(std::lround(expected.y * scale)));
    };
    const cv::Mat& coarse = s.current[levels];
    SearchWindow window;
    if (!WindowAt(coarse.size(), expected_at(levels), RadiusAtLevel(radius, levels), &window)) {
      reason = StabilizationReset::kShiftOutOfRange;  // the AOI moved past the frames' overlap
    } else {
      cv::Scalar mean, stddev;
      cv::meanStdDev(coarse(window.templ), mean, stddev);
      if (stddev[0] < options_.min_template_stddev) reason = StabilizationReset::kFeatureless;
    }
    bool searched = false;
    if (reason == StabilizationReset::kNone) {
      Match& m = s.match;
      SearchAll(s.previous[levels], coarse, window, &m);
      searched = true;
      for (int l = levels - 1; l >= 0 && searched; --l) {
        if (!WindowAt(s.current[l].size(), expected_at(l), RadiusAtLevel(radius, l), &window)) {
          searched = false;
          break;
        }
        // Doubling the coarser estimate can overshoot this level's range by the rounding pixels.
        cv::Point center(std::clamp(2 * m.x, window.lo.x, window.hi.x),
                         std::clamp(2 * m.y, window.lo.y, window.hi.y));
        for (int attempt = 0; attempt <= kMaxRecentrings; ++attempt) {
          const cv::Point lo(std::max(center.x - options_.refine_radius_px, window.lo.x),
                             std::max(center.y - options_.refine_radius_px, window.lo.y));
          const cv::Point hi(std::min(center.x + options_.refine_radius_px, window.hi.x),
                             std::min(center.y + options_.refine_radius_px, window.hi.y));
          SearchAround(s.previous[l], s.current[l], window.templ, lo, hi, &m);
          // A peak on the window's edge inside the search range may not be the maximum.
          const bool edge_x =
              (m.x == lo.x && lo.x > window.lo.x) || (m.x == hi.x && hi.x < window.hi.x);
          const bool edge_y =
              (m.y == lo.y && lo.y > window.lo.y) || (m.y == hi.y && hi.y < window.hi.y);
          if (!edge_x && !edge_y) break;
          center = {m.x, m.y};
        }
      }
      if (!searched) reason = StabilizationReset::kShiftOutOfRange;
    }
    if (searched) {
      const Match& m = s.match;
      score = m.score;
      relative_x_px = m.x;
      relative_y_px = m.y;
      if (!(m.score > options_.match_threshold)) {
        reason = StabilizationReset::kLowScore;
      } else if (std::abs(m.x - expected.x) >= radius || std::abs(m.y - expected.y) >= radius) {
        // At the search limit the true displacement may lie beyond it.
        reason = StabilizationReset::kShiftOutOfRange;
      } else if (options_.subpixel_peak) {
        const cv::Mat& surface = m.surface;
        const int col = m.x - m.lo.x;
        const int row = m.y - m.lo.y;
        if (col > 0 && col + 1 < surface.cols) {
          relative_x_px +=
              ParabolaPeakOffset(surface.at<float>(row, col - 1), surface.at<float>(row, col),
                                 surface.at<float>(row, col + 1));
        }
        if (row > 0 && row + 1 < surface.rows) {
          relative_y_px +=
              ParabolaPeakOffset(surface.at<float>(row - 1, col), surface.at<float>(row, col),
                                 surface.at<float>(row + 1, col));
        }
      }
    }
  }

  // Matching the raw predecessor found cur(y) ≈ prev(y + r); the predecessor was shown shifted by
  // its total shift p, so this frame aligns with it when shifted by p + r.
  double shift_x_px = 0;
  double shift_y_px = 0;
  if (reason == StabilizationReset::kNone && !hint.located) {
    shift_x_px = total_shift_x_px_ + relative_x_px;
    shift_y_px = total_shift_y_px_ + relative_y_px;
    if (std::abs(shift_x_px) > border || std::abs(shift_y_px) > border) {
      reason = StabilizationReset::kShiftOutOfRange;  // the crop could no longer hide it
    }
  }
  if (reason != StabilizationReset::kNone || hint.located) {
    // A restart places the frame where the caller asks (the paper: as it is), inside the border;
    // so does a frame the caller located.
    shift_x_px = std::clamp(hint.restart_shift_x_px, -static_cast<double>(border),
                            static_cast<double>(border));
    shift_y_px = std::clamp(hint.restart_shift_y_px, -static_cast<double>(border),
                            static_cast<double>(border));
    if (!std::isfinite(shift_x_px) || !std::isfinite(shift_y_px)) shift_x_px = shift_y_px = 0;
  }

  out.score = score;
  out.reset = reason != StabilizationReset::kNone;
  out.reset_reason = reason;
  out.located = hint.located;
  out.estimated_shift_x_px = shift_x_px;
  out.estimated_shift_y_px = shift_y_px;
  Image& image = out.image;
  image.width = detail.width - 2 * border;
  image.height = detail.height - 2 * border;
  image.channels = detail.channels;
  image.data.resize(image.bytes());  // keeps the capacity of a reused result
  cv::Mat cropped(image.height, image.width, type, image.data.data());
  if (options_.interpolation == ShiftInterpolation::kBilinear) {
    // output(u) = input(u + border - shift); |shift| <= border keeps every sample inside.
    const cv::Matx23d input_from_output(1, 0, border - shift_x_px, 0, 1, border - shift_y_px);
    cv::warpAffine(input, cropped, input_from_output, cropped.size(),
                   cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
    out.shift_x_px = shift_x_px;
    out.shift_y_px = shift_y_px;
  } else {
    const int whole_x = static_cast<int>(std::lround(shift_x_px));
    const int whole_y = static_cast<int>(std::lround(shift_y_px));
    input(cv::Rect(border - whole_x, border - whole_y, image.width, image.height)).copyTo(cropped);
    out.shift_x_px = whole_x;
    out.shift_y_px = whole_y;
  }

  std::swap(s.previous, s.current);
  s.have_previous = true;
  s.reset_requested = false;
  s.previous_width = detail.width;
  s.previous_height = detail.height;
  s.previous_channels = detail.channels;
  total_shift_x_px_ = shift_x_px;
  total_shift_y_px_ = shift_y_px;
  ++counters_.frames;
  if (out.reset) ++counters_.resets;
}

}  // namespace kestrel::agent::camera
