#include "agent/camera/interleave_scheduler.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace kestrel::agent::camera {
namespace {

bool PositiveFinite(double x) { return std::isfinite(x) && x > 0; }

std::string Field(const char* name, double value, const char* must) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value);
  return std::string("interleave option ") + name + " = " + text + ": " + must;
}

bool IsOverviewProfile(const CameraSettings& s) {
  return s.format == PixelFormat::kMono8 && s.readout.binning_h > 1 && s.readout.binning_v > 1;
}

bool IsDetailProfile(const CameraSettings& s) {
  return s.format == PixelFormat::kBayerRG8 && s.readout.binning_h == 1 && s.readout.binning_v == 1;
}

double ReadoutPixels(const geometry::SensorReadout& r) {
  return static_cast<double>(r.readout_width_px()) * r.readout_height_px();
}

}  // namespace

geometry::SensorReadout OverviewReadout() {
  // Centred as near as the binning grid allows: GenICam counts the offset in binned rows, so a
  // camera rounds 14 down to 12 and reports a region other than the one asked for.
  const int binning = 4;
  const int offset_y = (kSensorHeightPx - 2720) / 2 / binning * binning;
  return {0, offset_y, kSensorWidthPx, 2720, binning, binning};
}

std::string ValidateInterleaveOptions(const InterleaveOptions& o) {
  if (!PositiveFinite(o.overview_exposure_us))
    return Field("overview_exposure_us", o.overview_exposure_us, "must be positive");
  if (!PositiveFinite(o.detail_exposure_us))
    return Field("detail_exposure_us", o.detail_exposure_us, "must be positive");
  if (!std::isfinite(o.overview_gain_db) || o.overview_gain_db < 0)
    return Field("overview_gain_db", o.overview_gain_db, "must be 0 or more");
  if (!std::isfinite(o.detail_gain_db) || o.detail_gain_db < 0)
    return Field("detail_gain_db", o.detail_gain_db, "must be 0 or more");
  if (o.overviews_per_detail < 0 || o.overviews_per_detail > kMaxOverviewsPerDetail)
    return Field("overviews_per_detail", o.overviews_per_detail,
                 "must be 1..16 (fixed) or 0 (adaptive)");
  if (!PositiveFinite(o.required_detail_rate_hz))
    return Field("required_detail_rate_hz", o.required_detail_rate_hz, "must be positive");
  if (!PositiveFinite(o.link_budget_bit_per_s))
    return Field("link_budget_bit_per_s", o.link_budget_bit_per_s, "must be positive");
  if (!PositiveFinite(o.expected_switch_to_detail_s))
    return Field("expected_switch_to_detail_s", o.expected_switch_to_detail_s, "must be positive");
  if (!PositiveFinite(o.expected_switch_to_overview_s))
    return Field("expected_switch_to_overview_s", o.expected_switch_to_overview_s,
                 "must be positive");
  if (!PositiveFinite(o.expected_overview_interval_s))
    return Field("expected_overview_interval_s", o.expected_overview_interval_s,
                 "must be positive");
  if (!PositiveFinite(o.expected_overview_bytes_per_px))
    return Field("expected_overview_bytes_per_px", o.expected_overview_bytes_per_px,
                 "must be positive");
  if (!PositiveFinite(o.expected_detail_bytes_per_px))
    return Field("expected_detail_bytes_per_px", o.expected_detail_bytes_per_px,
                 "must be positive");
  if (!(o.estimate_weight > 0 && o.estimate_weight <= 1))
    return Field("estimate_weight", o.estimate_weight, "must be in (0, 1]");
  if (!PositiveFinite(o.rate_window_s))
    return Field("rate_window_s", o.rate_window_s, "must be positive");
  return "";
}

const char* InterleaveBoundName(InterleaveBound bound) {
  switch (bound) {
    case InterleaveBound::kOperator:
      return "operator";
    case InterleaveBound::kMaxOverviews:
      return "max_overviews";
    case InterleaveBound::kDetailRate:
      return "detail_rate";
    case InterleaveBound::kLinkBudget:
      return "link_budget";
    case InterleaveBound::kDetailRateAndLinkBudget:
      return "detail_rate_and_link_budget";
  }
  return "unknown";
}

void TimingStats::Add(double duration_s) {
  last_s = duration_s;
  max_s = count == 0 ? duration_s : std::max(max_s, duration_s);
  ++count;
  mean_s += (duration_s - mean_s) / static_cast<double>(count);
}

