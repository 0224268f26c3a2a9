#include "ocu/widgets/video_view.h"

#include <gtest/gtest.h>

#include <QApplication>
#include <QBuffer>
#include <QSignalSpy>
#include <QTest>
#include <QTouchDevice>

namespace kestrel::ocu::widgets {
namespace {

// An overview as the agent sends it: the paper's 480 × 340 readout, JPEG, one gray level.
protocol::VideoFrame JpegOverview(int gray = 200, uint64_t frame_id = 1) {
  QImage image(480, 340, QImage::Format_Grayscale8);
  image.fill(gray);
  QByteArray bytes;
  QBuffer buffer(&bytes);
  buffer.open(QIODevice::WriteOnly);
  EXPECT_TRUE(image.save(&buffer, "JPEG", 80));
  protocol::VideoFrame f;
  f.frame_id = frame_id;
  f.mode = protocol::VideoMode::kOverview;
  f.encoding = protocol::VideoEncoding::kJpeg;
  f.width_px = 480;
  f.height_px = 340;
  f.channels = 1;
  f.aoi_px[1] = 12;
  f.aoi_px[2] = 3840;
  f.aoi_px[3] = 2720;
  f.binning[0] = f.binning[1] = 4;
  f.data.assign(bytes.begin(), bytes.end());
  return f;
}

// Qt owns the device and deletes it with the application.
QTouchDevice* TouchScreen() {
  static QTouchDevice* const device = QTest::createTouchDevice();
  return device;
}

// A shown overview view on a manual clock; the window is exposed so touch events reach it.
class VideoViewTest : public ::testing::Test {
 protected:
  void Show(int width, int height) {
    view_.SetClock([this] { return now_; });
    view_.SetSelectionEnabled(true);
    view_.resize(width, height);
    view_.SetFrame(JpegOverview());
    view_.show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(&view_));
  }

  // Returns the only rectangle aoiSelected sent.
  static QRectF OnlySelection(const QSignalSpy& spy) {
    EXPECT_EQ(spy.count(), 1);
    return spy.isEmpty() ? QRectF() : spy.first().first().toRectF();
  }

  static void ExpectRect(const QRectF& r, double x0, double y0, double x1, double y1) {
    EXPECT_NEAR(r.left(), x0, 1e-9);
    EXPECT_NEAR(r.top(), y0, 1e-9);
    EXPECT_NEAR(r.right(), x1, 1e-9);
    EXPECT_NEAR(r.bottom(), y1, 1e-9);
  }

  void Drag(QPoint from, QPoint to) {
    QTest::mousePress(&view_, Qt::LeftButton, Qt::NoModifier, from);
    QTest::mouseMove(&view_, (from + to) / 2);
    QTest::mouseMove(&view_, to);
    QTest::mouseRelease(&view_, Qt::LeftButton, Qt::NoModifier, to);
  }

  QWidget* Target() { return &view_; }

