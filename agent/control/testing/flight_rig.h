#pragma once
// The twin's vehicle (flight controller and dynamics, a floor and nothing else) flown by the
// cascade PositionLoop → VelocityLoop, for the control tests: physics at 1 kHz, control at
// 200 Hz, the loops fed the true position, velocity and yaw (a perfect estimate) and the flight
// controller's reported roll, pitch, yaw rate and ground contact, as the agent would see them.

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>

#include "agent/control/position_loop.h"
#include "agent/control/vehicle_state.h"
#include "agent/control/velocity_loop.h"
#include "agent/sim/testing/vehicle_rig.h"

namespace kestrel::agent::control::testing {

struct FlightRig {
  sim::testing::VehicleRig rig;
  PositionLoopOptions position_options;
  VelocityLoopOptions velocity_options;
  std::unique_ptr<PositionLoop> position;
  std::unique_ptr<VelocityLoop> velocity;
  int decimation = 5;  // physics steps per control step
  double time_s = 0;   // since Start

  // Builds the loops from the options and places the vehicle (airborne above 0.3 m).
  void Start(const Eigen::Vector3d& position_m, double yaw_rad = 0, uint64_t seed = 1) {
    rig.Start(position_m, yaw_rad, seed);
    position = std::make_unique<PositionLoop>(position_options);
    velocity = std::make_unique<VelocityLoop>(velocity_options);
    time_s = 0;
  }

  double control_dt_s() const { return decimation / rig.vehicle.physics_rate_hz; }

  // The state as the agent would estimate it with a perfect localization.
  VehicleState Estimate() const {
    const sim::BodyState& s = rig.state();
    const drivers::FlightControllerStatus fc = rig.fc->Status();
    VehicleState out;
    out.time = s.time;
    out.position_m = s.position_world;
    out.velocity_mps = s.velocity_world;
    out.yaw_rad = s.yaw_rad;
    out.roll_rad = fc.roll_rad;
    out.pitch_rad = fc.pitch_rad;
    out.yaw_rate_radps = fc.yaw_rate_radps;
    out.on_ground = fc.on_ground;
    return out;
  }

  // Flies for seconds: at each control step reference(state) gives the velocity reference the
  // inner loops fly, then each() runs (after the command, before the physics).
  void Fly(double seconds, const std::function<VelocityReference(const VehicleState&)>& reference,
           const std::function<void()>& each = {}) {
    const int steps = static_cast<int>(std::lround(seconds * rig.vehicle.physics_rate_hz));
    for (int i = 0; i < steps; ++i) {
      if (i % decimation == 0) {
        const VehicleState state = Estimate();
        rig.fc->Command(
            velocity->Update(reference(state), state, rig.fc->Status(), control_dt_s()));
        if (each) each();
      }
      rig.Step();
      time_s += 1.0 / rig.vehicle.physics_rate_hz;
    }
  }

  // Flies toward target with the outer loops for seconds.
  void FlyTo(const PositionTarget& target, double seconds, double max_speed_mps,
             double max_climb_mps, const std::function<void()>& each = {}) {
    Fly(
        seconds,
        [&](const VehicleState& state) {
          return position->Update(target, state, control_dt_s(), max_speed_mps, max_climb_mps);
        },
        each);
  }

  const sim::BodyState& truth() const { return rig.state(); }
};

// A step response's figures from samples of the progress toward a step of the given size (0 at
// the start, size when there): overshoot as a fraction of the step, settling time into ±band.
class StepRecorder {
 public:
  StepRecorder(double size, double band) : size_(size), band_(band) {}
  void Sample(double t_s, double progress) {
    peak_ = std::max(peak_, progress / size_);
    if (std::abs(progress - size_) > band_)
      settled_at_s_ = std::numeric_limits<double>::quiet_NaN();
    else if (std::isnan(settled_at_s_))
      settled_at_s_ = t_s;
    if (reached_90_s_ < 0 && progress >= 0.9 * size_) reached_90_s_ = t_s;
    last_ = progress;
  }
  double overshoot() const { return std::max(0.0, peak_ - 1); }
  // Infinity when the last sample was outside the band.
  double settling_s() const {
    return std::isnan(settled_at_s_) ? std::numeric_limits<double>::infinity() : settled_at_s_;
  }
  // Negative until 90 % of the step was reached.
  double reached_90_s() const { return reached_90_s_; }
  double last() const { return last_; }

 private:
  double size_, band_;
  double peak_ = -std::numeric_limits<double>::infinity();
  double settled_at_s_ = std::numeric_limits<double>::quiet_NaN();
  double reached_90_s_ = -1;
  double last_ = 0;
};

// The first seed from 1 on whose flight controller draws |pitch bias| >= at_least_rad.
inline uint64_t SeedWithBias(double at_least_rad, uint64_t from = 1) {
  const sim::FlightControllerOptions o;
  uint64_t seed = from;
  while (std::abs(sim::FlightControllerSim(o, sim::VehicleOptions{}, seed).pitch_bias_rad()) <
         at_least_rad)
    ++seed;
  return seed;
}

}  // namespace kestrel::agent::control::testing
