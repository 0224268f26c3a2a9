#pragma once
// What the inspector's video needs apart from drawing (single-camera-interleaved-inspection.md,
// section 3.3): the geometry between the widget, the overview image and the sensor, the still a
// "capture still" yields, the camera status as text, and a still saved with its metadata. Qt Core
// only.

#include <QDateTime>
#include <QJsonObject>
#include <QPointF>
#include <QRectF>
#include <QSizeF>
#include <QString>
#include <cstdint>
#include <optional>

#include "shared/protocol/messages.h"

namespace kestrel::ocu::model {

// Image coordinates in this file are QPainter's: the image spans [0, width] × [0, height], pixel i
// covers [i, i + 1]. The protocol's overview pixels put pixel centres at integers instead
// (agent/camera/aoi_selector.h OverviewRect), which is half a pixel less.

// Returns the largest rectangle of image_size's aspect ratio centred in area (letterbox or
// pillarbox); empty when either size is empty.
QRectF LetterboxRect(const QSizeF& area, const QSizeF& image_size);

// Returns the image coordinates of area point p, for an image of image_size drawn into letterbox.
QPointF AreaToImage(const QPointF& p, const QRectF& letterbox, const QSizeF& image_size);

// Returns the area coordinates of image point p, the inverse of AreaToImage.
QPointF ImageToArea(const QPointF& p, const QRectF& letterbox, const QSizeF& image_size);

// Returns a rectangle in image coordinates as the protocol's overview pixels (CameraCommand
// rect_px, pixel centres at integers).
QRectF ImageRectToOverviewPx(const QRectF& image_rect);

// How overview image pixels lie on the sensor: the overview is the sensor readout (offset, size)
// binned and pyramid-reduced to the image's size.
struct OverviewSensorMapping {
  // The paper's overview (agent/camera/aoi_selector.h OverviewGeometry): sensor x 0..3840,
  // y 12..2732, binned 4 × 4 and reduced once, so one overview pixel is 8 × 8 sensor pixels.
  double readout_offset_x_px = 0;
  double readout_offset_y_px = 12;
  double sensor_px_per_image_px_x = 8;
  double sensor_px_per_image_px_y = 8;

  // Returns the mapping an overview frame states (its readout aoi_px over its width and height),
  // or the paper's when the frame carries no readout.
  static OverviewSensorMapping FromFrame(const protocol::VideoFrame& overview);

  // Returns a sensor readout (offset x, y, width, height in sensor pixels) in image coordinates.
  QRectF SensorToImage(const uint16_t readout_px[4]) const;
};

// Decides which detail frame is the still an accepted "capture still" asked for: the agent marks
// nothing in the streamed frame, so it is the first detail other than the one shown at the time
// of the acceptance.
class StillCatcher {
 public:
  // Waits for the next detail frame after the current one.
  void Arm();
  // Returns whether detail is the awaited still (which disarms); every detail must be offered.
  bool Offer(const protocol::VideoFrame& detail);
  // True while a still is awaited.
  bool armed() const { return armed_; }

 private:
  bool armed_ = false;
  std::optional<uint64_t> latest_frame_id_;
  std::optional<uint64_t> armed_at_frame_id_;
};

// The camera status as the inspector reads it, one text per topic.
struct CameraStatusText {
  QString interleave;  // "N = 6 (adaptive, limit: detail rate)"
  QString rates;       // "overview 10.8 fps, detail 1.0 fps"
  QString link;        // "sent 1.67 of 20.0 Mbit/s"
  QString aoi;         // "AOI tracking (object 3 at 1.50 m)"
  QString recording;   // "REC 12 frames" / "not recording"
  QString problem;     // camera disconnected or its last error; empty when none
};

// Returns the texts describing status.
CameraStatusText DescribeCameraStatus(const protocol::CameraStatus& status);

// Returns a frame's metadata (ids, vehicle capture time, mode, size, pose, AOI, exposure,
// stabilization) and the OCU's receive time as JSON, for a still's sidecar.
QJsonObject StillMetadata(const protocol::VideoFrame& frame, const QDateTime& received);

// Returns the file name stem of a still, from its vehicle capture time and frame id.
QString StillFileStem(const protocol::VideoFrame& frame);

// Writes frame's encoded image as received (no re-encoding) and its StillMetadata as a JSON
// sidecar into directory; returns the image's path, or an empty string with *error set.
QString SaveStill(const protocol::VideoFrame& frame, const QDateTime& received,
                  const QString& directory, QString* error);

}  // namespace kestrel::ocu::model
