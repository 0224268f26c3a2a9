// The real OCU main window against an agent, on a real QApplication (xcb under Xvfb): waits for
// scans, saves a screenshot, and checks pixel by pixel that the polar view drew the scan and that
// the status bar shows the link UP. The first case runs the real kestrel-agent binary in its
// simulation; the second an in-process FakeAgent, which keeps the GUI path testable on its own.
//
// Run: xvfb-run -a -s "-screen 0 1280x1024x24" ./gui_ocu_agent_test   (from the build directory)

#include <QVTKOpenGLNativeWidget.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <QApplication>
#include <QDockWidget>
#include <QElapsedTimer>
#include <QImage>
#include <QSettings>
#include <QStatusBar>
#include <QSurfaceFormat>
#include <QTabWidget>
#include <QTemporaryDir>
#include <QThread>
#include <QTimer>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "ocu/app/connection.h"
#include "ocu/app/main_window.h"
#include "ocu/model/link_client.h"
#include "ocu/testing/fake_agent.h"
#include "shared/protocol/key_file.h"
#include "shared/protocol/udp_socket.h"

namespace kestrel {
namespace {

using ocu::widgets::PolarView;

constexpr int kScanWaitMs = 10000;

std::string SourceDir() {
  const char* dir = std::getenv("KESTREL_SOURCE_DIR");
  return dir ? dir : KESTREL_SOURCE_DIR_DEFAULT;
}

// Runs the event loop until done() or timeout_ms pass; returns done().
bool WaitUntil(const std::function<bool()>& done, int timeout_ms) {
  QElapsedTimer timer;
  timer.start();
  while (!done() && timer.elapsed() < timeout_ms) {
    QCoreApplication::processEvents(QEventLoop::AllEvents, 5);
    QThread::msleep(2);
  }
  return done();
}

// Returns a UDP port that was free a moment ago (the agent binds it right after).
uint16_t FreeUdpPort() {
  protocol::UdpSocket probe("127.0.0.1", 0);
  return probe.ok() ? probe.port() : 0;
}

// A child process that dies with this test: killed in the destructor (also when an assertion
// returns early), and by the kernel if the test itself crashes.
class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& argv, const std::string& log_path)
      : log_path_(log_path) {
    pid_ = ::fork();
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        ::dup2(fd, STDOUT_FILENO);
        ::dup2(fd, STDERR_FILENO);
      }
      std::vector<char*> args;
      for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      std::perror("execv");
      ::_exit(127);
    }
  }
  ~ChildProcess() { Stop(); }

  bool started() const { return pid_ > 0; }

  // True while the child runs; records its exit status once it ended.
  bool Running() {
    if (pid_ <= 0 || exited_) return false;
    if (::waitpid(pid_, &status_, WNOHANG) == pid_) exited_ = true;
    return !exited_;
  }

  // Terminates the child (SIGTERM, then SIGKILL after 3 s) and reaps it.
  void Stop() {
    if (!Running()) return;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 300 && Running(); ++i) ::usleep(10000);
    if (Running()) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status_, 0);
      exited_ = true;
    }
  }

  // The end of what the child printed, for failure messages.
  std::string LogTail(size_t max_chars = 3000) const {
    std::ifstream in(log_path_);
    std::stringstream s;
    s << in.rdbuf();
    const std::string text = s.str();
    return text.size() > max_chars ? "..." + text.substr(text.size() - max_chars) : text;
  }

 private:
  pid_t pid_ = -1;
  int status_ = 0;
  bool exited_ = false;
  std::string log_path_;
};

struct PixelCheck {
  int beams_checked = 0;
  int beams_drawn = 0;
  int inside_points = 0;  // points at 40 % of a beam's range
  int inside_drawn = 0;   // ... of those wrongly in the scan colour
};

