// kestrel-stabilization-bench: the NCC stabilizer's cost per 600x480 detail frame (the budget on
// this machine is 3 ms; the board is a 1 GHz Cortex-A9), gray and RGB, on a textured tube wall
// jittered by the paper's 6.43 px RMS so every frame is a real match, not a restart.
// JSON with --benchmark_format=json.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "agent/camera/ncc_stabilizer.h"

namespace kestrel::agent::camera {
namespace {

constexpr int kWidthPx = 600;
constexpr int kHeightPx = 480;
constexpr int kFrames = 16;

// Vertical tubes with cylindrical shading under multiplicative scale texture, 0..255 RGB.
cv::Mat TubeWall(int width, int height) {
  cv::RNG rng(7);
  cv::Mat texture(height / 8 + 2, width / 8 + 2, CV_32F);
  rng.fill(texture, cv::RNG::UNIFORM, -1.0, 1.0);
  cv::resize(texture, texture, cv::Size(), 8, 8, cv::INTER_CUBIC);
  cv::Mat fine(height, width, CV_32F);
  rng.fill(fine, cv::RNG::UNIFORM, -1.0, 1.0);
  cv::GaussianBlur(fine, fine, cv::Size(0, 0), 1.5);
  cv::Mat canvas(height, width, CV_32FC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double u = std::fmod(x, 150.0) / 75.0 - 1;
      const double shading = 0.3 + 0.6 * std::sqrt(std::max(0.0, 1 - u * u));
      const double light =
          shading * (1 + 0.4 * texture.at<float>(y, x) + 1.5 * fine.at<float>(y, x));
      canvas.at<cv::Vec3f>(y, x) = cv::Vec3f(150, 120, 100) * static_cast<float>(light);
    }
  }
  return canvas;
}

std::vector<Image> JitteredFrames(bool rgb) {
  const cv::Mat canvas = TubeWall(1000, 900);
  std::mt19937 rng(1);
  std::normal_distribution<double> jitter(0, 6.43 / std::sqrt(2.0));
  cv::theRNG().state = 1;
  std::vector<Image> frames;
  for (int k = 0; k < kFrames; ++k) {
    const cv::Matx23d canvas_from_frame(1, 0, 200 + jitter(rng), 0, 1, 200 + jitter(rng));
    cv::Mat frame;
    cv::warpAffine(canvas, frame, canvas_from_frame, cv::Size(kWidthPx, kHeightPx),
                   cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
    cv::Mat noise(frame.size(), frame.type());
    cv::randn(noise, 0, 2.0);
    frame += noise;
    if (!rgb) cv::cvtColor(frame, frame, cv::COLOR_RGB2GRAY);
    frame.convertTo(frame, rgb ? CV_8UC3 : CV_8UC1);
    Image image;
    image.width = frame.cols;
    image.height = frame.rows;
    image.channels = frame.channels();
    image.data.assign(frame.data, frame.data + image.bytes());
    frames.push_back(std::move(image));
  }
  return frames;
}

void Stabilize(benchmark::State& state, bool rgb, ShiftInterpolation interpolation) {
  const std::vector<Image> frames = JitteredFrames(rgb);
  NccStabilizerOptions options;
  options.interpolation = interpolation;
  NccStabilizer stabilizer(options);
  // The pipeline's loop reuses one result, so the output buffer is not allocated per frame.
  StabilizedFrame out;
  size_t k = 0;
  for (auto _ : state) {
    stabilizer.Stabilize(frames[k++ % frames.size()], &out);
    benchmark::DoNotOptimize(out.image.data.data());
  }
  // Restarts would skip the matching and flatter the figure: they must stay at the first frame.
  state.counters["resets"] = static_cast<double>(stabilizer.counters().resets);
  state.counters["frames"] = static_cast<double>(stabilizer.counters().frames);
  state.SetLabel(rgb ? "600x480 RGB" : "600x480 gray");
}

void BM_StabilizeGray(benchmark::State& state) {
  Stabilize(state, false, ShiftInterpolation::kNearestPixel);
}
void BM_StabilizeRgb(benchmark::State& state) {
  Stabilize(state, true, ShiftInterpolation::kNearestPixel);
}
void BM_StabilizeRgbBilinear(benchmark::State& state) {
  Stabilize(state, true, ShiftInterpolation::kBilinear);
}

BENCHMARK(BM_StabilizeGray)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StabilizeRgb)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StabilizeRgbBilinear)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace kestrel::agent::camera
