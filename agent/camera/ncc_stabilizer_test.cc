#include "agent/camera/ncc_stabilizer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace kestrel::agent::camera {
namespace {

constexpr int kDetailWidthPx = 600;
constexpr int kDetailHeightPx = 480;
// The paper's measured jitter before stabilization (section 4.4): 6.43 px RMS of the L2 norm,
// i.e. 6.43 / sqrt(2) px per axis.
constexpr double kJitterRmsPx = 6.43;

// Smooth noise in [-1, 1]: uniform noise on a grid cell_px apart, bicubically enlarged.
cv::Mat SmoothNoise(int width, int height, double cell_px, cv::RNG& rng) {
  const int grid_w = std::max(2, static_cast<int>(width / cell_px) + 2);
  const int grid_h = std::max(2, static_cast<int>(height / cell_px) + 2);
  cv::Mat grid(grid_h, grid_w, CV_32F);
  rng.fill(grid, cv::RNG::UNIFORM, -1.0, 1.0);
  cv::Mat big;
  cv::resize(grid, big, cv::Size(), cell_px, cell_px, cv::INTER_CUBIC);
  return big(cv::Rect(0, 0, width, height)).clone();
}

// A boiler waterwall as the detail camera sees it from about a metre: vertical tubes (pitch about
// 150 px, slightly irregular) joined by membrane fins, lit from the front (cylindrical shading and
// a specular streak), under patchy scale and rust, with pits and horizontal weld seams. Values
// 0..255, RGB, CV_32FC3. Most of the texture is along the tubes, where stabilization is weakest.
cv::Mat RenderTubeWall(int width, int height, uint32_t seed) {
  cv::RNG rng(seed);
  // Albedo: several octaves of scale, and a rust mask from another field.
  cv::Mat scale =
      0.45 * SmoothNoise(width, height, 64, rng) + 0.3 * SmoothNoise(width, height, 16, rng) +
      0.15 * SmoothNoise(width, height, 5, rng) + 0.1 * SmoothNoise(width, height, 2, rng);
  cv::Mat rust_field = SmoothNoise(width, height, 90, rng);

  // Tube centres along x.
  std::vector<double> centers;
  for (double x = -80; x < width + 160; x += 150 + rng.uniform(-8.0, 8.0)) centers.push_back(x);
  const double tube_radius_px = 62;

  cv::Mat shading(height, width, CV_32F);
  for (int x = 0; x < width; ++x) {
    double nearest = 1e9;
    for (double c : centers) {
      if (std::abs(x - c) < std::abs(nearest)) nearest = x - c;
    }
    const double u = nearest / tube_radius_px;
    double value;
    if (std::abs(u) < 1) {
      const double lambert = std::sqrt(1 - u * u);
      const double streak = std::exp(-std::pow((u - 0.3) / 0.08, 2));
      value = 0.25 + 0.55 * lambert + 0.25 * streak;
    } else {
      const double fin = (std::abs(nearest) - tube_radius_px) / (75.0 - tube_radius_px);
      value = 0.35 - 0.2 * std::exp(-std::pow(fin / 0.15, 2));  // the dark fillet weld at the tube
    }
    for (int y = 0; y < height; ++y) shading.at<float>(y, x) = static_cast<float>(value);
  }

  // Horizontal weld seams with bead ripples.
  cv::Mat seams(height, width, CV_32F, cv::Scalar(0));
  for (int seam = 0; seam < height / 350 + 1; ++seam) {
    const int y0 = rng.uniform(40, height - 40);
    for (int y = y0 - 8; y <= y0 + 8; ++y) {
      const double across = (y - y0) / 8.0;
      for (int x = 0; x < width; ++x) {
        const double ripple = 0.5 + 0.5 * std::cos(2 * M_PI * (x / 7.0 + 0.8 * across * across));
        seams.at<float>(y, x) = static_cast<float>(0.25 * (1 - across * across) * ripple);
      }
    }
  }

  // Pits: small dark spots.
  cv::Mat pits(height, width, CV_32F, cv::Scalar(0));
  const int pit_count = width * height / 900;
  for (int i = 0; i < pit_count; ++i) {
    cv::circle(pits, {rng.uniform(0, width), rng.uniform(0, height)}, rng.uniform(1, 4),
               cv::Scalar(rng.uniform(0.3, 0.7)), cv::FILLED, cv::LINE_AA);
  }
  cv::GaussianBlur(pits, pits, cv::Size(3, 3), 0.8);

  cv::Mat canvas(height, width, CV_32FC3);
  const cv::Vec3f steel(150, 150, 158);
  const cv::Vec3f rust(150, 82, 40);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float rust_share = 1 / (1 + std::exp(-8 * (rust_field.at<float>(y, x) - 0.2f)));
      const cv::Vec3f albedo = (1 - rust_share) * steel + rust_share * rust;
      const float light = shading.at<float>(y, x) * (1 + 0.45f * scale.at<float>(y, x)) *
                              (1 - pits.at<float>(y, x)) +
                          seams.at<float>(y, x);
      canvas.at<cv::Vec3f>(y, x) = albedo * light * 1.1f;
    }
  }
  return canvas;
}

