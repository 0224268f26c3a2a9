#include "ocu/widgets/polar_view.h"

#include <QPainter>
#include <QPainterPath>
#include <algorithm>
#include <cmath>
#include <vector>

namespace kestrel::ocu::widgets {
namespace {

constexpr double kMarginPx = 24;         // room for the ring labels outside the outer ring
constexpr double kArrowPxPerMps = 0.35;  // of the radius: 1 m/s spans 35 % of the view
constexpr int kScanPointPx = 3;          // odd, so that the mapped pixel is the square's centre
const QColor kRingColor(0x3a, 0x46, 0x55);
const QColor kLabelColor(0x9a, 0xa8, 0xb8);
const QColor kHeadingColor(0x4f, 0xc3, 0xf7);
const QColor kVehicleColor(0xf0, 0xf0, 0xf0);
const QColor kVelocityColor(0x8b, 0xe3, 0x4a);

// Leading digits of the scales the view uses, each with its number of rings (steps of 1, 2, 5).
struct NiceScale {
  double lead;
  int rings;
};
constexpr NiceScale kNiceScales[] = {{1, 5}, {2, 4}, {3, 3}, {4, 4},
                                     {5, 5}, {6, 3}, {8, 4}, {10, 5}};

double Decade(double v) { return std::pow(10.0, std::floor(std::log10(v) + 1e-9)); }

double NiceCeil(double v) {
  const double p = Decade(v);
  for (const NiceScale& s : kNiceScales) {
    if (v <= s.lead * p * (1 + 1e-9)) return s.lead * p;
  }
  return 10 * p;
}

}  // namespace

PolarView::PolarView(QWidget* parent) : QWidget(parent) {
  setAttribute(Qt::WA_OpaquePaintEvent);
  setFocusPolicy(Qt::NoFocus);
}

double PolarView::ScaleFor(const protocol::LaserScan& scan) {
  std::vector<float> ranges;
  ranges.reserve(scan.ranges_mm.size());
  for (size_t i = 0; i < scan.ranges_mm.size(); ++i) {
    if (auto r = scan.RangeMeters(i)) ranges.push_back(*r);
  }
  if (ranges.empty()) return 10.0;
  const size_t k =
      std::min(ranges.size() - 1, static_cast<size_t>(std::ceil(0.95 * ranges.size())) - 1);
  std::nth_element(ranges.begin(), ranges.begin() + k, ranges.end());
  return std::max(1.0, NiceCeil(ranges[k]));
}

double PolarView::RadiusPx() const {
  return std::max(10.0, std::min(width(), height()) / 2.0 - kMarginPx);
}

QPointF PolarView::Centre() const { return QPointF(width() / 2.0, height() / 2.0); }

QPointF PolarView::MapToWidget(double range_m, double bearing_rad) const {
  const double px_per_m = RadiusPx() / scale_m_;
  const QPointF c = Centre();
  // Bearing 0 is up; positive bearings (to the vehicle's left) go to screen left.
  return QPointF(c.x() - range_m * std::sin(bearing_rad) * px_per_m,
                 c.y() - range_m * std::cos(bearing_rad) * px_per_m);
}

double PolarView::RingStepM() const {
  const double lead = scale_m_ / Decade(scale_m_);
  for (const NiceScale& s : kNiceScales) {
    if (std::abs(lead - s.lead) < 1e-6) return scale_m_ / s.rings;
  }
  return scale_m_ / 4;
}

void PolarView::setScan(const protocol::LaserScan& scan) {
  scan_ = scan;
  stale_ = false;
  scale_m_ = ScaleFor(scan);
  update();
}

void PolarView::setVelocity(double forward_mps, double left_mps) {
  forward_mps_ = forward_mps;
  left_mps_ = left_mps;
  update();
}

void PolarView::clearScan() {
  scan_.reset();
  update();
}

void PolarView::setStale(bool stale) {
  if (stale == stale_) return;
  stale_ = stale;
  update();
}

void PolarView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(kBackgroundColor));
  const QPointF c = Centre();
  const double radius = RadiusPx();
  p.setRenderHint(QPainter::Antialiasing, true);

  // Range rings, labelled where they cross the front-right diagonal, clear of the heading notch.
  const double step = RingStepM();
  QFont font = p.font();
  font.setPointSizeF(std::max(7.0, font.pointSizeF() * 0.85));
  p.setFont(font);
  for (int i = 1; i * step <= scale_m_ * (1 + 1e-9); ++i) {
    const double r_m = i * step;
    const double r_px = radius * r_m / scale_m_;
    p.setPen(QPen(kRingColor, 1));
    p.setBrush(Qt::NoBrush);
    p.drawEllipse(c, r_px, r_px);
    p.setPen(kLabelColor);
    p.drawText(MapToWidget(r_m, -M_PI / 4) + QPointF(3, -3),
               QString::number(r_m, 'g', 3) + QStringLiteral(" m"));
  }
  p.setPen(QPen(kRingColor, 1, Qt::DashLine));
  p.drawLine(QPointF(c.x() - radius, c.y()), QPointF(c.x() + radius, c.y()));
  p.drawLine(QPointF(c.x(), c.y() + radius), QPointF(c.x(), c.y() - radius));

  // Heading marker: a notch on the outer ring at bearing 0, with the scale.
  p.setPen(Qt::NoPen);
  p.setBrush(kHeadingColor);
  const QPointF top = MapToWidget(scale_m_, 0);
  QPolygonF notch;
  notch << QPointF(top.x(), top.y() + 2) << QPointF(top.x() - 8, top.y() - 12)
        << QPointF(top.x() + 8, top.y() - 12);
  p.drawPolygon(notch);
  p.setPen(kLabelColor);
  p.drawText(QRectF(0, 2, width() - 6, 18), Qt::AlignRight | Qt::AlignTop,
             QStringLiteral("scale %1 m").arg(scale_m_, 0, 'g', 3));
  if (!scan_) {
    p.drawText(rect(), Qt::AlignCenter | Qt::AlignBottom, QStringLiteral("no scan"));
  }

  // The vehicle: a triangle pointing along its heading.
  p.setPen(Qt::NoPen);
  p.setBrush(kVehicleColor);
  QPolygonF vehicle;
  vehicle << QPointF(c.x(), c.y() - 11) << QPointF(c.x() - 7, c.y() + 7)
          << QPointF(c.x() + 7, c.y() + 7);
  p.drawPolygon(vehicle);

  // Velocity arrow, from the centre in the vehicle's frame.
  const double speed = std::hypot(forward_mps_, left_mps_);
  if (speed > 0.01) {
    const double len = std::min(radius, speed * kArrowPxPerMps * radius);
    const double bearing = std::atan2(left_mps_, forward_mps_);
    const QPointF tip(c.x() - len * std::sin(bearing), c.y() - len * std::cos(bearing));
    p.setPen(QPen(kVelocityColor, 3, Qt::SolidLine, Qt::RoundCap));
    p.drawLine(c, tip);
    const QPointF back(std::sin(bearing),
                       std::cos(bearing));  // unit vector from tip towards centre
    const QPointF side(std::cos(bearing), -std::sin(bearing));  // perpendicular on screen
    QPolygonF head;
    head << tip << tip + back * 12 + side * 6 << tip + back * 12 - side * 6;
    p.setPen(Qt::NoPen);
    p.setBrush(kVelocityColor);
    p.drawPolygon(head);
  }

  // Scan points last and without antialiasing, so each mapped pixel is exactly kScanColor.
  // A scan whose geometry is not finite cannot be placed (and would be undefined to convert).
  if (scan_ && std::isfinite(scan_->angle_min_rad) && std::isfinite(scan_->angle_increment_rad)) {
    p.setRenderHint(QPainter::Antialiasing, false);
    const QColor scan_color(stale_ ? kStaleScanColor : kScanColor);
    for (size_t i = 0; i < scan_->ranges_mm.size(); ++i) {
      const std::optional<float> r = scan_->RangeMeters(i);
      if (!r) continue;
      const double bearing =
          scan_->angle_min_rad + static_cast<double>(i) * scan_->angle_increment_rad;
      const QPoint px = MapToWidget(*r, bearing).toPoint();
      p.fillRect(
          QRect(px.x() - kScanPointPx / 2, px.y() - kScanPointPx / 2, kScanPointPx, kScanPointPx),
          scan_color);
    }
  }
  if (stale_) {
    QFont bold = p.font();
    bold.setBold(true);
    bold.setPointSizeF(bold.pointSizeF() * 1.4);
    p.setFont(bold);
    p.setPen(QColor(0xff, 0x52, 0x52));
    p.drawText(QRectF(0, height() - 40, width(), 32), Qt::AlignCenter,
               QStringLiteral("LINK LOST - last scan, not live"));
  }
}

}  // namespace kestrel::ocu::widgets
