#pragma once
// Time-interleaved overview and detail acquisition with one camera
// (single-camera-interleaved-inspection.md, sections 3.2, 4.2 and 4.3).

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>

#include "agent/camera/camera_frame.h"
#include "shared/geometry/pinhole_camera.h"
#include "shared/time/time.h"

namespace kestrel::agent::camera {

// The UI-1490SE's sensor (paper, section 4).
constexpr int kSensorWidthPx = 3840;
constexpr int kSensorHeightPx = 2748;
// The most overviews interleaved per detail (paper, section 4.3: 1 to 16 evaluated).
constexpr int kMaxOverviewsPerDetail = 16;

// Returns the overview AOI of section 4: 3840 × 2720 sensor pixels centred vertically (y offset
// 14), binned 4 × 4 to a 960 × 680 readout.
geometry::SensorReadout OverviewReadout();

struct InterleaveOptions {
  // Exposure and gain per mode; the binned overview sums 16 pixels, so it needs far less light
  // (and a short exposure keeps the servoing view free of motion blur).
  double overview_exposure_us = 2000;
  double overview_gain_db = 0;
  double detail_exposure_us = 10000;
  double detail_gain_db = 6;
  // Overviews per detail: 1..16 fixed by the operator, or 0 to choose it from the measurements.
  int overviews_per_detail = 0;
  // The adaptive choice's constraints: at least this many details per second, and the encoded
  // frames' bits within this budget.
  double required_detail_rate_hz = 1.0;
  double link_budget_bit_per_s = 20e6;
  // What the choice assumes until it has measured them: switch times as the paper measured them
  // (section 4.2), the overview frame interval, and the encoded bytes per readout pixel (overview:
  // per binned pixel before the 2× pyramid; detail: per AOI pixel). The byte figures are on the
  // safe side: JPEG of the twin's boiler measures about 0.022 and 0.11 (kestrel-interleave-bench).
  double expected_switch_to_detail_s = 0.17;
  double expected_switch_to_overview_s = 0.19;
  double expected_overview_interval_s = 0.05;
  double expected_overview_bytes_per_px = 0.06;
  double expected_detail_bytes_per_px = 0.5;
  // Weight of a new measurement in the choice's running estimates (exponential average), so that
  // the choice follows a changed AOI or scene within a few cycles.
  double estimate_weight = 0.25;
  // The window over which the achieved frame and bit rates are reported.
  double rate_window_s = 5.0;
};

// Returns an empty string when options are usable, else which field is wrong and why.
std::string ValidateInterleaveOptions(const InterleaveOptions& options);

// Which constraint stopped the number of overviews per detail from being larger.
enum class InterleaveBound : uint8_t {
  kOperator = 0,                 // fixed by the operator
  kMaxOverviews = 1,             // 16 meets both constraints
  kDetailRate = 2,               // one more overview would miss the required detail rate
  kLinkBudget = 3,               // one more overview would exceed the link budget
  kDetailRateAndLinkBudget = 4,  // one more would break both
};
// Returns the bound's name for telemetry and the bench ("detail_rate", "link_budget", ...).
const char* InterleaveBoundName(InterleaveBound bound);

// The number of overviews per detail and what the cycle is predicted to achieve with it.
struct InterleaveChoice {
  int overviews_per_detail = 1;
  InterleaveBound bound = InterleaveBound::kMaxOverviews;
  // False when no N in 1..16 meets both constraints: then N is the one meeting the detail rate
  // with the fewest bits per second, or 1 when none meets the detail rate.
  bool constraints_met = true;
  // Switch to overview + (N - 1) overview intervals + switch to detail.
  double predicted_cycle_s = 0;
  double predicted_detail_rate_hz = 0;
  double predicted_overview_rate_hz = 0;
  double predicted_bit_rate_bit_per_s = 0;
};

// Online statistics of one kind of duration.
struct TimingStats {
  double last_s = 0;
  double mean_s = 0;
  double max_s = 0;
  uint64_t count = 0;

  // Adds one measured duration of duration_s.
  void Add(double duration_s);
};

// What the scheduler reports for telemetry and the bench.
struct InterleaveStats {
  FrameMode mode = FrameMode::kOverview;  // of the settings applied last
  bool detail_active = false;             // an AOI is selected, so details are interleaved
  InterleaveChoice choice;
  // Settings change to the first valid frame with the new settings (includes that frame's
  // exposure and readout), per direction.
  TimingStats switch_to_detail;
  TimingStats switch_to_overview;
  // Between consecutive valid frames of one mode with no settings change between them. Details
  // come one per cycle, so the detail interval only counts details the camera delivered twice.
  TimingStats overview_interval;
  TimingStats detail_interval;
  TimingStats detail_cycle;  // from one detail frame to the next
  // Over the last rate_window_s (or since the first settings when that is shorter).
  double overview_rate_hz = 0;
  double detail_rate_hz = 0;
  double encoded_bit_rate_bit_per_s = 0;
  uint64_t overview_frames = 0;
  uint64_t detail_frames = 0;
  uint64_t stale_frames = 0;             // frames taken with settings other than those applied last
  uint64_t overview_encoded_frames = 0;  // frames reported encoded, and their bytes
  uint64_t detail_encoded_frames = 0;
  uint64_t overview_encoded_bytes = 0;
  uint64_t detail_encoded_bytes = 0;
};

// What OnFrameArrived made of a frame.
struct FrameVerdict {
  bool counted = false;  // false: a stale frame (settings other than those applied last) or error
  FrameMode mode = FrameMode::kOverview;
  std::string error;  // non-empty for bad input (time running backwards)
};

// The interleaving of section 3.2 and 4.3: N overview frames (binned, gray, full field of view)
// then one detail frame (the AOI at full resolution, colour), repeated. Passive and thread-free:
// the camera driver asks which settings to apply, applies them, and reports when it did and when
// each valid frame arrived; time is passed in. Every switch is measured online (section 4.2's
// timings, settings change to first valid frame), and with N adaptive the scheduler picks the
// largest N whose cycle still meets the required detail rate and whose encoded bits fit the link
// budget (section 4.3, Figure 7). Without an AOI it streams overviews only.
class InterleaveScheduler {
 public:
  // Throws std::invalid_argument with ValidateInterleaveOptions' message when options are bad.
  explicit InterleaveScheduler(const InterleaveOptions& options);

