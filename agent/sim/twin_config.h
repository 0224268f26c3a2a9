#pragma once
// The twin's vehicle as a list of device files (resources/config/twin.yaml): the airframe with its
// flight controller, the IMU, the laser, the up/down range sensors (sonar or Leddar), the camera
// and the IR motion tracking. Each device file carries its datasheet numbers; this loads and
// validates them all, reporting every problem with its file and line.

#include <optional>
#include <string>

#include "agent/sim/airflow.h"
#include "agent/sim/camera_sim.h"
#include "agent/sim/flight_controller_sim.h"
#include "agent/sim/imu_sim.h"
#include "agent/sim/ir_tracking_sim.h"
#include "agent/sim/laser_sim.h"
#include "agent/sim/range_sensor_sim.h"
#include "agent/sim/vehicle_dynamics.h"
#include "agent/sim/world.h"

namespace kestrel::agent::sim {

struct TwinConfig {
  VehicleOptions vehicle;
  FlightControllerOptions flight_controller;
  ImuOptions imu;
  LaserSimOptions laser;
  RangeSensorOptions range_sensors;  // one model for both the up and the down sensor
  CameraOptions camera;              // used when the twin serves its camera
  IrTrackingOptions ir_tracking;
  double truth_log_rate_hz = 50;
  // Where the vehicle starts instead of the world's start (tests that begin in flight next to a
  // wall); landed is then ignored: airborne unless the gear is within 0.3 m of a surface.
  std::optional<StartPose> start_override;
};

// Loads path (a `twin:` map naming the device files, relative to it) into *config. Returns an empty
// string or every problem found, one per line.
std::string LoadTwinConfig(const std::string& path, TwinConfig* config);

}  // namespace kestrel::agent::sim
