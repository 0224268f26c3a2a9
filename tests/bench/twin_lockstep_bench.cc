// The twin's lockstep speed (issue 3's target: the full sensor suite without the camera at least
// 20× real time on one core): the twin alone in the boiler, and the whole agent flying the boiler
// inspection mission. The counter real_time_factor is simulated seconds per wall-clock second.

#include <benchmark/benchmark.h>

#include "agent/app/agent.h"
#include "agent/sim/twin.h"
#include "shared/testing/test_files.h"

namespace kestrel {
namespace {

std::string Source(const std::string& relative) {
  return std::string(KESTREL_SOURCE_DIR_DEFAULT) + "/" + relative;
}

// The twin with every sensor but the camera, hovering 1.5 m above the platform: ten seconds per
// iteration, the vehicle held by the agent's velocity controller on the truth.
void BM_TwinLockstepBoilerSensorSuite(benchmark::State& state) {
  agent::sim::TwinConfig config;
  const std::string problem =
      agent::sim::LoadTwinConfig(Source("resources/config/twin.yaml"), &config);
  if (!problem.empty()) {
    state.SkipWithError(problem.c_str());
    return;
  }
  std::string error;
  auto twin = agent::sim::Twin::Create(Source("resources/worlds/boiler.yaml"), config, 1, &error);
  if (!twin) {
    state.SkipWithError(error.c_str());
    return;
  }
  agent::control::VelocityLoop controller{agent::control::VelocityLoopOptions{}};
  const double target_z = twin->truth().position_world.z() + 1.5;
  Time now{};
  uint64_t scans = 0;
  std::vector<agent::sim::TimedInputReport> reports;
  for (auto _ : state) {
    for (int tick = 0; tick < 2000; ++tick) {  // 10 s at the agent's 200 Hz
      now += std::chrono::milliseconds(5);
      twin->AdvanceTo(now);
      const agent::sim::BodyState& s = twin->truth();
      const Eigen::Vector3d v_set(0, 0, std::clamp(target_z - s.position_world.z(), -0.5, 0.5));
      const agent::drivers::FlightControllerStatus fc = twin->flight_controller().Status();
      agent::control::VehicleState vs;  // the truth: this measures the twin, not the estimate
      vs.velocity_mps = s.velocity_world;
      vs.yaw_rad = s.yaw_rad;
      vs.roll_rad = fc.roll_rad;
      vs.pitch_rad = fc.pitch_rad;
      vs.on_ground = fc.on_ground;
      twin->flight_controller().Command(controller.Update({v_set, 0}, vs, fc, 0.005));
      while (twin->laser().TakeScan()) ++scans;
      benchmark::DoNotOptimize(twin->imu().TakeSamples());
      benchmark::DoNotOptimize(twin->range_down().TakeReading());
      benchmark::DoNotOptimize(twin->range_up().TakeReading());
      for (size_t c = 0; c < config.ir_tracking.cameras.size(); ++c)
        twin->ir_tracking().TakeReports(static_cast<int>(c), &reports);
    }
  }
  state.counters["real_time_factor"] =
      benchmark::Counter(10.0 * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["scans"] = static_cast<double>(scans);
  state.counters["altitude_m"] = twin->truth().position_world.z();
}

// The whole agent (twin, flight modes, velocity controller, mission executor) flying
// resources/missions/boiler_demo.yaml headless: one mission per iteration.
void BM_AgentLockstepBoilerMission(benchmark::State& state) {
  std::string problem;
  auto mission = mission::LoadMissionFile(Source("resources/missions/boiler_demo.yaml"), &problem);
  if (!mission) {
    state.SkipWithError(problem.c_str());
    return;
  }
  double simulated_s = 0;
  bool succeeded = true;
  for (auto _ : state) {
    agent::app::AgentSetup setup;
    setup.world_path = Source("resources/worlds/boiler.yaml");
    setup.serve_link = false;
    setup.mission = mission;
    setup.log = [](const std::string&) {};
    std::string error;
    auto agent = agent::app::Agent::Create(
        setup, agent::app::ParamStore(agent::app::AgentParamSpecs()), &error);
    if (!agent) {
      state.SkipWithError(error.c_str());
      return;
    }
    while (!agent->mission_done() && agent->next_tick() < Seconds(300))
      agent->RunUntil(agent->next_tick());
    simulated_s += agent->figures().duration_s;
    succeeded = succeeded && agent->mission()->succeeded();
  }
  state.counters["real_time_factor"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.counters["mission_s"] = simulated_s / static_cast<double>(state.iterations());
  if (!succeeded) state.SkipWithError("the mission failed");
}

BENCHMARK(BM_TwinLockstepBoilerSensorSuite)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_AgentLockstepBoilerMission)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace kestrel