// What the camera delivers: the canvas seen from origin (sub-pixel), optionally scaled and rotated
// about the frame's centre, with exposure flicker and sensor noise, as 8-bit gray or RGB.
struct View {
  double origin_x_px = 0;
  double origin_y_px = 0;
  double scale = 1;
  double rotation_rad = 0;
  int width_px = kDetailWidthPx;
  int height_px = kDetailHeightPx;
};

Image Capture(const cv::Mat& canvas, const View& view, bool rgb, std::mt19937& rng) {
  // output(u) = canvas(A u + t): rotation and scale about the frame centre, then the origin.
  const double c = std::cos(view.rotation_rad) / view.scale;
  const double s = std::sin(view.rotation_rad) / view.scale;
  const double cx = view.width_px / 2.0;
  const double cy = view.height_px / 2.0;
  const cv::Matx23d canvas_from_frame(c, -s, view.origin_x_px + cx - c * cx + s * cy, s, c,
                                      view.origin_y_px + cy - s * cx - c * cy);
  cv::Mat frame;
  cv::warpAffine(canvas, frame, canvas_from_frame, cv::Size(view.width_px, view.height_px),
                 cv::INTER_CUBIC | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT);
  std::normal_distribution<double> flicker(1.0, 0.02);
  cv::Mat noise(frame.size(), frame.type());
  cv::randn(noise, 0, 2.0);  // seeded through cv::theRNG() below
  frame = frame * flicker(rng) + noise;
  if (!rgb) cv::cvtColor(frame, frame, cv::COLOR_RGB2GRAY);
  cv::Mat bytes;
  frame.convertTo(bytes, rgb ? CV_8UC3 : CV_8UC1);
  Image image;
  image.width = bytes.cols;
  image.height = bytes.rows;
  image.channels = bytes.channels();
  image.data.assign(bytes.data, bytes.data + image.bytes());
  return image;
}

// The crop the stabilizer must return for a whole-pixel shift: input(u + border - shift).
Image ExpectedCrop(const Image& input, int border_px, int shift_x_px, int shift_y_px) {
  Image crop;
  crop.width = input.width - 2 * border_px;
  crop.height = input.height - 2 * border_px;
  crop.channels = input.channels;
  crop.data.resize(crop.bytes());
  const size_t row_bytes = static_cast<size_t>(crop.width) * crop.channels;
  for (int y = 0; y < crop.height; ++y) {
    const size_t from =
        (static_cast<size_t>(y + border_px - shift_y_px) * input.width + border_px - shift_x_px) *
        input.channels;
    std::memcpy(&crop.data[y * row_bytes], &input.data[from], row_bytes);
  }
  return crop;
}

class NccStabilizerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { canvas_ = new cv::Mat(RenderTubeWall(1800, 1500, 7)); }
  static void TearDownTestSuite() {
    delete canvas_;
    canvas_ = nullptr;
  }
  static const cv::Mat& canvas() { return *canvas_; }

  static cv::Mat* canvas_;
};
cv::Mat* NccStabilizerTest::canvas_ = nullptr;

// One stabilizer fed the jittered sequence: its options, and gray or the RGB frames.
struct JitterCase {
  std::string name;
  NccStabilizerOptions options;
  bool rgb = false;
};

struct JitterRun {
  double raw_rms_px = 0;       // the injected jitter, L2 norm about its mean
  double residual_rms_px = 0;  // what the applied shifts leave, against ground truth
  double estimate_rms_px = 0;  // what the sub-pixel estimates leave
  double max_residual_px = 0;
  double min_score = 1;
  int resets_after_first = 0;
  bool crops_match = true;  // kNearestPixel: the output is the input's pixels, unresampled
};

