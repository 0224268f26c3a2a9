#pragma once
// The flight modes the operator commands (velocity, virtual point, go-to, hold, takeoff, land,
// return) and the failsafes' hold, land and return, turned into a setpoint for the loops: either a
// velocity (joystick directions) or a position with a heading (everything else). Every mode change
// comes from a command that is accepted or refused with a reason. Velocity commands expire after
// the deadman time: a silent operator means hold, never "keep going".

#include <Eigen/Core>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "agent/control/flown_path.h"
#include "agent/control/vehicle_state.h"
#include "shared/protocol/messages.h"

namespace kestrel::agent::control {

struct ModeOptions {
  double deadman_s = 0.5;
  double max_speed_mps = 1.0;
  double max_climb_mps = 0.5;
  double max_yaw_rate_radps = 1.0;
  double takeoff_altitude_m = 1.0;       // above the surface the vehicle takes off from
  double goto_tolerance_m = 0.10;        // a go-to ends within this of its target...
  double goto_yaw_tolerance_rad = 0.05;  // ...and this of its heading
  double return_speed_mps = 0.5;         // along the flown path, back to the takeoff point
  double return_crumb_reached_m = 0.3;
  double max_target_distance_m = 50;  // a go-to or virtual point farther than this is refused
  FlownPathOptions path;
};

// What the loops are to fly now.
struct Setpoint {
  enum class Kind {
    kMotorsOff,  // landed
    kVelocity,   // velocity_mps_world and yaw_rate_radps
    kPosition,   // position_m with heading yaw_rad; velocity_mps_world is a feed-forward
  };
  Kind kind = Kind::kMotorsOff;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0;
  Eigen::Vector3d velocity_mps_world = Eigen::Vector3d::Zero();
  double yaw_rate_radps = 0;
  // Takeoff and landing: this vertical speed instead of the altitude loop's (NaN: none).
  double climb_mps = std::numeric_limits<double>::quiet_NaN();
  // Velocity with the vertical stick centred: hold this altitude (a non-pilot's stick at rest
  // means stay, in height too). NaN: none.
  double hold_altitude_m = std::numeric_limits<double>::quiet_NaN();
  // Takeoff and landing: the floor guard must let the vehicle reach the ground.
  bool floor_allowed = false;
  double max_speed_mps = 0;
  double max_climb_mps = 0;
};

// Something the operator should be told.
struct ModeEvent {
  protocol::Severity severity;
  std::string text;
};

class ModeManager {
 public:
  ModeManager(const ModeOptions& options, const control::VehicleState& initial);

  // Applies an operator command; returns an empty string when accepted, otherwise why not.
  std::string HandleCommand(const protocol::Command& command, const control::VehicleState& state,
                            Time now);

  // Failsafe actions; reason goes to the operator. Hold holds position at once (or, with the
  // position invalid, zero velocity); Land lands where the vehicle is; ReturnHome flies back along
  // the flown path and lands at the takeoff point, and returns why not when it cannot (then the
  // caller lands instead).
  void Hold(const control::VehicleState& state, const std::string& reason);
  void Land(const control::VehicleState& state, const std::string& reason);
  std::string ReturnHome(const control::VehicleState& state, const std::string& reason);

  // Returns the setpoint for the current mode and state; expires stale velocity commands, ends
  // go-to, takeoff and landing, and records the flown path.
  Setpoint Update(const control::VehicleState& state, Time now);

  protocol::FlightMode mode() const { return mode_; }
  // Time of the last accepted operator command.
  Time last_command_time() const { return last_command_time_; }
  const FlownPath& flown_path() const { return path_; }
  // Where the vehicle took off from (the first crumb), if it has.
  std::optional<Eigen::Vector3d> home() const;
  // Returns and clears the events produced since the last call.
  std::vector<ModeEvent> TakeEvents();

  // Replaces the limits (live parameter changes).
  void SetOptions(const ModeOptions& options) { options_ = options; }

 private:
  void EnterHold(const control::VehicleState& state);
  std::string StartReturn(const control::VehicleState& state);
  Eigen::Vector3d ClampVelocity(const Eigen::Vector3d& v) const;
  Setpoint PositionSetpoint(const Eigen::Vector3d& p, double yaw) const;
  Setpoint ReturnSetpoint(const control::VehicleState& state);
  std::string CheckTarget(const protocol::Command& c, const control::VehicleState& state) const;

  ModeOptions options_;
  protocol::FlightMode mode_;
  Eigen::Vector3d target_m_;  // hold point, go-to target, virtual point, takeoff or landing column
  double target_yaw_rad_ = 0;
  Eigen::Vector3d goto_start_m_ = Eigen::Vector3d::Zero();  // where the go-to began
  bool goto_climbed_ = false;
  bool hold_velocity_only_ = false;  // holding without a valid position
  Eigen::Vector3d commanded_velocity_body_ = Eigen::Vector3d::Zero();
  std::optional<double> velocity_hold_altitude_m_;
  double commanded_yaw_rate_ = 0;
  Time velocity_time_{};
  Time last_command_time_{};
  FlownPath path_;
  std::vector<Eigen::Vector3d> return_route_;  // crumbs still to fly back through, last first
  std::vector<ModeEvent> events_;
};

}  // namespace kestrel::agent::control
