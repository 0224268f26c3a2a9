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

constexpr double kNsPerS = 1e9;

// The alarm levels that flash, as bits of FlashPhases().
int FlashBit(protocol::AlarmLevel level) {
  return level == protocol::AlarmLevel::kDanger    ? 2
         : level == protocol::AlarmLevel::kWarning ? 1
                                                   : 0;
}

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

QPointF PolarView::MapVehicleToWidget(double forward_m, double left_m) const {
  const double px_per_m = RadiusPx() / scale_m_;
  const QPointF c = Centre();
  return QPointF(c.x() - left_m * px_per_m, c.y() - forward_m * px_per_m);
}

bool PolarView::FlashOn(protocol::AlarmLevel level, double time_s) {
  double period_s = 0;
  if (level == protocol::AlarmLevel::kDanger) period_s = kDangerFlashPeriodS;
  if (level == protocol::AlarmLevel::kWarning) period_s = kWarningFlashPeriodS;
  if (period_s <= 0) return true;
  const double phase = std::fmod(time_s, period_s);
  return (phase < 0 ? phase + period_s : phase) < period_s / 2;
}

QColor PolarView::SectorColor(protocol::AlarmLevel level, bool flash_on, bool stale) {
  if (stale) return QColor(kStaleSectorColor);
  switch (level) {
    case protocol::AlarmLevel::kDanger:
      return QColor(flash_on ? kDangerColor : kDangerDimColor);
    case protocol::AlarmLevel::kWarning:
      return QColor(flash_on ? kWarningColor : kWarningDimColor);
    case protocol::AlarmLevel::kCaution:
      return QColor(kCautionColor);
    case protocol::AlarmLevel::kClear:
      break;
  }
  return QColor(kClearSectorColor);
}

