#pragma once
// Keyboard teleoperation without a toolkit: the set of held keys becomes a body-frame velocity
// setpoint, resent at a fixed rate while any motion key is held (the agent's deadman expires a
// setpoint that is not refreshed). Releasing the last key sends exactly one hold, and so does
// losing the window focus, because the key releases will then never arrive. Time is passed in.

#include <optional>
#include <set>

#include "shared/time/time.h"

namespace kestrel::ocu::input {

// The keys the teleop understands; the Qt layer maps arrows/WASD/QE/RF/Space onto these.
enum class TeleopKey { kForward, kBack, kLeft, kRight, kYawLeft, kYawRight, kUp, kDown, kHold };

struct KeyboardTeleopOptions {
  double planar_speed_mps = 0.5;  // also with two planar keys: a diagonal is not faster
  double vertical_speed_mps = 0.3;
  double yaw_rate_radps = 0.5;
  double command_rate_hz = 20.0;  // setpoint resend rate while keys are held
};

// One command for the vehicle: a velocity setpoint, or hold.
struct TeleopCommand {
  bool hold = false;
  double forward_mps = 0;  // body frame
  double left_mps = 0;
  double up_mps = 0;
  double yaw_rate_radps = 0;  // counter-clockwise
};

class KeyboardTeleop {
 public:
  explicit KeyboardTeleop(const KeyboardTeleopOptions& options = KeyboardTeleopOptions());

  // Handles a key going down at now; returns the command to send now, if any (repeats ignored).
  std::optional<TeleopCommand> Press(TeleopKey key, Time now);

  // Handles a key going up at now; returns the command to send now, if any.
  std::optional<TeleopCommand> Release(TeleopKey key, Time now);

  // Handles the window losing focus at now: forgets the held keys and returns a hold, always: an
  // operator who left the window is not watching the vehicle.
  std::optional<TeleopCommand> FocusLost(Time now);

  // Returns the setpoint to resend at now when one is due (every 1/command_rate_hz while held).
  std::optional<TeleopCommand> Tick(Time now);

  // Returns the velocity the held keys ask for.
  TeleopCommand Current() const;

  // True while any motion key is held.
  bool active() const { return !held_.empty(); }

  // The speeds and rate this teleop was built with.
  const KeyboardTeleopOptions& options() const { return options_; }

 private:
  std::optional<TeleopCommand> SendNow(Time now);

  const KeyboardTeleopOptions options_;
  std::set<TeleopKey> held_;
  Time next_send_{};
};

}  // namespace kestrel::ocu::input
