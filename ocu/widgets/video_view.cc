#include "ocu/widgets/video_view.h"

#include <QMouseEvent>
#include <QPainter>
#include <QPen>
#include <QTouchEvent>
#include <algorithm>
#include <array>
#include <chrono>

namespace kestrel::ocu::widgets {
namespace {

constexpr int kRefreshIntervalMs = 250;

QRectF Span(const QPointF& a, const QPointF& b) { return QRectF(a, b).normalized(); }

}  // namespace

VideoView::VideoView(QWidget* parent) : QWidget(parent) {
  const auto start = std::chrono::steady_clock::now();
  clock_ = [start] {
    return std::chrono::duration_cast<Time>(std::chrono::steady_clock::now() - start);
  };
  setAttribute(Qt::WA_AcceptTouchEvents);
  setAttribute(Qt::WA_OpaquePaintEvent);
  setMinimumSize(160, 120);
  refresh_timer_.setInterval(kRefreshIntervalMs);
  connect(&refresh_timer_, &QTimer::timeout, this, &VideoView::RefreshTimedState);
  refresh_timer_.start();
}

void VideoView::SetClock(Clock clock) { clock_ = std::move(clock); }

void VideoView::SetCaption(const QString& caption) {
  caption_ = caption;
  update();
}

QImage VideoView::StretchLevels(const QImage& image) {
  // The 1st and 99th percentile of the brightness become black and white: a dark boiler wall
  // under a weak lamp shows its texture, and a few glints do not decide the scale.
  const QImage rgb = image.convertToFormat(QImage::Format_RGB32);
  std::array<uint32_t, 256> histogram{};
  for (int y = 0; y < rgb.height(); ++y) {
    const QRgb* row = reinterpret_cast<const QRgb*>(rgb.constScanLine(y));
    for (int x = 0; x < rgb.width(); ++x) ++histogram[qGray(row[x])];
  }
  const uint64_t total = static_cast<uint64_t>(rgb.width()) * rgb.height();
  int low = 0, high = 255;
  uint64_t seen = 0;
  for (int v = 0; v < 256; ++v) {
    seen += histogram[v];
    if (seen <= total / 100) low = v;
    if (seen < total - total / 100) high = v + 1;
  }
  high = std::min(high, 255);
  if (high - low < 8) return image;  // nearly uniform: stretching would only show noise
  std::array<uint8_t, 256> lut{};
  for (int v = 0; v < 256; ++v) {
    lut[v] = static_cast<uint8_t>(std::clamp((v - low) * 255 / (high - low), 0, 255));
  }
  QImage out(rgb.size(), QImage::Format_RGB32);
  for (int y = 0; y < rgb.height(); ++y) {
    const QRgb* in = reinterpret_cast<const QRgb*>(rgb.constScanLine(y));
    QRgb* o = reinterpret_cast<QRgb*>(out.scanLine(y));
    for (int x = 0; x < rgb.width(); ++x) {
      o[x] = qRgb(lut[qRed(in[x])], lut[qGreen(in[x])], lut[qBlue(in[x])]);
    }
  }
  return out;
}

void VideoView::SetAutoLevels(bool enabled) {
  auto_levels_ = enabled;
  display_ = auto_levels_ && !image_.isNull() ? StretchLevels(image_) : image_;
  scaled_ = QPixmap();
  update();
}

void VideoView::SetFrame(const protocol::VideoFrame& frame) {
  frame_ = frame;
  last_frame_time_ = clock_();
  stale_ = false;
  scaled_ = QPixmap();
  decode_error_.clear();
  if (!image_.loadFromData(frame.data.data(), static_cast<int>(frame.data.size()))) {
    image_ = QImage();
    decode_error_ =
        QStringLiteral("frame %1: cannot decode %2 bytes as %3")
            .arg(frame.frame_id)
            .arg(frame.data.size())
            .arg(frame.encoding == protocol::VideoEncoding::kPng ? QStringLiteral("PNG")
                                                                 : QStringLiteral("JPEG"));
  }
  display_ = auto_levels_ && !image_.isNull() ? StretchLevels(image_) : image_;
  if (frame.mode == protocol::VideoMode::kOverview) {
    mapping_ = model::OverviewSensorMapping::FromFrame(frame);
    if (status_) SetCameraStatus(*status_);
  }
  update();
}

void VideoView::SetCameraStatus(const protocol::CameraStatus& status) {
  status_ = status;
  aoi_out_of_view_ = status.aoi_state == protocol::AoiState::kOutOfView;
  if (status.aoi_state == protocol::AoiState::kNone || status.aoi_px[2] == 0 ||
      status.aoi_px[3] == 0) {
    tracked_aoi_.reset();
    // The first status may have left the agent before it accepted: the second one is the answer.
    if (++statuses_since_accepted_ > 1) accepted_.reset();
  } else {
    tracked_aoi_ = mapping_.SensorToImage(status.aoi_px);
    accepted_.reset();
  }
  update();
}

void VideoView::AnswerSelection(bool accepted, const QString& reason) {
  if (accepted) {
    if (pending_) accepted_ = pending_;
    statuses_since_accepted_ = 0;
  } else {
    ShowNotice(QStringLiteral("AOI refused: %1").arg(reason));
  }
  pending_.reset();
  update();
}

void VideoView::ShowNotice(const QString& text) {
  notice_ = text;
  notice_until_ = clock_() + Seconds(kNoticeSeconds);
  update();
}

void VideoView::RefreshTimedState() {
  const Time now = clock_();
  const bool stale = last_frame_time_ && now - *last_frame_time_ > Seconds(kStaleAfterSeconds);
  // While stale the age shown grows, so it is repainted at every refresh.
  if (stale || stale != stale_) update();
  stale_ = stale;
  if (notice_until_ && now >= *notice_until_) {
    notice_.clear();
    notice_until_.reset();
    update();
  }
}

QSizeF VideoView::FrameSize() const {
  if (frame_ && frame_->width_px > 0 && frame_->height_px > 0) {
    return QSizeF(frame_->width_px, frame_->height_px);
  }
  return image_.size();
}

QRectF VideoView::ImageRectInWidget() const {
  return model::LetterboxRect(QSizeF(size()), FrameSize());
}

QPointF VideoView::WidgetToImage(const QPointF& p) const {
  return model::AreaToImage(p, ImageRectInWidget(), FrameSize());
}

void VideoView::BeginDrag(const QPointF& widget_p) {
  CancelDrag();
  if (!selection_enabled_ || image_.isNull() || !ImageRectInWidget().contains(widget_p)) return;
  drag_a_ = widget_p;
  UpdateDrag(widget_p, widget_p);
}

void VideoView::UpdateDrag(const QPointF& a, const QPointF& b) {
  if (!drag_a_) return;
  drag_a_ = a;
  drag_b_ = b;
  const QRectF bounds(QPointF(0, 0), FrameSize());
  drawing_ = Span(WidgetToImage(a), WidgetToImage(b)).intersected(bounds);
  update();
}

void VideoView::FinishDrag() {
  if (!drag_a_ || !drawing_) return CancelDrag();
  const QRectF span = Span(*drag_a_, drag_b_);
  // A tap or a click, or a sliver: the inspector did not mean a rectangle.
  if (span.width() >= kMinDragPx && span.height() >= kMinDragPx && !drawing_->isEmpty()) {
    pending_ = drawing_;
    Q_EMIT aoiSelected(model::ImageRectToOverviewPx(*drawing_));
  }
  CancelDrag();
}

void VideoView::CancelDrag() {
  drag_a_.reset();
  drawing_.reset();
  update();
}

bool VideoView::event(QEvent* event) {
  switch (event->type()) {
    case QEvent::TouchBegin:
    case QEvent::TouchUpdate:
    case QEvent::TouchEnd:
    case QEvent::TouchCancel:
      if (!selection_enabled_) break;
      HandleTouch(static_cast<QTouchEvent*>(event));
      event->accept();
      return true;
    default:
      break;
  }
  return QWidget::event(event);
}

void VideoView::HandleTouch(QTouchEvent* event) {
  const QList<QTouchEvent::TouchPoint>& points = event->touchPoints();
  if (event->type() == QEvent::TouchCancel || points.isEmpty()) return CancelDrag();
  if (event->type() == QEvent::TouchBegin) {
    two_fingers_ = false;
    BeginDrag(points.first().pos());
  }
  const bool lifted = event->type() == QEvent::TouchEnd ||
                      std::any_of(points.begin(), points.end(), [](const auto& p) {
                        return p.state() == Qt::TouchPointReleased;
                      });
  if (points.size() >= 2) {
    // Two fingers span the rectangle; the first one lifted ends it.
    two_fingers_ = true;
    UpdateDrag(points[0].pos(), points[1].pos());
    if (lifted) FinishDrag();
  } else if (!two_fingers_) {
    if (drag_a_) UpdateDrag(*drag_a_, points[0].pos());
    if (lifted) FinishDrag();
  } else if (event->type() == QEvent::TouchEnd) {
    CancelDrag();
  }
}

void VideoView::mousePressEvent(QMouseEvent* event) {
  if (event->button() == Qt::LeftButton) {
    BeginDrag(event->localPos());
  } else {
    CancelDrag();
  }
}

void VideoView::mouseMoveEvent(QMouseEvent* event) {
  if ((event->buttons() & Qt::LeftButton) && drag_a_) UpdateDrag(*drag_a_, event->localPos());
}

void VideoView::mouseReleaseEvent(QMouseEvent* event) {
  if (event->button() != Qt::LeftButton || !drag_a_) return;
  UpdateDrag(*drag_a_, event->localPos());
  FinishDrag();
}

void VideoView::resizeEvent(QResizeEvent* event) {
  scaled_ = QPixmap();
  QWidget::resizeEvent(event);
}

void VideoView::DrawOverlay(QPainter& painter, const QRectF& image_rect, QRgb color, bool dashed,
                            const QString& label) const {
  const QRectF box = ImageRectInWidget();
  const QSizeF size = FrameSize();
  const QRectF r(model::ImageToArea(image_rect.topLeft(), box, size),
                 model::ImageToArea(image_rect.bottomRight(), box, size));
  QPen pen{QColor(color)};
  pen.setWidth(2);
  if (dashed) pen.setStyle(Qt::DashLine);
  painter.setPen(pen);
  painter.setBrush(Qt::NoBrush);
  painter.drawRect(r);
  if (!label.isEmpty()) painter.drawText(r.bottomLeft() + QPointF(2, 14), label);
}

void VideoView::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  painter.fillRect(rect(), Qt::black);
  const QRectF box = ImageRectInWidget();
  if (!image_.isNull() && !box.isEmpty()) {
    const QSize target = box.size().toSize();
    if (scaled_.size() != target) {
      scaled_ = QPixmap::fromImage(
          display_.scaled(target, Qt::IgnoreAspectRatio, Qt::SmoothTransformation));
    }
    painter.drawPixmap(box.topLeft(), scaled_);
  }

