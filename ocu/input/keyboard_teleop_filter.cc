#include "ocu/input/keyboard_teleop_filter.h"

#include <QEvent>
#include <QKeyEvent>
#include <QWidget>

namespace kestrel::ocu::input {
namespace {

// Polls the teleop faster than its command rate so the 20 Hz grid is kept to within a few ms.
constexpr int kTickPeriodMs = 5;

}  // namespace

KeyboardTeleopFilter::KeyboardTeleopFilter(QWidget* window, const KeyboardTeleopOptions& options,
                                           QObject* parent)
    : QObject(parent), window_(window), teleop_(options) {
  timer_.setTimerType(Qt::PreciseTimer);
  timer_.setInterval(kTickPeriodMs);
  connect(&timer_, &QTimer::timeout, this, [this] { Emit(teleop_.Tick(Now())); });
}

std::optional<TeleopKey> KeyboardTeleopFilter::MapKey(int qt_key) {
  switch (qt_key) {
    case Qt::Key_Up:
    case Qt::Key_W:
      return TeleopKey::kForward;
    case Qt::Key_Down:
    case Qt::Key_S:
      return TeleopKey::kBack;
    case Qt::Key_Left:
    case Qt::Key_A:
      return TeleopKey::kLeft;
    case Qt::Key_Right:
    case Qt::Key_D:
      return TeleopKey::kRight;
    case Qt::Key_Q:
      return TeleopKey::kYawLeft;
    case Qt::Key_E:
      return TeleopKey::kYawRight;
    case Qt::Key_R:
      return TeleopKey::kUp;
    case Qt::Key_F:
      return TeleopKey::kDown;
    case Qt::Key_Space:
      return TeleopKey::kHold;
    default:
      return std::nullopt;
  }
}

void KeyboardTeleopFilter::SetEnabled(bool enabled) {
  if (!enabled) Emit(teleop_.FocusLost(Now()));
  enabled_ = enabled;
}

Time KeyboardTeleopFilter::Now() const {
  return std::chrono::duration_cast<Time>(std::chrono::steady_clock::now() - start_);
}

bool KeyboardTeleopFilter::IsInWindow(QObject* object) const {
  // window() and not the parent chain: a dialog parented to the window is a window of its own.
  const QWidget* widget = qobject_cast<QWidget*>(object);
  return widget && widget->window() == window_;
}

void KeyboardTeleopFilter::Emit(const std::optional<TeleopCommand>& command) {
  if (teleop_.active()) {
    if (!timer_.isActive()) timer_.start();
  } else {
    timer_.stop();
  }
  if (!command) return;
  if (command->hold) {
    Q_EMIT holdCommand();
  } else {
    Q_EMIT velocityCommand(command->forward_mps, command->left_mps, command->up_mps,
                           command->yaw_rate_radps);
  }
}

bool KeyboardTeleopFilter::eventFilter(QObject* watched, QEvent* event) {
  switch (event->type()) {
    case QEvent::KeyPress:
    case QEvent::KeyRelease: {
      if (!enabled_ || !IsInWindow(watched)) break;
      auto* key_event = static_cast<QKeyEvent*>(event);
      // Keys pressed with Ctrl/Alt/Meta are shortcuts, not flying; a release always counts, or a
      // key held while Ctrl went down would keep flying.
      if (event->type() == QEvent::KeyPress &&
          (key_event->modifiers() & (Qt::ControlModifier | Qt::AltModifier | Qt::MetaModifier)))
        break;
      const std::optional<TeleopKey> key = MapKey(key_event->key());
      if (!key) break;
      if (!key_event->isAutoRepeat()) {
        Emit(event->type() == QEvent::KeyPress ? teleop_.Press(*key, Now())
                                               : teleop_.Release(*key, Now()));
      }
      return true;  // consumed, so that Space does not also click a focused button
    }
    case QEvent::WindowDeactivate:
      if (watched == window_) Emit(teleop_.FocusLost(Now()));
      break;
    case QEvent::ApplicationStateChange:
      if (static_cast<QApplicationStateChangeEvent*>(event)->applicationState() !=
          Qt::ApplicationActive) {
        Emit(teleop_.FocusLost(Now()));
      }
      break;
    default:
      break;
  }
  return QObject::eventFilter(watched, event);
}

}  // namespace kestrel::ocu::input
