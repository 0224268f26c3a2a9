#pragma once
// The vehicle's state as the agent's control believes it: what the flight modes and the loops work
// from. The agent fills it from the localization's estimate (position, velocity, heading) and the
// flight controller's status (attitude, battery, ground contact); never from the twin's truth.

#include <Eigen/Core>

#include "shared/time/time.h"

namespace kestrel::agent::control {

struct VehicleState {
  Time time{};
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();    // world frame
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();  // world frame
  double roll_rad = 0, pitch_rad = 0;
  double yaw_rad = 0;
  double yaw_rate_radps = 0;
  double battery_v = 0;
  double battery_percent = 0;
  bool on_ground = false;
  // False while the localization is lost: the position cannot be flown to, only the velocity
  // estimate and the range sensors are to be trusted.
  bool position_valid = true;
};

}  // namespace kestrel::agent::control
