#include "ocu/widgets/link_status.h"

#include <gtest/gtest.h>

#include <QApplication>

#include "ocu/testing/fake_agent.h"

namespace kestrel::ocu::widgets {
namespace {

using std::chrono::milliseconds;

// The status bar widget through a link's whole life, stepped on a manual clock.
TEST(LinkStatusTest, ShowsEveryStateAndTheLease) {
  const protocol::Key key = protocol::GenerateKey();
  testing::FakeAgent agent(testing::FakeAgentOptions(), key);
  ASSERT_TRUE(agent.ok());
  model::LinkClient link;
  Time now{0};
  link.SetClock([&now] { return now; });
  LinkStatus status(&link);
  EXPECT_EQ(status.stateText().toStdString(), "LINK DISCONNECTED");
  EXPECT_EQ(status.controlText().toStdString(), "NO CONTROL");

  model::VehicleLinkOptions options;
  options.agent = *protocol::PeerAddress::Parse("127.0.0.1", agent.port());
  QString error;
  ASSERT_TRUE(link.Connect(options, key, &error)) << error.toStdString();
  link.SetPollingEnabled(false);
  EXPECT_EQ(status.stateText().toStdString(), "LINK CONNECTING");
  auto run = [&](Duration d) {
    for (const Time end = now + d; now < end;) {
      now += milliseconds(10);
      agent.Poll(now);
      link.Poll(now);
    }
  };
  link.takeControl();
  run(Seconds(1.5));
  EXPECT_EQ(status.stateText().toStdString(), "LINK UP");
  EXPECT_EQ(status.controlText().toStdString(), "IN CONTROL");

  agent.SetSilent(true);
  run(Seconds(1.5));
  EXPECT_TRUE(status.stateText().startsWith(QStringLiteral("LINK LOST")))
      << status.stateText().toStdString();
  EXPECT_EQ(status.controlText().toStdString(), "NO CONTROL");

  agent.SetSilent(false);
  run(Seconds(0.3));
  // The statistics window that spans the silence counts as 100 % loss: DEGRADED until it rolls.
  EXPECT_TRUE(status.stateText().endsWith(QStringLiteral("(REGAINED)")))
      << status.stateText().toStdString();
  run(Seconds(1.2));
  EXPECT_EQ(status.stateText().toStdString(), "LINK UP (REGAINED)");
  EXPECT_EQ(status.controlText().toStdString(), "IN CONTROL");

  link.Disconnect();
  EXPECT_EQ(status.stateText().toStdString(), "LINK DISCONNECTED");
}

}  // namespace
}  // namespace kestrel::ocu::widgets

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
