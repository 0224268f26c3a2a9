// kestrel-ocu-gui-bench: the OCU's windows under the load — 40 Hz scans, a 10 fps overview,
// a 1 fps detail, the 3D map holding a large cloud — for --seconds S (default 10). Every turn of
// the event loop repaints both windows and the 3D map, and its time is a frame; every 250 ms a key
// press is posted and the time until the keyboard teleop emits its command is the input-to-command
// latency. Every frame follows a change, so above MapView3D::kFullDetailMaxPoints the map draws
// its thinned cloud, as while the view moves; one render of the whole cloud (the view standing
// still) is timed at the end. Prints JSON. Needs a display (xvfb-run -a -s "-screen 0
// 1280x1024x24"); not a test.
//   kestrel-ocu-gui-bench [--points N (default 1000000)] [--seconds S]

#include <QVTKOpenGLNativeWidget.h>

#include <QApplication>
#include <QBuffer>
#include <QDockWidget>
#include <QImage>
#include <QKeyEvent>
#include <QPainter>
#include <QSurfaceFormat>
#include <QTest>
#include <QTimer>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "ocu/app/main_window.h"
#include "ocu/model/link_client.h"
#include "ocu/testing/fake_agent.h"

namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

struct Stats {
  double mean = 0, p95 = 0, max = 0;
  size_t n = 0;
};

Stats Summarize(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  for (double x : v) s.mean += x / static_cast<double>(v.size());
  s.p95 = v[std::min(v.size() - 1, v.size() * 95 / 100)];
  s.max = v.back();
  return s;
}

