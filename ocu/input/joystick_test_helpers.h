#pragma once
// Test support: a virtual SDL joystick, driven by the test and read through the same SDL calls
// as a real device.

#include <SDL.h>

#include <stdexcept>
#include <string>

namespace kestrel::ocu::input {

class VirtualSdlJoystick {
 public:
  // Attaches a virtual device; a game controller gets SDL's automatic mapping (axis i and button
  // i become SDL_GameControllerAxis/Button i). SDL must be initialised (JoystickDevices does it).
  VirtualSdlJoystick(const char* name, bool game_controller, int axes, int buttons) {
    SDL_VirtualJoystickDesc desc{};
    desc.version = SDL_VIRTUAL_JOYSTICK_DESC_VERSION;
    desc.type = game_controller ? SDL_JOYSTICK_TYPE_GAMECONTROLLER : SDL_JOYSTICK_TYPE_FLIGHT_STICK;
    desc.naxes = static_cast<Uint16>(axes);
    desc.nbuttons = static_cast<Uint16>(buttons);
    desc.vendor_id = 0x1209;  // pid.codes' test range
    desc.product_id = game_controller ? 0x0001 : 0x0002;
    desc.name = name;
    const int index = SDL_JoystickAttachVirtualEx(&desc);
    if (index < 0) throw std::runtime_error(std::string("attach: ") + SDL_GetError());
    joystick_ = SDL_JoystickOpen(index);
    if (!joystick_) throw std::runtime_error(std::string("open: ") + SDL_GetError());
    instance_id_ = SDL_JoystickInstanceID(joystick_);
  }
  ~VirtualSdlJoystick() { Detach(); }
  VirtualSdlJoystick(const VirtualSdlJoystick&) = delete;
  VirtualSdlJoystick& operator=(const VirtualSdlJoystick&) = delete;

  // Sets an axis (-32768..32767) and a button; the reader sees them after its next poll.
  void SetAxis(int axis, int value) {
    SDL_JoystickSetVirtualAxis(joystick_, axis, static_cast<Sint16>(value));
  }
  void SetButton(int button, bool down) {
    SDL_JoystickSetVirtualButton(joystick_, button, down ? SDL_PRESSED : SDL_RELEASED);
  }

  // Unplugs the device.
  void Detach() {
    if (!joystick_) return;
    SDL_JoystickClose(joystick_);
    joystick_ = nullptr;
    for (int i = 0; i < SDL_NumJoysticks(); ++i) {
      if (SDL_JoystickGetDeviceInstanceID(i) == instance_id_) {
        SDL_JoystickDetachVirtual(i);
        break;
      }
    }
  }

 private:
  SDL_Joystick* joystick_ = nullptr;
  SDL_JoystickID instance_id_ = -1;
};

}  // namespace kestrel::ocu::input
