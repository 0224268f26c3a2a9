#include "ocu/widgets/virtual_joystick.h"

#include <QMouseEvent>
#include <QPainter>
#include <QTouchEvent>
#include <algorithm>
#include <cmath>

namespace kestrel::ocu::widgets {
namespace {

// The virtual device's axes: translation x, y, then altitude/yaw x, y (SDL's directions).
constexpr int kAxisCount = 4;
constexpr int kPollPeriodMs = 10;
constexpr double kDeadband = 0.08;  // a resting finger wobbles more than a spring stick

}  // namespace

VirtualJoystick::VirtualJoystick(const input::KeyboardTeleopOptions& options, QWidget* parent)
    : QWidget(parent),
      options_(options),
      mapping_(input::DefaultJoystickMapping(false, kAxisCount)),
      stream_(options.command_rate_hz) {
  for (input::AxisCalibration& axis : mapping_.axes) axis.deadband = kDeadband;
  mapping_.action_button.fill(-1);
  setAttribute(Qt::WA_AcceptTouchEvents);
  setMinimumSize(200, 100);
  const auto start = std::chrono::steady_clock::now();
  clock_ = [start] {
    return std::chrono::duration_cast<Time>(std::chrono::steady_clock::now() - start);
  };
  timer_.setInterval(kPollPeriodMs);
  connect(&timer_, &QTimer::timeout, this, &VirtualJoystick::Tick);
  timer_.start();
}

void VirtualJoystick::SetTimerEnabled(bool enabled) {
  if (enabled) {
    timer_.start();
  } else {
    timer_.stop();
  }
}

input::TeleopCommand VirtualJoystick::Current() const {
  const QPointF translation = deflection_[static_cast<int>(Stick::kTranslation)];
  const QPointF altitude_yaw = deflection_[static_cast<int>(Stick::kAltitudeYaw)];
  auto raw = [](double v) { return static_cast<int>(std::lround(v * input::kAxisRawMax)); };
  // The raw joystick default: axis 0 left, 1 forward, 2 yaw, 3 up.
  const std::vector<int> axes{raw(translation.x()), raw(translation.y()), raw(altitude_yaw.x()),
                              raw(altitude_yaw.y())};
  return input::CommandFromAxes(axes, mapping_, options_);
}

QPointF VirtualJoystick::StickCentre(Stick stick) const {
  const double half = width() / 2.0;
  return {half * (static_cast<int>(stick) + 0.5), height() / 2.0};
}

double VirtualJoystick::StickRadius() const {
  return std::max(10.0, std::min(width() / 2.0, static_cast<double>(height())) / 2.0 - 8);
}

int VirtualJoystick::StickAt(const QPointF& position) const {
  return position.x() < width() / 2.0 ? static_cast<int>(Stick::kTranslation)
                                      : static_cast<int>(Stick::kAltitudeYaw);
}

void VirtualJoystick::Grab(int stick, int pointer, const QPointF& position) {
  if (pointer_[stick] != kNoPointer) return;  // already held by another finger
  pointer_[stick] = pointer;
  Move(pointer, position);
}

void VirtualJoystick::Move(int pointer, const QPointF& position) {
  for (int stick = 0; stick < 2; ++stick) {
    if (pointer_[stick] != pointer) continue;
    QPointF d = (position - StickCentre(static_cast<Stick>(stick))) / StickRadius();
    const double length = std::hypot(d.x(), d.y());
    if (length > 1) d /= length;
    deflection_[stick] = d;
  }
  Send();
  update();
}

void VirtualJoystick::Release(int pointer) {
  for (int stick = 0; stick < 2; ++stick) {
    if (pointer_[stick] != pointer) continue;
    pointer_[stick] = kNoPointer;
    deflection_[stick] = QPointF();  // the spring
  }
  Send();
  update();
}

void VirtualJoystick::ReleaseAll() {
  pointer_.fill(kNoPointer);
  deflection_.fill(QPointF());
  Send();
  update();
}

void VirtualJoystick::Tick() { Send(); }

void VirtualJoystick::Send() {
  const std::optional<input::TeleopCommand> command = stream_.Update(Current(), clock_());
  if (!command) return;
  if (command->hold) {
    Q_EMIT holdCommand();
  } else {
    Q_EMIT velocityCommand(command->forward_mps, command->left_mps, command->up_mps,
                           command->yaw_rate_radps);
  }
}

void VirtualJoystick::mousePressEvent(QMouseEvent* event) {
  if (event->button() != Qt::LeftButton) return;
  Grab(StickAt(event->localPos()), kMousePointer, event->localPos());
}

void VirtualJoystick::mouseMoveEvent(QMouseEvent* event) { Move(kMousePointer, event->localPos()); }

void VirtualJoystick::mouseReleaseEvent(QMouseEvent* event) {
  if (event->button() == Qt::LeftButton) Release(kMousePointer);
}

void VirtualJoystick::HandleTouch(QTouchEvent* event) {
  for (const QTouchEvent::TouchPoint& point : event->touchPoints()) {
    switch (point.state()) {
      case Qt::TouchPointPressed:
        Grab(StickAt(point.pos()), point.id(), point.pos());
        break;
      case Qt::TouchPointMoved:
        Move(point.id(), point.pos());
        break;
      case Qt::TouchPointReleased:
        Release(point.id());
        break;
      default:
        break;
    }
  }
}

bool VirtualJoystick::event(QEvent* event) {
  switch (event->type()) {
    case QEvent::TouchBegin:
    case QEvent::TouchUpdate:
    case QEvent::TouchEnd:
      HandleTouch(static_cast<QTouchEvent*>(event));
      event->accept();
      return true;
    case QEvent::TouchCancel:
      ReleaseAll();
      return true;
    default:
      return QWidget::event(event);
  }
}

void VirtualJoystick::hideEvent(QHideEvent* event) {
  ReleaseAll();
  QWidget::hideEvent(event);
}

void VirtualJoystick::changeEvent(QEvent* event) {
  // The release of a finger or button pressed before the focus moved may never arrive.
  if (event->type() == QEvent::ActivationChange && !isActiveWindow()) ReleaseAll();
  QWidget::changeEvent(event);
}

void VirtualJoystick::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  painter.setRenderHint(QPainter::Antialiasing);
  const double radius = StickRadius();
  const QStringList labels{tr("forward / left"), tr("up / yaw")};
  for (int stick = 0; stick < 2; ++stick) {
    const QPointF centre = StickCentre(static_cast<Stick>(stick));
    painter.setPen(QPen(palette().color(QPalette::Mid), 2));
    painter.setBrush(palette().color(QPalette::Base));
    painter.drawEllipse(centre, radius, radius);
    painter.setPen(palette().color(QPalette::Text));
    painter.drawText(QRectF(centre.x() - radius, centre.y() + radius - 20, 2 * radius, 18),
                     Qt::AlignCenter, labels[stick]);
    painter.setBrush(pointer_[stick] == kNoPointer ? palette().color(QPalette::Button)
                                                   : palette().color(QPalette::Highlight));
    painter.drawEllipse(centre + deflection_[stick] * radius, radius / 3, radius / 3);
  }
}

}  // namespace kestrel::ocu::widgets
