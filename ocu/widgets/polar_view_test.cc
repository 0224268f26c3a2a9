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

// The agent's six 45 degree sectors over 270 degrees, right to left, all clear at 3 m.
protocol::CollisionStatus SixSectors() {
  protocol::CollisionStatus s;
  for (int i = 0; i < 6; ++i) {
    protocol::GuardState g;
    g.center_rad = static_cast<float>((-112.5 + 45 * i) * M_PI / 180);
    g.width_rad = static_cast<float>(M_PI / 4);
    g.clearance_m = 3.0f;
    s.guards.push_back(g);
  }
  return s;
}

constexpr double kDeg = M_PI / 180;
constexpr qint64 kNsPerS = 1000000000;

// A point in the middle of the sector band at bearing_rad.
QPoint OnBand(const PolarView& view, double bearing_rad) {
  const double band_mid = (1 + PolarView::kSectorBandInner) / 2;
  return view.MapToWidget(view.scale_m() * band_mid, bearing_rad).toPoint();
}

TEST(PolarViewTest, DrawsADangerSectorInTheDangerColourAtItsBearing) {
  PolarView view;
  view.resize(600, 600);
  protocol::CollisionStatus status = SixSectors();
  status.guards[3].level = protocol::AlarmLevel::kDanger;  // front-left: 0 to 45 degrees
  status.guards[3].clearance_m = 0.4f;
  status.guards[3].ttc_s = 0.8f;
  status.guards[1].level = protocol::AlarmLevel::kCaution;  // right: -90 to -45 degrees
  view.setCollisionStatus(status);
  view.setTime(0);
  const QImage image = Render(view);
  image.save(QStringLiteral("polar_view_sectors_test.png"));

  for (double deg : {5.0, 22.5, 40.0})
    EXPECT_EQ(image.pixel(OnBand(view, deg * kDeg)), PolarView::kDangerColor) << deg;
  for (double deg : {-40.0, -5.0, 50.0, 120.0})
    EXPECT_EQ(image.pixel(OnBand(view, deg * kDeg)), PolarView::kClearSectorColor) << deg;
  EXPECT_EQ(image.pixel(OnBand(view, -67.5 * kDeg)), PolarView::kCautionColor);
  // Behind, in the laser's blind cone, there is no sector.
  EXPECT_EQ(image.pixel(OnBand(view, 170 * kDeg)), PolarView::kBackgroundColor);
  // The clearance arc: 0.4 m ahead-left in the danger colour, nothing of it in other sectors.
  const QPoint arc = view.MapToWidget(0.4, 30 * kDeg).toPoint();
  bool arc_found = false;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx)
      arc_found |= image.pixel(arc + QPoint(dx, dy)) == PolarView::kDangerColor;
  }
  EXPECT_TRUE(arc_found);
}

TEST(PolarViewTest, WarningAndDangerSectorsFlashWithTheTimeGiven) {
  PolarView view;
  view.resize(600, 600);
  protocol::CollisionStatus status = SixSectors();
  status.guards[3].level = protocol::AlarmLevel::kDanger;
  status.guards[0].level = protocol::AlarmLevel::kWarning;
  view.setCollisionStatus(status);
  const QPoint danger = OnBand(view, 22.5 * kDeg);
  const QPoint warning = OnBand(view, -112.5 * kDeg);
  const QPoint clear = OnBand(view, 67.5 * kDeg);

  struct Expected {
    double time_s;
    QRgb danger;   // 0.5 s period
    QRgb warning;  // 1 s period
  };
  for (const Expected& e : {Expected{0.0, PolarView::kDangerColor, PolarView::kWarningColor},
                            Expected{0.3, PolarView::kDangerDimColor, PolarView::kWarningColor},
                            Expected{0.5, PolarView::kDangerColor, PolarView::kWarningDimColor},
                            Expected{0.8, PolarView::kDangerDimColor, PolarView::kWarningDimColor},
                            Expected{1.1, PolarView::kDangerColor, PolarView::kWarningColor}}) {
    view.setTime(static_cast<qint64>(e.time_s * kNsPerS));
    const QImage image = Render(view);
    EXPECT_EQ(image.pixel(danger), e.danger) << e.time_s;
    EXPECT_EQ(image.pixel(warning), e.warning) << e.time_s;
    EXPECT_EQ(image.pixel(clear), PolarView::kClearSectorColor) << e.time_s;
  }
  EXPECT_TRUE(PolarView::FlashOn(protocol::AlarmLevel::kCaution, 0.3));
}

TEST(PolarViewTest, StaleCollisionStatusIsGreyAndDoesNotFlash) {
  PolarView view;
  view.resize(600, 600);
  protocol::CollisionStatus status = SixSectors();
  status.guards[3].level = protocol::AlarmLevel::kDanger;
  status.guards[4].stale = 1;  // one guard without fresh data
  view.setCollisionStatus(status);
  view.setTime(0);
  const QPoint danger = OnBand(view, 22.5 * kDeg);
  EXPECT_EQ(Render(view).pixel(OnBand(view, 67.5 * kDeg)), PolarView::kStaleSectorColor);
  EXPECT_EQ(Render(view).pixel(danger), PolarView::kDangerColor);

  view.setCollisionStale(true);
  EXPECT_TRUE(view.collisionStale());
  for (double t : {0.0, 0.3}) {
    view.setTime(static_cast<qint64>(t * kNsPerS));
    const QImage image = Render(view);
    for (double deg : {-112.5, -67.5, -22.5, 22.5, 67.5, 112.5})
      EXPECT_EQ(image.pixel(OnBand(view, deg * kDeg)), PolarView::kStaleSectorColor) << deg;
  }
  view.setCollisionStatus(status);  // a fresh status is live again
  EXPECT_FALSE(view.collisionStale());
  view.setTime(0);
  EXPECT_EQ(Render(view).pixel(danger), PolarView::kDangerColor);
  view.clearCollisionStatus();
  EXPECT_EQ(Render(view).pixel(danger), PolarView::kBackgroundColor);
}

TEST(PolarViewTest, DrawsWallLinesAndTheHeading) {
  PolarView view;
  view.resize(600, 600);
  const QImage before = Render(view);
  PolarView::WallLines walls;
  walls.segments.push_back({QPointF(2.0, 1.5), QPointF(2.0, -1.5)});    // across, 2 m ahead
  walls.segments.push_back({QPointF(-1.0, -3.0), QPointF(4.0, -3.0)});  // along, 3 m right
  view.setWalls(walls);
  view.setHeading(M_PI / 2);  // facing world y: world x is to the vehicle's right
  const QImage image = Render(view);

  auto wall_near = [&](QPointF at) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (image.pixel(at.toPoint() + QPoint(dx, dy)) == PolarView::kWallColor) return true;
      }
    }
    return false;
  };
  EXPECT_TRUE(wall_near(view.MapVehicleToWidget(2.0, 0.7)));
  EXPECT_TRUE(wall_near(view.MapVehicleToWidget(1.0, -3.0)));
  EXPECT_FALSE(wall_near(view.MapVehicleToWidget(3.0, 0.7)));  // beyond the wall: nothing
  // The world-x tick on the outer ring, to the right.
  const QPoint tick = view.MapToWidget(view.scale_m(), -M_PI / 2).toPoint();
  EXPECT_NE(image.pixel(tick), before.pixel(tick));
}

}  // namespace
}  // namespace kestrel::ocu::widgets

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
