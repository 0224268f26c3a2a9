#include "ocu/widgets/polar_view.h"

#include <gtest/gtest.h>

#include <QApplication>
#include <QImage>
#include <QPixmap>
#include <cmath>
#include <vector>

#include "ocu/testing/fake_agent.h"

namespace kestrel::ocu::widgets {
namespace {

protocol::LaserScan SquareRoomScan() {
  return testing::RoomScan(testing::RoomScanOptions(), 2.0, 2.0,
                           0.0);  // 10 x 8 m room, from (2, 2)
}

double Bearing(const protocol::LaserScan& scan, size_t i) {
  return scan.angle_min_rad + static_cast<double>(i) * scan.angle_increment_rad;
}

QImage Render(PolarView& view) {
  QImage image = view.grab().toImage().convertToFormat(QImage::Format_RGB32);
  EXPECT_EQ(image.size(), view.size());  // no device pixel ratio scaling under offscreen
  return image;
}

bool IsScan(const QImage& image, QPoint p) {
  return image.rect().contains(p) && image.pixel(p) == PolarView::kScanColor;
}

TEST(PolarViewTest, MapsVehicleFrameHeadingUp) {
  PolarView view;
  view.resize(600, 600);
  view.setScan(SquareRoomScan());
  ASSERT_DOUBLE_EQ(view.scale_m(), 10.0);
  const QPointF c = view.MapToWidget(0, 0);
  EXPECT_DOUBLE_EQ(c.x(), 300);
  EXPECT_DOUBLE_EQ(c.y(), 300);
  const QPointF ahead = view.MapToWidget(5, 0);
  const QPointF left = view.MapToWidget(5, M_PI / 2);
  const QPointF right = view.MapToWidget(5, -M_PI / 2);
  const QPointF behind = view.MapToWidget(5, M_PI);
  EXPECT_NEAR(ahead.x(), 300, 1e-9);
  EXPECT_LT(ahead.y(), 300);  // forward is up
  EXPECT_LT(left.x(), 300);   // left is left
  EXPECT_NEAR(left.y(), 300, 1e-9);
  EXPECT_GT(right.x(), 300);
  EXPECT_GT(behind.y(), 300);
  // Half the scale is half the outer ring's radius (300 - 24 px margin).
  EXPECT_NEAR(300 - ahead.y(), 276 / 2.0, 1e-9);
}

TEST(PolarViewTest, DrawsScanPointsWhereTheBeamsEnd) {
  PolarView view;
  view.resize(640, 560);
  const protocol::LaserScan scan = SquareRoomScan();
  view.setScan(scan);
  const QImage image = Render(view);
  image.save(QStringLiteral("polar_view_test.png"));

  std::vector<QPoint> drawn;
  for (size_t i = 0; i < scan.ranges_mm.size(); ++i) {
    if (auto r = scan.RangeMeters(i))
      drawn.push_back(view.MapToWidget(*r, Bearing(scan, i)).toPoint());
  }
  ASSERT_EQ(drawn.size(), scan.ranges_mm.size());

  int checked = 0;
  for (size_t i = 0; i < scan.ranges_mm.size(); i += 45) {
    const double r = *scan.RangeMeters(i);
    const double b = Bearing(scan, i);
    const QPoint at = view.MapToWidget(r, b).toPoint();
    ASSERT_TRUE(image.rect().contains(at)) << "beam " << i;
    EXPECT_TRUE(IsScan(image, at)) << "beam " << i << " at " << at.x() << "," << at.y();
    // Inside the room along the same beam there is nothing: half and 80 % of the range.
    EXPECT_FALSE(IsScan(image, view.MapToWidget(r * 0.5, b).toPoint())) << "beam " << i;
    EXPECT_FALSE(IsScan(image, view.MapToWidget(r * 0.8, b).toPoint())) << "beam " << i;
    ++checked;
  }
  EXPECT_EQ(checked, 25);

  // Every scan-coloured pixel belongs to some beam's 3 x 3 point, and nothing else has the colour.
  int scan_pixels = 0;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      if (image.pixel(x, y) != PolarView::kScanColor) continue;
      ++scan_pixels;
      int best = 1 << 30;
      for (const QPoint& p : drawn)
        best = std::min(best, std::max(std::abs(p.x() - x), std::abs(p.y() - y)));
      ASSERT_LE(best, 1) << "stray scan pixel at " << x << "," << y;
    }
  }
  EXPECT_GT(scan_pixels, 1000);
  // Behind the vehicle (the 90 degree blind sector of a 270 degree scanner) nothing is drawn.
  const QPoint behind = view.MapToWidget(1.5, M_PI).toPoint();
  EXPECT_FALSE(IsScan(image, behind));
}

