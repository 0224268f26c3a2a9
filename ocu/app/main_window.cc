#include "ocu/app/main_window.h"

#include <QAction>
#include <QApplication>
#include <QCloseEvent>
#include <QComboBox>
#include <QDateTime>
#include <QDockWidget>
#include <QFileDialog>
#include <QGridLayout>
#include <QGroupBox>
#include <QLabel>
#include <QMenuBar>
#include <QPushButton>
#include <QSettings>
#include <QShowEvent>
#include <QSignalBlocker>
#include <QSplitter>
#include <QStatusBar>
#include <QVBoxLayout>
#include <algorithm>

#include "ocu/app/connect_dialog.h"
#include "ocu/model/replay_agent.h"
#include "ocu/widgets/joystick_calibration_dialog.h"
#include "ocu/widgets/replay_controls.h"
#include "shared/geometry/pinhole_camera.h"
#include "shared/protocol/key_file.h"
#include "shared/protocol/messages.h"

namespace kestrel::ocu::app {
namespace {

constexpr int kInfo = static_cast<int>(protocol::Severity::kInfo);
constexpr int kWarning = static_cast<int>(protocol::Severity::kWarning);
constexpr int kCritical = static_cast<int>(protocol::Severity::kCritical);

QPushButton* CommandButton(const QString& text, QWidget* parent) {
  auto* b = new QPushButton(text, parent);
  // Buttons never take the keyboard focus: the keys belong to teleop.
  b->setFocusPolicy(Qt::NoFocus);
  return b;
}

}  // namespace

MainWindow::MainWindow(model::LinkClient* link, const ConnectionSettings& settings, QWidget* parent)
    : QMainWindow(parent), link_(link), settings_(settings) {
  vehicle_ = new model::VehicleStateModel(link_, this);
  polar_view_ = new widgets::PolarView(this);
  vehicle_panel_ = new widgets::VehiclePanel(vehicle_, link_, this);
  event_log_ = new widgets::EventLog(this);
  link_status_ = new widgets::LinkStatus(link_, this);

  auto* commands = new QGroupBox(tr("Commands"), this);
  auto* take_control = CommandButton(tr("Take control"), commands);
  auto* hold = CommandButton(tr("Hold (Space)"), commands);
  auto* takeoff = CommandButton(tr("Take off"), commands);
  auto* land = CommandButton(tr("Land"), commands);
  auto* grid = new QGridLayout(commands);
  grid->addWidget(take_control, 0, 0);
  grid->addWidget(hold, 0, 1);
  grid->addWidget(takeoff, 1, 0);
  grid->addWidget(land, 1, 1);
  auto* keys =
      new QLabel(tr("W/S/A/D or arrows: move, Q/E: yaw, R/F: up/down, Space: hold"), commands);
  keys->setWordWrap(true);
  grid->addWidget(keys, 2, 0, 1, 2);

  auto* log_box = new QGroupBox(tr("Events"), this);
  auto* log_layout = new QVBoxLayout(log_box);
  log_layout->addWidget(event_log_);

  auto* side = new QWidget(this);
  auto* side_layout = new QVBoxLayout(side);
  side_layout->setContentsMargins(0, 0, 0, 0);
  side_layout->addWidget(vehicle_panel_);
  side_layout->addWidget(commands);
  side_layout->addWidget(log_box, 1);

  auto* splitter = new QSplitter(Qt::Horizontal, this);
  splitter->addWidget(polar_view_);
  splitter->addWidget(side);
  splitter->setStretchFactor(0, 3);
  splitter->setStretchFactor(1, 1);
  splitter->setObjectName(QStringLiteral("navigationSplitter"));
  // The alarms above everything else: part of the window, never behind a dialog.
  alarms_ = new model::AlarmModel(model::AlarmOptions(), this);
  alarm_sound_ = new widgets::AlarmSoundPlayer(this);
  alarm_banner_ = new widgets::AlarmBanner(alarms_, this);
  navigation_ = new QWidget(this);
  auto* navigation_layout = new QVBoxLayout(navigation_);
  navigation_layout->setContentsMargins(0, 0, 0, 0);
  navigation_layout->addWidget(alarm_banner_);
  navigation_layout->addWidget(splitter, 1);
  setCentralWidget(navigation_);
  statusBar()->addPermanentWidget(link_status_, 1);

  // The agent's parameters in a dock the operator can move, float or close.
  parameter_table_ = new model::ParameterTable(link_, this);
  parameters_panel_ = new widgets::ParametersPanel(parameter_table_, link_, this);
  auto* parameters_dock = new QDockWidget(tr("Parameters"), this);
  parameters_dock->setObjectName(QStringLiteral("parametersDock"));
  parameters_dock->setWidget(parameters_panel_);
  addDockWidget(Qt::RightDockWidgetArea, parameters_dock);
  parameters_dock->hide();  // shown from the View menu
  connect(link_, &model::LinkClient::linkStateChanged, this, [this](model::LinkClient::State s) {
    if (s == model::LinkClient::State::Up && link_->params().empty()) link_->requestParams();
  });

  // The inspector's window: its own top-level window unless the layout is tabs.
  inspection_ = new InspectionWindow(link_, nullptr);
  inspection_->setObjectName(QStringLiteral("inspectionWindow"));
  inspection_->setWindowTitle(tr("Kestrel OCU - inspection"));

  auto* file = menuBar()->addMenu(tr("&File"));
  QAction* connect_action = file->addAction(tr("&Connect..."));
  connect_action->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_K));
  QAction* quit_action = file->addAction(tr("&Quit"));
  quit_action->setShortcut(QKeySequence::Quit);
  connect(connect_action, &QAction::triggered, this, &MainWindow::showConnectDialog);
  connect(quit_action, &QAction::triggered, this, &QWidget::close);
  auto* view = menuBar()->addMenu(tr("&View"));
  view->addAction(parameters_dock->toggleViewAction());
  QAction* show_inspection = view->addAction(tr("&Inspection window"));
  connect(show_inspection, &QAction::triggered, this, [this] {
    if (layout_ == Layout::kTabs) {
      tabs_->setCurrentWidget(inspection_);
    } else {
      inspection_->show();
      inspection_->raise();
    }
  });
  tabs_action_ = view->addAction(tr("Single window (&tabs)"));
  tabs_action_->setCheckable(true);
  connect(tabs_action_, &QAction::toggled, this,
          [this](bool tabs) { setLayout(tabs ? Layout::kTabs : Layout::kTwoWindows); });

  connect(take_control, &QPushButton::clicked, link_, &model::LinkClient::takeControl);
  connect(hold, &QPushButton::clicked, link_, &model::LinkClient::hold);
  connect(takeoff, &QPushButton::clicked, link_, &model::LinkClient::takeoff);
  connect(land, &QPushButton::clicked, link_, &model::LinkClient::land);

  connect(link_, &model::LinkClient::scanChanged, this, [this] {
    if (link_->scan()) polar_view_->setScan(*link_->scan());
  });
  connect(vehicle_, &model::VehicleStateModel::stateChanged, this, [this] {
    const auto [forward, left] = vehicle_->BodyVelocityMps();
    polar_view_->setVelocity(forward, left);
  });
  connect(link_, &model::LinkClient::linkStateChanged, polar_view_,
          [this](model::LinkClient::State s) {
            polar_view_->setStale(s == model::LinkClient::State::Lost);
          });
  connect(link_, &model::LinkClient::eventReceived, event_log_, &widgets::EventLog::addEntry);
  connect(link_, &model::LinkClient::linkLost, this,
          [this] { event_log_->addEntry(kCritical, tr("link LOST: the agent has gone silent")); });
  connect(link_, &model::LinkClient::linkRegained, this,
          [this] { event_log_->addEntry(kInfo, tr("link regained")); });
  connect(link_, &model::LinkClient::commandRejected, this,
          [this](const QString& command, const QString& reason) {
            event_log_->addEntry(kWarning, tr("%1 not accepted: %2").arg(command, reason));
          });
  connect(link_, &model::LinkClient::hasControlChanged, this, [this](bool has) {
    event_log_->addEntry(has ? kInfo : kWarning,
                         has ? tr("this OCU holds control") : tr("this OCU does not hold control"));
  });
  connect(link_, &model::LinkClient::connectedChanged, this, &MainWindow::UpdateTitle);

  // Alarms: fed by the link; time (the flashing and the sounds) from the link's polls.
  connect(link_, &model::LinkClient::collisionChanged, this, [this] {
    if (!link_->collision()) return;
    alarms_->OnCollisionStatus(*link_->collision(), link_->Now());
    polar_view_->setCollisionStatus(*link_->collision());
    last_collision_ = link_->Now();
  });
  connect(link_, &model::LinkClient::telemetryChanged, this, [this] {
    if (!link_->telemetry()) return;
    alarms_->OnTelemetry(*link_->telemetry(), link_->Now());
    polar_view_->setHeading(link_->telemetry()->attitude_rad[2]);
  });
  connect(link_, &model::LinkClient::localizationChanged, this, [this] {
    if (link_->localization()) alarms_->OnLocalization(*link_->localization(), link_->Now());
  });
  connect(link_, &model::LinkClient::linkStateChanged, this,
          [this](model::LinkClient::State s) { alarms_->OnLinkState(s, link_->Now()); });
  connect(link_, &model::LinkClient::polled, this, [this](qint64 now_ns) {
    const Time now{now_ns};
    alarms_->Update(now);
    alarm_sound_->Service(alarms_, now);
    polar_view_->setTime(now_ns);
    // Without a fresh collision status the sectors are not to be trusted.
    polar_view_->setCollisionStale(link_->linkState() == model::LinkClient::State::Lost ||
                                   (last_collision_ && now - *last_collision_ > Seconds(1.0)));
  });

  teleop_ = new input::KeyboardTeleopFilter(this, input::KeyboardTeleopOptions(), this);
  qApp->installEventFilter(teleop_);
  connect(teleop_, &input::KeyboardTeleopFilter::velocityCommand, link_,
          &model::LinkClient::sendVelocity);
  // Sent even when this OCU does not seem to hold control (the lease flag lags the link): the
  // agent refuses a watcher's hold harmlessly.
  connect(teleop_, &input::KeyboardTeleopFilter::holdCommand, link_, &model::LinkClient::hold);

  // Joysticks (SDL2, hotplug) and the on-screen sticks for touch screens: the same commands as
  // the keyboard; sending stops when the device goes or the window is not in front, and the
  // agent's deadman then holds the vehicle.
  joystick_devices_ = new input::JoystickDevices(this);
  if (!joystick_devices_->ok()) {
    event_log_->addEntry(kWarning, tr("joysticks unavailable: %1").arg(joystick_devices_->error()));
  }
  joystick_settings_ = new QSettings(this);
  joystick_ = new input::JoystickTeleop(joystick_devices_, this, joystick_settings_,
                                        input::JoystickTeleopOptions(), this);
  connect(joystick_, &input::JoystickTeleop::velocityCommand, link_,
          &model::LinkClient::sendVelocity);
  connect(joystick_, &input::JoystickTeleop::holdCommand, link_, &model::LinkClient::hold);
  connect(joystick_, &input::JoystickTeleop::virtualPointCommand, link_,
          &model::LinkClient::sendVirtualPoint);
  // The virtual point starts on the vehicle's estimated position (telemetry).
  joystick_->SetVehiclePose([this]() -> std::optional<input::PointPose> {
    if (!vehicle_->valid()) return std::nullopt;
    return input::PointPose{vehicle_->xM(), vehicle_->yM(), vehicle_->zM(), vehicle_->yawRad()};
  });
  connect(joystick_, &input::JoystickTeleop::steeringChanged, this,
          [this](input::JoystickTeleop::Steering, const QString& text) {
            event_log_->addEntry(kInfo, text);
          });
  connect(joystick_, &input::JoystickTeleop::gateChanged, this,
          [this](input::JoystickTeleop::Gate, const QString& why) {
            if (!why.isEmpty()) statusBar()->showMessage(why, 5000);
          });
  connect(joystick_devices_, &input::JoystickDevices::deviceConnected, this, [this] {
    event_log_->addEntry(kInfo, tr("joystick connected: %1").arg(joystick_devices_->device().name));
    if (!joystick_->mappingError().isEmpty()) {
      event_log_->addEntry(kWarning,
                           tr("joystick settings not used: %1").arg(joystick_->mappingError()));
    }
  });
  connect(joystick_devices_, &input::JoystickDevices::deviceDisconnected, this, [this] {
    event_log_->addEntry(kWarning, tr("joystick disconnected: the vehicle holds"));
  });
  connect(joystick_, &input::JoystickTeleop::actionTriggered, this, &MainWindow::OnJoystickAction);
  virtual_joystick_ = new widgets::VirtualJoystick(input::KeyboardTeleopOptions(), this);
  connect(virtual_joystick_, &widgets::VirtualJoystick::velocityCommand, link_,
          &model::LinkClient::sendVelocity);
  connect(virtual_joystick_, &widgets::VirtualJoystick::holdCommand, link_,
          &model::LinkClient::hold);
  auto* sticks_dock = new QDockWidget(tr("On-screen sticks"), this);
  sticks_dock->setObjectName(QStringLiteral("sticksDock"));
  sticks_dock->setWidget(virtual_joystick_);
  addDockWidget(Qt::BottomDockWidgetArea, sticks_dock);
  sticks_dock->hide();
  view->addAction(sticks_dock->toggleViewAction());
  QAction* calibrate = file->addAction(tr("Calibrate &joystick..."));
  connect(calibrate, &QAction::triggered, this, [this] {
    if (!joystick_devices_->present()) {
      event_log_->addEntry(kWarning, tr("no joystick to calibrate"));
      return;
    }
    widgets::JoystickCalibrationDialog dialog(joystick_devices_, joystick_settings_, joystick_,
                                              this);
    dialog.exec();
  });

  // The 3D map in a dock: hidden until asked for (it is the costliest view to draw).
  map_view_ = new widgets::MapView3D(this);
  auto* map_dock = new QDockWidget(tr("3D map"), this);
  map_dock->setObjectName(QStringLiteral("mapDock"));
  map_dock->setWidget(map_view_);
  addDockWidget(Qt::RightDockWidgetArea, map_dock);
  map_dock->hide();
  view->addAction(map_dock->toggleViewAction());
  ConnectMap();

  // Recording what the link received, and replaying a recording through the same windows.
  recorder_ = new model::SessionRecorder(link_, this);
  record_action_ = file->addAction(tr("&Record session..."));
  record_action_->setCheckable(true);
  connect(record_action_, &QAction::triggered, this, &MainWindow::ToggleSessionRecording);
  connect(recorder_, &model::SessionRecorder::recordingChanged, record_action_,
          &QAction::setChecked);
  connect(recorder_, &model::SessionRecorder::errorOccurred, this, [this](const QString& why) {
    event_log_->addEntry(kCritical, tr("session recording stopped: %1").arg(why));
  });
  QAction* replay_action = file->addAction(tr("Re&play session..."));
  connect(replay_action, &QAction::triggered, this, &MainWindow::StartReplay);
  stop_replay_action_ = file->addAction(tr("&Stop replay"));
  stop_replay_action_->setEnabled(false);
  connect(stop_replay_action_, &QAction::triggered, this, &MainWindow::StopReplay);

  resize(1200, 800);
  inspection_->resize(1200, 800);
  UpdateTitle();
  RestoreLayout();
}

