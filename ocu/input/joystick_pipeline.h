#pragma once
// The joystick's signal chain without SDL or Qt: a raw axis value goes through calibration
// (centre, extents, deadband), reverse, an exponential curve and the command's range; a device's
// mapping binds axes to command channels and buttons to actions. Commands stream like the
// keyboard's: resent at a fixed rate while a stick is deflected, one hold when all sticks are back
// at centre, so a joystick at rest never overrides the agent. Time is passed in.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "ocu/input/keyboard_teleop.h"
#include "shared/time/time.h"

namespace kestrel::ocu::input {

// SDL's axis range.
constexpr int kAxisRawMin = -32768;
constexpr int kAxisRawMax = 32767;

struct AxisCalibration {
  int centre_raw = 0;  // the value at rest, which need not be 0
  int min_raw = kAxisRawMin;
  int max_raw = kAxisRawMax;
  double deadband = 0.05;  // fraction of the deflection on each side that reads as zero, 0..0.9
  bool reversed = false;
  double expo = 0;  // 0 = linear, 1 = cubic: finer control near centre
};

// Returns raw as a deflection in [-1, 1]: 0 at centre and inside the deadband, +-1 at the
// extents (each side scaled on its own, so an off-centre rest still reaches both ends), the
// deadband removed without a jump, then reversed and curved by expo.
double ShapeAxis(int raw, const AxisCalibration& calibration);

// The command channels an axis can drive (TeleopCommand's fields).
enum class JoystickChannel { kForward, kLeft, kUp, kYawRate };
constexpr int kJoystickChannelCount = 4;

// What a button can do; the OCU maps each to its command.
enum class JoystickAction {
  kCaptureStill,
  kToggleRecording,
  kZoomIn,  // the AOI zoom
  kZoomOut,
  kTakeControl,
  kHold,
  kTakeoff,
  kLand,
  kEmergencyLand,
  kModeVelocity,
  kModeVirtualPoint,
};
constexpr int kJoystickActionCount = 11;

// Returns the stable key of channel or action for stored settings ("forward", "capture_still").
const char* SettingsKey(JoystickChannel channel);
const char* SettingsKey(JoystickAction action);
// Returns the name an operator reads ("Capture still").
const char* DisplayName(JoystickAction action);
// True for actions that make the vehicle safer, delivered even while the window is inactive.
bool IsSafetyAction(JoystickAction action);

struct JoystickMapping {
  std::vector<AxisCalibration> axes;                                    // one per device axis
  std::array<int, kJoystickChannelCount> channel_axis{-1, -1, -1, -1};  // device axis; -1: none
  std::array<int, kJoystickActionCount> action_button;                  // device button; -1: none

  JoystickMapping() { action_button.fill(-1); }

  // Returns the actions bound to a device button.
  std::vector<JoystickAction> ActionsFor(int button) const;
};

// Returns the mapping a device starts with: for an SDL game controller (axes in
// SDL_GameControllerAxis order) the left stick translates and the right stick climbs and yaws;
// for a raw joystick axes 1/0 translate, 3 climbs and 2 yaws. Only harmless buttons are bound
// (take-off, landing and modes wait for the operator's calibration).
JoystickMapping DefaultJoystickMapping(bool game_controller, int axis_count);

// Returns the velocity the raw axes ask for under mapping, with the keyboard's limits: a
// diagonal is not faster than planar_speed_mps. Axes missing from raw_axes read as centred.
TeleopCommand CommandFromAxes(const std::vector<int>& raw_axes, const JoystickMapping& mapping,
                              const KeyboardTeleopOptions& limits);

// True when command asks for no motion at all.
bool IsStill(const TeleopCommand& command);

// Edge detection with lockout debouncing: a press counts at once, then the button's state is
// frozen for the debounce time so contact bounce cannot press it again.
class ButtonDebouncer {
 public:
  explicit ButtonDebouncer(Duration debounce);

  // Returns the buttons that went down at now, given every button's state.
  std::vector<int> Update(const std::vector<bool>& buttons, Time now);

  // Forgets all state (another device); buttons held at the next Update count as presses
  // only after they are released.
  void Reset();

 private:
  struct Button {
    bool down = false;
    std::optional<Time> changed_at;
  };
  const Duration debounce_;
  std::vector<Button> buttons_;
  bool fresh_ = true;
};

// The send rule: a deflection is sent at once, then resent every 1/rate_hz while it lasts;
// back at centre, or on Stop(), one hold ends the stream.
class CommandStream {
 public:
  explicit CommandStream(double rate_hz);

  // Returns the command to send at now for the velocity the sticks ask for, if one is due.
  std::optional<TeleopCommand> Update(const TeleopCommand& target, Time now);

  // Ends the stream; returns the hold to send if it was streaming.
  std::optional<TeleopCommand> Stop();

  // True between the first deflection and the hold.
  bool streaming() const { return streaming_; }

 private:
  const Duration period_;
  bool streaming_ = false;
  Time next_send_{};
};

}  // namespace kestrel::ocu::input