void InterleaveScheduler::Estimate::Add(double x, double weight) {
  value = measured ? value + weight * (x - value) : x;
  measured = true;
}

InterleaveScheduler::InterleaveScheduler(const InterleaveOptions& options)
    : options_(options), fixed_overviews_per_detail_(options.overviews_per_detail) {
  if (std::string e = ValidateInterleaveOptions(options_); !e.empty())
    throw std::invalid_argument(e);
}

std::string InterleaveScheduler::SetDetailAoi(const geometry::SensorReadout& aoi) {
  if (aoi.binning_h != 1 || aoi.binning_v != 1) {
    return "detail AOI binned " + std::to_string(aoi.binning_h) + " x " +
           std::to_string(aoi.binning_v) + ": details are read at full resolution (binning 1 x 1)";
  }
  if (std::string e = geometry::CheckReadout(aoi, kSensorWidthPx, kSensorHeightPx); !e.empty())
    return "detail AOI: " + e;
  if (aoi.width_px < 2 || aoi.height_px < 2) {
    return "detail AOI " + std::to_string(aoi.width_px) + " x " + std::to_string(aoi.height_px) +
           " is smaller than one 2 x 2 Bayer cell";
  }
  // Snapping inward keeps the AOI on the sensor (the sensor's sizes are even).
  geometry::SensorReadout snapped = aoi;
  snapped.offset_x_px = aoi.offset_x_px & ~1;
  snapped.offset_y_px = aoi.offset_y_px & ~1;
  snapped.width_px = aoi.width_px & ~1;
  snapped.height_px = aoi.height_px & ~1;
  detail_aoi_ = snapped;
  return "";
}

void InterleaveScheduler::ClearDetailAoi() { detail_aoi_.reset(); }

std::string InterleaveScheduler::SetOverviewsPerDetail(int overviews_per_detail) {
  if (overviews_per_detail < 0 || overviews_per_detail > kMaxOverviewsPerDetail) {
    return "overviews per detail " + std::to_string(overviews_per_detail) +
           " is out of range: 1..16 fixes it, 0 makes it adaptive";
  }
  fixed_overviews_per_detail_ = overviews_per_detail;
  return "";
}

CameraSettings InterleaveScheduler::OverviewSettings() const {
  CameraSettings s;
  s.readout = OverviewReadout();
  s.format = PixelFormat::kMono8;
  s.exposure_us = options_.overview_exposure_us;
  s.gain_db = options_.overview_gain_db;
  return s;
}

std::optional<CameraSettings> InterleaveScheduler::DetailSettings() const {
  if (!detail_aoi_) return std::nullopt;
  CameraSettings s;
  s.readout = *detail_aoi_;
  s.format = PixelFormat::kBayerRG8;
  s.exposure_us = options_.detail_exposure_us;
  s.gain_db = options_.detail_gain_db;
  return s;
}

FrameMode InterleaveScheduler::NextMode() const {
  if (!detail_aoi_ || !has_applied_) return FrameMode::kOverview;
  if (applied_mode_ == FrameMode::kDetail)
    return detail_done_ ? FrameMode::kOverview : FrameMode::kDetail;
  return overviews_in_cycle_ >= Choice().overviews_per_detail ? FrameMode::kDetail
                                                              : FrameMode::kOverview;
}

CameraSettings InterleaveScheduler::NextSettings() const {
  if (NextMode() == FrameMode::kOverview) return OverviewSettings();
  // A detail being waited for keeps its settings: a moved AOI applies from the next detail on.
  if (has_applied_ && applied_mode_ == FrameMode::kDetail) return applied_;
  return *DetailSettings();
}

bool InterleaveScheduler::SwitchDue() const { return !has_applied_ || NextSettings() != applied_; }

bool InterleaveScheduler::CheckTime(Time now, const char* what, std::string* error) {
  if (has_time_ && now < last_time_) {
    *error = std::string(what) + " at " + std::to_string(ToSeconds(now)) +
             " s is before the previous event at " + std::to_string(ToSeconds(last_time_)) + " s";
    return false;
  }
  if (!has_time_) first_time_ = now;
  has_time_ = true;
  last_time_ = now;
  return true;
}

