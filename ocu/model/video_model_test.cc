#include "ocu/model/video_model.h"

#include <gtest/gtest.h>

#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QTemporaryDir>

namespace kestrel::ocu::model {
namespace {

protocol::VideoFrame PaperOverview() {
  protocol::VideoFrame f;
  f.mode = protocol::VideoMode::kOverview;
  f.width_px = 480;
  f.height_px = 340;
  f.aoi_px[0] = 0;
  f.aoi_px[1] = 12;
  f.aoi_px[2] = 3840;
  f.aoi_px[3] = 2720;
  f.binning[0] = f.binning[1] = 4;
  return f;
}

TEST(VideoModelTest, LetterboxKeepsTheAspectCentred) {
  // Wider than the image: bars left and right.
  const QRectF pillar = LetterboxRect(QSizeF(1000, 340), QSizeF(480, 340));
  EXPECT_DOUBLE_EQ(pillar.width(), 480);
  EXPECT_DOUBLE_EQ(pillar.height(), 340);
  EXPECT_DOUBLE_EQ(pillar.left(), 260);
  EXPECT_DOUBLE_EQ(pillar.top(), 0);
  // Taller: bars above and below.
  const QRectF letter = LetterboxRect(QSizeF(960, 1000), QSizeF(480, 340));
  EXPECT_DOUBLE_EQ(letter.width(), 960);
  EXPECT_DOUBLE_EQ(letter.height(), 680);
  EXPECT_DOUBLE_EQ(letter.top(), 160);
  EXPECT_TRUE(LetterboxRect(QSizeF(100, 100), QSizeF()).isEmpty());
}

TEST(VideoModelTest, AreaAndImageCoordinatesAreInverse) {
  const QSizeF image(480, 340);
  const QRectF box = LetterboxRect(QSizeF(960, 1000), image);
  const QPointF corner = AreaToImage(box.bottomRight(), box, image);
  EXPECT_DOUBLE_EQ(corner.x(), 480);
  EXPECT_DOUBLE_EQ(corner.y(), 340);
  const QPointF p(123.25, 456.5);
  const QPointF back = ImageToArea(AreaToImage(p, box, image), box, image);
  EXPECT_NEAR(back.x(), p.x(), 1e-9);
  EXPECT_NEAR(back.y(), p.y(), 1e-9);
  // Two widget pixels are one image pixel at this scale.
  EXPECT_DOUBLE_EQ(AreaToImage(QPointF(2, 162), box, image).x(), 1);
  EXPECT_DOUBLE_EQ(AreaToImage(QPointF(2, 162), box, image).y(), 1);
}

TEST(VideoModelTest, OverviewPixelsPutCentresAtIntegers) {
  // The whole image is [-0.5, 479.5] × [-0.5, 339.5] in aoi_selector.h's OverviewRect.
  const QRectF whole = ImageRectToOverviewPx(QRectF(0, 0, 480, 340));
  EXPECT_DOUBLE_EQ(whole.left(), -0.5);
  EXPECT_DOUBLE_EQ(whole.top(), -0.5);
  EXPECT_DOUBLE_EQ(whole.right(), 479.5);
  EXPECT_DOUBLE_EQ(whole.bottom(), 339.5);
}

TEST(VideoModelTest, SensorAoiLandsOnTheOverviewAtOneEighth) {
  const OverviewSensorMapping m = OverviewSensorMapping::FromFrame(PaperOverview());
  EXPECT_DOUBLE_EQ(m.sensor_px_per_image_px_x, 8);
  EXPECT_DOUBLE_EQ(m.sensor_px_per_image_px_y, 8);
  const uint16_t aoi[4] = {1200, 812, 600, 480};
  const QRectF r = m.SensorToImage(aoi);
  EXPECT_DOUBLE_EQ(r.left(), 150);
  EXPECT_DOUBLE_EQ(r.top(), 100);  // the readout starts at sensor row 12
  EXPECT_DOUBLE_EQ(r.width(), 75);
  EXPECT_DOUBLE_EQ(r.height(), 60);
  // Sensor pixels 8..15 are overview pixel 1 (overview pixel 0's centre is sensor x 3.5).
  const uint16_t pixel[4] = {8, 12, 8, 8};
  const QRectF overview_px = ImageRectToOverviewPx(m.SensorToImage(pixel));
  EXPECT_DOUBLE_EQ(overview_px.center().x(), 1.0);
  EXPECT_DOUBLE_EQ(overview_px.center().y(), 0.0);

  // A frame without a readout gets the paper's mapping.
  protocol::VideoFrame bare;
  bare.width_px = 480;
  bare.height_px = 340;
  EXPECT_DOUBLE_EQ(OverviewSensorMapping::FromFrame(bare).readout_offset_y_px, 12);
  // Another readout (binned 2 × 2, no pyramid) gives another scale.
  protocol::VideoFrame other = PaperOverview();
  other.width_px = 1920;
  other.height_px = 1360;
  EXPECT_DOUBLE_EQ(OverviewSensorMapping::FromFrame(other).sensor_px_per_image_px_x, 2);
}

TEST(VideoModelTest, StillCatcherTakesTheFirstDetailAfterArming) {
  protocol::VideoFrame detail;
  detail.mode = protocol::VideoMode::kDetail;
  StillCatcher catcher;
  detail.frame_id = 5;
  EXPECT_FALSE(catcher.Offer(detail));  // not armed
  catcher.Arm();
  EXPECT_TRUE(catcher.armed());
  EXPECT_FALSE(catcher.Offer(detail));  // the frame shown when the capture was accepted
  detail.frame_id = 6;
  EXPECT_TRUE(catcher.Offer(detail));
  EXPECT_FALSE(catcher.armed());
  detail.frame_id = 7;
  EXPECT_FALSE(catcher.Offer(detail));

  StillCatcher fresh;  // armed before any detail: the first one is the still
  fresh.Arm();
  detail.frame_id = 1;  // an agent restart begins its ids again
  EXPECT_TRUE(fresh.Offer(detail));
}

TEST(VideoModelTest, DescribesTheCameraStatus) {
  protocol::CameraStatus s;
  s.connected = 1;
  s.adaptive = 1;
  s.overviews_per_detail = 6;
  s.interleave_limit = "detail rate";
  s.overview_fps = 10.84f;
  s.detail_fps = 1.04f;
  s.link_budget_bps = 20e6f;
  s.sent_bps = 1.67e6f;
  s.aoi_state = protocol::AoiState::kTracking;
  s.object_id = 3;
  s.object_distance_m = 1.5f;
  s.recording = 1;
  s.frames_recorded = 12;
  CameraStatusText t = DescribeCameraStatus(s);
  EXPECT_EQ(t.interleave.toStdString(), "N = 6 (adaptive, limit: detail rate)");
  EXPECT_EQ(t.rates.toStdString(), "overview 10.8 fps, detail 1.0 fps");
  EXPECT_EQ(t.link.toStdString(), "sent 1.67 of 20.0 Mbit/s");
  EXPECT_EQ(t.aoi.toStdString(), "AOI tracking (object 3 at 1.50 m)");
  EXPECT_EQ(t.recording.toStdString(), "REC 12 frames");
  EXPECT_TRUE(t.problem.isEmpty());

  s.adaptive = 0;
  s.overviews_per_detail = 4;
  s.aoi_state = protocol::AoiState::kOutOfView;
  s.recording = 0;
  s.record_errors = 2;
  s.frames_dropped = 5;
  s.connected = 0;
  s.last_error = "disk full";
  t = DescribeCameraStatus(s);
  EXPECT_EQ(t.interleave.toStdString(), "N = 4 (fixed)");
  EXPECT_EQ(t.link.toStdString(), "sent 1.67 of 20.0 Mbit/s, 5 frames dropped");
  EXPECT_EQ(t.aoi.toStdString(), "AOI out of view (object 3)");
  EXPECT_EQ(t.recording.toStdString(), "not recording (12 recorded), 2 errors");
  EXPECT_EQ(t.problem.toStdString(), "camera not connected; disk full");

  s.aoi_state = protocol::AoiState::kNone;
  EXPECT_EQ(DescribeCameraStatus(s).aoi.toStdString(), "AOI none");
}

TEST(VideoModelTest, SavesTheImageAsReceivedWithItsMetadata) {
  QTemporaryDir dir;
  ASSERT_TRUE(dir.isValid());
  protocol::VideoFrame f;
  f.frame_id = 42;
  f.capture_time_us = 12345678;
  f.mode = protocol::VideoMode::kDetail;
  f.width_px = 520;
  f.height_px = 400;
  f.channels = 3;
  f.pose_valid = 1;
  f.camera_position_m[0] = 1.25f;
  f.camera_position_m[1] = -2.5f;
  f.camera_position_m[2] = 1.0f;
  f.camera_orientation_wxyz[0] = 0.5f;
  f.camera_orientation_wxyz[3] = 0.5f;
  f.aoi_px[0] = 1200;
  f.object_id = 7;
  f.data = {0xff, 0xd8, 1, 2, 3, 0xff, 0xd9};
  const QDateTime received(QDate(2024, 5, 6), QTime(7, 8, 9, 123), Qt::UTC);
  QString error;
  const QString path = SaveStill(f, received, dir.path(), &error);
  ASSERT_FALSE(path.isEmpty()) << error.toStdString();
  EXPECT_TRUE(path.endsWith(QStringLiteral("still_12345678_42.jpg")));
  QFile image(path);
  ASSERT_TRUE(image.open(QIODevice::ReadOnly));
  const QByteArray bytes = image.readAll();
  EXPECT_EQ(std::vector<uint8_t>(bytes.begin(), bytes.end()), f.data);

  QFile sidecar(dir.filePath(QStringLiteral("still_12345678_42.json")));
  ASSERT_TRUE(sidecar.open(QIODevice::ReadOnly));
  const QJsonObject o = QJsonDocument::fromJson(sidecar.readAll()).object();
  EXPECT_EQ(o[QStringLiteral("frame_id")].toInt(), 42);
  EXPECT_EQ(o[QStringLiteral("capture_time_us")].toDouble(), 12345678.0);
  EXPECT_EQ(o[QStringLiteral("received")].toString().toStdString(), "2024-05-06T07:08:09.123Z");
  EXPECT_EQ(o[QStringLiteral("image")].toString().toStdString(), "still_12345678_42.jpg");
  EXPECT_EQ(o[QStringLiteral("mode")].toString().toStdString(), protocol::ToString(f.mode));
  EXPECT_TRUE(o[QStringLiteral("pose_valid")].toBool());
  const QJsonArray position = o[QStringLiteral("camera_position_m")].toArray();
  ASSERT_EQ(position.size(), 3);
  EXPECT_DOUBLE_EQ(position[0].toDouble(), 1.25);
  EXPECT_DOUBLE_EQ(position[1].toDouble(), -2.5);
  const QJsonArray orientation = o[QStringLiteral("camera_orientation_wxyz")].toArray();
  ASSERT_EQ(orientation.size(), 4);
  EXPECT_DOUBLE_EQ(orientation[3].toDouble(), 0.5);
  EXPECT_EQ(o[QStringLiteral("object_id")].toInt(), 7);

  EXPECT_TRUE(SaveStill(f, received, dir.filePath(QStringLiteral("missing")), &error).isEmpty());
  EXPECT_TRUE(error.contains(QStringLiteral("no such directory"))) << error.toStdString();
}

}  // namespace
}  // namespace kestrel::ocu::model
