#pragma once
// The OCU's main window, the navigation operator's: the polar view, the vehicle panel, the command
// buttons, the event log, the link status bar, and docks (parameters) the operator arranges; it
// also owns the inspector's window, beside it or as a tab (Layout), and remembers the arrangement.
// It connects them to a LinkClient; no logic of its own.

#include <QAction>
#include <QDockWidget>
#include <QMainWindow>
#include <QSettings>
#include <QTabWidget>
#include <optional>

#include "ocu/app/connection.h"
#include "ocu/app/inspection_window.h"
#include "ocu/input/joystick_devices.h"
#include "ocu/input/joystick_teleop.h"
#include "ocu/input/keyboard_teleop_filter.h"
#include "ocu/model/alarm_model.h"
#include "ocu/model/link_client.h"
#include "ocu/model/parameter_table.h"
#include "ocu/model/session_recorder.h"
#include "ocu/model/vehicle_state_model.h"
#include "ocu/widgets/alarm_banner.h"
#include "ocu/widgets/alarm_sound.h"
#include "ocu/widgets/event_log.h"
#include "ocu/widgets/link_status.h"
#include "ocu/widgets/map_view_3d.h"
#include "ocu/widgets/parameters_panel.h"
#include "ocu/widgets/polar_view.h"
#include "ocu/widgets/vehicle_panel.h"
#include "ocu/widgets/virtual_joystick.h"

namespace kestrel::ocu::app {

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  // Shows and drives link, which must outlive the window; settings prefill the connect dialog.
  explicit MainWindow(model::LinkClient* link,
                      const ConnectionSettings& settings = ConnectionSettings(),
                      QWidget* parent = nullptr);
  ~MainWindow() override;

  // How the two operators' views are arranged: the inspection window beside this one (the
  // paper's two operators, two screens), or both as tabs of this window (one small tablet).
  enum class Layout { kTwoWindows, kTabs };

  // The window's parts, for tests and screenshots.
  InspectionWindow* inspectionWindow() const { return inspection_; }
  widgets::ParametersPanel* parametersPanel() const { return parameters_panel_; }
  widgets::AlarmBanner* alarmBanner() const { return alarm_banner_; }
  input::JoystickTeleop* joystick() const { return joystick_; }
  widgets::MapView3D* mapView() const { return map_view_; }
  input::KeyboardTeleopFilter* keyboardTeleop() const { return teleop_; }
  model::AlarmModel* alarms() const { return alarms_; }
  Layout layout() const { return layout_; }
  widgets::PolarView* polarView() const { return polar_view_; }
  widgets::LinkStatus* linkStatus() const { return link_status_; }
  widgets::EventLog* eventLog() const { return event_log_; }
  widgets::VehiclePanel* vehiclePanel() const { return vehicle_panel_; }

 public Q_SLOTS:
  // Asks for host, port and key, then connects (and takes control once the link is up).
  void showConnectDialog();
  // Arranges the views; remembered with the windows' geometry and docks.
  void setLayout(kestrel::ocu::app::MainWindow::Layout layout);

 protected:
  // Remembers the layout (QSettings) and closes the inspection window with this one.
  void closeEvent(QCloseEvent* event) override;
  // Shows the inspection window with this one (two windows).
  void showEvent(QShowEvent* event) override;

 private:
  void UpdateTitle();
  void OnJoystickAction(input::JoystickAction action);
  // Feeds the 3D view and the polar map's walls from the link.
  void ConnectMap();
  void OnMapCloud();
  void OnVideoFrameForMap(const protocol::VideoFrame& frame, bool detail);
  // Recording the received session, and replaying one (the link then talks to a ReplayAgent).
  void ToggleSessionRecording(bool start);
  void StartReplay();
  void StopReplay();
  void SaveLayout() const;
  void RestoreLayout();

  model::LinkClient* const link_;
  ConnectionSettings settings_;
  model::VehicleStateModel* vehicle_;
  widgets::PolarView* polar_view_;
  widgets::VehiclePanel* vehicle_panel_;
  widgets::EventLog* event_log_;
  widgets::LinkStatus* link_status_;
  input::KeyboardTeleopFilter* teleop_;
  model::ParameterTable* parameter_table_;
  widgets::ParametersPanel* parameters_panel_;
  InspectionWindow* inspection_;
  QWidget* navigation_;  // this window's own content: polar view and side panel
  QTabWidget* tabs_ = nullptr;
  QAction* tabs_action_ = nullptr;
  Layout layout_ = Layout::kTwoWindows;
  model::AlarmModel* alarms_;
  widgets::AlarmSoundPlayer* alarm_sound_;
  widgets::AlarmBanner* alarm_banner_;
  std::optional<Time> last_collision_;  // when the last collision status arrived
  input::JoystickDevices* joystick_devices_;
  QSettings* joystick_settings_;  // each device's calibration and mapping
  input::JoystickTeleop* joystick_;
  widgets::VirtualJoystick* virtual_joystick_;
  widgets::MapView3D* map_view_;
  uint32_t map_epoch_drawn_ = 0;  // the cloud's epoch and points already in the 3D view
  size_t map_points_drawn_ = 0;
  model::SessionRecorder* recorder_;
  QAction* record_action_ = nullptr;
  QDockWidget* replay_dock_ = nullptr;
  QAction* stop_replay_action_ = nullptr;
};

}  // namespace kestrel::ocu::app
