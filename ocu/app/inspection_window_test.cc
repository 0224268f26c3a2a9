#include "ocu/app/inspection_window.h"

#include <gtest/gtest.h>

#include <QApplication>
#include <QBuffer>
#include <QComboBox>
#include <QPushButton>
#include <QTest>
#include <string>
#include <vector>

#include "shared/protocol/link_endpoint.h"
#include "shared/protocol/udp_socket.h"

namespace kestrel::ocu::app {
namespace {

using std::chrono::milliseconds;

protocol::EndpointOptions AgentEndpointOptions() {
  protocol::EndpointOptions o;
  o.direction = protocol::Direction::kAgentToOcu;
  return o;
}

// The camera side of an agent on a loopback socket: records every CameraCommand, answers it
// (refused with refusal when that is set), and sends the frames and statuses a test gives it.
// testing::FakeAgent has no camera.
class FakeCameraAgent {
 public:
  explicit FakeCameraAgent(const protocol::Key& key)
      : socket_("127.0.0.1", 0),
        endpoint_(
            AgentEndpointOptions(), key,
            [this](const protocol::PeerAddress& to, const std::vector<uint8_t>& d) {
              socket_.SendTo(to, d);
            },
            [](const std::string&) {}) {}

  bool ok() const { return socket_.ok(); }
  uint16_t port() const { return socket_.port(); }

  void Poll(Time now) {
    while (auto d = socket_.Receive())
      endpoint_.OnDatagram(d->from, d->data.data(), d->data.size(), now);
    for (protocol::ReceivedMessage& r : endpoint_.TakeReceived()) {
      const auto* c = std::get_if<protocol::CameraCommand>(&r.message);
      if (!c) continue;
      commands_.push_back(*c);
      protocol::CommandAck ack;
      if (!refusal.empty()) {
        ack.result = protocol::AckResult::kRefused;
        ack.reason = refusal;
      }
      endpoint_.Respond(r.from, c->command_id, ack, now);
    }
    endpoint_.Update(now);
  }

  void Broadcast(const protocol::Message& message, Time now) {
    for (const protocol::PeerAddress& peer : endpoint_.Peers()) {
      const protocol::PeerStatus* status = endpoint_.Status(peer);
      if (status && status->last_heard) endpoint_.Send(peer, message, now);
    }
  }

  const std::vector<protocol::CameraCommand>& commands() const { return commands_; }

  std::string refusal;

 private:
  protocol::UdpSocket socket_;
  protocol::LinkEndpoint endpoint_;
  std::vector<protocol::CameraCommand> commands_;
};

protocol::VideoFrame Frame(protocol::VideoMode mode, uint64_t frame_id, int width, int height) {
  QImage image(width, height, QImage::Format_RGB888);
  image.fill(QColor(120, 130, 140));
  QByteArray bytes;
  QBuffer buffer(&bytes);
  buffer.open(QIODevice::WriteOnly);
  EXPECT_TRUE(image.save(&buffer, "JPEG", 80));
  protocol::VideoFrame f;
  f.frame_id = frame_id;
  f.capture_time_us = frame_id * 100000;
  f.mode = mode;
  f.width_px = static_cast<uint16_t>(width);
  f.height_px = static_cast<uint16_t>(height);
  f.channels = 3;
  f.data.assign(bytes.begin(), bytes.end());
  return f;
}

protocol::VideoFrame Overview(uint64_t frame_id) {
  protocol::VideoFrame f = Frame(protocol::VideoMode::kOverview, frame_id, 480, 340);
  f.aoi_px[1] = 12;
  f.aoi_px[2] = 3840;
  f.aoi_px[3] = 2720;
  return f;
}

protocol::VideoFrame Detail(uint64_t frame_id, float x_m) {
  protocol::VideoFrame f = Frame(protocol::VideoMode::kDetail, frame_id, 520, 400);
  f.pose_valid = 1;
  f.camera_position_m[0] = x_m;
  f.camera_position_m[1] = 2.0f;
  f.camera_position_m[2] = 1.2f;
  return f;
}

protocol::CameraStatus Status() {
  protocol::CameraStatus s;
  s.connected = 1;
  s.adaptive = 1;
  s.overviews_per_detail = 6;
  s.interleave_limit = "detail rate";
  s.overview_fps = 10.8f;
  s.detail_fps = 1.04f;
  s.link_budget_bps = 20e6f;
  s.sent_bps = 1.67e6f;
  return s;
}

// The window on a LinkClient that talks to the fake over loopback, stepped on a manual clock.
class InspectionWindowTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(agent_.ok());
    link_.SetClock([this] { return now_; });
    model::VehicleLinkOptions options;
    options.agent = *protocol::PeerAddress::Parse("127.0.0.1", agent_.port());
    QString error;
    ASSERT_TRUE(link_.Connect(options, key_, &error)) << error.toStdString();
    link_.SetPollingEnabled(false);
    Run(Seconds(1.0));
    ASSERT_EQ(link_.linkState(), model::LinkClient::State::Up);
  }