// Checks the polar view's pixels against the scan it shows: every 40th beam with a range, at its
// mapped pixel, must be drawn in kScanColor; the free space inside the room must not.
PixelCheck CheckPolarView(const PolarView& view, const QImage& image) {
  PixelCheck check;
  const protocol::LaserScan& scan = *view.scan();
  for (size_t i = 0; i < scan.ranges_mm.size(); i += 40) {
    const std::optional<float> r = scan.RangeMeters(i);
    if (!r) continue;
    const double bearing = scan.angle_min_rad + static_cast<double>(i) * scan.angle_increment_rad;
    const QPoint at = view.MapToWidget(*r, bearing).toPoint();
    if (!image.rect().contains(at)) continue;  // beyond the view at this scale
    ++check.beams_checked;
    if (image.pixel(at) == PolarView::kScanColor) ++check.beams_drawn;
    const QPoint inside = view.MapToWidget(*r * 0.4, bearing).toPoint();
    ++check.inside_points;
    if (image.pixel(inside) == PolarView::kScanColor) ++check.inside_drawn;
  }
  return check;
}

// True when a pixel of kScanColor lies within radius_px of p: where a known wall must appear.
bool ScanNear(const QImage& image, QPointF p, int radius_px) {
  const QPoint c = p.toPoint();
  for (int dy = -radius_px; dy <= radius_px; ++dy) {
    for (int dx = -radius_px; dx <= radius_px; ++dx) {
      const QPoint q = c + QPoint(dx, dy);
      if (image.rect().contains(q) && image.pixel(q) == PolarView::kScanColor) return true;
    }
  }
  return false;
}

class GuiOcuTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(key_dir_.isValid());
    key_path_ = key_dir_.filePath(QStringLiteral("link.key")).toStdString();
    const std::string why = protocol::CreateKeyFile(key_path_);
    ASSERT_EQ(why, "");
    ASSERT_EQ(protocol::LoadKeyFile(key_path_, &key_), "");
  }

  // Connects a LinkClient and the real MainWindow to the agent at port, shows the window, and
  // waits for scans; returns false (after a failure message) when none arrive.
  bool OpenWindow(uint16_t port) {
    settings_.host = QStringLiteral("127.0.0.1");
    settings_.port = port;
    settings_.key_path = QString::fromStdString(key_path_);
    link_ = std::make_unique<ocu::model::LinkClient>();
    link_->SetAutoTakeControl(true);  // as kestrel-ocu does on connect
    QString error;
    if (!ocu::app::ConnectLink(link_.get(), settings_, &error)) {
      ADD_FAILURE() << "connect: " << error.toStdString();
      return false;
    }
    window_ = std::make_unique<ocu::app::MainWindow>(link_.get(), settings_);
    window_->resize(1200, 800);
    window_->show();
    const bool scans = WaitUntil(
        [this] {
          return link_->link()->scans_received() >= 3 && window_->polarView()->scan().has_value();
        },
        kScanWaitMs);
    if (!scans) {
      ADD_FAILURE() << "no scans within " << kScanWaitMs << " ms; link "
                    << link_->linkStateText().toStdString() << ", "
                    << link_->link()->scans_received() << " scans, "
                    << link_->link()->telemetry_received() << " telemetry";
    }
    return scans;
  }

  // Lets the window repaint, saves a screenshot and returns the polar view's own pixels.
  QImage Screenshot(const QString& file) {
    WaitUntil([] { return false; }, 200);  // a few more scans and repaints
    const QImage window_image = window_->grab().toImage();
    EXPECT_TRUE(window_image.save(file)) << file.toStdString();
    std::printf("screenshot: %s\n", qPrintable(file));
    return window_->polarView()->grab().toImage().convertToFormat(QImage::Format_RGB32);
  }

  void ExpectScanDrawn(const QImage& image) {
    const PixelCheck check = CheckPolarView(*window_->polarView(), image);
    EXPECT_GE(check.beams_checked, 15);
    EXPECT_EQ(check.beams_drawn, check.beams_checked)
        << "beams whose mapped pixel is not the scan colour";
    EXPECT_LE(check.inside_drawn, check.inside_points / 10) << "scan colour inside the room";
  }

  void ExpectStatusBarUp() {
    auto* status = window_->statusBar()->findChild<ocu::widgets::LinkStatus*>();
    ASSERT_NE(status, nullptr);
    EXPECT_EQ(status->stateText().toStdString(), "LINK UP");
    EXPECT_TRUE(status->isVisible());
  }

  QTemporaryDir key_dir_;
  std::string key_path_;
  protocol::Key key_{};
  ocu::app::ConnectionSettings settings_;
  std::unique_ptr<ocu::model::LinkClient> link_;
  std::unique_ptr<ocu::app::MainWindow> window_;

  void TearDown() override {
    window_.reset();
    link_.reset();
  }
};