// A JPEG frame of width × height showing a texture shifted by phase (so every frame differs).
kestrel::protocol::VideoFrame Frame(kestrel::protocol::VideoMode mode, int width, int height,
                                    bool rgb, int phase, uint64_t id) {
  QImage image(width, height, QImage::Format_RGB32);
  QPainter p(&image);
  for (int y = 0; y < height; y += 16) {
    for (int x = 0; x < width; x += 16) {
      const int v = static_cast<int>(127 + 100 * std::sin((x + phase) * 0.05) * std::cos(y * 0.07));
      p.fillRect(x, y, 16, 16, rgb ? QColor(v, v / 2, 255 - v) : QColor(v, v, v));
    }
  }
  p.end();
  if (!rgb) image = image.convertToFormat(QImage::Format_Grayscale8);
  QByteArray bytes;
  QBuffer buffer(&bytes);
  buffer.open(QIODevice::WriteOnly);
  image.save(&buffer, "JPEG", 85);
  kestrel::protocol::VideoFrame f;
  f.frame_id = id;
  f.mode = mode;
  f.width_px = static_cast<uint16_t>(width);
  f.height_px = static_cast<uint16_t>(height);
  f.channels = rgb ? 3 : 1;
  f.data.assign(bytes.begin(), bytes.end());
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  size_t points = 1000000;
  double seconds = 10;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--points") == 0) points = std::stoul(argv[i + 1]);
    if (std::strcmp(argv[i], "--seconds") == 0) seconds = std::stod(argv[i + 1]);
  }
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  kestrel::ocu::model::LinkClient link;
  kestrel::ocu::app::MainWindow window(&link);
  window.resize(1280, 800);
  window.show();
  auto* map_dock = window.findChild<QDockWidget*>(QStringLiteral("mapDock"));
  map_dock->show();
  window.resizeDocks({map_dock}, {560}, Qt::Horizontal);
  if (!QTest::qWaitForWindowExposed(&window)) {
    std::fprintf(stderr, "kestrel-ocu-gui-bench: no window (is there a display?)\n");
    return 1;
  }

  // The cloud, in the blocks the link delivers, before the clock starts.
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> along(0, 64), up(0, 15);
  std::vector<Eigen::Vector3f> block;
  for (size_t i = 0; i < points; ++i) {
    const float s = along(rng), z = up(rng);
    block.emplace_back(s < 20   ? s
                       : s < 32 ? 20
                       : s < 52 ? 52 - s
                                : 0,
                       s < 20   ? 0
                       : s < 32 ? s - 20
                       : s < 52 ? 12
                                : 64 - s,
                       z);
    if (block.size() == 4096 || i + 1 == points) {
      window.mapView()->appendCloudPoints(block);
      block.clear();
    }
  }
  window.mapView()->renderNow();

  // The load: scans at 40 Hz, overviews at 10 fps, details at 1 fps.
  kestrel::ocu::testing::RoomScanOptions room;
  const Clock::time_point start = Clock::now();
  uint64_t frame_id = 0;
  int scans = 0;
  QTimer scan_timer, overview_timer, detail_timer;
  QObject::connect(&scan_timer, &QTimer::timeout, [&] {
    const double t = Ms(Clock::now() - start) / 1000;
    window.polarView()->setScan(kestrel::ocu::testing::RoomScan(room, 4 + std::sin(t), 4, 0.3 * t));
    ++scans;
  });
  QObject::connect(&overview_timer, &QTimer::timeout, [&] {
    window.inspectionWindow()->overviewView()->SetFrame(
        Frame(kestrel::protocol::VideoMode::kOverview, 480, 340, false, static_cast<int>(frame_id),
              ++frame_id));
  });
  QObject::connect(&detail_timer, &QTimer::timeout, [&] {
    window.inspectionWindow()->detailView()->SetFrame(
        Frame(kestrel::protocol::VideoMode::kDetail, 520, 400, true, static_cast<int>(frame_id),
              ++frame_id));
  });
  scan_timer.start(25);
  overview_timer.start(100);
  detail_timer.start(1000);

  // Input to command: a key press posted to the window, until the teleop emits the command.
  std::vector<double> latency_ms;
  Clock::time_point pressed{};
  bool waiting = false;
  QObject::connect(window.keyboardTeleop(),
                   &kestrel::ocu::input::KeyboardTeleopFilter::velocityCommand,
                   [&](double forward, double, double, double) {
                     if (waiting && forward > 0) {
                       latency_ms.push_back(Ms(Clock::now() - pressed));
                       waiting = false;
                     }
                   });
  QTimer key_timer;
  bool key_down = false;
  QObject::connect(&key_timer, &QTimer::timeout, [&] {
    QWidget* target = window.focusWidget() ? window.focusWidget() : &window;
    if (!key_down) {
      pressed = Clock::now();
      waiting = true;
      QCoreApplication::postEvent(target,
                                  new QKeyEvent(QEvent::KeyPress, Qt::Key_W, Qt::NoModifier));
    } else {
      QCoreApplication::postEvent(target,
                                  new QKeyEvent(QEvent::KeyRelease, Qt::Key_W, Qt::NoModifier));
    }
    key_down = !key_down;
  });
  window.activateWindow();
  key_timer.start(125);

  // The frames: every turn of the loop repaints everything.
  std::vector<double> frame_ms;
  while (Ms(Clock::now() - start) < seconds * 1000) {
    QCoreApplication::processEvents();
    const Clock::time_point t0 = Clock::now();
    window.repaint();
    window.inspectionWindow()->repaint();
    window.mapView()->renderNow();
    frame_ms.push_back(Ms(Clock::now() - t0));
  }
  const double elapsed_s = Ms(Clock::now() - start) / 1000;
  // The view standing still: one render of the whole cloud (above the map view's full-detail
  // limit the frames above drew it thinned, as while the view moves).
  const bool thinned = window.mapView()->showingCoarseCloud();
  const Clock::time_point still_start = Clock::now();
  window.mapView()->renderStill();
  const double still_ms = Ms(Clock::now() - still_start);
  const Stats frames = Summarize(frame_ms);
  const Stats latency = Summarize(latency_ms);
  std::printf(
      "{\"cloud_points\": %zu, \"seconds\": %.1f, \"scans\": %d, \"video_frames\": %llu,\n"
      " \"fps\": %.1f, \"frame_ms\": {\"mean\": %.2f, \"p95\": %.2f, \"max\": %.2f, \"frames\": "
      "%zu},\n"
      " \"input_to_command_ms\": {\"mean\": %.2f, \"p95\": %.2f, \"max\": %.2f, \"presses\": "
      "%zu},\n"
      " \"cloud_thinned_while_moving\": %s, \"still_render_ms\": %.1f,\n"
      " \"targets\": {\"fps_min\": 30, \"input_to_command_ms_max\": 50}}\n",
      window.mapView()->cloudPoints(), elapsed_s, scans, static_cast<unsigned long long>(frame_id),
      static_cast<double>(frames.n) / elapsed_s, frames.mean, frames.p95, frames.max, frames.n,
      latency.mean, latency.p95, latency.max, latency.n, thinned ? "true" : "false", still_ms);
  return 0;
}
