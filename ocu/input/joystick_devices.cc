#include "ocu/input/joystick_devices.h"

#include <SDL.h>

namespace kestrel::ocu::input {
namespace {

constexpr Uint32 kSubsystems = SDL_INIT_GAMECONTROLLER | SDL_INIT_JOYSTICK;
constexpr int kPollPeriodMs = 10;  // button latency; commands keep their own 20 Hz grid

}  // namespace

JoystickDevices::JoystickDevices(QObject* parent) : QObject(parent) {
  qRegisterMetaType<JoystickDeviceInfo>();
  // The Wiimote belongs to the mocap module's hidapi reader.
  SDL_SetHint(SDL_HINT_JOYSTICK_HIDAPI_WII, "0");
  // Without SDL video there is no focus for SDL to track; the teleop gates on Qt's window.
  SDL_SetHint(SDL_HINT_JOYSTICK_ALLOW_BACKGROUND_EVENTS, "1");
  ok_ = SDL_InitSubSystem(kSubsystems) == 0;
  if (!ok_) {
    error_ = QStringLiteral("SDL joystick initialisation failed: %1").arg(SDL_GetError());
    return;
  }
  poll_timer_.setInterval(kPollPeriodMs);
  connect(&poll_timer_, &QTimer::timeout, this, &JoystickDevices::Poll);
  poll_timer_.start();
}

JoystickDevices::~JoystickDevices() {
  if (!ok_) return;
  Close();
  SDL_QuitSubSystem(kSubsystems);
}

bool JoystickDevices::AddMappingsFromFile(const QString& path, QString* error) {
  if (SDL_GameControllerAddMappingsFromFile(path.toLocal8Bit().constData()) < 0) {
    if (error) *error = QStringLiteral("%1: %2").arg(path, QString::fromUtf8(SDL_GetError()));
    return false;
  }
  return true;
}

void JoystickDevices::SetPollingEnabled(bool enabled) {
  if (enabled && ok_) {
    poll_timer_.start();
  } else {
    poll_timer_.stop();
  }
}

void JoystickDevices::Poll() {
  if (!ok_) return;
  SDL_PumpEvents();
  SDL_Event event;
  while (SDL_PeepEvents(&event, 1, SDL_GETEVENT, SDL_JOYDEVICEADDED, SDL_JOYDEVICEREMOVED) > 0) {
    if (event.type == SDL_JOYDEVICEADDED && !present()) {
      Open(event.jdevice.which);
    } else if (event.type == SDL_JOYDEVICEREMOVED && event.jdevice.which == instance_id_) {
      Close();
      OpenFirstPresent();
    }
  }
  // Only the device state matters; axis/button/controller events would pile up unread.
  SDL_FlushEvents(SDL_FIRSTEVENT, SDL_LASTEVENT);
  ReadState();
  Q_EMIT polled();
}

void JoystickDevices::Open(int device_index) {
  if (SDL_IsGameController(device_index)) {
    controller_ = SDL_GameControllerOpen(device_index);
    joystick_ = controller_ ? SDL_GameControllerGetJoystick(controller_) : nullptr;
  }
  if (!joystick_) {
    controller_ = nullptr;
    joystick_ = SDL_JoystickOpen(device_index);
  }
  if (!joystick_) return;  // gone again already; its removal event follows
  char guid[33];
  SDL_JoystickGetGUIDString(SDL_JoystickGetGUID(joystick_), guid, sizeof(guid));
  const char* name =
      controller_ ? SDL_GameControllerName(controller_) : SDL_JoystickName(joystick_);
  instance_id_ = SDL_JoystickInstanceID(joystick_);
  device_.guid = QString::fromLatin1(guid);
  device_.name = QString::fromUtf8(name ? name : "");
  device_.game_controller = controller_ != nullptr;
  device_.axis_count = controller_ ? SDL_CONTROLLER_AXIS_MAX : SDL_JoystickNumAxes(joystick_);
  device_.button_count =
      controller_ ? SDL_CONTROLLER_BUTTON_MAX : SDL_JoystickNumButtons(joystick_);
  ReadState();
  Q_EMIT deviceConnected(device_);
}

void JoystickDevices::Close() {
  if (!joystick_) return;
  if (controller_) {
    SDL_GameControllerClose(controller_);
  } else {
    SDL_JoystickClose(joystick_);
  }
  controller_ = nullptr;
  joystick_ = nullptr;
  instance_id_ = -1;
  axes_.clear();
  buttons_.clear();
  Q_EMIT deviceDisconnected(device_);
}

void JoystickDevices::OpenFirstPresent() {
  for (int i = 0; i < SDL_NumJoysticks() && !present(); ++i) Open(i);
}

void JoystickDevices::ReadState() {
  if (!joystick_) return;
  axes_.resize(device_.axis_count);
  buttons_.resize(device_.button_count);
  for (int i = 0; i < device_.axis_count; ++i) {
    axes_[i] = controller_
                   ? SDL_GameControllerGetAxis(controller_, static_cast<SDL_GameControllerAxis>(i))
                   : SDL_JoystickGetAxis(joystick_, i);
  }
  for (int i = 0; i < device_.button_count; ++i) {
    buttons_[i] = controller_ ? SDL_GameControllerGetButton(
                                    controller_, static_cast<SDL_GameControllerButton>(i))
                              : SDL_JoystickGetButton(joystick_, i);
  }
}

}  // namespace kestrel::ocu::input
