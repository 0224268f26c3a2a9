// The planar SLAM's cost per scan of the twin's Hokuyo (1081 beams) in the boiler, as the agent
// runs it: a slow flight along the chamber, the motion prior from the true increment with IMU-like
// noise (σ 1 cm and 0.3° per scan). Counters: ms_per_scan, and the particles' grids' peak memory
// (OccupancyGrid::unshared_bytes summed over the particles).

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "agent/sim/laser_sim.h"
#include "agent/sim/world.h"
#include "agent/slam/planar_slam.h"

namespace kestrel {
namespace {

using agent::slam::MotionPrior;
using agent::slam::PlanarSlam;
using agent::slam::PlanarSlamOptions;
using agent::slam::Proposal;
using geometry::Pose2D;

constexpr int kScans = 400;  // 10 s at 40 Hz
constexpr double kNoiseM = 0.01, kNoiseRad = 0.3 * M_PI / 180;

struct Recording {
  std::vector<agent::drivers::RangeScan> scans;
  std::vector<Pose2D> truth;  // world_T_body at each scan's first beam
};

Pose2D PathAt(double t_s) {
  // A slow ellipse around the chamber's centre at 10 m, turning as it goes (0.2 m/s, 4°/s).
  Pose2D p;
  const double w = 0.2 / 1.5;
  p.translation = Eigen::Vector2d(3.8 + 1.5 * std::cos(w * t_s), 5.5 + 2.5 * std::sin(w * t_s));
  p.yaw_rad = 0.5 + 0.07 * t_s;
  return p;
}

const Recording& Boiler() {
  static const Recording recording = [] {
    static agent::sim::World world;
    const std::string problem = agent::sim::LoadWorld(
        std::string(KESTREL_SOURCE_DIR_DEFAULT) + "/resources/worlds/boiler.yaml", &world);
    if (!problem.empty()) throw std::runtime_error(problem);
    agent::sim::LaserSim laser(agent::sim::LaserSimOptions(), &world, 7);
    Recording r;
    const double step_s = 0.001;
    for (int tick = 0; static_cast<int>(r.scans.size()) < kScans; ++tick) {
      const double t = tick * step_s;
      const Pose2D p = PathAt(t);
      agent::sim::BodyState s;
      s.time = std::chrono::duration_cast<Time>(std::chrono::duration<double>(t));
      s.position_world = Eigen::Vector3d(p.translation.x(), p.translation.y(), 10.0);
      s.yaw_rad = p.yaw_rad;
      s.world_R_body = agent::sim::RotationFromEuler(0, 0, p.yaw_rad);
      laser.Update(s);
      if (auto scan = laser.TakeScan()) {
        const double t0 = std::chrono::duration<double>(scan->time).count();
        r.truth.push_back(PathAt(t0));
        r.scans.push_back(std::move(*scan));
      }
    }
    return r;
  }();
  return recording;
}

void BM_PlanarSlamBoiler(benchmark::State& state) {
  const Recording* rec = nullptr;
  try {
    rec = &Boiler();
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  PlanarSlamOptions options;
  options.particles = static_cast<int>(state.range(0));
  options.proposal = state.range(1) == 0 ? Proposal::kImu : Proposal::kScanMatch;
  double seconds = 0, peak_bytes = 0, error_m = 0;
  int64_t scans = 0;
  uint64_t seed = 1;
  for (auto _ : state) {
    PlanarSlam slam(options, seed);
    std::mt19937_64 rng(seed++);
    std::normal_distribution<double> n01(0.0, 1.0);
    for (size_t i = 0; i < rec->scans.size(); ++i) {
      MotionPrior prior;
      if (i > 0) {
        prior.delta = rec->truth[i - 1].Inverse() * rec->truth[i];
        prior.delta.translation += kNoiseM * Eigen::Vector2d(n01(rng), n01(rng));
        prior.delta.yaw_rad += kNoiseRad * n01(rng);
        prior.covariance =
            Eigen::Vector3d(kNoiseM * kNoiseM, kNoiseM * kNoiseM, kNoiseRad * kNoiseRad)
                .asDiagonal();
      }
      const auto start = std::chrono::steady_clock::now();
      const agent::slam::SlamUpdate& u = slam.Update(rec->scans[i], prior);
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      benchmark::DoNotOptimize(u);
      peak_bytes = std::max(peak_bytes, static_cast<double>(slam.grid_unshared_bytes()));
      ++scans;
    }
    // The final estimate against the truth, relative to the start (the SLAM starts at identity).
    const Pose2D truth = rec->truth.front().Inverse() * rec->truth.back();
    error_m = (slam.last().world_T_body.translation - truth.translation).norm();
  }
  state.counters["ms_per_scan"] = 1000 * seconds / static_cast<double>(std::max<int64_t>(1, scans));
  state.counters["grid_peak_bytes"] = peak_bytes;
  state.counters["final_error_m"] = error_m;
}
BENCHMARK(BM_PlanarSlamBoiler)
    ->ArgNames({"particles", "scan_match"})
    ->ArgsProduct({{10, 30, 100}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace kestrel