Image ToGray(const Image& rgb) {
  const cv::Mat from(rgb.height, rgb.width, CV_8UC3, const_cast<uint8_t*>(rgb.data.data()));
  cv::Mat gray;
  cv::cvtColor(from, gray, cv::COLOR_RGB2GRAY);
  Image image;
  image.width = gray.cols;
  image.height = gray.rows;
  image.channels = 1;
  image.data.assign(gray.data, gray.data + image.bytes());
  return image;
}

// Feeds frames jittered by a random translation per frame (kJitterRmsPx) about one view to one
// stabilizer per case (the same frames to all) and measures, against the true shifts, where the
// content lands in each output.
std::vector<JitterRun> RunJitter(const cv::Mat& canvas, const std::vector<JitterCase>& cases,
                                 uint32_t seed, int frames) {
  std::mt19937 rng(seed);
  cv::theRNG().state = seed;
  std::normal_distribution<double> jitter(0, kJitterRmsPx / std::sqrt(2.0));
  std::vector<std::unique_ptr<NccStabilizer>> stabilizers;
  for (const JitterCase& c : cases)
    stabilizers.push_back(std::make_unique<NccStabilizer>(c.options));
  std::vector<JitterRun> runs(cases.size());
  std::vector<double> residual_sq(cases.size(), 0), estimate_sq(cases.size(), 0);
  std::vector<cv::Point2d> injected;
  for (int k = 0; k < frames; ++k) {
    const cv::Point2d j(jitter(rng), jitter(rng));
    injected.push_back(j);
    View view;
    view.origin_x_px = 600 + j.x;
    view.origin_y_px = 500 + j.y;
    const Image rgb = Capture(canvas, view, true, rng);
    const Image gray = ToGray(rgb);
    for (size_t i = 0; i < cases.size(); ++i) {
      SCOPED_TRACE(cases[i].name);
      const Image& frame = cases[i].rgb ? rgb : gray;
      const StabilizedFrame out = stabilizers[i]->Stabilize(frame);
      EXPECT_TRUE(out.ok()) << out.error;
      if (k == 0) {
        EXPECT_EQ(out.reset_reason, StabilizationReset::kFirstFrame);
        continue;
      }
      JitterRun& run = runs[i];
      if (out.reset) ++run.resets_after_first;
      run.min_score = std::min(run.min_score, out.score);
      // Output content sits at j - shift in canvas pixels; it should stay where frame 0 put it.
      const cv::Point2d e = j - cv::Point2d(out.shift_x_px, out.shift_y_px) - injected[0];
      residual_sq[i] += e.dot(e);
      run.max_residual_px = std::max(run.max_residual_px, std::hypot(e.x, e.y));
      const cv::Point2d e_estimate =
          j - cv::Point2d(out.estimated_shift_x_px, out.estimated_shift_y_px) - injected[0];
      estimate_sq[i] += e_estimate.dot(e_estimate);
      if (cases[i].options.interpolation == ShiftInterpolation::kNearestPixel) {
        const Image expected =
            ExpectedCrop(frame, cases[i].options.border_px, static_cast<int>(out.shift_x_px),
                         static_cast<int>(out.shift_y_px));
        if (out.image.width != expected.width || out.image.height != expected.height ||
            out.image.channels != expected.channels || out.image.data != expected.data) {
          run.crops_match = false;
        }
      }
    }
  }
  cv::Point2d mean(0, 0);
  for (const cv::Point2d& j : injected) mean += j / frames;
  double raw_sq = 0;
  for (const cv::Point2d& j : injected) raw_sq += (j - mean).dot(j - mean);
  for (size_t i = 0; i < cases.size(); ++i) {
    runs[i].raw_rms_px = std::sqrt(raw_sq / frames);
    runs[i].residual_rms_px = std::sqrt(residual_sq[i] / (frames - 1));
    runs[i].estimate_rms_px = std::sqrt(estimate_sq[i] / (frames - 1));
  }
  return runs;
}

std::string Format(double value) {
  std::ostringstream text;
  text.precision(3);
  text << std::fixed << value;
  return text.str();
}