  void Run(Duration d) {
    for (const Time end = now_ + d; now_ < end;) {
      now_ += milliseconds(10);
      agent_.Poll(now_);
      link_.Poll(now_);
    }
  }

  // Sends message and runs until the window has it.
  void Deliver(const protocol::Message& message) {
    agent_.Broadcast(message, now_);
    Run(Seconds(0.3));
  }

  // Clicks button and returns the command the agent received for it.
  protocol::CameraCommand Press(QPushButton* button) {
    const size_t before = agent_.commands().size();
    QTest::mouseClick(button, Qt::LeftButton);
    Run(Seconds(0.3));
    EXPECT_EQ(agent_.commands().size(), before + 1);
    return agent_.commands().empty() ? protocol::CameraCommand() : agent_.commands().back();
  }

  const protocol::Key key_ = protocol::GenerateKey();
  FakeCameraAgent agent_{key_};
  Time now_{0};
  model::LinkClient link_;
  InspectionWindow window_{&link_};
};

TEST_F(InspectionWindowTest, ButtonsSendTheirCameraCommands) {
  EXPECT_EQ(Press(window_.captureStillButton()).type, protocol::CameraCommandType::kCaptureStill);
  EXPECT_EQ(Press(window_.clearAoiButton()).type, protocol::CameraCommandType::kClearAoi);
  EXPECT_EQ(window_.recordButton()->text().toStdString(), "Start recording");
  EXPECT_EQ(Press(window_.recordButton()).type, protocol::CameraCommandType::kStartRecording);

  // The button follows the agent's state, not the click.
  protocol::CameraStatus recording = Status();
  recording.recording = 1;
  Deliver(recording);
  EXPECT_EQ(window_.recordButton()->text().toStdString(), "Stop recording");
  EXPECT_EQ(Press(window_.recordButton()).type, protocol::CameraCommandType::kStopRecording);

  ASSERT_EQ(window_.aoiSizeBox()->currentIndex(), InspectionWindow::kDefaultAoiSize);
  QTest::keyClick(window_.aoiSizeBox(), Qt::Key_Up);  // one preset narrower: zoom in
  Run(Seconds(0.3));
  ASSERT_FALSE(agent_.commands().empty());
  const protocol::CameraCommand size = agent_.commands().back();
  EXPECT_EQ(size.type, protocol::CameraCommandType::kSetAoiSize);
  EXPECT_EQ(size.size_px[0], 400);
  EXPECT_EQ(size.size_px[1], 320);
}

TEST_F(InspectionWindowTest, ShowsTheCameraStatus) {
  EXPECT_EQ(window_.statusText().toStdString(), "no camera status");
  protocol::CameraStatus s = Status();
  s.aoi_state = protocol::AoiState::kTracking;
  s.object_id = 2;
  s.object_distance_m = 1.5f;
  s.recording = 1;
  s.frames_recorded = 12;
  Deliver(s);
  EXPECT_EQ(window_.statusText().toStdString(),
            "N = 6 (adaptive, limit: detail rate) | overview 10.8 fps, detail 1.0 fps | sent 1.67 "
            "of 20.0 Mbit/s | AOI tracking (object 2 at 1.50 m) | REC 12 frames");

  s.adaptive = 0;
  s.overviews_per_detail = 3;
  s.aoi_state = protocol::AoiState::kOutOfView;
  s.connected = 0;
  Deliver(s);
  const std::string text = window_.statusText().toStdString();
  EXPECT_NE(text.find("N = 3 (fixed)"), std::string::npos) << text;
  EXPECT_NE(text.find("AOI out of view"), std::string::npos) << text;
  EXPECT_NE(text.find("camera not connected"), std::string::npos) << text;
}