MainWindow::~MainWindow() {
  qApp->removeEventFilter(teleop_);
  if (layout_ == Layout::kTwoWindows) delete inspection_;  // a tab is deleted with the tabs
}

namespace {

// The inspection camera's sensor as the agent's camera status gives it; nothing before the first
// status (or from an agent that does not know its camera).
std::optional<geometry::PinholeIntrinsics> InspectionSensor(
    const std::optional<protocol::CameraStatus>& status) {
  if (!status || status->sensor_px[0] == 0 || status->sensor_px[1] == 0 ||
      !(status->focal_px[0] > 0 && status->focal_px[1] > 0))
    return std::nullopt;
  geometry::PinholeIntrinsics k;
  k.width_px = status->sensor_px[0];
  k.height_px = status->sensor_px[1];
  k.fx_px = status->focal_px[0];
  k.fy_px = status->focal_px[1];
  k.cx_px = status->principal_px[0];
  k.cy_px = status->principal_px[1];
  return k;
}

Eigen::Isometry3d CameraPose(const protocol::VideoFrame& f) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() =
      Eigen::Vector3d(f.camera_position_m[0], f.camera_position_m[1], f.camera_position_m[2]);
  pose.linear() = Eigen::Quaterniond(f.camera_orientation_wxyz[0], f.camera_orientation_wxyz[1],
                                     f.camera_orientation_wxyz[2], f.camera_orientation_wxyz[3])
                      .normalized()
                      .toRotationMatrix();
  return pose;
}