  if (tracked_aoi_) {
    DrawOverlay(painter, *tracked_aoi_, aoi_out_of_view_ ? kOutOfViewColor : kTrackedColor,
                aoi_out_of_view_,
                aoi_out_of_view_ ? QStringLiteral("AOI OUT OF VIEW") : QStringLiteral("AOI"));
  } else if (accepted_) {
    DrawOverlay(painter, *accepted_, kTrackedColor, false, QStringLiteral("AOI accepted"));
  }
  if (pending_) {
    DrawOverlay(painter, *pending_, kDrawingColor, true, QStringLiteral("asking the agent..."));
  }
  if (drawing_) DrawOverlay(painter, *drawing_, kDrawingColor, false, QString());

  painter.setPen(Qt::white);
  if (!caption_.isEmpty()) painter.drawText(QPointF(6, 16), caption_);
  QString state;
  if (!frame_) {
    state = QStringLiteral("NO VIDEO");
  } else if (!decode_error_.isEmpty()) {
    state = decode_error_;
  } else if (stale_ && last_frame_time_) {
    painter.fillRect(box, QColor(0, 0, 0, 140));
    state = QStringLiteral("STALE: no frame for %1 s")
                .arg(ToSeconds(clock_() - *last_frame_time_), 0, 'f', 0);
  }
  if (!state.isEmpty()) painter.drawText(rect(), Qt::AlignCenter, state);
  if (!notice_.isEmpty()) {
    const QRect band(0, height() - 28, width(), 28);
    painter.fillRect(band, QColor(160, 0, 0, 200));
    painter.drawText(band, Qt::AlignCenter, notice_);
  }
}

}  // namespace kestrel::ocu::widgets