  // Selects the detail AOI (unbinned sensor pixels), used from the next switch to detail on; it is
  // snapped to the 2 × 2 Bayer grid (even offset and size) so that every detail's mosaic starts
  // R G. Returns an empty string, or what is wrong (binned, empty or outside the sensor).
  std::string SetDetailAoi(const geometry::SensorReadout& aoi);
  // Drops the AOI: overviews only from now on (a detail being waited for is abandoned).
  void ClearDetailAoi();
  // Fixes N to overviews_per_detail (1..16), or makes it adaptive with 0; returns an empty string
  // or what is wrong.
  std::string SetOverviewsPerDetail(int overviews_per_detail);

  // Returns the settings the camera should run with now.
  CameraSettings NextSettings() const;
  // Returns the mode of NextSettings().
  FrameMode NextMode() const;
  // Returns true when NextSettings() differs from the settings applied last (or none was applied).
  bool SwitchDue() const;

  // Records that settings were applied to the camera at now; a change starts a switch measured to
  // the first valid frame. Returns an empty string, or what is wrong (settings neither an overview
  // nor a detail profile, time running backwards).
  std::string OnSettingsApplied(const CameraSettings& settings, Time now);
  // Records a valid frame taken with settings that arrived at now: counts it when its settings are
  // those applied last, else reports it stale.
  FrameVerdict OnFrameArrived(const CameraSettings& settings, Time now);
  // Records that a frame taken with settings was encoded to encoded_bytes for the link at now.
  std::string OnFrameEncoded(const CameraSettings& settings, size_t encoded_bytes, Time now);

  // Returns N and the constraint that bound it, from the current estimates.
  InterleaveChoice Choice() const;
  // Returns the statistics, with the rates over the window ending at now.
  InterleaveStats Stats(Time now) const;

  // Returns the overview settings (OverviewReadout, Mono8, the overview exposure and gain).
  CameraSettings OverviewSettings() const;
  // Returns the detail settings for the current AOI (BayerRG8, unbinned); nullopt without an AOI.
  std::optional<CameraSettings> DetailSettings() const;
  // Returns the AOI details are taken with (snapped), or nullopt without one.
  const std::optional<geometry::SensorReadout>& detail_aoi() const { return detail_aoi_; }
  // Returns the options the scheduler was made with.
  const InterleaveOptions& options() const { return options_; }

 private:
  // A running estimate: the first measurement, then an exponential average.
  struct Estimate {
    double value = 0;
    bool measured = false;
    void Add(double x, double weight);
    double Or(double prior) const { return measured ? value : prior; }
  };

  // Returns the choice's prediction for n overviews per detail.
  InterleaveChoice Predict(int overviews_per_detail) const;
  // Returns whether now is not before the last event, else fills *error.
  bool CheckTime(Time now, const char* what, std::string* error);
  // Returns the rate of the events in times over the window ending at now.
  double WindowRate(const std::deque<Time>& times, Time now) const;
  // Drops window entries older than the window before now.
  void Prune(Time now);

  const InterleaveOptions options_;
  int fixed_overviews_per_detail_;  // 0: adaptive
  std::optional<geometry::SensorReadout> detail_aoi_;

  bool has_applied_ = false;
  CameraSettings applied_;
  FrameMode applied_mode_ = FrameMode::kOverview;
  bool awaiting_first_frame_ = false;  // a switch is being measured
  bool first_switch_ = true;           // from the camera's power-on settings: not measured
  Time switch_start_{};
  bool has_last_frame_ = false;  // a frame arrived since the settings were applied last
  Time last_frame_{};
  int overviews_in_cycle_ = 0;  // since the last detail (or the start)
  bool detail_done_ = false;    // the applied detail settings delivered their frame
  bool has_last_detail_ = false;
  Time last_detail_{};

  bool has_time_ = false;
  Time first_time_{};
  Time last_time_{};

  Estimate switch_to_detail_s_, switch_to_overview_s_, overview_interval_s_;
  Estimate overview_bytes_per_px_, detail_bytes_per_px_;

  std::deque<Time> overview_times_, detail_times_;
  std::deque<std::pair<Time, size_t>> encoded_;  // (time, bytes)

  InterleaveStats stats_;  // counters and timings; rates and choice filled in by Stats()
};

}  // namespace kestrel::agent::camera