geometry::SensorReadout ReadoutOf(const protocol::VideoFrame& f) {
  return geometry::SensorReadout{f.aoi_px[0], f.aoi_px[1],  f.aoi_px[2],
                                 f.aoi_px[3], f.binning[0], f.binning[1]};
}

}  // namespace

void MainWindow::ConnectMap() {
  connect(link_, &model::LinkClient::mapCloudChanged, this, &MainWindow::OnMapCloud);
  connect(link_, &model::LinkClient::wallLinesChanged, this, [this] {
    widgets::PolarView::WallLines walls;
    for (const protocol::WallLine& w : link_->link()->wall_lines()) {
      walls.segments.push_back(
          {QPointF(w.start_m[0], w.start_m[1]), QPointF(w.end_m[0], w.end_m[1])});
    }
    polar_view_->setWalls(walls);
  });
  connect(link_, &model::LinkClient::telemetryChanged, this, [this] {
    if (!link_->telemetry()) return;
    const protocol::Telemetry& t = *link_->telemetry();
    const Eigen::Vector3d p(t.position_m[0], t.position_m[1], t.position_m[2]);
    map_view_->appendTrajectoryPoint(p);
    map_view_->setVehiclePose(p, t.attitude_rad[2]);
  });
  connect(link_, &model::LinkClient::overviewChanged, this, [this] {
    if (link_->overview()) OnVideoFrameForMap(*link_->overview(), false);
  });
  connect(link_, &model::LinkClient::detailChanged, this, [this] {
    if (link_->detail()) OnVideoFrameForMap(*link_->detail(), true);
  });
  connect(link_, &model::LinkClient::cameraStatusChanged, this, [this] {
    if (link_->camera() && link_->camera()->aoi_state == protocol::AoiState::kNone) {
      map_view_->setAoiPoint(std::nullopt);
    }
  });
  // Stills go into the 3D view where they were taken.
  connect(inspection_->gallery(), &widgets::DetailGallery::stillAdded, this, [this](int index) {
    const widgets::DetailGallery::Still& still = inspection_->gallery()->still(index);
    const std::optional<geometry::PinholeIntrinsics> sensor = InspectionSensor(link_->camera());
    if (!still.frame.pose_valid || !sensor) return;
    map_view_->addDetailImage(still.image, CameraPose(still.frame),
                              ReadoutOf(still.frame).ReadoutIntrinsics(*sensor),
                              link_->camera()->object_distance_m);
  });
}

