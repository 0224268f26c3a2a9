// kestrel-map3d-bench: the 3D view's cost with a large wall cloud. Fills the cloud the way the
// link does (4096 points per update, rendered after each), then orbits the view; prints JSON with
// the frame time at 1 million points (the thinned cloud, as while the view moves), the one render
// of the whole cloud once it stands still, and the cost of one update there. Run it under a display
// (xvfb-run -a -s "-screen 0 1280x1024x24" kestrel-map3d-bench); not part of the test run.

#include <QVTKOpenGLNativeWidget.h>
#include <vtkCamera.h>
#include <vtkOpenGLRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>

#include <QApplication>
#include <QSurfaceFormat>
#include <QTest>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "ocu/widgets/map_view_3d.h"

namespace {

using Clock = std::chrono::steady_clock;

double Milliseconds(Clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

// Points on the walls of a 20 m x 12 m x 15 m boiler, in the order a flight would see them.
std::vector<Eigen::Vector3f> BoilerWalls(size_t count, std::mt19937* rng) {
  std::uniform_real_distribution<float> along(0, 64), up(0, 15), noise(-0.02f, 0.02f);
  std::vector<Eigen::Vector3f> points(count);
  for (Eigen::Vector3f& p : points) {
    const float s = along(*rng);
    const float z = up(*rng);
    if (s < 20)
      p = {s, 0, z};
    else if (s < 32)
      p = {20, s - 20, z};
    else if (s < 52)
      p = {52 - s, 12, z};
    else
      p = {0, 64 - s, z};
    p += Eigen::Vector3f(noise(*rng), noise(*rng), 0);
  }
  return points;
}

// The OpenGL renderer's name (llvmpipe under Xvfb), from VTK's capability report.
std::string RendererName(vtkOpenGLRenderWindow* window) {
  const std::string caps = window->ReportCapabilities();
  const std::string key = "OpenGL renderer string:";
  const size_t at = caps.find(key);
  if (at == std::string::npos) return "unknown";
  const size_t start = caps.find_first_not_of(' ', at + key.size());
  return caps.substr(start, caps.find('\n', start) - start);
}

struct Stats {
  double mean_ms = 0, p95_ms = 0, max_ms = 0;
};

Stats Summarize(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  Stats s;
  for (double v : ms) s.mean_ms += v / static_cast<double>(ms.size());
  s.p95_ms = ms[std::min(ms.size() - 1, ms.size() * 95 / 100)];
  s.max_ms = ms.back();
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  kestrel::ocu::widgets::MapView3D view;
  view.resize(1280, 720);
  view.show();
  if (!QTest::qWaitForWindowExposed(&view)) {
    std::fprintf(stderr, "kestrel-map3d-bench: no window (is there a display?)\n");
    return 1;
  }
  auto* window = vtkOpenGLRenderWindow::SafeDownCast(view.renderWidget()->renderWindow());
  auto render = [&] {
    view.renderNow();
    window->WaitForCompletion();  // the GPU's work too, not only its submission
  };

  constexpr size_t kPoints = 1000000;
  constexpr size_t kPerUpdate = 4096;
  std::mt19937 rng(1);
  const std::vector<Eigen::Vector3f> cloud = BoilerWalls(kPoints, &rng);
  std::vector<double> update_ms;  // append + render, over the last 50 updates before 1 M
  const Clock::time_point fill_start = Clock::now();
  for (size_t first = 0; first < kPoints; first += kPerUpdate) {
    const size_t n = std::min(kPerUpdate, kPoints - first);
    const Clock::time_point t0 = Clock::now();
    view.appendCloudPoints(
        std::vector<Eigen::Vector3f>(cloud.begin() + first, cloud.begin() + first + n));
    render();
    if (first + 50 * kPerUpdate >= kPoints) update_ms.push_back(Milliseconds(Clock::now() - t0));
  }
  const double fill_s = Milliseconds(Clock::now() - fill_start) / 1000;
  view.resetView();
  render();

  vtkCamera* camera = window->GetRenderers()->GetFirstRenderer()->GetActiveCamera();
  std::vector<double> frame_ms;
  for (int i = 0; i < 120; ++i) {
    camera->Azimuth(3.0);  // orbiting, as a drag would
    const Clock::time_point t0 = Clock::now();
    render();
    frame_ms.push_back(Milliseconds(Clock::now() - t0));
  }
  const Clock::time_point still_start = Clock::now();
  view.renderStill();
  window->WaitForCompletion();
  const double still_ms = Milliseconds(Clock::now() - still_start);
  const Stats frames = Summarize(frame_ms);
  const Stats updates = Summarize(update_ms);
  std::printf(
      "{\"points\": %zu, \"viewport_px\": [1280, 720], \"renderer\": \"%s\",\n"
      " \"orbit_frame_ms\": {\"mean\": %.2f, \"p95\": %.2f, \"max\": %.2f, \"frames\": %zu},\n"
      " \"still_render_ms\": %.1f,\n"
      " \"update_%zu_points_ms\": {\"mean\": %.2f, \"p95\": %.2f, \"max\": %.2f},\n"
      " \"fill_to_1M_s\": %.2f}\n",
      view.cloudPoints(), RendererName(window).c_str(), frames.mean_ms, frames.p95_ms,
      frames.max_ms, frame_ms.size(), still_ms, kPerUpdate, updates.mean_ms, updates.p95_ms,
      updates.max_ms, fill_s);
  return 0;
}