std::string InterleaveScheduler::OnSettingsApplied(const CameraSettings& settings, Time now) {
  FrameMode mode;
  if (IsOverviewProfile(settings)) {
    mode = FrameMode::kOverview;
  } else if (IsDetailProfile(settings)) {
    mode = FrameMode::kDetail;
  } else {
    return std::string("applied settings (") + PixelFormatName(settings.format) + ", binning " +
           std::to_string(settings.readout.binning_h) + " x " +
           std::to_string(settings.readout.binning_v) +
           ") are neither an overview (Mono8, binned) nor a detail (BayerRG8, unbinned)";
  }
  std::string error;
  if (!CheckTime(now, "settings applied", &error)) return error;
  if (has_applied_ && settings == applied_) return "";  // re-applied: nothing changes on the camera

  if (has_applied_) first_switch_ = false;
  awaiting_first_frame_ = true;
  switch_start_ = now;
  has_last_frame_ = false;
  if (mode == FrameMode::kOverview && applied_mode_ == FrameMode::kDetail) overviews_in_cycle_ = 0;
  if (mode == FrameMode::kDetail) detail_done_ = false;
  has_applied_ = true;
  applied_ = settings;
  applied_mode_ = mode;
  stats_.mode = mode;
  Prune(now);
  return "";
}

FrameVerdict InterleaveScheduler::OnFrameArrived(const CameraSettings& settings, Time now) {
  FrameVerdict verdict;
  if (!CheckTime(now, "frame arrival", &verdict.error)) return verdict;
  if (!has_applied_ || settings != applied_) {
    ++stats_.stale_frames;  // still in flight from before the switch, or never asked for
    return verdict;
  }
  verdict.counted = true;
  verdict.mode = applied_mode_;
  const bool overview = applied_mode_ == FrameMode::kOverview;
  if (awaiting_first_frame_) {
    awaiting_first_frame_ = false;
    if (!first_switch_) {
      const double switch_s = ToSeconds(now - switch_start_);
      if (overview) {
        stats_.switch_to_overview.Add(switch_s);
        switch_to_overview_s_.Add(switch_s, options_.estimate_weight);
      } else {
        stats_.switch_to_detail.Add(switch_s);
        switch_to_detail_s_.Add(switch_s, options_.estimate_weight);
      }
    }
  } else if (has_last_frame_) {
    const double interval_s = ToSeconds(now - last_frame_);
    if (overview) {
      stats_.overview_interval.Add(interval_s);
      overview_interval_s_.Add(interval_s, options_.estimate_weight);
    } else {
      stats_.detail_interval.Add(interval_s);
    }
  }
  has_last_frame_ = true;
  last_frame_ = now;

  if (overview) {
    ++overviews_in_cycle_;
    ++stats_.overview_frames;
    overview_times_.push_back(now);
  } else {
    detail_done_ = true;
    ++stats_.detail_frames;
    detail_times_.push_back(now);
    if (has_last_detail_) stats_.detail_cycle.Add(ToSeconds(now - last_detail_));
    has_last_detail_ = true;
    last_detail_ = now;
  }
  Prune(now);
  return verdict;
}

std::string InterleaveScheduler::OnFrameEncoded(const CameraSettings& settings,
                                                size_t encoded_bytes, Time now) {
  const bool overview = IsOverviewProfile(settings);
  if (!overview && !IsDetailProfile(settings)) {
    return std::string("encoded frame's settings (") + PixelFormatName(settings.format) +
           ") are neither an overview's nor a detail's";
  }
  const double pixels = ReadoutPixels(settings.readout);
  if (!(pixels > 0)) return "encoded frame's readout is empty";
  std::string error;
  if (!CheckTime(now, "frame encoded", &error)) return error;
  const double bytes_per_px = static_cast<double>(encoded_bytes) / pixels;
  if (overview) {
    overview_bytes_per_px_.Add(bytes_per_px, options_.estimate_weight);
    ++stats_.overview_encoded_frames;
    stats_.overview_encoded_bytes += encoded_bytes;
  } else {
    detail_bytes_per_px_.Add(bytes_per_px, options_.estimate_weight);
    ++stats_.detail_encoded_frames;
    stats_.detail_encoded_bytes += encoded_bytes;
  }
  encoded_.emplace_back(now, encoded_bytes);
  Prune(now);
  return "";
}

