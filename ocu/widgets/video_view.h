#pragma once
// One camera stream, letterboxed: the latest VideoFrame decoded once per frame, the tracked AOI and
// the rectangle being drawn over it, the agent's answer to a selection, and a "no video"/"stale"
// state. On the overview, the inspector selects the object of interest by a mouse drag, a one
// finger drag, or two fingers spanning the rectangle (single-camera-interleaved-inspection.md,
// section 3.3).

#include <QImage>
#include <QPixmap>
#include <QPointF>
#include <QRectF>
#include <QString>
#include <QTimer>
#include <QWidget>
#include <functional>
#include <optional>

#include "ocu/model/video_model.h"
#include "shared/protocol/messages.h"
#include "shared/time/time.h"

class QTouchEvent;

namespace kestrel::ocu::widgets {

class VideoView : public QWidget {
  Q_OBJECT

 public:
  // Returns the time to judge staleness and message expiry by.
  using Clock = std::function<Time()>;

  static constexpr double kStaleAfterSeconds = 2.0;
  static constexpr double kNoticeSeconds = 5.0;
  // A press released within this distance (widget pixels) is a click, not a selection.
  static constexpr double kMinDragPx = 6.0;
  static constexpr QRgb kTrackedColor = 0xff00e070;
  static constexpr QRgb kOutOfViewColor = 0xffffa000;
  static constexpr QRgb kDrawingColor = 0xff40c0ff;

  // Creates a view with no frame; the clock defaults to the monotonic clock.
  explicit VideoView(QWidget* parent = nullptr);

  // Replaces the clock; tests pass a manual one and call RefreshTimedState themselves.
  void SetClock(Clock clock);
  // Enables AOI selection by mouse and touch (the overview's view; off by default).
  void SetSelectionEnabled(bool enabled) { selection_enabled_ = enabled; }
  // Sets the caption drawn in the top-left corner ("OVERVIEW", "DETAIL").
  void SetCaption(const QString& caption);

  // Shows the frames with their brightness stretched (display only: image() stays the frame's).
  void SetAutoLevels(bool enabled);
  bool autoLevels() const { return auto_levels_; }
  // Returns image with its 1st..99th brightness percentiles stretched to black..white (unchanged
  // when nearly uniform).
  static QImage StretchLevels(const QImage& image);

  // Shows frame, decoding its image now; an undecodable frame shows why instead.
  void SetFrame(const protocol::VideoFrame& frame);
  // Takes the tracked AOI from status (sensor pixels, drawn on the overview's image).
  void SetCameraStatus(const protocol::CameraStatus& status);
  // Shows the agent's answer to the last selection: accepted, the drawn rectangle stands until the
  // tracked AOI arrives; refused, the reason is shown over the video for kNoticeSeconds.
  void AnswerSelection(bool accepted, const QString& reason);
  // Shows text over the video for kNoticeSeconds.
  void ShowNotice(const QString& text);
  // Updates the stale state and expires the notice at the clock's time (a timer calls it too).
  void RefreshTimedState();

  // The state shown, for the window's status and for tests.
  bool hasFrame() const { return frame_.has_value(); }
  bool stale() const { return stale_; }
  QString notice() const { return notice_; }
  const QImage& image() const { return image_; }
  // What is drawn: image(), or its stretched levels.
  const QImage& displayImage() const { return display_; }
  const std::optional<protocol::VideoFrame>& frame() const { return frame_; }
  // The tracked AOI, the rectangle being drawn and the one awaiting the agent's answer, in image
  // coordinates (QPainter's: the image spans [0, width] × [0, height]).
  const std::optional<QRectF>& trackedAoi() const { return tracked_aoi_; }
  const std::optional<QRectF>& drawingRect() const { return drawing_; }
  const std::optional<QRectF>& pendingRect() const { return pending_; }
  // Returns where the image is drawn in the widget.
  QRectF ImageRectInWidget() const;
  // Returns the image coordinates of widget point p (outside the image when p is in the border).
  QPointF WidgetToImage(const QPointF& p) const;

 Q_SIGNALS:
  // The inspector drew a rectangle: in the protocol's overview pixels (CameraCommand rect_px).
  void aoiSelected(const QRectF& overview_px);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;
  bool event(QEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;

 private:
  QSizeF FrameSize() const;
  void BeginDrag(const QPointF& widget_p);
  void UpdateDrag(const QPointF& a, const QPointF& b);
  void FinishDrag();
  void CancelDrag();
  void HandleTouch(QTouchEvent* event);
  void DrawOverlay(QPainter& painter, const QRectF& image_rect, QRgb color, bool dashed,
                   const QString& label) const;

  Clock clock_;
  QTimer refresh_timer_;
  bool selection_enabled_ = false;
  QString caption_;

  std::optional<protocol::VideoFrame> frame_;
  QImage image_;
  QImage display_;  // image_ as drawn (levels stretched when auto_levels_)
  bool auto_levels_ = false;
  QString decode_error_;
  QPixmap scaled_;  // image_ scaled to the widget, rebuilt on a new frame or a resize
  std::optional<Time> last_frame_time_;
  bool stale_ = false;
  model::OverviewSensorMapping mapping_;

  std::optional<protocol::CameraStatus> status_;
  std::optional<QRectF> tracked_aoi_;
  bool aoi_out_of_view_ = false;

  std::optional<QPointF> drag_a_;  // the drag's two corners in widget pixels, while dragging
  QPointF drag_b_;
  bool two_fingers_ = false;
  std::optional<QRectF> drawing_;
  std::optional<QRectF> pending_;
  std::optional<QRectF> accepted_;  // shown until a CameraStatus says where the AOI is
  int statuses_since_accepted_ = 0;

  QString notice_;
  std::optional<Time> notice_until_;
};

}  // namespace kestrel::ocu::widgets
