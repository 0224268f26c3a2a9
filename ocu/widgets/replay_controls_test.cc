#include "ocu/widgets/replay_controls.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <QApplication>
#include <QComboBox>
#include <QLabel>
#include <QPushButton>
#include <QSlider>
#include <filesystem>

#include "ocu/model/link_client.h"
#include "shared/testing/sample_messages.h"

namespace kestrel::ocu::widgets {
namespace {

using std::chrono::milliseconds;

// Two seconds of 20 Hz telemetry whose time_us counts the records.
std::string WriteSession() {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("kestrel_replay_controls_" + std::to_string(::getpid()) + ".ksession"))
                               .string();
  model::SessionWriter writer;
  EXPECT_TRUE(writer.Open(path, model::SessionHeader())) << writer.error();
  for (int i = 0; i <= 40; ++i) {
    protocol::Telemetry t = kestrel::testing::SampleTelemetry();
    t.time_us = static_cast<uint64_t>(i);
    EXPECT_TRUE(writer.Append(milliseconds(50 * i), t));
  }
  EXPECT_TRUE(writer.Close());
  return path;
}

TEST(ReplayControlsTest, PlaysPausesSeeksAndSetsTheSpeed) {
  const std::string path = WriteSession();
  const protocol::Key key = protocol::GenerateKey();
  auto replay = std::make_unique<model::ReplayAgent>(path, model::ReplayAgentOptions(), key);
  ASSERT_TRUE(replay->ok()) << replay->error();
  const uint16_t port = replay->port();
  Time now{0};
  ReplayControls controls(std::move(replay), QString::fromStdString(path));
  controls.SetClock([&now] { return now; });
  controls.SetPollingEnabled(false);
  auto* play = controls.findChild<QPushButton*>(QStringLiteral("replayPlay"));
  auto* slider = controls.findChild<QSlider*>(QStringLiteral("replayPosition"));
  auto* speed = controls.findChild<QComboBox*>(QStringLiteral("replaySpeed"));
  auto* time = controls.findChild<QLabel*>(QStringLiteral("replayTime"));
  auto* file = controls.findChild<QLabel*>(QStringLiteral("replayFile"));
  ASSERT_TRUE(play && slider && speed && time && file);
  EXPECT_EQ(file->text().toStdString(), std::filesystem::path(path).filename().string());
  EXPECT_EQ(slider->maximum(), 2000);
  EXPECT_EQ(time->text().toStdString(), "00:00.0 / 00:02.0");
  EXPECT_EQ(play->text().toStdString(), "Play");

  model::LinkClient client;
  client.SetClock([&now] { return now; });
  model::VehicleLinkOptions options;
  options.agent = *protocol::PeerAddress::Parse("127.0.0.1", port);
  QString error;
  ASSERT_TRUE(client.Connect(options, key, &error)) << error.toStdString();
  client.SetPollingEnabled(false);
  auto run = [&](Duration d) {
    for (const Time end = now + d; now < end;) {
      now += milliseconds(10);
      controls.Poll();
      client.Poll(now);
    }
  };
  run(Seconds(0.5));
  ASSERT_EQ(client.linkState(), model::LinkClient::State::Up);

  play->click();
  EXPECT_EQ(play->text().toStdString(), "Pause");
  run(Seconds(1));
  EXPECT_EQ(slider->value(), 1000);
  EXPECT_EQ(time->text().toStdString(), "00:01.0 / 00:02.0");
  EXPECT_EQ(client.telemetry()->time_us, 20u);
  play->click();
  EXPECT_EQ(play->text().toStdString(), "Play");
  EXPECT_FALSE(controls.replay()->playing());

  slider->setValue(1520);  // the operator moves the slider
  EXPECT_EQ(controls.replay()->position(), milliseconds(1520));
  run(milliseconds(10));
  EXPECT_EQ(client.telemetry()->time_us, 30u);
  EXPECT_EQ(time->text().toStdString(), "00:01.5 / 00:02.0");
  slider->setValue(300);
  run(milliseconds(10));
  EXPECT_EQ(client.telemetry()->time_us, 6u);

  speed->setCurrentIndex(speed->findData(4.0));
  EXPECT_DOUBLE_EQ(controls.replay()->speed(), 4.0);
  play->click();
  run(Seconds(0.25));
  EXPECT_EQ(slider->value(), 1300);
  EXPECT_EQ(client.telemetry()->time_us, 26u);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace kestrel::ocu::widgets

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