TEST_F(GuiOcuTest, MainWindowShowsTheRealAgentsScan) {
#ifndef KESTREL_AGENT_BINARY
  FAIL() << "built without the kestrel-agent target: configure with agent/ present";
#else
  const std::string agent = KESTREL_AGENT_BINARY;
  ASSERT_EQ(::access(agent.c_str(), X_OK), 0) << agent << " is not an executable";
  const std::string world = SourceDir() + "/resources/worlds/room.yaml";
  ASSERT_EQ(::access(world.c_str(), R_OK), 0) << world;
  const uint16_t port = FreeUdpPort();
  ASSERT_NE(port, 0);
  ChildProcess process({agent, "--sim", world, "--port", std::to_string(port), "--key", key_path_},
                       "gui_ocu_agent_test.agent.log");
  ASSERT_TRUE(process.started());
  ASSERT_TRUE(OpenWindow(port)) << "agent log:\n" << process.LogTail();
  ASSERT_TRUE(process.Running()) << "the agent exited:\n" << process.LogTail();

  EXPECT_TRUE(WaitUntil([this] { return link_->hasControl(); }, 5000)) << "TakeControl not granted";
  const QImage image = Screenshot(QStringLiteral("gui_ocu_agent_test.png"));
  ExpectScanDrawn(image);
  ExpectStatusBarUp();
  EXPECT_EQ(window_->linkStatus()->controlText().toStdString(), "IN CONTROL");
  // The agent's localization status reaches the vehicle panel (the room is a plain box: ok).
  EXPECT_TRUE(
      WaitUntil([this] { return window_->vehiclePanel()->localizationText() != "-"; }, 5000));
  EXPECT_TRUE(window_->vehiclePanel()->localizationText().startsWith("ok"))
      << window_->vehiclePanel()->localizationText().toStdString();

  // The room seen from (2, 2) heading +x: the wall x = 10 lies 8 m ahead (screen up), y = 0 is 2 m
  // to the right (screen right), y = 8 is 6 m to the left (screen left). A 4 px window allows for
  // the simulated range noise.
  const PolarView& view = *window_->polarView();
  EXPECT_TRUE(ScanNear(image, view.MapToWidget(8.0, 0.0), 4)) << "wall ahead";
  EXPECT_TRUE(ScanNear(image, view.MapToWidget(2.0, -M_PI / 2), 4)) << "wall to the right";
  EXPECT_TRUE(ScanNear(image, view.MapToWidget(6.0, M_PI / 2), 4)) << "wall to the left";
  EXPECT_FALSE(ScanNear(image, view.MapToWidget(2.0, M_PI / 2), 4))
      << "mirror image: left is right";
  EXPECT_FALSE(ScanNear(image, view.MapToWidget(6.0, -M_PI / 2), 4))
      << "mirror image: right is left";

  process.Stop();
#endif
}

// The number of distinct gray levels in image: a drawn video frame has many, a blank view few.
int GrayLevels(const QImage& image) {
  std::vector<bool> seen(256, false);
  int levels = 0;
  for (int y = 0; y < image.height(); y += 2) {
    for (int x = 0; x < image.width(); x += 2) {
      const int g = qGray(image.pixel(x, y));
      if (!seen[g]) ++levels;
      seen[g] = true;
    }
  }
  return levels;
}

