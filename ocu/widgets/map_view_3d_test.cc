// The 3D view under a real OpenGL (Xvfb and Mesa): what it draws is read back from the framebuffer.

#include "ocu/widgets/map_view_3d.h"

#include <QVTKOpenGLNativeWidget.h>
#include <gtest/gtest.h>
#include <vtkCamera.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>

#include <QApplication>
#include <QSurfaceFormat>
#include <QTest>
#include <QToolButton>
#include <functional>
#include <set>

namespace kestrel::ocu::widgets {
namespace {

// Counts the pixels for which pred holds.
int CountPixels(const QImage& image, const std::function<bool(QColor)>& pred) {
  int n = 0;
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) n += pred(image.pixelColor(x, y));
  return n;
}

// A wall 4 m ahead: x = 4, y in [-2, 2], z in [0, 3], every 5 cm.
std::vector<Eigen::Vector3f> Wall() {
  std::vector<Eigen::Vector3f> points;
  for (int iy = 0; iy <= 80; ++iy)
    for (int iz = 0; iz <= 60; ++iz) points.emplace_back(4.0f, -2.0f + 0.05f * iy, 0.05f * iz);
  return points;
}

geometry::PinholeIntrinsics Intrinsics() {
  geometry::PinholeIntrinsics k;
  k.width_px = 640;
  k.height_px = 480;
  k.fx_px = k.fy_px = 600;
  k.cx_px = 319.5;
  k.cy_px = 239.5;
  return k;
}

// A camera at (1, 0, 1.5) looking along world +x (camera x right = world -y, y down = world -z).
Eigen::Isometry3d CameraLookingAtTheWall() {
  Eigen::Matrix3d world_R_camera;
  world_R_camera.col(0) = Eigen::Vector3d(0, -1, 0);
  world_R_camera.col(1) = Eigen::Vector3d(0, 0, -1);
  world_R_camera.col(2) = Eigen::Vector3d(1, 0, 0);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = world_R_camera;
  t.translation() = Eigen::Vector3d(1, 0, 1.5);
  return t;
}

class MapView3DTest : public ::testing::Test {
 protected:
  void SetUp() override {
    view_.resize(640, 480);
    view_.show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(&view_));
  }
  QImage Grab() {
    view_.renderNow();
    return view_.renderWidget()->grabFramebuffer();
  }
  vtkCamera* Camera() {
    return view_.renderWidget()
        ->renderWindow()
        ->GetRenderers()
        ->GetFirstRenderer()
        ->GetActiveCamera();
  }
  MapView3D view_;
};

TEST_F(MapView3DTest, DrawsTheCloudColouredByHeightAndTheTrajectory) {
  const QImage empty = Grab();
  EXPECT_EQ(CountPixels(empty, [&](QColor c) { return c != empty.pixelColor(0, 0); }), 0);

  view_.appendCloudPoints(Wall());
  for (int i = 0; i <= 30; ++i) view_.appendTrajectoryPoint(Eigen::Vector3d(0.1 * i, 0, 1.5));
  EXPECT_EQ(view_.cloudPoints(), 81u * 61u);
  EXPECT_EQ(view_.trajectoryPoints(), 31u);
  view_.resetView();
  const QImage image = Grab();
  ASSERT_FALSE(image.isNull());
  std::set<QRgb> colours;
  for (int y = 0; y < image.height(); y += 4)
    for (int x = 0; x < image.width(); x += 4) colours.insert(image.pixel(x, y));
  EXPECT_GT(colours.size(), 20u) << "the view looks uniform";
  // Heights 0..3 m span the colour scale: blue at the floor, red at the top, green between.
  const int low =
      CountPixels(image, [](QColor c) { return c.blue() > 200 && c.red() < 60 && c.green() < 90; });
  const int high =
      CountPixels(image, [](QColor c) { return c.red() > 200 && c.blue() < 60 && c.green() < 90; });
  const int middle =
      CountPixels(image, [](QColor c) { return c.green() > 200 && c.red() < 90 && c.blue() < 90; });
  EXPECT_GT(low, 50);
  EXPECT_GT(high, 50);
  EXPECT_GT(middle, 50);
  const int trajectory = CountPixels(image, [](QColor c) {
    return c.red() > 200 && c.green() > 170 && c.green() < 240 && c.blue() < 110;
  });
  EXPECT_GT(trajectory, 20) << "the trajectory's yellow";

  view_.clearCloud();
  view_.clearTrajectory();
  const QImage cleared = Grab();
  EXPECT_EQ(CountPixels(cleared, [&](QColor c) { return c != cleared.pixelColor(0, 0); }), 0);
}

TEST_F(MapView3DTest, AppendsPastABlockAndCountsWhatIsBeyondTheCap) {
  std::vector<Eigen::Vector3f> points(MapView3D::kCloudBlockPoints + 100, Eigen::Vector3f(1, 2, 3));
  view_.appendCloudPoints(points);
  EXPECT_EQ(view_.cloudPoints(), points.size());
  points.assign(MapView3D::kMaxCloudPoints - points.size() + 7, Eigen::Vector3f(1, 2, 0.5f));
  view_.appendCloudPoints(points);
  EXPECT_EQ(view_.cloudPoints(), MapView3D::kMaxCloudPoints);
  EXPECT_EQ(view_.cloudPointsDropped(), 7u);
  EXPECT_FALSE(Grab().isNull());
}