void MainWindow::OnMapCloud() {
  const model::MapCloud& cloud = link_->link()->map_cloud();
  if (cloud.epoch != map_epoch_drawn_ || cloud.points.size() < map_points_drawn_) {
    map_view_->clearCloud();  // the agent's cloud started over
    map_epoch_drawn_ = cloud.epoch;
    map_points_drawn_ = 0;
  }
  std::vector<Eigen::Vector3f> added;
  added.reserve(cloud.points.size() - map_points_drawn_);
  for (size_t i = map_points_drawn_; i < cloud.points.size(); ++i) {
    const protocol::MapPoint& p = cloud.points[i];
    added.emplace_back(p.x_m(), p.y_m(), p.z_m());
  }
  map_points_drawn_ = cloud.points.size();
  if (!added.empty()) map_view_->appendCloudPoints(added);
}

void MainWindow::OnVideoFrameForMap(const protocol::VideoFrame& frame, bool detail) {
  const std::optional<geometry::PinholeIntrinsics> sensor_intrinsics =
      InspectionSensor(link_->camera());
  if (!frame.pose_valid || frame.aoi_px[2] == 0 || frame.aoi_px[3] == 0 || !sensor_intrinsics)
    return;
  const Eigen::Isometry3d pose = CameraPose(frame);
  const geometry::PinholeIntrinsics image = ReadoutOf(frame).ReadoutIntrinsics(*sensor_intrinsics);
  const double distance = link_->camera() && link_->camera()->object_distance_m > 0
                              ? link_->camera()->object_distance_m
                              : 1.5;
  map_view_->setCameraFrustum(pose, image, distance);
  if (detail && link_->camera() && link_->camera()->aoi_state != protocol::AoiState::kNone) {
    // The object: at its distance along the ray through the detail's centre.
    const geometry::PinholeCamera sensor(*sensor_intrinsics);
    const Eigen::Vector2d centre(frame.aoi_px[0] + frame.aoi_px[2] / 2.0,
                                 frame.aoi_px[1] + frame.aoi_px[3] / 2.0);
    map_view_->setAoiPoint(pose * (sensor.Ray(centre) * distance));
  }
}

