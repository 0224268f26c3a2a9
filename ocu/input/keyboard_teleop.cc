#include "ocu/input/keyboard_teleop.h"

#include <cmath>

namespace kestrel::ocu::input {
namespace {

TeleopCommand Hold() {
  TeleopCommand c;
  c.hold = true;
  return c;
}

}  // namespace

KeyboardTeleop::KeyboardTeleop(const KeyboardTeleopOptions& options) : options_(options) {}

TeleopCommand KeyboardTeleop::Current() const {
  auto axis = [this](TeleopKey plus, TeleopKey minus) {
    return (held_.count(plus) ? 1.0 : 0.0) - (held_.count(minus) ? 1.0 : 0.0);
  };
  TeleopCommand c;
  double forward = axis(TeleopKey::kForward, TeleopKey::kBack);
  double left = axis(TeleopKey::kLeft, TeleopKey::kRight);
  const double norm = std::hypot(forward, left);
  if (norm > 0) {
    forward /= norm;
    left /= norm;
  }
  c.forward_mps = forward * options_.planar_speed_mps;
  c.left_mps = left * options_.planar_speed_mps;
  c.up_mps = axis(TeleopKey::kUp, TeleopKey::kDown) * options_.vertical_speed_mps;
  c.yaw_rate_radps = axis(TeleopKey::kYawLeft, TeleopKey::kYawRight) * options_.yaw_rate_radps;
  return c;
}

std::optional<TeleopCommand> KeyboardTeleop::SendNow(Time now) {
  next_send_ = now + Seconds(1.0 / options_.command_rate_hz);
  return Current();
}

std::optional<TeleopCommand> KeyboardTeleop::Press(TeleopKey key, Time now) {
  if (key == TeleopKey::kHold) {
    // Hold is a stop: keys still held stay ignored until pressed again.
    held_.clear();
    return Hold();
  }
  if (!held_.insert(key).second) return std::nullopt;
  return SendNow(now);
}

std::optional<TeleopCommand> KeyboardTeleop::Release(TeleopKey key, Time now) {
  if (held_.erase(key) == 0) return std::nullopt;
  if (held_.empty()) return Hold();
  return SendNow(now);
}

std::optional<TeleopCommand> KeyboardTeleop::FocusLost(Time now) {
  (void)now;
  held_.clear();
  return Hold();
}

std::optional<TeleopCommand> KeyboardTeleop::Tick(Time now) {
  if (held_.empty() || now < next_send_) return std::nullopt;
  // Keep the grid when on time; after a long stall, restart it from now instead of bursting.
  const Duration period = Seconds(1.0 / options_.command_rate_hz);
  next_send_ = now - next_send_ < period ? next_send_ + period : now + period;
  return Current();
}

}  // namespace kestrel::ocu::input
