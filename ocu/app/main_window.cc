#include "ocu/app/main_window.h"

#include <QAction>
#include <QApplication>
#include <QGridLayout>
#include <QGroupBox>
#include <QLabel>
#include <QMenuBar>
#include <QPushButton>
#include <QSplitter>
#include <QStatusBar>
#include <QVBoxLayout>

#include "ocu/app/connect_dialog.h"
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
  vehicle_panel_ = new widgets::VehiclePanel(vehicle_, this);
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
  setCentralWidget(splitter);
  statusBar()->addPermanentWidget(link_status_, 1);

  auto* file = menuBar()->addMenu(tr("&File"));
  QAction* connect_action = file->addAction(tr("&Connect..."));
  connect_action->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_K));
  QAction* quit_action = file->addAction(tr("&Quit"));
  quit_action->setShortcut(QKeySequence::Quit);
  connect(connect_action, &QAction::triggered, this, &MainWindow::showConnectDialog);
  connect(quit_action, &QAction::triggered, this, &QWidget::close);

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
  connect(link_, &model::LinkClient::linkLost, this, [this] {
    event_log_->addEntry(kCritical, tr("link LOST: the agent has gone silent"));
  });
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

  teleop_ = new input::KeyboardTeleopFilter(this, input::KeyboardTeleopOptions(), this);
  qApp->installEventFilter(teleop_);
  connect(teleop_, &input::KeyboardTeleopFilter::velocityCommand, link_,
          &model::LinkClient::sendVelocity);
  // Sent even when this OCU does not seem to hold control (the lease flag lags the link): the
  // agent refuses a watcher's hold harmlessly.
  connect(teleop_, &input::KeyboardTeleopFilter::holdCommand, link_, &model::LinkClient::hold);

  resize(1200, 800);
  UpdateTitle();
}

MainWindow::~MainWindow() { qApp->removeEventFilter(teleop_); }

void MainWindow::UpdateTitle() {
  const QString agent = link_->agentAddress();
  setWindowTitle(agent.isEmpty() ? tr("Kestrel OCU (not connected)")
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
