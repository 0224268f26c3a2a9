#pragma once
// Two on-screen sticks for touch screens: the left one translates (up = forward, left = left),
// the right one climbs (up) and yaws (left = counter-clockwise). Driven by mouse or touch, each
// springs back to centre on release. A stick's deflection becomes a raw axis value that goes
// through the same pipeline and send rule as a device, so the signals match JoystickTeleop's.
// Releasing both sticks, hiding the widget or its window losing focus ends the stream with a hold.

#include <QPointF>
#include <QTimer>
#include <QWidget>
#include <array>
#include <chrono>
#include <functional>

#include "ocu/input/joystick_pipeline.h"

class QTouchEvent;

namespace kestrel::ocu::widgets {

class VirtualJoystick : public QWidget {
  Q_OBJECT

 public:
  enum class Stick { kTranslation = 0, kAltitudeYaw = 1 };

  // Returns the time to act at.
  using Clock = std::function<Time()>;

  // A widget with the keyboard's speeds, deadband and command rate in options.
  explicit VirtualJoystick(const input::KeyboardTeleopOptions& options = {},
                           QWidget* parent = nullptr);

  // Replaces the monotonic clock; tests pass a manual one and call Tick() themselves.
  void SetClock(Clock clock) { clock_ = std::move(clock); }
  // Starts or stops the resend timer (on by default).
  void SetTimerEnabled(bool enabled);

  // Sends the command that is due now, if any (the resend timer calls it).
  void Tick();

  // Returns the deflection of a stick, each coordinate in [-1, 1], x right and y down.
  QPointF deflection(Stick stick) const { return deflection_[static_cast<int>(stick)]; }
  // Returns the velocity the sticks ask for now.
  input::TeleopCommand Current() const;
  // Returns the centre and radius of a stick's travel, in widget pixels.
  QPointF StickCentre(Stick stick) const;
  double StickRadius() const;

  QSize sizeHint() const override { return {360, 180}; }

 Q_SIGNALS:
  // The same commands as JoystickTeleop's.
  void velocityCommand(double forward_mps, double left_mps, double up_mps, double yaw_rate_radps);
  void holdCommand();

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  bool event(QEvent* event) override;
  void hideEvent(QHideEvent* event) override;
  void changeEvent(QEvent* event) override;

 private:
  static constexpr int kNoPointer = -2;
  static constexpr int kMousePointer = -1;

  int StickAt(const QPointF& position) const;
  void Grab(int stick, int pointer, const QPointF& position);
  void Move(int pointer, const QPointF& position);
  void Release(int pointer);
  void ReleaseAll();
  void HandleTouch(QTouchEvent* event);
  void Send();

  const input::KeyboardTeleopOptions options_;
  input::JoystickMapping mapping_;
  input::CommandStream stream_;
  QTimer timer_;
  Clock clock_;
  std::array<QPointF, 2> deflection_;
  std::array<int, 2> pointer_{kNoPointer, kNoPointer};  // the touch point id holding each stick
};

}  // namespace kestrel::ocu::widgets
