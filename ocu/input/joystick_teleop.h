#pragma once
// Joystick teleoperation: after every poll of JoystickDevices, the open device's axes go through
// its mapping (stored per device in QSettings) into body-frame velocity setpoints, streamed at
// the keyboard's 20 Hz and limits while a stick is deflected; button presses become actions.
// In virtual-point steering (the mode buttons switch) the same setpoints move a point the vehicle
// follows (virtual_point.h) instead, sent as virtual-point commands at the same rate.
// Velocity is sent only while a device is present and the window is active and not minimized;
// when that ends, one hold is sent (the agent's deadman would hold anyway, later) and
// gateChanged says why. Hold, land and emergency land act even while the window is inactive.

#include <QObject>
#include <QPointer>
#include <QSettings>
#include <QString>
#include <QWidget>
#include <chrono>
#include <functional>
#include <memory>

#include "ocu/input/joystick_devices.h"
#include "ocu/input/joystick_pipeline.h"
#include "ocu/input/virtual_point.h"

namespace kestrel::ocu::input {

struct JoystickTeleopOptions {
  KeyboardTeleopOptions limits;  // the keyboard's speeds and command rate
  double button_debounce_s = 0.03;
  VirtualPointOptions virtual_point;
};

class JoystickTeleop : public QObject {
  Q_OBJECT

 public:
  // Why velocity is or is not being sent.
  enum class Gate { kOpen, kNoDevice, kWindowInactive, kWindowMinimized, kDisabled };
  Q_ENUM(Gate)
  // What the sticks command.
  enum class Steering { kVelocity, kVirtualPoint };
  Q_ENUM(Steering)

  // Returns the time to act at.
  using Clock = std::function<Time()>;

  // Drives the vehicle from devices (not owned) while window is the active window; mappings are
  // read from settings, or from a default QSettings when settings is nullptr.
  JoystickTeleop(JoystickDevices* devices, QWidget* window, QSettings* settings = nullptr,
                 const JoystickTeleopOptions& options = JoystickTeleopOptions(),
                 QObject* parent = nullptr);

  // Replaces the monotonic clock; tests pass a manual one and call JoystickDevices::Poll().
  void SetClock(Clock clock) { clock_ = std::move(clock); }

  // Enables or disables sending (the calibration dialog disables it while open).
  void SetEnabled(bool enabled);

  // Where the vehicle is now, for virtual-point steering (nothing while unknown).
  using VehiclePose = std::function<std::optional<PointPose>()>;
  void SetVehiclePose(VehiclePose pose) { vehicle_pose_ = std::move(pose); }
  // Switches the steering (the mode buttons do too); virtual-point steering needs a known vehicle
  // pose. Returns "" or why not; steeringChanged tells the change.
  QString SetSteering(Steering steering);
  Steering steering() const { return steering_; }
  // The virtual point, while steering by it and placed.
  const std::optional<PointPose>& virtualPoint() const { return point_.point(); }

  // Uses mapping for the open device from now on (after a calibration saved it).
  void SetMapping(const JoystickMapping& mapping);

  // Re-reads the open device's mapping from the settings, falling back to the default.
  void ReloadMapping();

  // The mapping in use for the open device.
  const JoystickMapping& mapping() const { return mapping_; }
  // Why velocity is or is not being sent, and the text to show the operator.
  Gate gate() const { return gate_; }
  QString gateText() const;
  // The problem with the stored mapping, when the default had to be used instead.
  const QString& mappingError() const { return mapping_error_; }

 Q_SIGNALS:
  // A body-frame velocity setpoint to send (LinkClient::sendVelocity).
  void velocityCommand(double forward_mps, double left_mps, double up_mps, double yaw_rate_radps);
  // A virtual point for the vehicle to follow (LinkClient::sendVirtualPoint): world frame.
  void virtualPointCommand(double x_m, double y_m, double z_m, double yaw_rad);
  // A hold to send (LinkClient::hold).
  void holdCommand();
  // The steering changed (text for the operator: "Joystick steers a virtual point").
  void steeringChanged(kestrel::ocu::input::JoystickTeleop::Steering steering, const QString& text);
  // A mapped button was pressed.
  void actionTriggered(kestrel::ocu::input::JoystickAction action);
  // Sending became possible or stopped; text says why ("Joystick disconnected: ...").
  void gateChanged(kestrel::ocu::input::JoystickTeleop::Gate gate, const QString& text);

 private:
  void OnPolled();
  void OnDeviceConnected();
  Gate CurrentGate() const;
  void Emit(const std::optional<TeleopCommand>& command);

  JoystickDevices* const devices_;
  QPointer<QWidget> window_;
  std::unique_ptr<QSettings> own_settings_;
  QSettings* settings_;
  const JoystickTeleopOptions options_;
  Clock clock_;
  JoystickMapping mapping_;
  QString mapping_error_;
  ButtonDebouncer debouncer_;
  CommandStream stream_;
  bool enabled_ = true;
  bool had_device_ = false;
  Gate gate_ = Gate::kNoDevice;
  VehiclePose vehicle_pose_;
  Steering steering_ = Steering::kVelocity;
  VirtualPoint point_;
  std::optional<Time> last_point_time_;
};

}  // namespace kestrel::ocu::input

Q_DECLARE_METATYPE(kestrel::ocu::input::JoystickAction)