void MainWindow::ToggleSessionRecording(bool start) {
  if (!start) {
    recorder_->Stop();
    return;
  }
  const QString path = QFileDialog::getSaveFileName(
      this, tr("Record session"),
      QDateTime::currentDateTime().toString(QStringLiteral("'kestrel-'yyyyMMdd-HHmmss'.ksession'")),
      tr("Kestrel sessions (*.ksession)"));
  QString error;
  if (path.isEmpty() || !recorder_->Start(path, &error)) {
    record_action_->setChecked(false);
    if (!error.isEmpty()) event_log_->addEntry(kCritical, tr("cannot record: %1").arg(error));
    return;
  }
  event_log_->addEntry(kInfo, tr("recording the session to %1").arg(path));
}

void MainWindow::StartReplay() {
  const QString path = QFileDialog::getOpenFileName(this, tr("Replay session"), QString(),
                                                    tr("Kestrel sessions (*.ksession)"));
  if (path.isEmpty()) return;
  const protocol::Key key = protocol::GenerateKey();
  auto replay =
      std::make_unique<model::ReplayAgent>(path.toStdString(), model::ReplayAgentOptions{}, key);
  if (!replay->ok()) {
    event_log_->addEntry(kCritical,
                         tr("cannot replay: %1").arg(QString::fromStdString(replay->error())));
    return;
  }
  if (!replay->session().problem().empty()) {
    event_log_->addEntry(kWarning, tr("the session is cut short: %1 (replayed up to there)")
                                       .arg(QString::fromStdString(replay->session().problem())));
  }
  StopReplay();
  recorder_->Stop();
  const uint16_t port = replay->port();
  auto* controls = new widgets::ReplayControls(std::move(replay), path, this);
  replay_dock_ = new QDockWidget(tr("Replay"), this);
  replay_dock_->setObjectName(QStringLiteral("replayDock"));
  replay_dock_->setWidget(controls);
  addDockWidget(Qt::BottomDockWidgetArea, replay_dock_);
  model::VehicleLinkOptions o;
  o.agent = protocol::PeerAddress{0x7F000001, port};
  o.bind_address = "127.0.0.1";
  link_->SetAutoTakeControl(false);  // a replay refuses every command
  QString error;
  if (!link_->Connect(o, key, &error)) {
    event_log_->addEntry(kCritical, tr("cannot replay: %1").arg(error));
    StopReplay();
    return;
  }
  map_view_->clearCloud();
  map_view_->clearTrajectory();
  stop_replay_action_->setEnabled(true);
  event_log_->addEntry(kInfo, tr("REPLAY of %1: commands are refused").arg(path));
  UpdateTitle();
}

