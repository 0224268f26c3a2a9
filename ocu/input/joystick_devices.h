#pragma once
// SDL2 joysticks for the Qt thread: initialises SDL's joystick and game controller subsystems
// (no video), pumps SDL's events from a QTimer, follows hotplug and keeps one device open, read
// through SDL's Game Controller mapping when SDL knows the device and as a raw joystick otherwise.

#include <QObject>
#include <QString>
#include <QTimer>
#include <vector>

struct _SDL_GameController;
struct _SDL_Joystick;

namespace kestrel::ocu::input {

// The open device, as stored settings identify it.
struct JoystickDeviceInfo {
  QString guid;  // SDL's 32 hex digits
  QString name;
  bool game_controller = false;  // axes and buttons in SDL_GameControllerAxis/Button order
  int axis_count = 0;
  int button_count = 0;
};

class JoystickDevices : public QObject {
  Q_OBJECT

 public:
  // Initialises SDL's joystick subsystems (reference counted by SDL) and starts polling every
  // 10 ms; on failure ok() is false and error() says why.
  explicit JoystickDevices(QObject* parent = nullptr);
  ~JoystickDevices() override;

  // True when SDL initialised.
  bool ok() const { return ok_; }
  // SDL's error when it did not.
  const QString& error() const { return error_; }

  // Adds SDL Game Controller mappings (gamecontrollerdb.txt format) from path; returns false
  // with *error set when SDL cannot read it. Applies to devices opened afterwards.
  static bool AddMappingsFromFile(const QString& path, QString* error);

  // Starts or stops the poll timer; tests stop it and call Poll() themselves.
  void SetPollingEnabled(bool enabled);

  // Pumps SDL's events: opens a device that appeared when none is open, closes the open one when
  // it disappears (opening the next one present), reads its state, then emits polled().
  void Poll();

  // True while a device is open.
  bool present() const { return joystick_ != nullptr; }
  // The open device, or the last one open.
  const JoystickDeviceInfo& device() const { return device_; }
  // The open device's axes (-32768..32767) and buttons, as of the last Poll().
  const std::vector<int>& axes() const { return axes_; }
  const std::vector<bool>& buttons() const { return buttons_; }

 Q_SIGNALS:
  void deviceConnected(const kestrel::ocu::input::JoystickDeviceInfo& device);
  void deviceDisconnected(const kestrel::ocu::input::JoystickDeviceInfo& device);
  // After every Poll(), with fresh axes() and buttons().
  void polled();

 private:
  void Open(int device_index);
  void Close();
  void OpenFirstPresent();
  void ReadState();

  bool ok_ = false;
  QString error_;
  QTimer poll_timer_;
  _SDL_GameController* controller_ = nullptr;  // set when SDL maps the device
  _SDL_Joystick* joystick_ = nullptr;          // the open device (owned by controller_ if set)
  int instance_id_ = -1;
  JoystickDeviceInfo device_;
  std::vector<int> axes_;
  std::vector<bool> buttons_;
};

}  // namespace kestrel::ocu::input

Q_DECLARE_METATYPE(kestrel::ocu::input::JoystickDeviceInfo)