// Both operators' windows with the agent flying in the twin with its camera: the navigation
// window draws the scan, the inspection window the overview stream; screenshots of both.
TEST_F(GuiOcuTest, BothWindowsShowTheAgentInTheTwin) {
#ifndef KESTREL_AGENT_BINARY
  FAIL() << "built without the kestrel-agent target: configure with agent/ present";
#else
  const std::string agent = KESTREL_AGENT_BINARY;
  const std::string world = SourceDir() + "/resources/worlds/room.yaml";
  const uint16_t port = FreeUdpPort();
  ASSERT_NE(port, 0);
  ChildProcess process(
      {agent, "--sim", world, "--camera", "--port", std::to_string(port), "--key", key_path_},
      "gui_ocu_windows_test.agent.log");
  ASSERT_TRUE(process.started());
  ASSERT_TRUE(OpenWindow(port)) << "agent log:\n" << process.LogTail();
  ocu::app::InspectionWindow* inspection = window_->inspectionWindow();
  ASSERT_NE(inspection, nullptr);
  EXPECT_TRUE(inspection->isWindow());
  EXPECT_TRUE(inspection->isVisible()) << "the inspection window opens with the navigation one";
  ASSERT_TRUE(WaitUntil([this] { return link_->link()->overviews_received() >= 3; }, 20000))
      << "no overview frames; agent log:\n"
      << process.LogTail();
  WaitUntil([] { return false; }, 300);  // repaints
  const QImage navigation = Screenshot(QStringLiteral("gui_ocu_navigation.png"));
  ExpectScanDrawn(navigation);
  const QImage inspection_image = inspection->grab().toImage();
  EXPECT_TRUE(inspection_image.save(QStringLiteral("gui_ocu_inspection.png")));
  std::printf("screenshot: gui_ocu_inspection.png\n");
  // The frame itself, not the view's captions: the room's far wall is dim under the lamp (a few
  // gray levels), but not uniform; and the view draws it (its image area is not one colour).
  EXPECT_GE(GrayLevels(inspection->overviewView()->image()), 4) << "the overview frame is uniform";
  const QImage drawn =
      inspection->overviewView()
          ->grab(inspection->overviewView()->ImageRectInWidget().toRect().adjusted(0, 40, 0, 0))
          .toImage();
  EXPECT_GE(GrayLevels(drawn), 4) << "the overview view drew no frame";

  // The 3D map: the agent's wall cloud arrives and is drawn.
  auto* map_dock = window_->findChild<QDockWidget*>(QStringLiteral("mapDock"));
  ASSERT_NE(map_dock, nullptr);
  map_dock->show();
  window_->resizeDocks({map_dock}, {560}, Qt::Horizontal);
  ASSERT_TRUE(WaitUntil([this] { return window_->mapView()->cloudPoints() > 1000; }, 20000))
      << "map points drawn: " << window_->mapView()->cloudPoints();
  window_->mapView()->renderNow();
  WaitUntil([] { return false; }, 300);
  const QImage map = window_->mapView()->renderWidget()->grabFramebuffer();
  EXPECT_TRUE(map.save(QStringLiteral("gui_ocu_map3d.png")));
  std::printf("screenshot: gui_ocu_map3d.png\n");
  EXPECT_GT(GrayLevels(map), 20) << "the 3D view looks blank";
  window_->grab().save(QStringLiteral("gui_ocu_navigation_map3d.png"));
  ASSERT_TRUE(process.Running()) << "the agent exited:\n" << process.LogTail();
  process.Stop();
#endif
}

// The layout: two windows by default; tabs on request; remembered by the next window.
TEST_F(GuiOcuTest, TheLayoutSwitchesToTabsAndIsRemembered) {
  link_ = std::make_unique<ocu::model::LinkClient>();
  window_ = std::make_unique<ocu::app::MainWindow>(link_.get(), settings_);
  window_->show();
  EXPECT_EQ(window_->layout(), ocu::app::MainWindow::Layout::kTwoWindows);
  EXPECT_TRUE(window_->inspectionWindow()->isWindow());
  window_->setLayout(ocu::app::MainWindow::Layout::kTabs);
  EXPECT_FALSE(window_->inspectionWindow()->isWindow());
  auto* tabs = window_->findChild<QTabWidget*>(QStringLiteral("layoutTabs"));
  ASSERT_NE(tabs, nullptr);
  EXPECT_EQ(tabs->count(), 2);
  EXPECT_EQ(tabs->indexOf(window_->inspectionWindow()), 1);
  window_->close();  // saves the layout
  window_.reset();
  window_ = std::make_unique<ocu::app::MainWindow>(link_.get(), settings_);
  EXPECT_EQ(window_->layout(), ocu::app::MainWindow::Layout::kTabs);
  window_->setLayout(ocu::app::MainWindow::Layout::kTwoWindows);
  EXPECT_TRUE(window_->inspectionWindow()->isWindow());
  EXPECT_EQ(window_->findChild<QTabWidget*>(QStringLiteral("layoutTabs")), nullptr);
  window_->close();
}

