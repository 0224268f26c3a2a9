#pragma once
// The minimal simulation's vehicle: a point with a first-order response to velocity setpoints,
// kept out of the world's solids. Records every contact. The digital twin's dynamics replace it.

#include <string>
#include <vector>

#include "agent/drivers/flight_controller.h"
#include "agent/sim/world.h"

namespace kestrel::agent::sim {

struct VehicleSimOptions {
  double velocity_time_constant_s = 0.3;
  double radius_m = 0.35;
  double battery_endurance_s = 1200;
};

struct Contact {
  Time time{};
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double speed_mps = 0;  // speed toward the solid when contact began
  std::string what;
};

class VehicleSim : public drivers::FlightController {
 public:
  VehicleSim(const VehicleSimOptions& options, const World* world);

  void SetVelocitySetpoint(const Eigen::Vector3d& velocity_mps_world, double yaw_rate_radps) override;
  drivers::VehicleState State() const override { return state_; }

  // Advances the vehicle by dt, ending at time now.
  void Step(Time now, double dt_s);

  const std::vector<Contact>& contacts() const { return contacts_; }
  // Smallest clearance between the vehicle's hull and any solid seen so far.
  double min_clearance_m() const { return min_clearance_m_; }
  double distance_flown_m() const { return distance_flown_m_; }

 private:
  const VehicleSimOptions options_;
  const World* world_;
  drivers::VehicleState state_;
  Eigen::Vector3d setpoint_mps_ = Eigen::Vector3d::Zero();
  double yaw_rate_setpoint_ = 0;
  std::vector<Contact> contacts_;
  bool in_contact_ = false;
  double min_clearance_m_;
  double distance_flown_m_ = 0;
  double flight_time_s_ = 0;
};

}  // namespace kestrel::agent::sim
