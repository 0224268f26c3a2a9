#pragma once
// A top-down polar view of the latest laser scan in the vehicle's frame: the vehicle at the centre,
// heading up (vehicle x forward is screen up, vehicle y left is screen left), range rings labelled
// in metres on a scale that follows the scan, and the velocity as an arrow.

#include <QColor>
#include <QPointF>
#include <QWidget>
#include <optional>

#include "shared/protocol/messages.h"

namespace kestrel::ocu::widgets {

class PolarView : public QWidget {
  Q_OBJECT

 public:
  // The colour of scan points, used for nothing else in the view, so a test can find them.
  static constexpr QRgb kScanColor = qRgb(0xff, 0x2d, 0x95);
  // The colour of a stale scan's points (shown while the link is lost).
  static constexpr QRgb kStaleScanColor = qRgb(0x6d, 0x5a, 0x64);
  static constexpr QRgb kBackgroundColor = qRgb(0x12, 0x16, 0x1c);

  // Creates an empty view at the 10 m scale.
  explicit PolarView(QWidget* parent = nullptr);

  // Maps a point at range_m and bearing_rad (counter-clockwise from the vehicle's x axis) to
  // widget pixel coordinates at the current size and scale.
  QPointF MapToWidget(double range_m, double bearing_rad) const;

  // The range at the outermost ring, in metres.
  double scale_m() const { return scale_m_; }
  // The scan being drawn, if any.
  const std::optional<protocol::LaserScan>& scan() const { return scan_; }
  // True while the scan is marked stale.
  bool stale() const { return stale_; }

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

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  double RadiusPx() const;
  QPointF Centre() const;
  double RingStepM() const;

  std::optional<protocol::LaserScan> scan_;
  double scale_m_ = 10.0;
  bool stale_ = false;
  double forward_mps_ = 0;
  double left_mps_ = 0;
};

}  // namespace kestrel::ocu::widgets
