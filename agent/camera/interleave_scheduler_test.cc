#include "agent/camera/interleave_scheduler.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace kestrel::agent::camera {
namespace {

geometry::SensorReadout Aoi(int x, int y, int w, int h) { return {x, y, w, h, 1, 1}; }

// Plays the camera driver on a fake clock: applies what the scheduler asks for when a switch is
// due and delivers frames with the settings applied last.
class FakeDriver {
 public:
  explicit FakeDriver(InterleaveScheduler* scheduler) : s_(scheduler) {}

  // Applies the next settings at the current time when the scheduler wants a change.
  void ApplyIfDue() {
    if (!s_->SwitchDue()) return;
    current_ = s_->NextSettings();
    ASSERT_EQ(s_->OnSettingsApplied(current_, now_), "");
  }
  // Advances the clock by after_s and delivers one frame with the current settings.
  FrameVerdict Frame(double after_s) {
    now_ += Seconds(after_s);
    return s_->OnFrameArrived(current_, now_);
  }
  // Reports an encoded size for the current settings at the current time.
  void Encoded(size_t bytes) { ASSERT_EQ(s_->OnFrameEncoded(current_, bytes, now_), ""); }

  Time now() const { return now_; }
  const CameraSettings& current() const { return current_; }

 private:
  InterleaveScheduler* s_;
  Time now_{};
  CameraSettings current_;
};

// Returns 'O' and 'D' for each counted frame of frames frames delivered every interval_s.
std::string Sequence(FakeDriver* d, int frames, double interval_s = 0.05) {
  std::string seq;
  for (int i = 0; i < frames; ++i) {
    d->ApplyIfDue();
    const FrameVerdict v = d->Frame(interval_s);
    EXPECT_TRUE(v.error.empty()) << v.error;
    if (v.counted) seq += v.mode == FrameMode::kDetail ? 'D' : 'O';
  }
  return seq;
}

InterleaveOptions Fixed(int n) {
  InterleaveOptions o;
  o.overviews_per_detail = n;
  return o;
}

TEST(InterleaveSchedulerTest, NOverviewsThenOneDetailRepeated) {
  InterleaveScheduler s(Fixed(3));
  ASSERT_EQ(s.SetDetailAoi(Aoi(1620, 1134, 600, 480)), "");
  FakeDriver d(&s);
  EXPECT_EQ(Sequence(&d, 16), "OOODOOODOOODOOOD");
  const InterleaveStats st = s.Stats(d.now());
  EXPECT_EQ(st.overview_frames, 12u);
  EXPECT_EQ(st.detail_frames, 4u);
  EXPECT_EQ(st.stale_frames, 0u);
  EXPECT_EQ(st.choice.overviews_per_detail, 3);
  EXPECT_EQ(st.choice.bound, InterleaveBound::kOperator);
}

TEST(InterleaveSchedulerTest, OverviewOnlyWithoutAoi) {
  InterleaveScheduler s(Fixed(2));
  FakeDriver d(&s);
  EXPECT_EQ(Sequence(&d, 10), "OOOOOOOOOO");
  EXPECT_FALSE(s.SwitchDue());
  EXPECT_FALSE(s.Stats(d.now()).detail_active);
  EXPECT_FALSE(s.DetailSettings().has_value());
  // Selecting an AOI brings the detail at the next switch; dropping it returns to overviews.
  ASSERT_EQ(s.SetDetailAoi(Aoi(0, 0, 600, 480)), "");
  EXPECT_TRUE(s.SwitchDue());
  EXPECT_EQ(Sequence(&d, 4), "DOOD");
  s.ClearDetailAoi();
  EXPECT_EQ(Sequence(&d, 6), "OOOOOO");
}

TEST(InterleaveSchedulerTest, ClearingTheAoiAbandonsTheDetailWaitedFor) {
  InterleaveScheduler s(Fixed(1));
  ASSERT_EQ(s.SetDetailAoi(Aoi(0, 0, 600, 480)), "");
  FakeDriver d(&s);
  EXPECT_EQ(Sequence(&d, 1), "O");
  d.ApplyIfDue();
  ASSERT_EQ(d.current().format, PixelFormat::kBayerRG8);
  s.ClearDetailAoi();
  EXPECT_TRUE(s.SwitchDue());
  EXPECT_EQ(s.NextMode(), FrameMode::kOverview);
}

TEST(InterleaveSchedulerTest, AoiMovedBetweenDetailsAppliesAtTheNextDetail) {
  InterleaveScheduler s(Fixed(2));
  ASSERT_EQ(s.SetDetailAoi(Aoi(100, 200, 600, 480)), "");
  FakeDriver d(&s);
  EXPECT_EQ(Sequence(&d, 2), "OO");
  d.ApplyIfDue();
  ASSERT_EQ(d.current().readout, Aoi(100, 200, 600, 480));
  // The tracker moves the AOI while the detail is being taken: that detail keeps its settings.
  ASSERT_EQ(s.SetDetailAoi(Aoi(1001, 503, 641, 479)), "");
  EXPECT_FALSE(s.SwitchDue());
  EXPECT_EQ(s.NextSettings().readout, Aoi(100, 200, 600, 480));
  EXPECT_EQ(Sequence(&d, 1), "D");
  EXPECT_EQ(Sequence(&d, 2), "OO");
  d.ApplyIfDue();
  // Snapped to the Bayer grid: even offset and size.
  EXPECT_EQ(d.current().readout, Aoi(1000, 502, 640, 478));
  EXPECT_EQ(Sequence(&d, 1), "D");
}

TEST(InterleaveSchedulerTest, OverviewSettingsAreThePapersBinnedFullField) {
  InterleaveOptions o;
  o.overview_exposure_us = 1500;
  o.overview_gain_db = 2;
  InterleaveScheduler s(o);
  const CameraSettings ov = s.OverviewSettings();
  EXPECT_EQ(ov.readout, (geometry::SensorReadout{0, 12, 3840, 2720, 4, 4}));
  EXPECT_EQ(ov.readout.readout_width_px(), 960);
  EXPECT_EQ(ov.readout.readout_height_px(), 680);
  EXPECT_EQ(geometry::CheckReadout(ov.readout, kSensorWidthPx, kSensorHeightPx), "");
  EXPECT_EQ(ov.format, PixelFormat::kMono8);
  EXPECT_EQ(ov.exposure_us, 1500);
  EXPECT_EQ(ov.gain_db, 2);
  EXPECT_EQ(s.NextSettings(), ov);
}

TEST(InterleaveSchedulerTest, DetailSettingsAreTheAoiUnbinnedInColour) {
  InterleaveOptions o;
  o.detail_exposure_us = 8000;
  o.detail_gain_db = 4;
  InterleaveScheduler s(o);
  ASSERT_EQ(s.SetDetailAoi(Aoi(1620, 1134, 600, 480)), "");
  const CameraSettings de = *s.DetailSettings();
  EXPECT_EQ(de.readout, Aoi(1620, 1134, 600, 480));
  EXPECT_EQ(de.readout.readout_width_px(), 600);
  EXPECT_EQ(de.readout.readout_height_px(), 480);
  EXPECT_EQ(de.readout.binning_h, 1);
  EXPECT_EQ(de.readout.binning_v, 1);
  EXPECT_EQ(de.format, PixelFormat::kBayerRG8);
  EXPECT_EQ(de.exposure_us, 8000);
  EXPECT_EQ(de.gain_db, 4);
  // The whole sensor is a valid AOI too.
  ASSERT_EQ(s.SetDetailAoi(Aoi(0, 0, kSensorWidthPx, kSensorHeightPx)), "");
  EXPECT_EQ(s.DetailSettings()->readout, Aoi(0, 0, 3840, 2748));
}

// A scripted sequence of applies and frames (N = 2) and the statistics it must give.
TEST(InterleaveSchedulerTest, TimingStatisticsFromAScriptedSequence) {
  InterleaveScheduler s(Fixed(2));
  ASSERT_EQ(s.SetDetailAoi(Aoi(1620, 1134, 600, 480)), "");
  const CameraSettings ov = s.OverviewSettings(), de = *s.DetailSettings();
  const auto t = [](double seconds) { return Time(Seconds(seconds)); };
  const auto apply = [&](const CameraSettings& c, double at) {
    ASSERT_EQ(s.NextSettings(), c) << "at " << at;
    ASSERT_EQ(s.OnSettingsApplied(c, t(at)), "");
  };
  const auto frame = [&](const CameraSettings& c, double at, size_t bytes) {
    const FrameVerdict v = s.OnFrameArrived(c, t(at));
    ASSERT_TRUE(v.counted) << "at " << at;
    ASSERT_EQ(s.OnFrameEncoded(c, bytes, t(at)), "");
  };
  apply(ov, 0.0);  // from the camera's power-on settings: not measured
  frame(ov, 0.100, 30000);
  frame(ov, 0.150, 30000);  // interval 0.05
  apply(de, 0.150);
  frame(de, 0.350, 100000);  // to detail 0.20
  apply(ov, 0.350);
  frame(ov, 0.560, 30000);  // to overview 0.21
  frame(ov, 0.620, 30000);  // interval 0.06
  apply(de, 0.620);
  frame(de, 0.800, 100000);  // to detail 0.18; detail cycle 0.45
  apply(ov, 0.800);
  frame(ov, 1.030, 30000);  // to overview 0.23
  // A detail still in flight after the switch is stale.
  const FrameVerdict stale = s.OnFrameArrived(de, t(1.040));
  EXPECT_FALSE(stale.counted);
  EXPECT_TRUE(stale.error.empty());

  const InterleaveStats st = s.Stats(t(1.040));
  EXPECT_EQ(st.switch_to_detail.count, 2u);
  EXPECT_NEAR(st.switch_to_detail.last_s, 0.18, 1e-9);
  EXPECT_NEAR(st.switch_to_detail.mean_s, 0.19, 1e-9);
  EXPECT_NEAR(st.switch_to_detail.max_s, 0.20, 1e-9);
  EXPECT_EQ(st.switch_to_overview.count, 2u);
  EXPECT_NEAR(st.switch_to_overview.last_s, 0.23, 1e-9);
  EXPECT_NEAR(st.switch_to_overview.mean_s, 0.22, 1e-9);
  EXPECT_NEAR(st.switch_to_overview.max_s, 0.23, 1e-9);
  EXPECT_EQ(st.overview_interval.count, 2u);
  EXPECT_NEAR(st.overview_interval.last_s, 0.06, 1e-9);
  EXPECT_NEAR(st.overview_interval.mean_s, 0.055, 1e-9);
  EXPECT_NEAR(st.overview_interval.max_s, 0.06, 1e-9);
  EXPECT_EQ(st.detail_interval.count, 0u);
  EXPECT_EQ(st.detail_cycle.count, 1u);
  EXPECT_NEAR(st.detail_cycle.last_s, 0.45, 1e-9);
  EXPECT_EQ(st.overview_frames, 5u);
  EXPECT_EQ(st.detail_frames, 2u);
  EXPECT_EQ(st.stale_frames, 1u);
  EXPECT_EQ(st.overview_encoded_frames, 5u);
  EXPECT_EQ(st.detail_encoded_frames, 2u);
  EXPECT_EQ(st.overview_encoded_bytes, 150000u);
  EXPECT_EQ(st.detail_encoded_bytes, 200000u);
  EXPECT_EQ(st.mode, FrameMode::kOverview);
  // The window (5 s) is longer than the run: rates over the 1.04 s since the first settings.
  EXPECT_NEAR(st.overview_rate_hz, 5 / 1.04, 1e-9);
  EXPECT_NEAR(st.detail_rate_hz, 2 / 1.04, 1e-9);
  EXPECT_NEAR(st.encoded_bit_rate_bit_per_s, 8 * 350000 / 1.04, 1e-6);
  // Long after the last frame the window is empty.
  const InterleaveStats later = s.Stats(t(10.0));
  EXPECT_EQ(later.overview_rate_hz, 0);
  EXPECT_EQ(later.detail_rate_hz, 0);
  EXPECT_EQ(later.encoded_bit_rate_bit_per_s, 0);
}

TEST(InterleaveSchedulerTest, SlidingWindowRates) {
  InterleaveOptions o = Fixed(4);
  o.rate_window_s = 2.0;
  InterleaveScheduler s(o);
  ASSERT_EQ(s.SetDetailAoi(Aoi(0, 0, 600, 480)), "");
  FakeDriver d(&s);
  Sequence(&d, 100, 0.1);  // 10 s of frames every 0.1 s: 80 overviews, 20 details
  const InterleaveStats st = s.Stats(d.now());
  // The last 2 s hold 20 frames, 4 of 5 overviews.
  EXPECT_NEAR(st.overview_rate_hz, 8.0, 1e-9);
  EXPECT_NEAR(st.detail_rate_hz, 2.0, 1e-9);
}

// The largest N whose predicted cycle (switch to overview + (N - 1) intervals + switch to detail)
// meets the detail rate and whose bits fit the budget, computed here by brute force.
int ExpectedN(double to_overview_s, double to_detail_s, double interval_s, double overview_bits,
              double detail_bits, double rate_hz, double budget_bit_per_s) {
  int best = 0;
  for (int n = 1; n <= 16; ++n) {
    const double cycle_s = to_overview_s + to_detail_s + (n - 1) * interval_s;
    if (1 / cycle_s >= rate_hz && (n * overview_bits + detail_bits) / cycle_s <= budget_bit_per_s)
      best = n;
  }
  return best;
}

TEST(InterleaveSchedulerTest, AdaptiveNFromExpectedTimingsBoundByDetailRate) {
  InterleaveOptions o;
  o.expected_switch_to_overview_s = 0.22;
  o.expected_switch_to_detail_s = 0.18;
  o.expected_overview_interval_s = 0.065;
  o.expected_overview_bytes_per_px = 0.05;
  o.expected_detail_bytes_per_px = 0.5;
  InterleaveScheduler s(o);
  ASSERT_EQ(s.SetDetailAoi(Aoi(0, 0, 600, 480)), "");
  const InterleaveChoice c = s.Choice();
  // 0.4 s of switching leaves 0.6 s: 9 more intervals of 0.065 s (0.985 s), not 10 (1.05 s).
  EXPECT_EQ(c.overviews_per_detail, 10);
  EXPECT_EQ(c.overviews_per_detail,
            ExpectedN(0.22, 0.18, 0.065, 8 * 0.05 * 960 * 680, 8 * 0.5 * 600 * 480, 1.0, 20e6));
  EXPECT_EQ(c.bound, InterleaveBound::kDetailRate);
  EXPECT_TRUE(c.constraints_met);
  EXPECT_NEAR(c.predicted_cycle_s, 0.985, 1e-9);
  EXPECT_NEAR(c.predicted_detail_rate_hz, 1 / 0.985, 1e-9);
  EXPECT_NEAR(c.predicted_overview_rate_hz, 10 / 0.985, 1e-9);
  // A slower detail requirement allows all 16.
  InterleaveOptions slow = o;
  slow.required_detail_rate_hz = 0.5;
  InterleaveScheduler s2(slow);
  ASSERT_EQ(s2.SetDetailAoi(Aoi(0, 0, 600, 480)), "");
  EXPECT_EQ(s2.Choice().overviews_per_detail, 16);
  EXPECT_EQ(s2.Choice().bound, InterleaveBound::kMaxOverviews);
}

TEST(InterleaveSchedulerTest, AdaptiveNBoundByLinkBudget) {
  InterleaveOptions o;
  o.expected_switch_to_overview_s = 0.22;
  o.expected_switch_to_detail_s = 0.18;
  o.expected_overview_interval_s = 0.06;
  o.expected_overview_bytes_per_px = 0.25;  // 1.31 Mbit an overview
  o.expected_detail_bytes_per_px = 0.5;     // 1.15 Mbit a 600 × 480 detail
  o.link_budget_bit_per_s = 10e6;
  InterleaveScheduler s(o);
  ASSERT_EQ(s.SetDetailAoi(Aoi(0, 0, 600, 480)), "");
  const InterleaveChoice c = s.Choice();
  // N = 3: 5.07 Mbit in 0.52 s (9.75 Mbit/s); N = 4: 6.37 Mbit in 0.58 s (11.0 Mbit/s).
  EXPECT_EQ(c.overviews_per_detail, 3);
  EXPECT_EQ(c.overviews_per_detail,
            ExpectedN(0.22, 0.18, 0.06, 8 * 0.25 * 960 * 680, 8 * 0.5 * 600 * 480, 1.0, 10e6));
  EXPECT_EQ(c.bound, InterleaveBound::kLinkBudget);
  EXPECT_TRUE(c.constraints_met);
  EXPECT_LE(c.predicted_bit_rate_bit_per_s, 10e6);
  // A larger AOI costs more bits a detail: fewer overviews fit (N = 2: 4.53 Mbit in 0.46 s).
  ASSERT_EQ(s.SetDetailAoi(Aoi(0, 0, 800, 600)), "");
  EXPECT_EQ(s.Choice().overviews_per_detail, 2);
  EXPECT_EQ(s.Choice().overviews_per_detail,
            ExpectedN(0.22, 0.18, 0.06, 8 * 0.25 * 960 * 680, 8 * 0.5 * 800 * 600, 1.0, 10e6));
  EXPECT_EQ(s.Choice().bound, InterleaveBound::kLinkBudget);
}

TEST(InterleaveSchedulerTest, NothingFitsKeepsTheDetailRateAndSaysSo) {
  InterleaveOptions o;
  o.link_budget_bit_per_s = 1e5;  // far below one detail a second
  InterleaveScheduler s(o);
  ASSERT_EQ(s.SetDetailAoi(Aoi(0, 0, 600, 480)), "");
  const InterleaveChoice c = s.Choice();
  EXPECT_FALSE(c.constraints_met);
  EXPECT_GE(c.predicted_detail_rate_hz, 1.0);
  EXPECT_EQ(c.bound, InterleaveBound::kLinkBudget);
  InterleaveOptions both = o;
  both.required_detail_rate_hz = 10;  // no cycle is that short
  InterleaveScheduler s2(both);
  ASSERT_EQ(s2.SetDetailAoi(Aoi(0, 0, 600, 480)), "");
  EXPECT_EQ(s2.Choice().overviews_per_detail, 1);
  EXPECT_EQ(s2.Choice().bound, InterleaveBound::kDetailRateAndLinkBudget);
  EXPECT_FALSE(s2.Choice().constraints_met);
}

// The choice follows what it measures: priors that would allow 1 overview are replaced by the
// measured switches, intervals and sizes, and the sequence then runs with the chosen N.
TEST(InterleaveSchedulerTest, AdaptiveNFromMeasuredTimingsDrivesTheSequence) {
  InterleaveOptions o;
  o.expected_switch_to_overview_s = 0.5;
  o.expected_switch_to_detail_s = 0.47;
  InterleaveScheduler s(o);
  ASSERT_EQ(s.SetDetailAoi(Aoi(0, 0, 600, 480)), "");
  EXPECT_EQ(s.Choice().overviews_per_detail, 1);
  FakeDriver d(&s);
  std::vector<int> overviews_per_cycle{0};
  for (int i = 0; i < 200; ++i) {
    const CameraSettings before = d.current();
    const bool first = i == 0;
    d.ApplyIfDue();
    const bool switched = first || d.current() != before;
    // The camera: 0.22 s to the first overview, 0.18 s to the detail, 0.065 s between overviews.
    const bool detail = d.current().format == PixelFormat::kBayerRG8;
    const double after_s = switched && !first ? (detail ? 0.18 : 0.22) : 0.065;
    const FrameVerdict v = d.Frame(after_s);
    ASSERT_TRUE(v.counted);
    d.Encoded(detail ? 144000 : 32640);  // 0.5 and 0.05 bytes per readout pixel
    if (v.mode == FrameMode::kDetail)
      overviews_per_cycle.push_back(0);
    else
      ++overviews_per_cycle.back();
  }
  const InterleaveChoice c = s.Choice();
  EXPECT_EQ(c.overviews_per_detail, 10);
  EXPECT_EQ(c.bound, InterleaveBound::kDetailRate);
  // The last complete cycles ran 10 overviews each.
  ASSERT_GE(overviews_per_cycle.size(), 4u);
  EXPECT_EQ(overviews_per_cycle[overviews_per_cycle.size() - 2], 10);
  EXPECT_EQ(overviews_per_cycle[overviews_per_cycle.size() - 3], 10);
  const InterleaveStats st = s.Stats(d.now());
  EXPECT_NEAR(st.switch_to_detail.mean_s, 0.18, 1e-9);
  EXPECT_NEAR(st.switch_to_overview.mean_s, 0.22, 1e-9);
  EXPECT_NEAR(st.overview_interval.mean_s, 0.065, 1e-9);
  EXPECT_NEAR(st.detail_cycle.last_s, 0.985, 1e-9);
  EXPECT_NEAR(st.detail_rate_hz, 1 / 0.985, 0.25);  // whole cycles in a 5 s window
}

TEST(InterleaveSchedulerTest, FixedNHonouredEvenWhenConstraintsFail) {
  InterleaveOptions o = Fixed(16);
  o.required_detail_rate_hz = 2.0;
  InterleaveScheduler s(o);
  ASSERT_EQ(s.SetDetailAoi(Aoi(0, 0, 600, 480)), "");
  FakeDriver d(&s);
  EXPECT_EQ(Sequence(&d, 34), std::string(16, 'O') + "D" + std::string(16, 'O') + "D");
  EXPECT_EQ(s.Choice().overviews_per_detail, 16);
  EXPECT_EQ(s.Choice().bound, InterleaveBound::kOperator);
  EXPECT_FALSE(s.Choice().constraints_met);
  // The operator changes N at run time; 0 hands it back to the adaptive choice.
  ASSERT_EQ(s.SetOverviewsPerDetail(1), "");
  EXPECT_EQ(Sequence(&d, 4), "ODOD");
  ASSERT_EQ(s.SetOverviewsPerDetail(0), "");
  EXPECT_NE(s.Choice().bound, InterleaveBound::kOperator);
}

TEST(InterleaveSchedulerTest, BadOptionsRefusedWithTheirName) {
  EXPECT_EQ(ValidateInterleaveOptions(InterleaveOptions{}), "");
  const auto refused = [](void (*edit)(InterleaveOptions*), const std::string& field) {
    InterleaveOptions o;
    edit(&o);
    const std::string e = ValidateInterleaveOptions(o);
    EXPECT_NE(e.find(field), std::string::npos) << field << ": " << e;
    EXPECT_THROW(InterleaveScheduler{o}, std::invalid_argument) << field;
  };
  refused([](InterleaveOptions* o) { o->overview_exposure_us = 0; }, "overview_exposure_us");
  refused([](InterleaveOptions* o) { o->detail_exposure_us = -1; }, "detail_exposure_us");
  refused([](InterleaveOptions* o) { o->detail_gain_db = -3; }, "detail_gain_db");
  refused(
      [](InterleaveOptions* o) { o->overview_gain_db = std::numeric_limits<double>::infinity(); },
      "overview_gain_db");
  refused([](InterleaveOptions* o) { o->overviews_per_detail = 17; }, "overviews_per_detail");
  refused([](InterleaveOptions* o) { o->overviews_per_detail = -1; }, "overviews_per_detail");
  refused([](InterleaveOptions* o) { o->required_detail_rate_hz = 0; }, "required_detail_rate_hz");
  refused([](InterleaveOptions* o) { o->link_budget_bit_per_s = 0; }, "link_budget_bit_per_s");
  refused([](InterleaveOptions* o) { o->expected_switch_to_detail_s = 0; },
          "expected_switch_to_detail_s");
  refused([](InterleaveOptions* o) { o->expected_overview_interval_s = -1; },
          "expected_overview_interval_s");
  refused([](InterleaveOptions* o) { o->expected_detail_bytes_per_px = 0; },
          "expected_detail_bytes_per_px");
  refused([](InterleaveOptions* o) { o->estimate_weight = 1.5; }, "estimate_weight");
  refused([](InterleaveOptions* o) { o->rate_window_s = 0; }, "rate_window_s");
}

TEST(InterleaveSchedulerTest, BadInputRefused) {
  InterleaveScheduler s(InterleaveOptions{});
  EXPECT_NE(s.SetOverviewsPerDetail(17), "");
  EXPECT_NE(s.SetDetailAoi({0, 0, 600, 480, 2, 2}).find("binning 1 x 1"), std::string::npos);
  EXPECT_NE(s.SetDetailAoi(Aoi(3500, 0, 600, 480)).find("outside"), std::string::npos);
  EXPECT_NE(s.SetDetailAoi(Aoi(0, 0, 0, 480)), "");
  EXPECT_NE(s.SetDetailAoi(Aoi(0, 0, 1, 1)), "");
  EXPECT_FALSE(s.detail_aoi().has_value());

  CameraSettings rgb;
  rgb.format = PixelFormat::kRgb8;
  EXPECT_NE(s.OnSettingsApplied(rgb, Time(Seconds(1))).find("neither"), std::string::npos);
  EXPECT_NE(s.OnFrameEncoded(rgb, 1000, Time(Seconds(1))), "");
  ASSERT_EQ(s.OnSettingsApplied(s.OverviewSettings(), Time(Seconds(1))), "");
  const FrameVerdict back = s.OnFrameArrived(s.OverviewSettings(), Time(Seconds(0.5)));
  EXPECT_FALSE(back.counted);
  EXPECT_NE(back.error.find("before"), std::string::npos);
  EXPECT_NE(s.OnSettingsApplied(s.OverviewSettings(), Time(Seconds(0.5))), "");
}

}  // namespace
}  // namespace kestrel::agent::camera