void MainWindow::StopReplay() {
  if (!replay_dock_) return;
  link_->Disconnect();
  delete replay_dock_;  // and the controls with their ReplayAgent
  replay_dock_ = nullptr;
  stop_replay_action_->setEnabled(false);
  event_log_->addEntry(kInfo, tr("replay ended; File > Connect to fly"));
  UpdateTitle();
}

void MainWindow::OnJoystickAction(input::JoystickAction action) {
  auto zoom = [this](int step) {
    QComboBox* box = inspection_->aoiSizeBox();
    box->setCurrentIndex(std::clamp(box->currentIndex() + step, 0, box->count() - 1));
  };
  switch (action) {
    case input::JoystickAction::kCaptureStill:
      inspection_->captureStillButton()->click();
      break;
    case input::JoystickAction::kToggleRecording:
      inspection_->recordButton()->click();
      break;
    case input::JoystickAction::kZoomIn:  // presets run from the most zoomed in
      zoom(-1);
      break;
    case input::JoystickAction::kZoomOut:
      zoom(+1);
      break;
    case input::JoystickAction::kTakeControl:
      link_->takeControl();
      break;
    case input::JoystickAction::kHold:
      link_->hold();
      break;
    case input::JoystickAction::kTakeoff:
      link_->takeoff();
      break;
    case input::JoystickAction::kLand:
    case input::JoystickAction::kEmergencyLand:  // the protocol's land is the quickest descent
      link_->land();
      break;
    case input::JoystickAction::kModeVelocity:  // JoystickTeleop switched; steeringChanged
    case input::JoystickAction::kModeVirtualPoint:
      break;
  }
}