TEST_F(InspectionWindowTest, ADragOnTheOverviewSelectsAndShowsTheAgentsAnswer) {
  window_.resize(1400, 900);
  window_.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window_));
  Deliver(Overview(1));
  Deliver(Detail(1, 1.0f));
  widgets::VideoView* overview = window_.overviewView();
  ASSERT_TRUE(overview->hasFrame());
  ASSERT_TRUE(window_.detailView()->hasFrame());
  ASSERT_EQ(overview->image().size(), QSize(480, 340));

  const QRectF box = overview->ImageRectInWidget();
  const QPoint from = (box.topLeft() + QPointF(0.2 * box.width(), 0.3 * box.height())).toPoint();
  const QPoint to = (box.topLeft() + QPointF(0.6 * box.width(), 0.7 * box.height())).toPoint();
  const QPointF from_px = overview->WidgetToImage(from) - QPointF(0.5, 0.5);
  const QPointF to_px = overview->WidgetToImage(to) - QPointF(0.5, 0.5);
  agent_.refusal = "no map points inside the rectangle";
  QTest::mousePress(overview, Qt::LeftButton, Qt::NoModifier, from);
  QTest::mouseMove(overview, to);
  QTest::mouseRelease(overview, Qt::LeftButton, Qt::NoModifier, to);
  Run(Seconds(0.3));
  ASSERT_EQ(agent_.commands().size(), 1u);
  const protocol::CameraCommand select = agent_.commands().back();
  EXPECT_EQ(select.type, protocol::CameraCommandType::kSelectAoi);
  EXPECT_NEAR(select.rect_px[0], from_px.x(), 1e-3);
  EXPECT_NEAR(select.rect_px[1], from_px.y(), 1e-3);
  EXPECT_NEAR(select.rect_px[2], to_px.x(), 1e-3);
  EXPECT_NEAR(select.rect_px[3], to_px.y(), 1e-3);
  EXPECT_TRUE(overview->notice().contains(QStringLiteral("no map points inside the rectangle")))
      << overview->notice().toStdString();
  EXPECT_FALSE(overview->pendingRect());

  agent_.refusal.clear();
  QTest::mousePress(overview, Qt::LeftButton, Qt::NoModifier, from);
  QTest::mouseMove(overview, to);
  QTest::mouseRelease(overview, Qt::LeftButton, Qt::NoModifier, to);
  Run(Seconds(0.3));
  ASSERT_EQ(agent_.commands().size(), 2u);
  EXPECT_FALSE(overview->pendingRect());
  protocol::CameraStatus tracking = Status();
  tracking.aoi_state = protocol::AoiState::kTracking;
  tracking.aoi_px[0] = 1200;
  tracking.aoi_px[1] = 812;
  tracking.aoi_px[2] = 600;
  tracking.aoi_px[3] = 480;
  Deliver(tracking);
  ASSERT_TRUE(overview->trackedAoi());
  EXPECT_EQ(*overview->trackedAoi(), QRectF(150, 100, 75, 60));

  // Another refused request's reason is shown over the video too.
  agent_.refusal = "no AOI selected";
  Press(window_.captureStillButton());
  EXPECT_TRUE(overview->notice().contains(QStringLiteral("no AOI selected")))
      << overview->notice().toStdString();
}

TEST_F(InspectionWindowTest, AnAcceptedCaptureFillsTheGallery) {
  Deliver(Detail(1, 1.0f));
  EXPECT_EQ(window_.gallery()->count(), 0);
  EXPECT_EQ(Press(window_.captureStillButton()).type, protocol::CameraCommandType::kCaptureStill);
  EXPECT_TRUE(window_.gallery()->awaitingStill());
  Deliver(Detail(2, 1.75f));
  ASSERT_EQ(window_.gallery()->count(), 1);
  const widgets::DetailGallery::Still& still = window_.gallery()->still(0);
  EXPECT_EQ(still.frame.frame_id, 2u);
  EXPECT_EQ(still.frame.capture_time_us, 200000u);
  EXPECT_FLOAT_EQ(still.frame.camera_position_m[0], 1.75f);
  EXPECT_TRUE(still.received.isValid());
  Deliver(Detail(3, 2.0f));
  EXPECT_EQ(window_.gallery()->count(), 1);
}

TEST_F(InspectionWindowTest, TheVideoGoesStaleWhenFramesStop) {
  Deliver(Overview(1));
  ASSERT_TRUE(window_.overviewView()->hasFrame());
  Run(Seconds(2.5));
  window_.overviewView()->RefreshTimedState();
  EXPECT_TRUE(window_.overviewView()->stale());
  Deliver(Overview(2));
  EXPECT_FALSE(window_.overviewView()->stale());
}

}  // namespace
}  // namespace kestrel::ocu::app

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
