// The collision guard's cost from scan in to alarm out, per scan of the twin's Hokuyo (1081
// beams): AddScan, the up and down readings, Update, Limit of a velocity command and
// TakeLevelChanges, as the agent runs them each scan: the time per iteration is the time per scan.
// Target: well under 1 ms per scan.
// Scenarios: flying at 1 m/s toward a wall with a box obstacle (alarms rise, the limiter cuts),
// and hovering in a corner inside d_min (the limiter's retreat, two projections per call).

#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "agent/safety/collision_guard.h"
#include "agent/safety/fake_range_scan.h"

namespace kestrel {
namespace {

using agent::drivers::RangeDirection;
using agent::safety::CollisionGuard;
using agent::safety::CollisionOptions;
namespace fake = agent::safety::testing;

constexpr int kScans = 2400;  // 60 s at 40 Hz

// Scans of a flight at speed_mps toward a wall start_m ahead, a 0.4 m box ahead-left, 1.5 cm noise.
std::vector<agent::drivers::RangeScan> Flight(double start_m, double speed_mps) {
  std::mt19937 rng(1);
  std::vector<agent::drivers::RangeScan> scans;
  scans.reserve(kScans);
  for (int k = 0; k < kScans; ++k) {
    const double t_s = k * fake::kHokuyoPeriodS;
    // Back and forth between start_m and 1 m so the alarms keep rising and falling.
    const double period_s = 2.0 * (start_m - 1.0) / speed_mps;
    const double phase = std::fmod(t_s, period_s) / period_s;
    const double front_m = start_m - (start_m - 1.0) * (phase < 0.5 ? 2 * phase : 2 - 2 * phase);
    std::vector<fake::Segment> walls = fake::Room(front_m, 2.0, 4.0, 2.0);
    fake::AddBox(Eigen::Vector2d(front_m - 0.5, 1.0), 0.4, &walls);
    scans.push_back(fake::HokuyoScan(Seconds(t_s), walls, 0.015, &rng, k));
  }
  return scans;
}

void Run(benchmark::State& state, const std::vector<agent::drivers::RangeScan>& scans,
         const Eigen::Vector3d& command) {
  auto guard = std::make_unique<CollisionGuard>(CollisionOptions{});
  size_t i = 0;
  int64_t limited = 0, changes = 0;
  for (auto _ : state) {
    if (i == scans.size()) {
      state.PauseTiming();
      guard = std::make_unique<CollisionGuard>(CollisionOptions{});
      i = 0;
      state.ResumeTiming();
    }
    const agent::drivers::RangeScan& scan = scans[i++];
    guard->AddScan(scan);
    guard->AddRange(fake::SonarReading(RangeDirection::kUp, 2.0, scan.time));
    guard->AddRange(fake::SonarReading(RangeDirection::kDown, 1.5, scan.time));
    guard->Update(scan.time);
    const agent::safety::LimitResult r = guard->Limit(command, scan.time, false);
    limited += r.limited;
    changes += static_cast<int64_t>(guard->TakeLevelChanges().size());
    benchmark::DoNotOptimize(r);
  }
  state.counters["scans_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["limited_fraction"] =
      static_cast<double>(limited) / static_cast<double>(std::max<int64_t>(1, state.iterations()));
  state.counters["level_rises"] = static_cast<double>(changes);
}

void BM_ScanToAlarmApproach(benchmark::State& state) {
  static const std::vector<agent::drivers::RangeScan> scans = Flight(6.0, 1.0);
  Run(state, scans, Eigen::Vector3d(1.0, 0.3, 0.0));
}
BENCHMARK(BM_ScanToAlarmApproach)->Unit(benchmark::kMicrosecond);

void BM_ScanToAlarmCornerInsideDMin(benchmark::State& state) {
  static const std::vector<agent::drivers::RangeScan> scans = [] {
    std::mt19937 rng(2);
    std::vector<agent::drivers::RangeScan> s;
    for (int k = 0; k < kScans; ++k) {
      s.push_back(fake::HokuyoScan(Seconds(k * fake::kHokuyoPeriodS),
                                   fake::Room(0.3 + 0.345, 0.35 + 0.28, 4.0, 3.0), 0.015, &rng, k));
    }
    return s;
  }();
  Run(state, scans, Eigen::Vector3d(0.5, 0.5, 0.0));
}
BENCHMARK(BM_ScanToAlarmCornerInsideDMin)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace kestrel