TEST(PolarViewTest, SkipsBeamsWithoutARange) {
  protocol::LaserScan scan = SquareRoomScan();
  // Every tenth beam has no echo, the next one is beyond range: neither may be drawn, nor move
  // the scale (0xFFFF would be 65 m).
  for (size_t i = 0; i + 1 < scan.ranges_mm.size(); i += 10) {
    scan.ranges_mm[i] = protocol::LaserScan::kNoReturn;
    scan.ranges_mm[i + 1] = protocol::LaserScan::kBeyondRange;
  }
  PolarView view;
  view.resize(600, 600);
  view.setScan(scan);
  EXPECT_DOUBLE_EQ(view.scale_m(), 10.0);
  const QImage image = Render(view);
  // A no-return beam drawn as 0 m would sit on the vehicle at the centre.
  const QPoint centre = view.MapToWidget(0, 0).toPoint();
  for (int dy = -2; dy <= 2; ++dy) {
    for (int dx = -2; dx <= 2; ++dx) EXPECT_FALSE(IsScan(image, centre + QPoint(dx, dy)));
  }
  // The valid neighbours are still drawn.
  const size_t i = 542;
  ASSERT_TRUE(scan.RangeMeters(i));
  EXPECT_TRUE(IsScan(image, view.MapToWidget(*scan.RangeMeters(i), Bearing(scan, i)).toPoint()));
}

TEST(PolarViewTest, ScaleFollowsTheScan) {
  testing::RoomScanOptions small;
  small.width_m = 2.0;
  small.depth_m = 2.0;
  EXPECT_DOUBLE_EQ(PolarView::ScaleFor(testing::RoomScan(small, 1.0, 1.0, 0.3)), 2.0);  // 1.36 m
  testing::RoomScanOptions hall;
  hall.width_m = 40.0;
  hall.depth_m = 25.0;
  EXPECT_DOUBLE_EQ(PolarView::ScaleFor(testing::RoomScan(hall, 20.0, 12.0, 0.0)), 30.0);  // 22.4 m
  testing::RoomScanOptions closet;
  closet.width_m = 0.6;
  closet.depth_m = 0.6;
  EXPECT_DOUBLE_EQ(PolarView::ScaleFor(testing::RoomScan(closet, 0.3, 0.3, 0.0)),
                   1.0);  // at least 1 m
  protocol::LaserScan empty;
  empty.ranges_mm.assign(100, protocol::LaserScan::kNoReturn);
  EXPECT_DOUBLE_EQ(PolarView::ScaleFor(empty), 10.0);

  // A small room fills the view: the same 1 m is farther from the centre than at the 10 m scale.
  PolarView view;
  view.resize(600, 600);
  view.setScan(testing::RoomScan(small, 1.0, 1.0, 0.0));
  const QImage image = Render(view);
  const protocol::LaserScan& s = *view.scan();
  const size_t forward = s.ranges_mm.size() / 2;  // bearing 0: the wall 1 m ahead
  const QPoint at = view.MapToWidget(*s.RangeMeters(forward), 0).toPoint();
  EXPECT_NEAR(300 - at.y(), 276 / 2, 1);
  EXPECT_TRUE(IsScan(image, at));
}

TEST(PolarViewTest, DrawsTheVelocityArrowAndClearsTheScan) {
  PolarView view;
  view.resize(600, 600);
  view.setScan(SquareRoomScan());
  const QPoint on_arrow =
      view.MapToWidget(view.scale_m() * 0.15, M_PI / 2).toPoint();  // left of centre
  const QRgb before = Render(view).pixel(on_arrow);
  view.setVelocity(0.0, 1.0);  // sliding left
  const QImage image = Render(view);
  EXPECT_NE(image.pixel(on_arrow), before);
  EXPECT_NE(image.pixel(on_arrow), PolarView::kScanColor);

  view.clearScan();
  EXPECT_FALSE(view.scan());
  const QImage cleared = Render(view);
  for (int y = 0; y < cleared.height(); ++y) {
    for (int x = 0; x < cleared.width(); ++x) ASSERT_NE(cleared.pixel(x, y), PolarView::kScanColor);
  }
}

TEST(PolarViewTest, StaleScanIsDimmedUntilTheNextOne) {
  PolarView view;
  view.resize(600, 600);
  const protocol::LaserScan scan = SquareRoomScan();
  view.setScan(scan);
  view.setStale(true);
  const QImage stale = Render(view);
  const size_t i = 300;
  const QPoint at = view.MapToWidget(*scan.RangeMeters(i), Bearing(scan, i)).toPoint();
  EXPECT_EQ(stale.pixel(at), PolarView::kStaleScanColor);
  for (int y = 0; y < stale.height(); ++y) {
    for (int x = 0; x < stale.width(); ++x) ASSERT_NE(stale.pixel(x, y), PolarView::kScanColor);
  }
  view.setScan(scan);  // a fresh scan is live again
  EXPECT_FALSE(view.stale());
  EXPECT_EQ(Render(view).pixel(at), PolarView::kScanColor);
}

}  // namespace
}  // namespace kestrel::ocu::widgets

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
