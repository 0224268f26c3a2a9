#include "ocu/widgets/detail_gallery.h"

#include <gtest/gtest.h>

#include <QApplication>
#include <QBuffer>
#include <QFile>
#include <QJsonDocument>
#include <QJsonObject>
#include <QPushButton>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QTest>

namespace kestrel::ocu::widgets {
namespace {

constexpr int kCaptureStill = static_cast<int>(protocol::CameraCommandType::kCaptureStill);
constexpr int kSelectAoi = static_cast<int>(protocol::CameraCommandType::kSelectAoi);

// A stabilized detail as the agent streams it: 520 × 400 RGB, taken from a known pose.
protocol::VideoFrame Detail(uint64_t frame_id, float x_m) {
  QImage image(520, 400, QImage::Format_RGB888);
  image.fill(QColor(180, 90, 40));
  QByteArray bytes;
  QBuffer buffer(&bytes);
  buffer.open(QIODevice::WriteOnly);
  EXPECT_TRUE(image.save(&buffer, "PNG"));
  protocol::VideoFrame f;
  f.frame_id = frame_id;
  f.capture_time_us = 12345678 + frame_id * 1000000;
  f.mode = protocol::VideoMode::kDetail;
  f.encoding = protocol::VideoEncoding::kPng;
  f.width_px = 520;
  f.height_px = 400;
  f.channels = 3;
  f.pose_valid = 1;
  f.camera_position_m[0] = x_m;
  f.camera_position_m[1] = -2.5f;
  f.camera_position_m[2] = 1.0f;
  f.camera_orientation_wxyz[0] = 0.7071f;
  f.camera_orientation_wxyz[3] = 0.7071f;
  f.aoi_px[0] = 1136;
  f.aoi_px[1] = 748;
  f.aoi_px[2] = 728;
  f.aoi_px[3] = 608;
  f.object_id = 3;
  f.data.assign(bytes.begin(), bytes.end());
  return f;
}

const QDateTime kReceived(QDate(2024, 5, 6), QTime(7, 8, 9, 123), Qt::UTC);

TEST(DetailGalleryTest, TakesTheFirstDetailAfterAnAcceptedCapture) {
  DetailGallery gallery;
  QSignalSpy added(&gallery, &DetailGallery::stillAdded);
  gallery.onDetailFrame(Detail(10, 1.0f), kReceived);
  EXPECT_EQ(gallery.count(), 0);  // the stream alone adds nothing

  gallery.onCameraCommandAnswered(kSelectAoi, true, QString());
  EXPECT_FALSE(gallery.awaitingStill());
  gallery.onCameraCommandAnswered(kCaptureStill, true, QString());
  EXPECT_TRUE(gallery.awaitingStill());
  gallery.onDetailFrame(Detail(11, 1.25f), kReceived.addSecs(1));
  gallery.onDetailFrame(Detail(12, 1.5f), kReceived.addSecs(2));

  ASSERT_EQ(gallery.count(), 1);
  EXPECT_EQ(added.count(), 1);
  EXPECT_FALSE(gallery.awaitingStill());
  const DetailGallery::Still& still = gallery.still(0);
  EXPECT_EQ(still.frame.frame_id, 11u);
  EXPECT_EQ(still.frame.capture_time_us, 23345678u);
  EXPECT_FLOAT_EQ(still.frame.camera_position_m[0], 1.25f);
  EXPECT_FLOAT_EQ(still.frame.camera_orientation_wxyz[3], 0.7071f);
  EXPECT_EQ(still.received, kReceived.addSecs(1));
  EXPECT_EQ(still.image.size(), QSize(520, 400));
  EXPECT_EQ(gallery.selectedIndex(), 0);
  const QString metadata = gallery.selectedMetadataText();
  EXPECT_TRUE(metadata.contains(QStringLiteral("frame 11"))) << metadata.toStdString();
  EXPECT_TRUE(metadata.contains(QStringLiteral("t = 23.346 s"))) << metadata.toStdString();
  EXPECT_TRUE(metadata.contains(QStringLiteral("(1.25, -2.50, 1.00) m"))) << metadata.toStdString();
  EXPECT_TRUE(metadata.contains(QStringLiteral("q = (0.7071, 0.0000, 0.0000, 0.7071)")))
      << metadata.toStdString();
}

TEST(DetailGalleryTest, ARefusedCaptureTakesNothingAndSaysWhy) {
  DetailGallery gallery;
  gallery.onCameraCommandAnswered(kCaptureStill, false, QStringLiteral("refused: no AOI"));
  gallery.onDetailFrame(Detail(1, 1.0f), kReceived);
  EXPECT_EQ(gallery.count(), 0);
  EXPECT_TRUE(gallery.message().contains(QStringLiteral("refused: no AOI")))
      << gallery.message().toStdString();
}

TEST(DetailGalleryTest, AddsTheCurrentDetailOnDemand) {
  DetailGallery gallery;
  QTest::mouseClick(gallery.addCurrentButton(), Qt::LeftButton);
  EXPECT_EQ(gallery.count(), 0);
  gallery.onDetailFrame(Detail(4, 1.0f), kReceived);
  gallery.onDetailFrame(Detail(5, 2.0f), kReceived.addSecs(1));
  QTest::mouseClick(gallery.addCurrentButton(), Qt::LeftButton);
  ASSERT_EQ(gallery.count(), 1);
  EXPECT_EQ(gallery.still(0).frame.frame_id, 5u);
  EXPECT_FLOAT_EQ(gallery.still(0).frame.camera_position_m[0], 2.0f);
}

TEST(DetailGalleryTest, SelectingAStillShowsItsMetadata) {
  DetailGallery gallery;
  gallery.addStill(Detail(1, 1.0f), kReceived);
  gallery.addStill(Detail(2, 3.0f), kReceived.addSecs(5));
  EXPECT_EQ(gallery.selectedIndex(), 1);  // the newest
  EXPECT_TRUE(gallery.selectedMetadataText().contains(QStringLiteral("(3.00, -2.50, 1.00) m")));
  gallery.Select(0);
  EXPECT_TRUE(gallery.selectedMetadataText().contains(QStringLiteral("(1.00, -2.50, 1.00) m")));
  EXPECT_TRUE(gallery.saveButton()->isEnabled());
}

TEST(DetailGalleryTest, SavesTheSelectedStillWithASidecar) {
  QTemporaryDir dir;
  ASSERT_TRUE(dir.isValid());
  DetailGallery gallery;
  QString error;
  EXPECT_TRUE(gallery.SaveSelected(dir.path(), &error).isEmpty());  // nothing selected
  const protocol::VideoFrame frame = Detail(7, 1.0f);
  gallery.addStill(frame, kReceived);
  const QString path = gallery.SaveSelected(dir.path(), &error);
  ASSERT_FALSE(path.isEmpty()) << error.toStdString();
  EXPECT_TRUE(path.endsWith(QStringLiteral(".png")));
  QFile image(path);
  ASSERT_TRUE(image.open(QIODevice::ReadOnly));
  EXPECT_EQ(image.size(), static_cast<qint64>(frame.data.size()));
  QString sidecar_path = path;
  sidecar_path.replace(QStringLiteral(".png"), QStringLiteral(".json"));
  QFile sidecar(sidecar_path);
  ASSERT_TRUE(sidecar.open(QIODevice::ReadOnly));
  const QJsonObject o = QJsonDocument::fromJson(sidecar.readAll()).object();
  EXPECT_EQ(o[QStringLiteral("frame_id")].toInt(), 7);
  EXPECT_EQ(o[QStringLiteral("object_id")].toInt(), 3);
}

TEST(DetailGalleryTest, AnUndecodableFrameIsNotAdded) {
  DetailGallery gallery;
  protocol::VideoFrame broken = Detail(9, 1.0f);
  broken.data.resize(16);
  gallery.addStill(broken, kReceived);
  EXPECT_EQ(gallery.count(), 0);
  EXPECT_TRUE(gallery.message().contains(QStringLiteral("cannot decode")));
}

}  // namespace
}  // namespace kestrel::ocu::widgets

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