int PolarView::FlashPhases(double time_s) const {
  if (!collision_ || collision_stale_) return 0;
  int phases = 0;
  for (const protocol::GuardState& g : collision_->guards) {
    if (!g.stale && FlashOn(g.level, time_s)) phases |= FlashBit(g.level);
  }
  return phases;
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

void PolarView::setCollisionStatus(const protocol::CollisionStatus& status) {
  collision_ = status;
  collision_stale_ = false;
  update();
}

void PolarView::clearCollisionStatus() {
  collision_.reset();
  update();
}

void PolarView::setCollisionStale(bool stale) {
  if (stale == collision_stale_) return;
  collision_stale_ = stale;
  update();
}

void PolarView::setWalls(const WallLines& walls) {
  walls_ = walls;
  update();
}

void PolarView::setHeading(double yaw_rad) {
  yaw_rad_ = yaw_rad;
  update();
}

void PolarView::setTime(qint64 now_ns) {
  const double time_s = static_cast<double>(now_ns) / kNsPerS;
  const bool repaint = FlashPhases(time_s) != FlashPhases(time_s_);
  time_s_ = time_s;
  if (repaint) update();
}

void PolarView::PaintSectors(QPainter& p) const {
  const QPointF c = Centre();
  const double radius = RadiusPx();
  const QRectF outer(c.x() - radius, c.y() - radius, 2 * radius, 2 * radius);
  const double inner_px = radius * kSectorBandInner;
  const QRectF inner(c.x() - inner_px, c.y() - inner_px, 2 * inner_px, 2 * inner_px);
  for (const protocol::GuardState& g : collision_->guards) {
    if (g.kind != protocol::GuardKind::kLaserSector || !std::isfinite(g.center_rad) ||
        !std::isfinite(g.width_rad) || g.width_rad <= 0)
      continue;
    const bool stale = collision_stale_ || g.stale;
    const QColor color = SectorColor(g.level, FlashOn(g.level, time_s_), stale);
    // Qt's angles: degrees counter-clockwise from 3 o'clock; bearing 0 is 12 o'clock.
    const double start_deg = 90 + (g.center_rad - g.width_rad / 2) * 180 / M_PI;
    const double span_deg = g.width_rad * 180 / M_PI;

    // The free space up to the clearance, faintly, then the band and the clearance arc.
    const bool has_clearance = g.clearance_m >= 0 && std::isfinite(g.clearance_m);
    const double reach_px =
        has_clearance ? std::min(radius, radius * g.clearance_m / scale_m_) : radius;
    QColor faint = color;
    faint.setAlpha(60);
    p.setPen(Qt::NoPen);
    p.setBrush(faint);
    p.drawPie(QRectF(c.x() - reach_px, c.y() - reach_px, 2 * reach_px, 2 * reach_px),
              static_cast<int>(std::lround(start_deg * 16)),
              static_cast<int>(std::lround(span_deg * 16)));

    QPainterPath band;
    band.arcMoveTo(outer, start_deg);
    band.arcTo(outer, start_deg, span_deg);
    band.arcTo(inner, start_deg + span_deg, -span_deg);
    band.closeSubpath();
    p.setBrush(color);
    p.drawPath(band);
    if (has_clearance && reach_px < radius) {
      p.setPen(QPen(color, 3, Qt::SolidLine, Qt::FlatCap));
      p.setBrush(Qt::NoBrush);
      p.drawArc(QRectF(c.x() - reach_px, c.y() - reach_px, 2 * reach_px, 2 * reach_px),
                static_cast<int>(std::lround(start_deg * 16)),
                static_cast<int>(std::lround(span_deg * 16)));
    }
    if (!stale && g.level >= protocol::AlarmLevel::kCaution && g.ttc_s >= 0) {
      p.setPen(kLabelColor);
      const QPointF at = MapToWidget(scale_m_ * 0.78, g.center_rad);
      p.drawText(QRectF(at.x() - 30, at.y() - 9, 60, 18), Qt::AlignCenter,
                 QStringLiteral("%1 s").arg(g.ttc_s, 0, 'f', 1));
    }
  }
}

void PolarView::PaintOverlayText(QPainter& p) const {
  p.setPen(kLabelColor);
  double y = 2;
  if (yaw_rad_) {
    double deg = std::fmod(*yaw_rad_ * 180 / M_PI, 360.0);
    if (deg < 0) deg += 360;
    p.drawText(QRectF(6, y, 200, 18), Qt::AlignLeft | Qt::AlignTop,
               QStringLiteral("heading %1°").arg(std::lround(deg) % 360));
    y += 18;
  }
  if (!collision_) return;
  if (collision_stale_) {
    p.setPen(QColor(kStaleSectorColor).lighter(150));
    p.drawText(QRectF(6, y, 300, 18), Qt::AlignLeft | Qt::AlignTop,
               QStringLiteral("collision data stale"));
  }
  // The vertical guards, bottom left: their clearance in their level's colour.
  double bottom = height() - 4;
  for (const protocol::GuardState& g : collision_->guards) {
    if (g.kind == protocol::GuardKind::kLaserSector) continue;
    const bool stale = collision_stale_ || g.stale;
    p.setPen(g.level == protocol::AlarmLevel::kClear && !stale
                 ? QColor(kLabelColor)
                 : SectorColor(g.level, FlashOn(g.level, time_s_), stale));
    const QString name =
        g.kind == protocol::GuardKind::kUp ? QStringLiteral("up") : QStringLiteral("down");
    const QString value = g.clearance_m >= 0 ? QStringLiteral("%1 m").arg(g.clearance_m, 0, 'f', 2)
                                             : QStringLiteral("no data");
    p.drawText(QRectF(6, bottom - 18, 200, 18), Qt::AlignLeft | Qt::AlignBottom,
               name + QStringLiteral(" ") + value);
    bottom -= 18;
  }
}

void PolarView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(kBackgroundColor));
  const QPointF c = Centre();
  const double radius = RadiusPx();
  p.setRenderHint(QPainter::Antialiasing, true);
  if (collision_) PaintSectors(p);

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

  // World x, where the vehicle's heading is measured from: a tick on the outer ring.
  if (yaw_rad_) {
    p.setPen(QPen(kHeadingColor, 2));
    p.drawLine(MapToWidget(scale_m_ * 0.94, -*yaw_rad_), MapToWidget(scale_m_ * 1.06, -*yaw_rad_));
    p.drawText(MapToWidget(scale_m_ * 1.06, -*yaw_rad_) + QPointF(-4, 4), QStringLiteral("x"));
  }

  p.setPen(QPen(QColor(kWallColor), 2, Qt::SolidLine, Qt::RoundCap));
  for (const WallSegment& w : walls_.segments) {
    p.drawLine(MapVehicleToWidget(w.start_m.x(), w.start_m.y()),
               MapVehicleToWidget(w.end_m.x(), w.end_m.y()));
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
  PaintOverlayText(p);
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
