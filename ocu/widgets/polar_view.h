#pragma once
// A top-down polar view of the latest laser scan in the vehicle's frame: the vehicle at the centre,
// heading up (vehicle x forward is screen up, vehicle y left is screen left), range rings labelled
// in metres on a scale that follows the scan, and the velocity as an arrow. With a collision
// status, the guard's sectors coloured by alarm level (flashing at warning and danger) with their
// clearance, as the paper's Figure 8 (confined-space-lrf-inspection.md); the extracted wall lines
// and the world heading.

#include <QColor>
#include <QPointF>
#include <QWidget>
#include <optional>
#include <vector>

#include "shared/protocol/messages.h"

class QPainter;

namespace kestrel::ocu::widgets {

class PolarView : public QWidget {
  Q_OBJECT

 public:
  // The colour of scan points, used for nothing else in the view, so a test can find them.
  static constexpr QRgb kScanColor = qRgb(0xff, 0x2d, 0x95);
  // The colour of a stale scan's points (shown while the link is lost).
  static constexpr QRgb kStaleScanColor = qRgb(0x6d, 0x5a, 0x64);
  static constexpr QRgb kBackgroundColor = qRgb(0x12, 0x16, 0x1c);
  // Sector colours by alarm level; a flashing sector alternates with its dim colour.
  static constexpr QRgb kClearSectorColor = qRgb(0x2e, 0x5e, 0x3e);
  static constexpr QRgb kCautionColor = qRgb(0xfd, 0xd8, 0x35);
  static constexpr QRgb kWarningColor = qRgb(0xff, 0x8f, 0x00);
  static constexpr QRgb kWarningDimColor = qRgb(0x5c, 0x36, 0x0a);
  static constexpr QRgb kDangerColor = qRgb(0xe5, 0x1c, 0x23);
  static constexpr QRgb kDangerDimColor = qRgb(0x52, 0x14, 0x18);
  static constexpr QRgb kStaleSectorColor = qRgb(0x5a, 0x5e, 0x63);
  static constexpr QRgb kWallColor = qRgb(0xb3, 0x88, 0xff);
  // The sector band: from this fraction of the outer ring's radius to the ring.
  static constexpr double kSectorBandInner = 0.9;
  // Flash periods; a flashing sector shows its full colour in the first half of each.
  static constexpr double kWarningFlashPeriodS = 1.0;
  static constexpr double kDangerFlashPeriodS = 0.5;

  // One extracted wall line, vehicle frame (x forward, y left), metres.
  struct WallSegment {
    QPointF start_m;
    QPointF end_m;
  };
  struct WallLines {
    std::vector<WallSegment> segments;
  };

  // Creates an empty view at the 10 m scale.
  explicit PolarView(QWidget* parent = nullptr);

  // Maps a point at range_m and bearing_rad (counter-clockwise from the vehicle's x axis) to
  // widget pixel coordinates at the current size and scale.
  QPointF MapToWidget(double range_m, double bearing_rad) const;
  // Maps a vehicle-frame point (x forward, y left, metres) to widget pixel coordinates.
  QPointF MapVehicleToWidget(double forward_m, double left_m) const;

  // Returns the colour a sector at level is drawn in: dim in a flash's off phase, grey when stale.
  static QColor SectorColor(protocol::AlarmLevel level, bool flash_on, bool stale);
  // Returns whether a sector at level shows its full colour at time_s (always below warning).
  static bool FlashOn(protocol::AlarmLevel level, double time_s);

  // The range at the outermost ring, in metres.
  double scale_m() const { return scale_m_; }
  // The scan being drawn, if any.
  const std::optional<protocol::LaserScan>& scan() const { return scan_; }
  // True while the scan is marked stale.
  bool stale() const { return stale_; }
  // The collision status being drawn, if any.
  const std::optional<protocol::CollisionStatus>& collision() const { return collision_; }
  // True while the collision status is marked stale.
  bool collisionStale() const { return collision_stale_; }

  // Returns the display scale for a scan: the 95th percentile of its valid ranges rounded up to
  // 1, 2, 3, 4, 5, 6 or 8 times a power of ten (at least 1 m); 10 m without valid ranges.
  static double ScaleFor(const protocol::LaserScan& scan);

  // Square and large: the view is the window's main content.
  QSize sizeHint() const override { return QSize(600, 600); }
  QSize minimumSizeHint() const override { return QSize(200, 200); }

 public Q_SLOTS:
  // Shows scan (replacing the previous one) and adapts the scale to it.
  void setScan(const kestrel::protocol::LaserScan& scan);
  // Shows the body-frame velocity as an arrow from the centre.
  void setVelocity(double forward_mps, double left_mps);
  // Forgets the scan.
  void clearScan();
  // Marks the scan as stale (the link is lost): drawn dimmed under a warning, until the next scan.
  void setStale(bool stale);
  // Shows the collision guard's sectors and vertical clearances (live again until marked stale).
  void setCollisionStatus(const kestrel::protocol::CollisionStatus& status);
  // Forgets the collision status.
  void clearCollisionStatus();
  // Marks the collision status as stale (too old, or the link is lost): grey, not flashing.
  void setCollisionStale(bool stale);
  // Shows the extracted wall lines (replacing the previous ones).
  void setWalls(const kestrel::ocu::widgets::PolarView::WallLines& walls);
  // Shows the vehicle's world heading (counter-clockwise from world x) and the world x direction.
  void setHeading(double yaw_rad);
  // Sets the time the flashing follows, nanoseconds on any monotonic clock (LinkClient::polled).
  void setTime(qint64 now_ns);

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  double RadiusPx() const;
  QPointF Centre() const;
  double RingStepM() const;
  // The flash phase of every flashing sector at time_s, one bit per level.
  int FlashPhases(double time_s) const;
  void PaintSectors(QPainter& p) const;
  void PaintOverlayText(QPainter& p) const;

  std::optional<protocol::LaserScan> scan_;
  double scale_m_ = 10.0;
  bool stale_ = false;
  double forward_mps_ = 0;
  double left_mps_ = 0;
  std::optional<protocol::CollisionStatus> collision_;
  bool collision_stale_ = false;
  WallLines walls_;
  std::optional<double> yaw_rad_;
  double time_s_ = 0;
};

}  // namespace kestrel::ocu::widgets