TEST(NccStabilizerOptionsTest, DefaultsAreThePapersAndBadOptionsAreRefused) {
  const NccStabilizerOptions defaults;
  EXPECT_DOUBLE_EQ(defaults.match_threshold, 0.95);  // m_thresh, section 4
  EXPECT_EQ(defaults.border_px, 40);                 // b, section 4
  EXPECT_EQ(ValidateNccStabilizerOptions(defaults), "");

  NccStabilizerOptions bad;
  bad.match_threshold = 1.0;
  EXPECT_NE(ValidateNccStabilizerOptions(bad).find("match_threshold"), std::string::npos);
  bad = {};
  bad.border_px = -1;
  EXPECT_NE(ValidateNccStabilizerOptions(bad, "detail").find("detail: border_px"),
            std::string::npos);
  bad = {};
  bad.max_shift_px = 0;
  EXPECT_NE(ValidateNccStabilizerOptions(bad).find("max_shift_px"), std::string::npos);
  bad = {};
  bad.pyramid_levels = 9;
  EXPECT_NE(ValidateNccStabilizerOptions(bad).find("pyramid_levels"), std::string::npos);
  bad = {};
  bad.refine_radius_px = 0;
  EXPECT_NE(ValidateNccStabilizerOptions(bad).find("refine_radius_px"), std::string::npos);
  bad = {};
  bad.min_template_stddev = std::nan("");
  EXPECT_NE(ValidateNccStabilizerOptions(bad).find("min_template_stddev"), std::string::npos);
  EXPECT_THROW(NccStabilizer{bad}, std::invalid_argument);
}

class NccStabilizerJitterTest : public NccStabilizerTest,
                                public ::testing::WithParamInterface<uint32_t> {};

