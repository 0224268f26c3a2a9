#pragma once
// The Qt side of keyboard teleop: an application-wide event filter that feeds key presses and
// releases aimed at one window (auto-repeat ignored) and that window's loss of focus into a
// KeyboardTeleop, runs its resend timer, and emits the resulting commands.

#include <QObject>
#include <QPointer>
#include <QTimer>
#include <QWidget>
#include <chrono>
#include <optional>

#include "ocu/input/keyboard_teleop.h"

namespace kestrel::ocu::input {

class KeyboardTeleopFilter : public QObject {
  Q_OBJECT

 public:
  // Watches key events for window (and the widgets inside it) once installed on the application
  // with qApp->installEventFilter(filter).
  explicit KeyboardTeleopFilter(QWidget* window,
                                const KeyboardTeleopOptions& options = KeyboardTeleopOptions(),
                                QObject* parent = nullptr);

  // Returns the teleop key for a Qt key code (arrows, WASD, Q/E, R/F, Space), if it is one.
  static std::optional<TeleopKey> MapKey(int qt_key);

  // Enables or disables teleop; disabling while keys are held sends a hold.
  void SetEnabled(bool enabled);
  // True while teleop reacts to keys.
  bool enabled() const { return enabled_; }

  // Feeds key and focus events to the teleop; consumes the teleop keys aimed at the window.
  bool eventFilter(QObject* watched, QEvent* event) override;

 Q_SIGNALS:
  // A body-frame velocity setpoint to send.
  void velocityCommand(double forward_mps, double left_mps, double up_mps, double yaw_rate_radps);
  // A hold to send.
  void holdCommand();

 private:
  bool IsInWindow(QObject* object) const;
  Time Now() const;
  void Emit(const std::optional<TeleopCommand>& command);

  QPointer<QWidget> window_;
  KeyboardTeleop teleop_;
  QTimer timer_;
  bool enabled_ = true;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace kestrel::ocu::input