void MainWindow::setLayout(Layout layout) {
  if (layout == layout_ && (layout == Layout::kTwoWindows || tabs_)) return;
  layout_ = layout;
  const QSignalBlocker block(tabs_action_);
  tabs_action_->setChecked(layout == Layout::kTabs);
  if (layout == Layout::kTabs) {
    inspection_->hide();
    tabs_ = new QTabWidget(this);
    tabs_->setObjectName(QStringLiteral("layoutTabs"));
    takeCentralWidget();
    tabs_->addTab(navigation_, tr("Navigation"));
    tabs_->addTab(inspection_, tr("Inspection"));  // reparented: no longer a window
    setCentralWidget(tabs_);
  } else if (tabs_) {
    tabs_->removeTab(tabs_->indexOf(inspection_));
    tabs_->removeTab(tabs_->indexOf(navigation_));
    inspection_->setParent(nullptr);
    inspection_->setWindowFlags(Qt::Window);
    takeCentralWidget();
    setCentralWidget(navigation_);
    tabs_->deleteLater();
    tabs_ = nullptr;
    if (isVisible()) inspection_->show();
  }
}

void MainWindow::showEvent(QShowEvent* event) {
  QMainWindow::showEvent(event);
  if (layout_ == Layout::kTwoWindows) inspection_->show();
}

void MainWindow::closeEvent(QCloseEvent* event) {
  SaveLayout();
  if (layout_ == Layout::kTwoWindows) inspection_->close();
  QMainWindow::closeEvent(event);
}

void MainWindow::SaveLayout() const {
  QSettings settings;
  settings.beginGroup(QStringLiteral("layout"));
  settings.setValue(QStringLiteral("tabs"), layout_ == Layout::kTabs);
  settings.setValue(QStringLiteral("navigationGeometry"), saveGeometry());
  settings.setValue(QStringLiteral("navigationState"), saveState());
  settings.setValue(QStringLiteral("inspectionGeometry"), inspection_->saveGeometry());
  settings.endGroup();
}

void MainWindow::RestoreLayout() {
  QSettings settings;
  settings.beginGroup(QStringLiteral("layout"));
  restoreGeometry(settings.value(QStringLiteral("navigationGeometry")).toByteArray());
  restoreState(settings.value(QStringLiteral("navigationState")).toByteArray());
  inspection_->restoreGeometry(settings.value(QStringLiteral("inspectionGeometry")).toByteArray());
  if (settings.value(QStringLiteral("tabs"), false).toBool()) setLayout(Layout::kTabs);
  settings.endGroup();
}

void MainWindow::UpdateTitle() {
  const QString agent = link_->agentAddress();
  setWindowTitle(replay_dock_      ? tr("Kestrel OCU - REPLAY")
                 : agent.isEmpty() ? tr("Kestrel OCU (not connected)")
                                   : tr("Kestrel OCU - %1").arg(agent));
}

void MainWindow::showConnectDialog() {
  ConnectDialog dialog(settings_, this);
  while (dialog.exec() == QDialog::Accepted) {
    QString error;
    link_->SetAutoTakeControl(!dialog.settings().watch_only);
    if (ConnectLink(link_, dialog.settings(), &error)) {
      settings_ = dialog.settings();
      event_log_->addEntry(kInfo, tr("connecting to %1").arg(link_->agentAddress()));
      return;
    }
    dialog.ShowError(error);
  }
}

}  // namespace kestrel::ocu::app