InterleaveChoice InterleaveScheduler::Predict(int n) const {
  const double switch_to_overview_s =
      switch_to_overview_s_.Or(options_.expected_switch_to_overview_s);
  const double switch_to_detail_s = switch_to_detail_s_.Or(options_.expected_switch_to_detail_s);
  const double overview_interval_s = overview_interval_s_.Or(options_.expected_overview_interval_s);
  const double overview_bytes = overview_bytes_per_px_.Or(options_.expected_overview_bytes_per_px) *
                                ReadoutPixels(OverviewReadout());
  const double detail_bytes = detail_aoi_
                                  ? detail_bytes_per_px_.Or(options_.expected_detail_bytes_per_px) *
                                        ReadoutPixels(*detail_aoi_)
                                  : 0.0;
  InterleaveChoice c;
  c.overviews_per_detail = n;
  // The measured switches include the first frame after them, so the cycle holds n - 1 more
  // overview intervals, not n overviews and a detail on top of the switches.
  c.predicted_cycle_s = switch_to_overview_s + (n - 1) * overview_interval_s + switch_to_detail_s;
  c.predicted_detail_rate_hz = 1.0 / c.predicted_cycle_s;
  c.predicted_overview_rate_hz = n / c.predicted_cycle_s;
  c.predicted_bit_rate_bit_per_s = 8.0 * (n * overview_bytes + detail_bytes) / c.predicted_cycle_s;
  return c;
}

InterleaveChoice InterleaveScheduler::Choice() const {
  const auto meets_rate = [&](const InterleaveChoice& c) {
    return c.predicted_detail_rate_hz >= options_.required_detail_rate_hz;
  };
  const auto meets_link = [&](const InterleaveChoice& c) {
    return c.predicted_bit_rate_bit_per_s <= options_.link_budget_bit_per_s;
  };
  const auto bound_of = [&](const InterleaveChoice& c) {
    const bool rate = !meets_rate(c), link = !meets_link(c);
    return rate && link ? InterleaveBound::kDetailRateAndLinkBudget
           : rate       ? InterleaveBound::kDetailRate
                        : InterleaveBound::kLinkBudget;
  };
  if (fixed_overviews_per_detail_ > 0) {
    InterleaveChoice c = Predict(fixed_overviews_per_detail_);
    c.bound = InterleaveBound::kOperator;
    c.constraints_met = meets_rate(c) && meets_link(c);
    return c;
  }
  for (int n = kMaxOverviewsPerDetail; n >= 1; --n) {
    InterleaveChoice c = Predict(n);
    if (!meets_rate(c) || !meets_link(c)) continue;
    c.bound =
        n == kMaxOverviewsPerDetail ? InterleaveBound::kMaxOverviews : bound_of(Predict(n + 1));
    return c;
  }
  // Nothing fits: keep the detail rate if any N can, with the least overload of the link.
  std::optional<InterleaveChoice> best;
  for (int n = 1; n <= kMaxOverviewsPerDetail; ++n) {
    const InterleaveChoice c = Predict(n);
    if (meets_rate(c) &&
        (!best || c.predicted_bit_rate_bit_per_s < best->predicted_bit_rate_bit_per_s))
      best = c;
  }
  InterleaveChoice c = best ? *best : Predict(1);
  c.constraints_met = false;
  c.bound = bound_of(c);
  return c;
}

double InterleaveScheduler::WindowRate(const std::deque<Time>& times, Time now) const {
  if (!has_time_) return 0;
  const Duration window = Seconds(options_.rate_window_s);
  const double span_s = ToSeconds(std::min(window, now - first_time_));
  if (!(span_s > 0)) return 0;
  const auto n = std::count_if(times.begin(), times.end(),
                               [&](Time t) { return t > now - window && t <= now; });
  return static_cast<double>(n) / span_s;
}

void InterleaveScheduler::Prune(Time now) {
  const Time oldest = now - Seconds(options_.rate_window_s);
  while (!overview_times_.empty() && overview_times_.front() <= oldest) overview_times_.pop_front();
  while (!detail_times_.empty() && detail_times_.front() <= oldest) detail_times_.pop_front();
  while (!encoded_.empty() && encoded_.front().first <= oldest) encoded_.pop_front();
}

InterleaveStats InterleaveScheduler::Stats(Time now) const {
  InterleaveStats s = stats_;
  s.detail_active = detail_aoi_.has_value();
  s.choice = Choice();
  s.overview_rate_hz = WindowRate(overview_times_, now);
  s.detail_rate_hz = WindowRate(detail_times_, now);
  if (has_time_) {
    const Duration window = Seconds(options_.rate_window_s);
    const double span_s = ToSeconds(std::min(window, now - first_time_));
    size_t bytes = 0;
    for (const auto& [t, b] : encoded_)
      if (t > now - window && t <= now) bytes += b;
    s.encoded_bit_rate_bit_per_s = span_s > 0 ? 8.0 * static_cast<double>(bytes) / span_s : 0;
  }
  return s;
}

}  // namespace kestrel::agent::camera