  Time now_{0};
  VideoView view_;
};

TEST_F(VideoViewTest, DecodesTheJpegAndLetterboxesIt) {
  Show(960, 1000);
  ASSERT_EQ(view_.image().size(), QSize(480, 340));
  EXPECT_EQ(view_.ImageRectInWidget(), QRectF(0, 160, 960, 680));
  const QImage shot = view_.grab().toImage().convertToFormat(QImage::Format_RGB32);
  ASSERT_EQ(shot.size(), QSize(960, 1000));
  EXPECT_EQ(shot.pixel(480, 80), qRgb(0, 0, 0));  // the bar above
  EXPECT_NEAR(qGray(shot.pixel(480, 500)), 200, 3);
  EXPECT_EQ(shot.pixel(480, 920), qRgb(0, 0, 0));  // the bar below
}

TEST_F(VideoViewTest, MouseDragSelectsOverviewPixelsInALetterbox) {
  Show(960, 1000);  // 2 widget px per image px, image from y = 160
  QSignalSpy spy(&view_, &VideoView::aoiSelected);
  Drag(QPoint(200, 360), QPoint(500, 560));
  // Image (100, 100)-(250, 200); overview pixels put centres at integers.
  ExpectRect(OnlySelection(spy), 99.5, 99.5, 249.5, 199.5);
  ASSERT_TRUE(view_.pendingRect());
  ExpectRect(*view_.pendingRect(), 100, 100, 250, 200);
  EXPECT_FALSE(view_.drawingRect());
}

TEST_F(VideoViewTest, MouseDragSelectsOverviewPixelsInAPillarbox) {
  Show(1000, 340);  // 1 widget px per image px, image from x = 260
  QSignalSpy spy(&view_, &VideoView::aoiSelected);
  Drag(QPoint(460, 150), QPoint(360, 50));  // drawn up and left: the same rectangle
  ExpectRect(OnlySelection(spy), 99.5, 49.5, 199.5, 149.5);
}

TEST_F(VideoViewTest, DragIsClippedToTheImage) {
  Show(1000, 340);
  QSignalSpy spy(&view_, &VideoView::aoiSelected);
  Drag(QPoint(700, 300), QPoint(990, 339));  // ends in the right bar
  ExpectRect(OnlySelection(spy), 439.5, 299.5, 479.5, 338.5);
}

TEST_F(VideoViewTest, AClickOrAPressInTheBarDoesNotSelect) {
  Show(960, 1000);
  QSignalSpy spy(&view_, &VideoView::aoiSelected);
  QTest::mouseClick(&view_, Qt::LeftButton, Qt::NoModifier, QPoint(400, 400));
  Drag(QPoint(400, 400), QPoint(403, 402));  // a jitter of a few pixels
  Drag(QPoint(400, 400), QPoint(600, 403));  // a sliver
  Drag(QPoint(400, 100), QPoint(600, 400));  // begun in the bar above the image
  EXPECT_EQ(spy.count(), 0);
  EXPECT_FALSE(view_.pendingRect());
}

TEST_F(VideoViewTest, OneFingerDragSelects) {
  Show(960, 1000);
  QSignalSpy spy(&view_, &VideoView::aoiSelected);
  QTouchDevice* device = TouchScreen();
  QTest::touchEvent(&view_, device).press(0, QPoint(100, 260), Target());
  QTest::touchEvent(&view_, device).move(0, QPoint(200, 300), Target());
  QTest::touchEvent(&view_, device).move(0, QPoint(300, 460), Target());
  QTest::touchEvent(&view_, device).release(0, QPoint(300, 460), Target());
  ExpectRect(OnlySelection(spy), 49.5, 49.5, 149.5, 149.5);
}

TEST_F(VideoViewTest, TwoFingersSpanTheRectangle) {
  Show(960, 1000);
  QSignalSpy spy(&view_, &VideoView::aoiSelected);
  QTouchDevice* device = TouchScreen();
  QTest::touchEvent(&view_, device)
      .press(0, QPoint(300, 400), Target())
      .press(1, QPoint(320, 420), Target());
  QTest::touchEvent(&view_, device)
      .move(0, QPoint(200, 360), Target())
      .move(1, QPoint(600, 760), Target());
  EXPECT_EQ(spy.count(), 0);  // still spreading
  ASSERT_TRUE(view_.drawingRect());
  ExpectRect(*view_.drawingRect(), 100, 100, 300, 300);
  QTest::touchEvent(&view_, device)
      .release(0, QPoint(200, 360), Target())
      .release(1, QPoint(600, 760), Target());
  ExpectRect(OnlySelection(spy), 99.5, 99.5, 299.5, 299.5);
}

TEST_F(VideoViewTest, ATapDoesNotSelect) {
  Show(960, 1000);
  QSignalSpy spy(&view_, &VideoView::aoiSelected);
  QTouchDevice* device = TouchScreen();
  QTest::touchEvent(&view_, device).press(0, QPoint(400, 400), Target());
  QTest::touchEvent(&view_, device).release(0, QPoint(402, 401), Target());
  EXPECT_EQ(spy.count(), 0);
}

TEST_F(VideoViewTest, ShowsARefusalsReasonForSomeSeconds) {
  Show(960, 1000);
  Drag(QPoint(200, 360), QPoint(500, 560));
  ASSERT_TRUE(view_.pendingRect());
  view_.AnswerSelection(false, QStringLiteral("no map points inside the rectangle"));
  EXPECT_FALSE(view_.pendingRect());
  EXPECT_TRUE(view_.notice().contains(QStringLiteral("no map points inside the rectangle")))
      << view_.notice().toStdString();
  now_ += Seconds(VideoView::kNoticeSeconds - 0.5);
  view_.RefreshTimedState();
  EXPECT_FALSE(view_.notice().isEmpty());
  now_ += Seconds(1.0);
  view_.RefreshTimedState();
  EXPECT_TRUE(view_.notice().isEmpty());
}

TEST_F(VideoViewTest, AnAcceptedSelectionBecomesTheTrackedAoi) {
  Show(960, 1000);
  Drag(QPoint(200, 360), QPoint(500, 560));
  view_.AnswerSelection(true, QString());
  EXPECT_FALSE(view_.pendingRect());
  EXPECT_TRUE(view_.notice().isEmpty());

  protocol::CameraStatus status;
  status.aoi_state = protocol::AoiState::kTracking;
  status.aoi_px[0] = 1200;  // sensor pixels: overview (150, 100), 75 × 60
  status.aoi_px[1] = 812;
  status.aoi_px[2] = 600;
  status.aoi_px[3] = 480;
  view_.SetCameraStatus(status);
  ASSERT_TRUE(view_.trackedAoi());
  EXPECT_EQ(*view_.trackedAoi(), QRectF(150, 100, 75, 60));
  // Drawn at widget (300, 360)-(450, 480): its top edge in the tracked colour.
  const QImage shot = view_.grab().toImage().convertToFormat(QImage::Format_RGB32);
  bool edge_found = false;
  for (int y = 358; y <= 362; ++y) edge_found |= shot.pixel(375, y) == VideoView::kTrackedColor;
  EXPECT_TRUE(edge_found);
  EXPECT_NE(shot.pixel(375, 420), VideoView::kTrackedColor);  // inside: the video

  status.aoi_state = protocol::AoiState::kNone;
  view_.SetCameraStatus(status);
  EXPECT_FALSE(view_.trackedAoi());
}

TEST_F(VideoViewTest, GoesStaleTwoSecondsAfterTheLastFrame) {
  VideoView empty;
  EXPECT_FALSE(empty.hasFrame());
  Show(960, 1000);
  now_ += Seconds(1.5);
  view_.RefreshTimedState();
  EXPECT_FALSE(view_.stale());
  now_ += Seconds(1.0);
  view_.RefreshTimedState();
  EXPECT_TRUE(view_.stale());
  view_.SetFrame(JpegOverview(100, 2));
  EXPECT_FALSE(view_.stale());
  EXPECT_EQ(view_.frame()->frame_id, 2u);
}

TEST_F(VideoViewTest, AnUndecodableFrameIsShownAsSuchAndCannotBeSelectedOn) {
  Show(960, 1000);
  protocol::VideoFrame broken = JpegOverview();
  broken.data.resize(20);
  view_.SetFrame(broken);
  EXPECT_TRUE(view_.hasFrame());
  EXPECT_TRUE(view_.image().isNull());
  QSignalSpy spy(&view_, &VideoView::aoiSelected);
  Drag(QPoint(200, 360), QPoint(500, 560));
  EXPECT_EQ(spy.count(), 0);
}

// Auto levels stretch a dim frame to the full range for display, and leave the frame itself.
TEST(VideoViewLevelsTest, ADimFrameIsStretchedForDisplayOnly) {
  QImage dim(64, 48, QImage::Format_Grayscale8);  // gray levels 10..29
  for (int y = 0; y < dim.height(); ++y) {
    uchar* row = dim.scanLine(y);
    for (int x = 0; x < dim.width(); ++x) row[x] = static_cast<uchar>(10 + (x * 20) / dim.width());
  }
  const QImage stretched = VideoView::StretchLevels(dim);
  int lo = 255, hi = 0;
  for (int y = 0; y < stretched.height(); ++y) {
    for (int x = 0; x < stretched.width(); ++x) {
      lo = std::min(lo, qGray(stretched.pixel(x, y)));
      hi = std::max(hi, qGray(stretched.pixel(x, y)));
    }
  }
  EXPECT_LE(lo, 16);
  EXPECT_GE(hi, 240);
  // Uniform: nothing to stretch, returned as it is.
  QImage flat(32, 32, QImage::Format_Grayscale8);
  flat.fill(40);
  EXPECT_EQ(VideoView::StretchLevels(flat), flat);
}

}  // namespace
}  // namespace kestrel::ocu::widgets

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