// The paper's figure: 6.43 px RMS jitter in, a steady image out (section 4.4).
TEST_P(NccStabilizerJitterTest, RemovesThePapersJitterGrayRgbAndBilinear) {
  const uint32_t seed = GetParam();
  NccStabilizerOptions bilinear;
  bilinear.interpolation = ShiftInterpolation::kBilinear;
  const std::vector<JitterCase> cases = {
      {"gray", {}, false}, {"rgb", {}, true}, {"gray_bilinear", bilinear, false}};
  const std::vector<JitterRun> runs = RunJitter(canvas(), cases, seed, 120);
  for (size_t i = 0; i < cases.size(); ++i) {
    const JitterRun& run = runs[i];
    SCOPED_TRACE(cases[i].name);
    // The injected jitter is the paper's.
    EXPECT_GT(run.raw_rms_px, 0.8 * kJitterRmsPx);
    EXPECT_LT(run.raw_rms_px, 1.2 * kJitterRmsPx);
    EXPECT_EQ(run.resets_after_first, 0);
    EXPECT_GT(run.min_score, cases[i].options.match_threshold);
    EXPECT_LT(run.residual_rms_px, 1.0);
    EXPECT_LT(run.estimate_rms_px, 1.0);
    EXPECT_LT(run.max_residual_px, 2.0);
    EXPECT_TRUE(run.crops_match);
    const std::string prefix = cases[i].name + "_seed" + std::to_string(seed) + "_";
    RecordProperty(prefix + "raw_jitter_rms_px", Format(run.raw_rms_px));
    RecordProperty(prefix + "residual_jitter_rms_px", Format(run.residual_rms_px));
    RecordProperty(prefix + "estimate_residual_rms_px", Format(run.estimate_rms_px));
    std::cout << "[ jitter   ] " << cases[i].name << " seed " << seed << ": raw "
              << Format(run.raw_rms_px) << " px RMS, residual " << Format(run.residual_rms_px)
              << " px RMS (max " << Format(run.max_residual_px) << "), sub-pixel estimate "
              << Format(run.estimate_rms_px) << " px RMS, min score " << Format(run.min_score)
              << "\n";
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, NccStabilizerJitterTest, ::testing::Values(1u, 2u, 3u));

// The pyramid depth, refinement radius and search range change the cost, not the result (odd
// ranges exercise the rounding between levels; level 0 is the exhaustive full-resolution search).
TEST_F(NccStabilizerTest, OtherSearchSettingsStabilizeAsWell) {
  struct Setting {
    int pyramid_levels;
    int refine_radius_px;
    int max_shift_px;
  };
  std::vector<JitterCase> cases;
  for (const Setting& setting :
       {Setting{0, 1, 40}, Setting{1, 1, 41}, Setting{3, 1, 37}, Setting{2, 3, 43}}) {
    JitterCase c;
    c.name = "levels " + std::to_string(setting.pyramid_levels) + ", refine " +
             std::to_string(setting.refine_radius_px) + ", range " +
             std::to_string(setting.max_shift_px);
    c.options.pyramid_levels = setting.pyramid_levels;
    c.options.refine_radius_px = setting.refine_radius_px;
    c.options.max_shift_px = setting.max_shift_px;
    cases.push_back(c);
  }
  const std::vector<JitterRun> runs = RunJitter(canvas(), cases, 21, 30);
  for (size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(cases[i].name);
    EXPECT_EQ(runs[i].resets_after_first, 0);
    EXPECT_LT(runs[i].estimate_rms_px, 0.3);
    EXPECT_LT(runs[i].residual_rms_px, 1.0);
  }
}

// A large viewpoint change must restart the stabilization (frame placed as it is), never shift
// onto a wrong match; the frames after it stabilize against the new view.
TEST_F(NccStabilizerTest, LargeViewpointChangeResetsInsteadOfShifting) {
  struct Change {
    const char* name;
    View view;
  };
  View far_region;  // another part of the wall, also along the same tubes
  far_region.origin_x_px = 1000;
  far_region.origin_y_px = 950;
  View same_tubes_below;  // the same tube columns 450 px further down: only the texture differs
  same_tubes_below.origin_x_px = 600;
  same_tubes_below.origin_y_px = 950;
  View zoomed;  // the vehicle moved closer
  zoomed.origin_x_px = 600;
  zoomed.origin_y_px = 500;
  zoomed.scale = 1.3;
  View rotated;  // the vehicle yawed about the optical axis
  rotated.origin_x_px = 600;
  rotated.origin_y_px = 500;
  rotated.rotation_rad = 10 * M_PI / 180;
  for (const Change& change :
       {Change{"far_region", far_region}, Change{"same_tubes_below", same_tubes_below},
        Change{"zoomed", zoomed}, Change{"rotated", rotated}}) {
    SCOPED_TRACE(change.name);
    std::mt19937 rng(11);
    cv::theRNG().state = 11;
    NccStabilizer stabilizer;
    View before;
    before.origin_x_px = 600;
    before.origin_y_px = 500;
    for (int k = 0; k < 3; ++k) {
      before.origin_x_px += 3;
      ASSERT_EQ(stabilizer.Stabilize(Capture(canvas(), before, false, rng)).reset, k == 0);
    }
    const Image changed = Capture(canvas(), change.view, false, rng);
    const StabilizedFrame out = stabilizer.Stabilize(changed);
    ASSERT_TRUE(out.ok()) << out.error;
    EXPECT_TRUE(out.reset);
    EXPECT_EQ(out.reset_reason, StabilizationReset::kLowScore);
    EXPECT_LT(out.score, stabilizer.options().match_threshold);
    EXPECT_EQ(out.shift_x_px, 0);
    EXPECT_EQ(out.shift_y_px, 0);
    EXPECT_EQ(out.image.data, ExpectedCrop(changed, 40, 0, 0).data);
    RecordProperty(std::string(change.name) + "_score", Format(out.score));
    std::cout << "[ viewpoint] " << change.name << ": score " << Format(out.score) << "\n";

    // Jitter about the new view is removed relative to the new reference.
    View next = change.view;
    next.origin_x_px += 4.6;
    next.origin_y_px -= 2.3;
    const StabilizedFrame after = stabilizer.Stabilize(Capture(canvas(), next, false, rng));
    EXPECT_FALSE(after.reset) << StabilizationResetName(after.reset_reason);
    // A canvas displacement d shows in the frame as scale * R(-rotation) * d, and that is the
    // shift that puts the content back.
    const double c = std::cos(change.view.rotation_rad);
    const double s = std::sin(change.view.rotation_rad);
    EXPECT_NEAR(after.estimated_shift_x_px, change.view.scale * (c * 4.6 + s * -2.3), 0.3);
    EXPECT_NEAR(after.estimated_shift_y_px, change.view.scale * (-s * 4.6 + c * -2.3), 0.3);
  }
}

// Intended slow motion (a pan) accumulates a shift; past the border the crop could no longer hide
// it, so the stabilizer restarts there and follows on.
TEST_F(NccStabilizerTest, AccumulatedShiftBeyondTheBorderRestarts) {
  std::mt19937 rng(5);
  cv::theRNG().state = 5;
  NccStabilizer stabilizer;
  View view;
  view.origin_x_px = 600;
  view.origin_y_px = 500;
  int restart_frame = -1;
  for (int k = 1; k <= 20; ++k) {
    view.origin_x_px += 3;  // the content moves 3 px left per frame, so the shift is +3 px
    const StabilizedFrame out = stabilizer.Stabilize(Capture(canvas(), view, false, rng));
    ASSERT_TRUE(out.ok()) << out.error;
    if (k == 1) continue;
    if (out.reset) {
      EXPECT_EQ(out.reset_reason, StabilizationReset::kShiftOutOfRange);
      EXPECT_GT(out.score, 0.95);  // the match itself was good
      restart_frame = k;
      break;
    }
    EXPECT_NEAR(out.estimated_shift_x_px, 3.0 * (k - 1), 0.5);
    EXPECT_NEAR(out.estimated_shift_y_px, 0, 0.5);
  }
  // 3 px per frame from frame 1 passes 40 px at frame 15.
  EXPECT_EQ(restart_frame, 15);
  view.origin_x_px += 3;
  const StabilizedFrame next = stabilizer.Stabilize(Capture(canvas(), view, false, rng));
  EXPECT_FALSE(next.reset);
  EXPECT_NEAR(next.estimated_shift_x_px, 3.0, 0.5);
}

// The AOI tracker moved the detail AOI between two frames (by 30, -20 px on the sensor): told so,
// the stabilizer searches around the move and keeps the content where it was in the output; not
// told, a search of ±16 px misses it and restarts.
TEST_F(NccStabilizerTest, AnAoiMoveItIsToldOfContinuesTheStabilization) {
  NccStabilizerOptions options;
  options.max_shift_px = 16;
  View view;
  view.origin_x_px = 600;
  view.origin_y_px = 500;
  View moved = view;
  moved.origin_x_px += 30 + 3;  // the move and 3, 2 px of jitter
  moved.origin_y_px += -20 + 2;
  for (const bool told : {false, true}) {
    std::mt19937 rng(12);
    cv::theRNG().state = 12;
    NccStabilizer stabilizer(options);
    const Image first = Capture(canvas(), view, false, rng);
    const StabilizedFrame a = stabilizer.Stabilize(first);
    ASSERT_TRUE(a.ok()) << a.error;
    const Image second = Capture(canvas(), moved, false, rng);
    StabilizationHint hint;
    if (told) {
      hint.expected_motion_x_px = 30;
      hint.expected_motion_y_px = -20;
    }
    StabilizedFrame b;
    stabilizer.Stabilize(second, hint, &b);
    ASSERT_TRUE(b.ok()) << b.error;
    if (!told) {
      EXPECT_TRUE(b.reset) << "a ±16 px search found a 33 px motion";
      continue;
    }
    EXPECT_FALSE(b.reset) << StabilizationResetName(b.reset_reason);
    EXPECT_GT(b.score, 0.95);
    EXPECT_NEAR(b.estimated_shift_x_px, 33, 0.5);
    EXPECT_NEAR(b.estimated_shift_y_px, -18, 0.5);
    EXPECT_EQ(b.shift_x_px, 33);
    EXPECT_EQ(b.shift_y_px, -18);
    const Image expected = ExpectedCrop(second, options.border_px, 33, -18);
    EXPECT_TRUE(b.image.data == expected.data) << "not the input's pixels at the shift";
    // The same wall in both outputs: they differ by sensor noise only.
    const cv::Mat out_a(a.image.height, a.image.width, CV_8UC1,
                        const_cast<uint8_t*>(a.image.data.data()));
    const cv::Mat out_b(b.image.height, b.image.width, CV_8UC1,
                        const_cast<uint8_t*>(b.image.data.data()));
    cv::Mat difference;
    cv::absdiff(out_a, out_b, difference);
    EXPECT_LT(cv::mean(difference)[0], 6.0);
  }
}

// A restart places the frame at the caller's shift (a tracked object's offset from the centre),
// clamped to the border, instead of as it is; so does a frame the caller located.
TEST_F(NccStabilizerTest, ARestartOrALocatedFrameAppliesTheHintsShiftInsideTheBorder) {
  std::mt19937 rng(13);
  cv::theRNG().state = 13;
  NccStabilizer stabilizer;
  View view;
  view.origin_x_px = 600;
  view.origin_y_px = 500;
  StabilizationHint hint;
  hint.restart_shift_x_px = 12.4;
  hint.restart_shift_y_px = -7;
  const Image first = Capture(canvas(), view, false, rng);
  StabilizedFrame out;
  stabilizer.Stabilize(first, hint, &out);
  ASSERT_TRUE(out.ok()) << out.error;
  EXPECT_EQ(out.reset_reason, StabilizationReset::kFirstFrame);
  EXPECT_EQ(out.shift_x_px, 12);
  EXPECT_EQ(out.shift_y_px, -7);
  EXPECT_TRUE(out.image.data == ExpectedCrop(first, 40, 12, -7).data);
  // The next frame continues from there: 2 px more motion, 14 px of shift; the restart shift is
  // only for restarts.
  view.origin_x_px += 2;
  hint.restart_shift_x_px = -30;
  stabilizer.Stabilize(Capture(canvas(), view, false, rng), hint, &out);
  EXPECT_FALSE(out.reset);
  EXPECT_NEAR(out.estimated_shift_x_px, 14.4, 0.5);
  stabilizer.Reset();
  hint.restart_shift_x_px = 100;
  hint.restart_shift_y_px = -60;
  stabilizer.Stabilize(Capture(canvas(), view, false, rng), hint, &out);
  EXPECT_EQ(out.reset_reason, StabilizationReset::kRequested);
  EXPECT_EQ(out.shift_x_px, 40);
  EXPECT_EQ(out.shift_y_px, -40);
  // A frame the caller located (the object found in it) is placed at the shift without a match
  // and without a restart; the chain goes on from there.
  hint = {};
  hint.located = true;
  hint.restart_shift_x_px = -5;
  hint.restart_shift_y_px = 9;
  const Image located = Capture(canvas(), view, false, rng);
  stabilizer.Stabilize(located, hint, &out);
  EXPECT_TRUE(out.located);
  EXPECT_FALSE(out.reset);
  EXPECT_TRUE(std::isnan(out.score));
  EXPECT_TRUE(out.image.data == ExpectedCrop(located, 40, -5, 9).data);
  view.origin_y_px += 3;
  stabilizer.Stabilize(Capture(canvas(), view, false, rng), StabilizationHint{}, &out);
  EXPECT_FALSE(out.reset);
  EXPECT_NEAR(out.estimated_shift_x_px, -5, 0.5);
  EXPECT_NEAR(out.estimated_shift_y_px, 12, 0.5);
}

// A new AOI arrives as a different size (or format), or the AOI tracker says so: restart.
TEST_F(NccStabilizerTest, NewAoiOrSizeResets) {
  std::mt19937 rng(9);
  cv::theRNG().state = 9;
  NccStabilizer stabilizer;
  View view;
  view.origin_x_px = 600;
  view.origin_y_px = 500;
  ASSERT_EQ(stabilizer.Stabilize(Capture(canvas(), view, true, rng)).reset_reason,
            StabilizationReset::kFirstFrame);
  view.origin_x_px += 2;
  EXPECT_FALSE(stabilizer.Stabilize(Capture(canvas(), view, true, rng)).reset);

  View bigger = view;
  bigger.width_px = 640;
  bigger.height_px = 512;
  const StabilizedFrame resized = stabilizer.Stabilize(Capture(canvas(), bigger, true, rng));
  EXPECT_TRUE(resized.reset);
  EXPECT_EQ(resized.reset_reason, StabilizationReset::kFormatChanged);
  EXPECT_TRUE(std::isnan(resized.score));
  EXPECT_EQ(resized.image.width, 640 - 80);
  EXPECT_EQ(resized.image.height, 512 - 80);
  EXPECT_EQ(resized.image.channels, 3);

  const StabilizedFrame gray = stabilizer.Stabilize(Capture(canvas(), bigger, false, rng));
  EXPECT_EQ(gray.reset_reason, StabilizationReset::kFormatChanged);
  EXPECT_EQ(gray.image.channels, 1);

  bigger.origin_y_px += 2;
  EXPECT_FALSE(stabilizer.Stabilize(Capture(canvas(), bigger, false, rng)).reset);
  stabilizer.Reset();
  EXPECT_EQ(stabilizer.total_shift_y_px(), 0);
  const StabilizedFrame requested = stabilizer.Stabilize(Capture(canvas(), bigger, false, rng));
  EXPECT_EQ(requested.reset_reason, StabilizationReset::kRequested);
  EXPECT_EQ(requested.shift_y_px, 0);
  EXPECT_EQ(stabilizer.counters().frames, 6u);
  EXPECT_EQ(stabilizer.counters().resets, 4u);
}

// A featureless view (a clean painted patch, a lens cap) has no defined NCC peak: OpenCV scores a
// flat template 1 everywhere, which must not become a shift to the search corner.
TEST_F(NccStabilizerTest, FeaturelessFrameRestartsInsteadOfShifting) {
  std::mt19937 rng(3);
  cv::theRNG().state = 3;
  NccStabilizer stabilizer;
  View view;
  view.origin_x_px = 600;
  view.origin_y_px = 500;
  stabilizer.Stabilize(Capture(canvas(), view, false, rng));
  const cv::Mat flat_canvas(1500, 1800, CV_32FC3, cv::Scalar(120, 120, 120));
  const StabilizedFrame flat = stabilizer.Stabilize(Capture(flat_canvas, view, false, rng));
  ASSERT_TRUE(flat.ok()) << flat.error;
  EXPECT_EQ(flat.reset_reason, StabilizationReset::kFeatureless);
  EXPECT_EQ(flat.shift_x_px, 0);
  EXPECT_EQ(flat.shift_y_px, 0);
  // Back to texture: a flat predecessor gives no match either.
  const StabilizedFrame back = stabilizer.Stabilize(Capture(canvas(), view, false, rng));
  EXPECT_TRUE(back.reset);
  EXPECT_EQ(back.shift_x_px, 0);
}

// Bad input is refused with a message saying what is wrong, and leaves the state alone.
TEST_F(NccStabilizerTest, BadInputIsAnErrorNotACrash) {
  std::mt19937 rng(4);
  cv::theRNG().state = 4;
  NccStabilizer stabilizer;
  View view;
  view.origin_x_px = 600;
  view.origin_y_px = 500;
  ASSERT_TRUE(stabilizer.Stabilize(Capture(canvas(), view, false, rng)).ok());

  const auto error_of = [&](const Image& image) { return stabilizer.Stabilize(image).error; };
  EXPECT_NE(error_of(Image{}).find("empty"), std::string::npos);

  Image truncated = Capture(canvas(), view, false, rng);
  truncated.data.resize(truncated.data.size() - 100);
  EXPECT_NE(error_of(truncated).find("bytes"), std::string::npos);

  Image two_channels = Capture(canvas(), view, false, rng);
  two_channels.channels = 2;
  two_channels.width /= 2;
  EXPECT_NE(error_of(two_channels).find("channels"), std::string::npos);

  View tiny = view;
  tiny.width_px = 80;
  tiny.height_px = 200;
  EXPECT_NE(error_of(Capture(canvas(), tiny, false, rng)).find("border"), std::string::npos);
  tiny.width_px = 100;  // 25 px wide at level 2: a 3 px template inside the 11 px search
  EXPECT_NE(error_of(Capture(canvas(), tiny, false, rng)).find("too small"), std::string::npos);

  Image negative;
  negative.width = -600;
  negative.height = 480;
  EXPECT_NE(error_of(negative).find("empty"), std::string::npos);

  const StabilizedFrame refused = stabilizer.Stabilize(Image{});
  EXPECT_FALSE(refused.ok());
  EXPECT_TRUE(refused.image.empty());
  EXPECT_EQ(stabilizer.counters().rejected, 7u);

  // The predecessor is still the last good frame: the next one stabilizes against it.
  view.origin_x_px -= 5;
  const StabilizedFrame next = stabilizer.Stabilize(Capture(canvas(), view, false, rng));
  EXPECT_FALSE(next.reset) << StabilizationResetName(next.reset_reason);
  EXPECT_NEAR(next.estimated_shift_x_px, -5, 0.3);
}

}  // namespace
}  // namespace kestrel::agent::camera
