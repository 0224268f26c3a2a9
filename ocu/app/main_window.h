#pragma once
// The OCU's main window: lays out the polar view, the vehicle panel, the command buttons, the
// event log and the link status bar, and connects them to a LinkClient. No logic of its own.

#include <QMainWindow>

#include "ocu/app/connection.h"
#include "ocu/input/keyboard_teleop_filter.h"
#include "ocu/model/link_client.h"
#include "ocu/model/vehicle_state_model.h"
#include "ocu/widgets/event_log.h"
#include "ocu/widgets/link_status.h"
#include "ocu/widgets/polar_view.h"
#include "ocu/widgets/vehicle_panel.h"

namespace kestrel::ocu::app {

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  // Shows and drives link, which must outlive the window; settings prefill the connect dialog.
  explicit MainWindow(model::LinkClient* link,
                      const ConnectionSettings& settings = ConnectionSettings(),
                      QWidget* parent = nullptr);
  ~MainWindow() override;

  // The window's parts, for tests and screenshots.
  widgets::PolarView* polarView() const { return polar_view_; }
  widgets::LinkStatus* linkStatus() const { return link_status_; }
  widgets::EventLog* eventLog() const { return event_log_; }
  widgets::VehiclePanel* vehiclePanel() const { return vehicle_panel_; }

 public Q_SLOTS:
  // Asks for host, port and key, then connects (and takes control once the link is up).
  void showConnectDialog();

 private:
  void UpdateTitle();

  model::LinkClient* const link_;
  ConnectionSettings settings_;
  model::VehicleStateModel* vehicle_;
  widgets::PolarView* polar_view_;
  widgets::VehiclePanel* vehicle_panel_;
  widgets::EventLog* event_log_;
  widgets::LinkStatus* link_status_;
  input::KeyboardTeleopFilter* teleop_;
};

}  // namespace kestrel::ocu::app
