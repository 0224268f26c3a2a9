#pragma once
// The agent's view of the flight controller: it takes velocity setpoints and reports the vehicle
// state. Implemented by the simulated vehicle (sim/) and, on hardware, by the autopilot driver.

#include <Eigen/Core>

#include "shared/time/time.h"

namespace kestrel::agent::drivers {

struct VehicleState {
  Time time{};
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();    // world frame
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();  // world frame
  double yaw_rad = 0;
  double yaw_rate_radps = 0;
  double battery_v = 0;
  double battery_percent = 0;
  bool on_ground = false;
};

class FlightController {
 public:
  virtual ~FlightController() = default;
  // Commands a world-frame velocity and a yaw rate, held until the next setpoint.
  virtual void SetVelocitySetpoint(const Eigen::Vector3d& velocity_mps_world, double yaw_rate_radps) = 0;
  // Returns the latest vehicle state.
  virtual VehicleState State() const = 0;
};

}  // namespace kestrel::agent::drivers
