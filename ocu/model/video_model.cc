#include "ocu/model/video_model.h"

#include <QDir>
#include <QFileInfo>
#include <QJsonArray>
#include <QJsonDocument>
#include <QSaveFile>
#include <QStringList>

namespace kestrel::ocu::model {
namespace {

template <class T, size_t N>
QJsonArray ToJson(const T (&values)[N]) {
  QJsonArray a;
  for (const T& v : values) a.append(static_cast<double>(v));
  return a;
}

bool WriteFile(const QString& path, const QByteArray& bytes, QString* error) {
  QSaveFile file(path);
  if (!file.open(QIODevice::WriteOnly) || file.write(bytes) != bytes.size() || !file.commit()) {
    *error = QStringLiteral("cannot write %1: %2").arg(path, file.errorString());
    return false;
  }
  return true;
}

}  // namespace

QRectF LetterboxRect(const QSizeF& area, const QSizeF& image_size) {
  if (area.isEmpty() || image_size.isEmpty()) return QRectF();
  const QSizeF fitted = image_size.scaled(area, Qt::KeepAspectRatio);
  return QRectF(QPointF((area.width() - fitted.width()) / 2, (area.height() - fitted.height()) / 2),
                fitted);
}

QPointF AreaToImage(const QPointF& p, const QRectF& letterbox, const QSizeF& image_size) {
  if (letterbox.isEmpty()) return QPointF();
  return QPointF((p.x() - letterbox.left()) * image_size.width() / letterbox.width(),
                 (p.y() - letterbox.top()) * image_size.height() / letterbox.height());
}

QPointF ImageToArea(const QPointF& p, const QRectF& letterbox, const QSizeF& image_size) {
  if (image_size.isEmpty()) return QPointF();
  return QPointF(letterbox.left() + p.x() * letterbox.width() / image_size.width(),
                 letterbox.top() + p.y() * letterbox.height() / image_size.height());
}

QRectF ImageRectToOverviewPx(const QRectF& image_rect) { return image_rect.translated(-0.5, -0.5); }

OverviewSensorMapping OverviewSensorMapping::FromFrame(const protocol::VideoFrame& overview) {
  OverviewSensorMapping m;
  if (overview.aoi_px[2] == 0 || overview.aoi_px[3] == 0 || overview.width_px == 0 ||
      overview.height_px == 0) {
    return m;
  }
  m.readout_offset_x_px = overview.aoi_px[0];
  m.readout_offset_y_px = overview.aoi_px[1];
  m.sensor_px_per_image_px_x = static_cast<double>(overview.aoi_px[2]) / overview.width_px;
  m.sensor_px_per_image_px_y = static_cast<double>(overview.aoi_px[3]) / overview.height_px;
  return m;
}

QRectF OverviewSensorMapping::SensorToImage(const uint16_t readout_px[4]) const {
  return QRectF((readout_px[0] - readout_offset_x_px) / sensor_px_per_image_px_x,
                (readout_px[1] - readout_offset_y_px) / sensor_px_per_image_px_y,
                readout_px[2] / sensor_px_per_image_px_x, readout_px[3] / sensor_px_per_image_px_y);
}

void StillCatcher::Arm() {
  armed_ = true;
  armed_at_frame_id_ = latest_frame_id_;
}

bool StillCatcher::Offer(const protocol::VideoFrame& detail) {
  latest_frame_id_ = detail.frame_id;
  // Not "greater than": the agent's frame ids restart with the agent.
  if (!armed_ || (armed_at_frame_id_ && detail.frame_id == *armed_at_frame_id_)) return false;
  armed_ = false;
  return true;
}

CameraStatusText DescribeCameraStatus(const protocol::CameraStatus& s) {
  CameraStatusText t;
  const QString n =
      s.overviews_per_detail > 0 ? QString::number(s.overviews_per_detail) : QStringLiteral("–");
  const QString limit = QString::fromStdString(s.interleave_limit);
  if (s.adaptive) {
    t.interleave = limit.isEmpty() ? QStringLiteral("N = %1 (adaptive)").arg(n)
                                   : QStringLiteral("N = %1 (adaptive, limit: %2)").arg(n, limit);
  } else {
    t.interleave = QStringLiteral("N = %1 (fixed)").arg(n);
  }
  t.rates = QStringLiteral("overview %1 fps, detail %2 fps")
                .arg(s.overview_fps, 0, 'f', 1)
                .arg(s.detail_fps, 0, 'f', 1);
  t.link = QStringLiteral("sent %1 of %2 Mbit/s")
               .arg(s.sent_bps / 1e6, 0, 'f', 2)
               .arg(s.link_budget_bps / 1e6, 0, 'f', 1);
  if (s.frames_dropped > 0) t.link += QStringLiteral(", %1 frames dropped").arg(s.frames_dropped);
  switch (s.aoi_state) {
    case protocol::AoiState::kNone:
      t.aoi = QStringLiteral("AOI none");
      break;
    case protocol::AoiState::kTracking:
      t.aoi = s.object_distance_m > 0 ? QStringLiteral("AOI tracking (object %1 at %2 m)")
                                            .arg(s.object_id)
                                            .arg(s.object_distance_m, 0, 'f', 2)
                                      : QStringLiteral("AOI tracking (object %1)").arg(s.object_id);
      break;
    case protocol::AoiState::kOutOfView:
      t.aoi = QStringLiteral("AOI out of view (object %1)").arg(s.object_id);
      break;
  }
  if (s.recording) {
    t.recording = QStringLiteral("REC %1 frames").arg(s.frames_recorded);
  } else {
    t.recording = s.frames_recorded > 0
                      ? QStringLiteral("not recording (%1 recorded)").arg(s.frames_recorded)
                      : QStringLiteral("not recording");
  }
  if (s.record_errors > 0) t.recording += QStringLiteral(", %1 errors").arg(s.record_errors);
  QStringList problems;
  if (!s.connected) problems << QStringLiteral("camera not connected");
  if (!s.last_error.empty()) problems << QString::fromStdString(s.last_error);
  t.problem = problems.join(QStringLiteral("; "));
  return t;
}

QJsonObject StillMetadata(const protocol::VideoFrame& f, const QDateTime& received) {
  QJsonObject o;
  o[QStringLiteral("frame_id")] = static_cast<double>(f.frame_id);
  o[QStringLiteral("capture_time_us")] = static_cast<double>(f.capture_time_us);
  o[QStringLiteral("received")] = received.toString(Qt::ISODateWithMs);
  o[QStringLiteral("mode")] = QString::fromUtf8(protocol::ToString(f.mode));
  o[QStringLiteral("encoding")] =
      f.encoding == protocol::VideoEncoding::kPng ? QStringLiteral("png") : QStringLiteral("jpeg");
  o[QStringLiteral("width_px")] = f.width_px;
  o[QStringLiteral("height_px")] = f.height_px;
  o[QStringLiteral("channels")] = f.channels;
  o[QStringLiteral("pose_valid")] = f.pose_valid != 0;
  o[QStringLiteral("camera_position_m")] = ToJson(f.camera_position_m);
  o[QStringLiteral("camera_orientation_wxyz")] = ToJson(f.camera_orientation_wxyz);
  o[QStringLiteral("aoi_px")] = ToJson(f.aoi_px);
  o[QStringLiteral("binning")] = ToJson(f.binning);
  o[QStringLiteral("exposure_us")] = f.exposure_us;
  o[QStringLiteral("gain_db")] = f.gain_db;
  o[QStringLiteral("stabilization_shift_px")] = ToJson(f.stabilization_shift_px);
  o[QStringLiteral("stabilization_score")] = f.stabilization_score;
  o[QStringLiteral("object_id")] = static_cast<double>(f.object_id);
  return o;
}

QString StillFileStem(const protocol::VideoFrame& f) {
  return QStringLiteral("still_%1_%2").arg(f.capture_time_us).arg(f.frame_id);
}

QString SaveStill(const protocol::VideoFrame& frame, const QDateTime& received,
                  const QString& directory, QString* error) {
  const QDir dir(directory);
  if (directory.isEmpty() || !dir.exists()) {
    *error = QStringLiteral("no such directory: %1").arg(directory);
    return QString();
  }
  if (frame.data.empty()) {
    *error = QStringLiteral("frame %1 has no image data").arg(frame.frame_id);
    return QString();
  }
  const QString stem = dir.filePath(StillFileStem(frame));
  const QString image_path =
      stem + (frame.encoding == protocol::VideoEncoding::kPng ? QStringLiteral(".png")
                                                              : QStringLiteral(".jpg"));
  const QByteArray image(reinterpret_cast<const char*>(frame.data.data()),
                         static_cast<int>(frame.data.size()));
  QJsonObject metadata = StillMetadata(frame, received);
  metadata[QStringLiteral("image")] = QFileInfo(image_path).fileName();
  if (!WriteFile(image_path, image, error) ||
      !WriteFile(stem + QStringLiteral(".json"), QJsonDocument(metadata).toJson(), error)) {
    return QString();
  }
  return image_path;
}

}  // namespace kestrel::ocu::model