// Above kFullDetailMaxPoints the renders after a change draw every kCoarseStride-th point, and
// the whole cloud is drawn once the view stood still; a smaller cloud is always drawn whole.
TEST_F(MapView3DTest, ALargeCloudIsThinnedWhileTheViewMovesAndWholeWhenStill) {
  // A dense wall: 301 × 1001 points 1 cm apart, x = 4, y in [-1.5, 1.5], z in [0, 1].
  std::vector<Eigen::Vector3f> dense;
  for (int iy = 0; iy <= 300; ++iy)
    for (int iz = 0; iz <= 1000; ++iz) dense.emplace_back(4.0f, -1.5f + 0.01f * iy, 0.001f * iz);
  std::vector<Eigen::Vector3f> small(dense.begin(),
                                     dense.begin() + MapView3D::kFullDetailMaxPoints);
  view_.appendCloudPoints(small);
  view_.resetView();
  view_.renderNow();
  EXPECT_FALSE(view_.showingCoarseCloud());

  view_.clearCloud();
  view_.appendCloudPoints(dense);
  ASSERT_GT(view_.cloudPoints(), MapView3D::kFullDetailMaxPoints);
  view_.resetView();
  Camera()->Zoom(8);  // close up, where the thinning shows as gaps
  const QImage moving = Grab();
  EXPECT_TRUE(view_.showingCoarseCloud());
  QTest::qWait(MapView3D::kStillRenderDelayMs + 300);  // the still render
  EXPECT_FALSE(view_.showingCoarseCloud());
  const QImage still = view_.renderWidget()->grabFramebuffer();
  const QColor background = still.pixelColor(0, 0);
  const int lit_moving = CountPixels(moving, [&](QColor c) { return c != background; });
  const int lit_still = CountPixels(still, [&](QColor c) { return c != background; });
  EXPECT_GT(lit_moving, 1000) << "the thinned cloud still shows the wall";
  EXPECT_GT(lit_still, lit_moving + lit_moving / 4) << "the still render draws every point";
}

TEST_F(MapView3DTest, DetailImagesFrustumAndAoiAreDrawnWhereTheCameraLooks) {
  QImage detail(64, 48, QImage::Format_RGB888);
  detail.fill(QColor(0, 255, 255));
  const Eigen::Isometry3d camera = CameraLookingAtTheWall();
  view_.addDetailImage(detail, camera, Intrinsics(), 2.9);
  view_.setCameraFrustum(camera, Intrinsics(), 1.0);
  view_.setAoiPoint(Eigen::Vector3d(3.9, 0, 1.5));
  view_.setVehiclePose(Eigen::Vector3d(1, 0, 1.5), 0.0);
  view_.resetView();
  const QImage image = Grab();
  EXPECT_GT(CountPixels(image,
                        [](QColor c) { return c.green() > 200 && c.blue() > 200 && c.red() < 60; }),
            500)
      << "the detail image's cyan";
  EXPECT_GT(CountPixels(image,
                        [](QColor c) {
                          return c.green() > 200 && c.red() < 120 && c.blue() < 160 &&
                                 c.blue() > 60;
                        }),
            10)
      << "the frustum's green";
  EXPECT_GT(CountPixels(image,
                        [](QColor c) { return c.red() > 150 && c.blue() > 130 && c.green() < 90; }),
            10)
      << "the AOI's magenta";
  for (size_t i = 0; i < MapView3D::kMaxDetailImages + 5; ++i)
    view_.addDetailImage(detail, camera, Intrinsics(), 2.9);
  EXPECT_EQ(view_.detailImages(), MapView3D::kMaxDetailImages);
  view_.clearDetailImages();
  EXPECT_EQ(view_.detailImages(), 0u);
}

TEST_F(MapView3DTest, FollowingKeepsTheViewOnTheVehicle) {
  view_.setVehiclePose(Eigen::Vector3d(1, 1, 1), 0.0);
  view_.findChildren<QToolButton*>()[0]->click();  // "Follow vehicle"
  ASSERT_TRUE(view_.followVehicle());
  double focal[3];
  Camera()->GetFocalPoint(focal);
  EXPECT_NEAR(focal[0], 1, 1e-9);
  const double distance = Camera()->GetDistance();
  view_.setVehiclePose(Eigen::Vector3d(3, -2, 1.5), 1.0);
  Camera()->GetFocalPoint(focal);
  EXPECT_NEAR(focal[0], 3, 1e-9);
  EXPECT_NEAR(focal[1], -2, 1e-9);
  EXPECT_NEAR(focal[2], 1.5, 1e-9);
  EXPECT_NEAR(Camera()->GetDistance(), distance, 1e-6);
  view_.setFollowVehicle(false);
  EXPECT_FALSE(view_.findChildren<QToolButton*>()[0]->isChecked());
  view_.setVehiclePose(Eigen::Vector3d(5, 5, 1), 0.0);
  Camera()->GetFocalPoint(focal);
  EXPECT_NEAR(focal[0], 3, 1e-9);
  EXPECT_FALSE(Grab().isNull());
}

}  // namespace
}  // namespace kestrel::ocu::widgets

int main(int argc, char** argv) {
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
