#include "agent/camera/detail_target_lock.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

namespace kestrel::agent::camera {
namespace {

// The offset (-0.5..0.5) of the maximum of the parabola through three scores around a peak.
double ParabolaPeak(double before, double at, double after) {
  const double curvature = before - 2 * at + after;
  if (!(curvature < 0)) return 0;
  return std::clamp(0.5 * (before - after) / curvature, -0.5, 0.5);
}

// rect clipped to an image of size.
cv::Rect Clip(const cv::Rect& rect, const cv::Size& size) {
  return rect & cv::Rect(0, 0, size.width, size.height);
}

}  // namespace

std::string ValidateDetailTargetLockOptions(const DetailTargetLockOptions& o) {
  std::ostringstream error;
  if (o.pyramid_level < 0 || o.pyramid_level > 3) {
    error << "detail_target_lock: pyramid_level " << o.pyramid_level << " must lie in [0, 3]";
  } else if (o.patch_px < (16 << o.pyramid_level)) {
    error << "detail_target_lock: patch_px " << o.patch_px << " must be at least "
          << (16 << o.pyramid_level) << " (16 px at pyramid level " << o.pyramid_level << ")";
  } else if (o.search_radius_px < 1) {
    error << "detail_target_lock: search_radius_px " << o.search_radius_px << " must be >= 1";
  } else if (!(o.min_score > -1 && o.min_score < 1)) {
    error << "detail_target_lock: min_score " << o.min_score << " must lie in (-1, 1)";
  } else if (!(o.min_patch_stddev >= 0) || !std::isfinite(o.min_patch_stddev)) {
    error << "detail_target_lock: min_patch_stddev " << o.min_patch_stddev
          << " must be >= 0 and finite";
  } else if (!(o.max_correction_px > 0) || !std::isfinite(o.max_correction_px)) {
    error << "detail_target_lock: max_correction_px " << o.max_correction_px
          << " must be positive and finite";
  }
  return error.str();
}

struct DetailTargetLock::Impl {
  cv::Mat previous;  // the last detail's texture (see Locate), full resolution
  Eigen::Vector2d previous_object_px = Eigen::Vector2d::Zero();  // where the object was in it
  bool have_previous = false;
  cv::Mat gray, light, current, templ_small, window_small, surface;
};

DetailTargetLock::DetailTargetLock(const DetailTargetLockOptions& options)
    : options_(options), impl_(std::make_unique<Impl>()) {
  const std::string error = ValidateDetailTargetLockOptions(options_);
  if (!error.empty()) throw std::invalid_argument(error);
}

DetailTargetLock::~DetailTargetLock() = default;

void DetailTargetLock::Reset() {
  impl_->have_previous = false;
  correction_px_.reset();
}

TargetLocation DetailTargetLock::Locate(const Image& detail, const geometry::SensorReadout& aoi,
                                        const std::optional<Eigen::Vector2d>& geometric_px) {
  TargetLocation out;
  Impl& s = *impl_;
  if (detail.empty() || (detail.channels != 1 && detail.channels != 3) ||
      detail.data.size() != detail.bytes() || detail.width != aoi.width_px ||
      detail.height != aoi.height_px) {
    std::ostringstream reason;
    reason << "detail image " << detail.width << "x" << detail.height << "x" << detail.channels
           << " does not match its AOI " << aoi.width_px << "x" << aoi.height_px;
    out.unmatched_reason = reason.str();
    return out;
  }
  ++counters_.frames;
  const cv::Mat input(detail.height, detail.width, detail.channels == 3 ? CV_8UC3 : CV_8UC1,
                      const_cast<uint8_t*>(detail.data.data()));
  if (detail.channels == 3) {
    cv::cvtColor(input, s.gray, cv::COLOR_RGB2GRAY);
  } else {
    input.copyTo(s.gray);
  }
  // The wall's texture without the lamp's light, which moves with the camera: the gray image
  // minus its blur at a few times the texture's scale.
  cv::resize(s.gray, s.light, cv::Size(), 0.125, 0.125, cv::INTER_AREA);
  cv::GaussianBlur(s.light, s.light, cv::Size(0, 0), 12);
  cv::resize(s.light, s.light, s.gray.size(), 0, 0, cv::INTER_LINEAR);
  cv::subtract(s.gray, s.light, s.current, cv::noArray(), CV_16S);
  s.current.convertTo(s.current, CV_32F);
  if (!geometric_px || !geometric_px->allFinite()) {
    out.unmatched_reason = "no pose";
    s.have_previous = false;
    return out;
  }
  const Eigen::Vector2d offset(aoi.offset_x_px, aoi.offset_y_px);
  const Eigen::Vector2d predicted =
      *geometric_px + correction_px_.value_or(Eigen::Vector2d::Zero()) - offset;
  out.object_px = predicted;

  const int half = options_.patch_px / 2;
  const int scale = 1 << options_.pyramid_level;
  // The patch around the object in the previous detail, whole pixels; f is the object's
  // sub-pixel place in it.
  const cv::Rect templ_rect(static_cast<int>(std::floor(s.previous_object_px.x())) - half,
                            static_cast<int>(std::floor(s.previous_object_px.y())) - half,
                            options_.patch_px, options_.patch_px);
  if (!s.have_previous) {
    out.unmatched_reason = "first detail";
  } else if (s.previous.size() != s.current.size() ||
             Clip(templ_rect, s.previous.size()) != templ_rect) {
    out.unmatched_reason = "patch off the frame";
  } else {
    const cv::Mat templ = s.previous(templ_rect);
    cv::Scalar mean, stddev;
    cv::meanStdDev(templ, mean, stddev);
    // Where the patch's top-left corner is searched: around the prediction, on the frame.
    const Eigen::Vector2d f = s.previous_object_px - Eigen::Vector2d(templ_rect.x, templ_rect.y);
    const cv::Point expected(static_cast<int>(std::lround(predicted.x() - f.x())),
                             static_cast<int>(std::lround(predicted.y() - f.y())));
    const int r = options_.search_radius_px;
    const cv::Rect window = Clip(cv::Rect(expected.x - r, expected.y - r, options_.patch_px + 2 * r,
                                          options_.patch_px + 2 * r),
                                 s.current.size());
    if (stddev[0] < options_.min_patch_stddev) {
      out.unmatched_reason = "featureless";
    } else if (window.width < options_.patch_px + 2 * scale ||
               window.height < options_.patch_px + 2 * scale) {
      out.unmatched_reason = "patch off the frame";
    } else {
      // Coarse: the whole window at 1/scale resolution.
      cv::Point corner = window.tl();
      if (options_.pyramid_level > 0) {
        cv::resize(templ, s.templ_small, cv::Size(), 1.0 / scale, 1.0 / scale, cv::INTER_AREA);
        cv::resize(s.current(window), s.window_small, cv::Size(), 1.0 / scale, 1.0 / scale,
                   cv::INTER_AREA);
        cv::matchTemplate(s.window_small, s.templ_small, s.surface, cv::TM_CCOEFF_NORMED);
        cv::Point peak;
        cv::minMaxLoc(s.surface, nullptr, nullptr, nullptr, &peak);
        corner = window.tl() + peak * scale;
      }
      // Fine: full resolution within a coarse pixel of the coarse peak (the whole window when no
      // pyramid is used).
      const int margin = options_.pyramid_level > 0 ? scale : r;
      const cv::Rect fine =
          Clip(cv::Rect(corner.x - margin, corner.y - margin, options_.patch_px + 2 * margin,
                        options_.patch_px + 2 * margin),
               s.current.size()) &
          window;
      cv::matchTemplate(s.current(fine), templ, s.surface, cv::TM_CCOEFF_NORMED);
      double best = 0;
      cv::Point peak;
      cv::minMaxLoc(s.surface, nullptr, &best, nullptr, &peak);
      out.score = best;
      Eigen::Vector2d found(fine.x + peak.x, fine.y + peak.y);
      if (peak.x > 0 && peak.x + 1 < s.surface.cols) {
        found.x() += ParabolaPeak(s.surface.at<float>(peak.y, peak.x - 1), best,
                                  s.surface.at<float>(peak.y, peak.x + 1));
      }
      if (peak.y > 0 && peak.y + 1 < s.surface.rows) {
        found.y() += ParabolaPeak(s.surface.at<float>(peak.y - 1, peak.x), best,
                                  s.surface.at<float>(peak.y + 1, peak.x));
      }
      if (!(best >= options_.min_score)) {
        out.unmatched_reason = "low score";
      } else {
        const Eigen::Vector2d object = found + f;
        const Eigen::Vector2d correction = offset + object - *geometric_px;
        if (correction.norm() > options_.max_correction_px) {
          // The pose's word, without the correction that led the search astray.
          ++counters_.dropped;
          out.unmatched_reason = "implausible correction";
          correction_px_.reset();
          out.object_px = *geometric_px - offset;
        } else {
          out.object_px = object;
          out.matched = true;
          correction_px_ = correction;
          ++counters_.matched;
        }
      }
    }
  }
  std::swap(s.previous, s.current);
  s.previous_object_px = *out.object_px;
  s.have_previous = true;
  return out;
}

}  // namespace kestrel::agent::camera