TEST_F(GuiOcuTest, MainWindowShowsAFakeAgentsScan) {
  ocu::testing::FakeAgentOptions options;
  options.scan_rate_hz = 40;
  ocu::testing::FakeAgent agent(options, key_);
  ASSERT_TRUE(agent.ok());
  // The fake runs in this thread, stepped by the same event loop as the window.
  const auto start = std::chrono::steady_clock::now();
  QTimer agent_timer;
  QObject::connect(&agent_timer, &QTimer::timeout, [&] {
    agent.Poll(std::chrono::duration_cast<Time>(std::chrono::steady_clock::now() - start));
  });
  agent_timer.start(5);
  ASSERT_TRUE(OpenWindow(agent.port()));
  EXPECT_TRUE(WaitUntil([this] { return link_->hasControl(); }, 5000));
  const QImage image = Screenshot(QStringLiteral("gui_ocu_fake_agent_test.png"));
  ExpectScanDrawn(image);
  ExpectStatusBarUp();
  EXPECT_EQ(window_->linkStatus()->controlText().toStdString(), "IN CONTROL");
  const PolarView& view = *window_->polarView();
  EXPECT_TRUE(ScanNear(image, view.MapToWidget(8.0, 0.0), 1));
  EXPECT_TRUE(ScanNear(image, view.MapToWidget(2.0, -M_PI / 2), 1));
  EXPECT_TRUE(ScanNear(image, view.MapToWidget(6.0, M_PI / 2), 1));

  // Silence the fake: the status bar must say LOST, then REGAINED.
  agent.SetSilent(true);
  EXPECT_TRUE(WaitUntil(
      [this] { return link_->linkState() == ocu::model::LinkClient::State::Lost; }, 3000));
  EXPECT_TRUE(window_->linkStatus()->stateText().startsWith(QStringLiteral("LINK LOST")))
      << window_->linkStatus()->stateText().toStdString();
  window_->grab().save(QStringLiteral("gui_ocu_fake_agent_lost.png"));
  // The last scan stays on screen, but dimmed: nothing may look live.
  EXPECT_TRUE(window_->polarView()->stale());
  const QImage lost = window_->polarView()->grab().toImage().convertToFormat(QImage::Format_RGB32);
  EXPECT_EQ(CheckPolarView(*window_->polarView(), lost).beams_drawn, 0);
  agent.SetSilent(false);
  EXPECT_TRUE(
      WaitUntil([this] { return link_->linkState() == ocu::model::LinkClient::State::Up; }, 3000));
  EXPECT_EQ(window_->linkStatus()->stateText().toStdString(), "LINK UP (REGAINED)");
  EXPECT_TRUE(WaitUntil([this] { return !window_->polarView()->stale(); }, 1000));
  ASSERT_GE(window_->eventLog()->count(), 2);
  bool lost_logged = false;
  for (int i = 0; i < window_->eventLog()->count(); ++i) {
    lost_logged =
        lost_logged || window_->eventLog()->text(i).startsWith(QStringLiteral("link LOST"));
  }
  EXPECT_TRUE(lost_logged);
  agent_timer.stop();
}

}  // namespace
}  // namespace kestrel

int main(int argc, char** argv) {
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());  // the 3D map
  QApplication app(argc, argv);
  // The windows remember their layout in QSettings: here in a directory of this run's own.
  QTemporaryDir settings_dir;
  QSettings::setDefaultFormat(QSettings::IniFormat);
  QSettings::setPath(QSettings::IniFormat, QSettings::UserScope, settings_dir.path());
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
