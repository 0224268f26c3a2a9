#include "ocu/input/joystick_teleop.h"

#include <QGuiApplication>

#include "ocu/input/joystick_settings.h"

namespace kestrel::ocu::input {

JoystickTeleop::JoystickTeleop(JoystickDevices* devices, QWidget* window, QSettings* settings,
                               const JoystickTeleopOptions& options, QObject* parent)
    : QObject(parent),
      devices_(devices),
      window_(window),
      own_settings_(settings ? nullptr : std::make_unique<QSettings>()),
      settings_(settings ? settings : own_settings_.get()),
      options_(options),
      debouncer_(Seconds(options.button_debounce_s)),
      stream_(options.limits.command_rate_hz),
      point_(options.virtual_point) {
  qRegisterMetaType<JoystickAction>();
  qRegisterMetaType<Gate>();
  qRegisterMetaType<Steering>();
  const auto start = std::chrono::steady_clock::now();
  clock_ = [start] {
    return std::chrono::duration_cast<Time>(std::chrono::steady_clock::now() - start);
  };
  connect(devices_, &JoystickDevices::deviceConnected, this, &JoystickTeleop::OnDeviceConnected);
  // Another device may open in the same poll: what the old one commanded must not carry over.
  connect(devices_, &JoystickDevices::deviceDisconnected, this, [this] { Emit(stream_.Stop()); });
  connect(devices_, &JoystickDevices::polled, this, &JoystickTeleop::OnPolled);
  if (devices_->present()) OnDeviceConnected();
}

void JoystickTeleop::SetEnabled(bool enabled) {
  enabled_ = enabled;
  OnPolled();
}

QString JoystickTeleop::SetSteering(Steering steering) {
  if (steering == steering_) return QString();
  if (steering == Steering::kVirtualPoint) {
    const std::optional<PointPose> vehicle = vehicle_pose_ ? vehicle_pose_() : std::nullopt;
    if (!vehicle) return QStringLiteral("virtual point: the vehicle's position is not known");
    point_.Reset(*vehicle);
  }
  // Whatever the sticks commanded in the old steering ends with a hold.
  Emit(stream_.Stop());
  steering_ = steering;
  last_point_time_.reset();
  Q_EMIT steeringChanged(steering_, steering_ == Steering::kVirtualPoint
                                        ? QStringLiteral("Joystick steers a virtual point")
                                        : QStringLiteral("Joystick steers the velocity"));
  return QString();
}

void JoystickTeleop::SetMapping(const JoystickMapping& mapping) {
  mapping_ = mapping;
  mapping_error_.clear();
}

void JoystickTeleop::ReloadMapping() {
  const JoystickDeviceInfo& device = devices_->device();
  if (auto stored = LoadJoystickMapping(*settings_, device.guid, device.name, &mapping_error_)) {
    mapping_ = *stored;
  } else {
    mapping_ = DefaultJoystickMapping(device.game_controller, device.axis_count);
  }
}

void JoystickTeleop::OnDeviceConnected() {
  Emit(stream_.Stop());
  had_device_ = true;
  debouncer_.Reset();
  ReloadMapping();
}

JoystickTeleop::Gate JoystickTeleop::CurrentGate() const {
  if (!enabled_) return Gate::kDisabled;
  if (!devices_->present()) return Gate::kNoDevice;
  if (!window_) return Gate::kWindowInactive;
  if (window_->isMinimized()) return Gate::kWindowMinimized;
  if (!window_->isActiveWindow() || QGuiApplication::applicationState() != Qt::ApplicationActive)
    return Gate::kWindowInactive;
  return Gate::kOpen;
}

QString JoystickTeleop::gateText() const {
  switch (gate_) {
    case Gate::kOpen:
      return QStringLiteral("Joystick active: %1").arg(devices_->device().name);
    case Gate::kNoDevice:
      return had_device_ ? QStringLiteral("Joystick disconnected: %1").arg(devices_->device().name)
                         : QStringLiteral("No joystick");
    case Gate::kWindowInactive:
      return QStringLiteral("Joystick paused: the window is not active");
    case Gate::kWindowMinimized:
      return QStringLiteral("Joystick paused: the window is minimized");
    case Gate::kDisabled:
      return QStringLiteral("Joystick disabled");
  }
  return QString();
}

void JoystickTeleop::OnPolled() {
  const Time now = clock_();
  const Gate gate = CurrentGate();
  if (gate != gate_) {
    if (gate != Gate::kOpen) Emit(stream_.Stop());
    gate_ = gate;
    Q_EMIT gateChanged(gate_, gateText());
  }
  if (!devices_->present()) return;
  // Buttons are tracked even while paused, so that a press during the pause is not replayed.
  for (int button : debouncer_.Update(devices_->buttons(), now)) {
    for (JoystickAction action : mapping_.ActionsFor(button)) {
      if (gate_ == Gate::kOpen || (gate_ != Gate::kDisabled && IsSafetyAction(action))) {
        if (action == JoystickAction::kModeVelocity) SetSteering(Steering::kVelocity);
        if (action == JoystickAction::kModeVirtualPoint) {
          if (const QString why = SetSteering(Steering::kVirtualPoint); !why.isEmpty())
            Q_EMIT steeringChanged(steering_, why);
        }
        Q_EMIT actionTriggered(action);
      }
    }
  }
  if (gate_ == Gate::kOpen) {
    Emit(stream_.Update(CommandFromAxes(devices_->axes(), mapping_, options_.limits), now));
  }
}

void JoystickTeleop::Emit(const std::optional<TeleopCommand>& command) {
  if (!command) return;
  if (command->hold) {
    last_point_time_.reset();
    Q_EMIT holdCommand();
  } else if (steering_ == Steering::kVirtualPoint) {
    const std::optional<PointPose> vehicle = vehicle_pose_ ? vehicle_pose_() : std::nullopt;
    if (!vehicle) {
      // Position unknown (telemetry stopped): no point can be placed; the vehicle holds.
      steering_ = Steering::kVelocity;
      last_point_time_.reset();
      Q_EMIT steeringChanged(steering_, QStringLiteral("virtual point ended: the vehicle's "
                                                       "position is not known; holding"));
      Q_EMIT holdCommand();
      return;
    }
    const Time now = clock_();
    // The first command after a rest moves the point by one command period.
    const double dt_s = last_point_time_ ? ToSeconds(now - *last_point_time_)
                                         : 1.0 / options_.limits.command_rate_hz;
    last_point_time_ = now;
    const PointPose p = point_.Move(*command, dt_s, *vehicle);
    Q_EMIT virtualPointCommand(p.x_m, p.y_m, p.z_m, p.yaw_rad);
  } else {
    Q_EMIT velocityCommand(command->forward_mps, command->left_mps, command->up_mps,
                           command->yaw_rate_radps);
  }
}

}  // namespace kestrel::ocu::input
