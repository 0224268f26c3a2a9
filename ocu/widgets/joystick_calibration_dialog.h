#pragma once
// The joystick calibration wizard for the open device: centre (sticks at rest), extents (every
// axis to both ends), then per axis its channel, reverse, deadband and expo with live bars, then
// the buttons by pressing them ("press the button for Capture still"). Saving stores the mapping
// for the device's GUID and name and emits mappingSaved. The teleop is paused while the dialog
// is open: sticks are moved and buttons pressed here without meaning to fly or land.

#include <QDialog>
#include <QElapsedTimer>
#include <QPointer>
#include <QSettings>
#include <QString>
#include <vector>

#include "ocu/input/joystick_devices.h"
#include "ocu/input/joystick_pipeline.h"
#include "ocu/input/joystick_teleop.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QListWidget;
class QProgressBar;
class QPushButton;
class QStackedWidget;

namespace kestrel::ocu::widgets {

class JoystickCalibrationDialog : public QDialog {
  Q_OBJECT

 public:
  enum Page { kCentrePage, kExtentsPage, kAxesPage, kButtonsPage };

  // Calibrates the device open in devices (not owned), starting from its stored mapping in
  // settings (not owned) or the default one; teleop (not owned, may be nullptr) is disabled
  // until the dialog is destroyed, and takes the saved mapping.
  JoystickCalibrationDialog(input::JoystickDevices* devices, QSettings* settings,
                            input::JoystickTeleop* teleop, QWidget* parent = nullptr);
  ~JoystickCalibrationDialog() override;

  // The page shown.
  Page page() const;
  // Goes to the next or the previous page, taking the centre or extents when leaving their page.
  void Next();
  void Back();
  // Stores the mapping for the device, emits mappingSaved and accepts; false while the device
  // is unplugged.
  bool Save();

  // The mapping as calibrated so far.
  const input::JoystickMapping& mapping() const { return mapping_; }
  // The action whose button the buttons page waits for, or -1 when all were visited.
  int currentAction() const { return current_action_; }

 Q_SIGNALS:
  // The mapping was stored for the device (JoystickTeleop::ReloadMapping picks it up).
  void mappingSaved();

 private:
  QWidget* BuildCentrePage();
  QWidget* BuildExtentsPage();
  QWidget* BuildAxesPage();
  QWidget* BuildButtonsPage();
  void OnPolled();
  void OnDeviceChanged();
  void ShowPage(int page);
  void TakeCentre();
  void TakeExtents();
  void BindCurrentAction(int button);
  void AdvanceAction();
  void RefreshButtonList();
  static void SetBar(QProgressBar* bar, double value);

  input::JoystickDevices* const devices_;
  QSettings* const settings_;
  QPointer<input::JoystickTeleop> teleop_;
  const input::JoystickDeviceInfo device_;  // the device being calibrated
  input::JoystickMapping mapping_;
  input::ButtonDebouncer debouncer_;
  QElapsedTimer clock_;

  std::vector<std::vector<int>> rest_samples_;  // per axis, while on the centre page
  std::vector<int> seen_min_, seen_max_;        // per axis, while on the extents page
  int current_action_ = 0;

  QStackedWidget* pages_ = nullptr;
  QLabel* status_ = nullptr;
  QPushButton* back_ = nullptr;
  QPushButton* next_ = nullptr;
  QPushButton* save_ = nullptr;
  std::vector<QProgressBar*> raw_bars_;     // centre and extents pages share one set
  std::vector<QProgressBar*> shaped_bars_;  // axes page: the output
  std::vector<QComboBox*> channels_;
  std::vector<QCheckBox*> reversed_;
  std::vector<QDoubleSpinBox*> deadbands_;
  std::vector<QDoubleSpinBox*> expos_;
  QLabel* button_prompt_ = nullptr;
  QListWidget* button_list_ = nullptr;
  QWidget* raw_bars_box_ = nullptr;
};

}  // namespace kestrel::ocu::widgets
