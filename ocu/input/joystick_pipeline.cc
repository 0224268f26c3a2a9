#include "ocu/input/joystick_pipeline.h"

#include <algorithm>
#include <cmath>

namespace kestrel::ocu::input {
namespace {

TeleopCommand Hold() {
  TeleopCommand c;
  c.hold = true;
  return c;
}

}  // namespace

double ShapeAxis(int raw, const AxisCalibration& calibration) {
  const double offset = raw - calibration.centre_raw;
  const double extent = offset >= 0 ? calibration.max_raw - calibration.centre_raw
                                    : calibration.centre_raw - calibration.min_raw;
  if (extent <= 0) return 0;  // a side never moved during calibration cannot deflect
  const double deflection = std::clamp(offset / extent, -1.0, 1.0);
  const double deadband = std::clamp(calibration.deadband, 0.0, 0.9);
  const double magnitude = std::abs(deflection);
  if (magnitude <= deadband) return 0;
  double value = std::copysign((magnitude - deadband) / (1 - deadband), deflection);
  if (calibration.reversed) value = -value;
  const double expo = std::clamp(calibration.expo, 0.0, 1.0);
  return (1 - expo) * value + expo * value * value * value;
}

const char* SettingsKey(JoystickChannel channel) {
  switch (channel) {
    case JoystickChannel::kForward:
      return "forward";
    case JoystickChannel::kLeft:
      return "left";
    case JoystickChannel::kUp:
      return "up";
    case JoystickChannel::kYawRate:
      return "yaw_rate";
  }
  return "?";
}

const char* SettingsKey(JoystickAction action) {
  switch (action) {
    case JoystickAction::kCaptureStill:
      return "capture_still";
    case JoystickAction::kToggleRecording:
      return "toggle_recording";
    case JoystickAction::kZoomIn:
      return "zoom_in";
    case JoystickAction::kZoomOut:
      return "zoom_out";
    case JoystickAction::kTakeControl:
      return "take_control";
    case JoystickAction::kHold:
      return "hold";
    case JoystickAction::kTakeoff:
      return "takeoff";
    case JoystickAction::kLand:
      return "land";
    case JoystickAction::kEmergencyLand:
      return "emergency_land";
    case JoystickAction::kModeVelocity:
      return "mode_velocity";
    case JoystickAction::kModeVirtualPoint:
      return "mode_virtual_point";
  }
  return "?";
}

const char* DisplayName(JoystickAction action) {
  switch (action) {
    case JoystickAction::kCaptureStill:
      return "Capture still";
    case JoystickAction::kToggleRecording:
      return "Start/stop recording";
    case JoystickAction::kZoomIn:
      return "AOI zoom in";
    case JoystickAction::kZoomOut:
      return "AOI zoom out";
    case JoystickAction::kTakeControl:
      return "Take control";
    case JoystickAction::kHold:
      return "Hold";
    case JoystickAction::kTakeoff:
      return "Take off";
    case JoystickAction::kLand:
      return "Land";
    case JoystickAction::kEmergencyLand:
      return "Emergency land";
    case JoystickAction::kModeVelocity:
      return "Velocity mode";
    case JoystickAction::kModeVirtualPoint:
      return "Virtual point mode";
  }
  return "?";
}

bool IsSafetyAction(JoystickAction action) {
  return action == JoystickAction::kHold || action == JoystickAction::kLand ||
         action == JoystickAction::kEmergencyLand;
}

std::vector<JoystickAction> JoystickMapping::ActionsFor(int button) const {
  std::vector<JoystickAction> actions;
  if (button < 0) return actions;
  for (int i = 0; i < kJoystickActionCount; ++i) {
    if (action_button[i] == button) actions.push_back(static_cast<JoystickAction>(i));
  }
  return actions;
}

JoystickMapping DefaultJoystickMapping(bool game_controller, int axis_count) {
  JoystickMapping mapping;
  mapping.axes.resize(std::max(axis_count, 0));
  auto bind = [&](JoystickChannel channel, int axis) {
    if (axis >= axis_count) return;
    // SDL's stick axes grow rightwards and downwards; the commands grow left, forward, up, CCW.
    mapping.axes[axis].reversed = true;
    mapping.channel_axis[static_cast<int>(channel)] = axis;
  };
  auto button = [&](JoystickAction action, int index) {
    mapping.action_button[static_cast<int>(action)] = index;
  };
  if (game_controller) {
    // SDL_CONTROLLER_AXIS_LEFTX, LEFTY, RIGHTX, RIGHTY = 0..3.
    bind(JoystickChannel::kLeft, 0);
    bind(JoystickChannel::kForward, 1);
    bind(JoystickChannel::kYawRate, 2);
    bind(JoystickChannel::kUp, 3);
    // SDL_CONTROLLER_BUTTON_A, B, X, Y, LEFTSHOULDER, RIGHTSHOULDER = 0, 1, 2, 3, 9, 10;
    // DPAD_LEFT, DPAD_RIGHT = 13, 14.
    button(JoystickAction::kCaptureStill, 0);
    button(JoystickAction::kHold, 1);
    button(JoystickAction::kToggleRecording, 2);
    button(JoystickAction::kTakeControl, 3);
    button(JoystickAction::kZoomOut, 9);
    button(JoystickAction::kZoomIn, 10);
    button(JoystickAction::kModeVelocity, 13);
    button(JoystickAction::kModeVirtualPoint, 14);
  } else {
    bind(JoystickChannel::kLeft, 0);
    bind(JoystickChannel::kForward, 1);
    bind(JoystickChannel::kYawRate, 2);
    bind(JoystickChannel::kUp, 3);
    button(JoystickAction::kCaptureStill, 0);
    button(JoystickAction::kHold, 1);
  }
  return mapping;
}

TeleopCommand CommandFromAxes(const std::vector<int>& raw_axes, const JoystickMapping& mapping,
                              const KeyboardTeleopOptions& limits) {
  auto channel = [&](JoystickChannel c) {
    const int axis = mapping.channel_axis[static_cast<int>(c)];
    if (axis < 0 || axis >= static_cast<int>(raw_axes.size()) ||
        axis >= static_cast<int>(mapping.axes.size())) {
      return 0.0;
    }
    return ShapeAxis(raw_axes[axis], mapping.axes[axis]);
  };
  double forward = channel(JoystickChannel::kForward);
  double left = channel(JoystickChannel::kLeft);
  const double norm = std::hypot(forward, left);
  if (norm > 1) {
    forward /= norm;
    left /= norm;
  }
  TeleopCommand command;
  command.forward_mps = forward * limits.planar_speed_mps;
  command.left_mps = left * limits.planar_speed_mps;
  command.up_mps = channel(JoystickChannel::kUp) * limits.vertical_speed_mps;
  command.yaw_rate_radps = channel(JoystickChannel::kYawRate) * limits.yaw_rate_radps;
  return command;
}

bool IsStill(const TeleopCommand& command) {
  return command.forward_mps == 0 && command.left_mps == 0 && command.up_mps == 0 &&
         command.yaw_rate_radps == 0;
}

ButtonDebouncer::ButtonDebouncer(Duration debounce) : debounce_(debounce) {}

void ButtonDebouncer::Reset() {
  buttons_.clear();
  fresh_ = true;
}

std::vector<int> ButtonDebouncer::Update(const std::vector<bool>& buttons, Time now) {
  std::vector<int> pressed;
  if (fresh_) {
    // Buttons already down when a device appears were not pressed now.
    buttons_.assign(buttons.size(), Button{});
    for (size_t i = 0; i < buttons.size(); ++i) buttons_[i].down = buttons[i];
    fresh_ = false;
    return pressed;
  }
  buttons_.resize(buttons.size());
  for (size_t i = 0; i < buttons.size(); ++i) {
    Button& b = buttons_[i];
    if (buttons[i] == b.down) continue;
    if (b.changed_at && now - *b.changed_at < debounce_) continue;
    b.down = buttons[i];
    b.changed_at = now;
    if (b.down) pressed.push_back(static_cast<int>(i));
  }
  return pressed;
}

CommandStream::CommandStream(double rate_hz) : period_(Seconds(1.0 / rate_hz)) {}

std::optional<TeleopCommand> CommandStream::Update(const TeleopCommand& target, Time now) {
  if (IsStill(target)) return Stop();
  if (!streaming_) {
    streaming_ = true;
    next_send_ = now + period_;
    return target;
  }
  if (now < next_send_) return std::nullopt;
  // Keep the grid when on time; after a long stall, restart it from now instead of bursting.
  next_send_ = now - next_send_ < period_ ? next_send_ + period_ : now + period_;
  return target;
}

std::optional<TeleopCommand> CommandStream::Stop() {
  if (!streaming_) return std::nullopt;
  streaming_ = false;
  return Hold();
}

}  // namespace kestrel::ocu::input
