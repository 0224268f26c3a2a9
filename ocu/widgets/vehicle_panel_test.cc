#include "ocu/widgets/vehicle_panel.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ocu/testing/fake_agent.h"

namespace kestrel::ocu::widgets {
namespace {

using std::chrono::milliseconds;

protocol::Telemetry Flying() {
  protocol::Telemetry t;
  t.position_m[2] = 4.5f;
  t.attitude_rad[0] = static_cast<float>(2.0 * M_PI / 180);
  t.attitude_rad[1] = static_cast<float>(-3.0 * M_PI / 180);
  t.attitude_rad[2] = static_cast<float>(90.0 * M_PI / 180);
  t.altitude_m = 1.3f;
  return t;
}

// Upstairs in the multifloor world: the panel names the slab below and the roof above, and says
// when a level is not known.
TEST(VehiclePanelTest, ShowsTheAttitudeAndTheLevelsAroundTheVehicle) {
  model::VehicleStateModel vehicle;
  VehiclePanel panel(&vehicle);
  EXPECT_EQ(panel.altitudeText().toStdString(), "-");
  EXPECT_EQ(panel.linkText().toStdString(), "");  // no link given: no link row
  vehicle.setTelemetry(Flying());
  EXPECT_EQ(panel.attitudeText().simplified().toStdString(), "2.0 -3.0 90.0");
  EXPECT_EQ(panel.altitudeText().toStdString(), "1.30  (z 4.50; ground ?, ceiling ?)");
  protocol::LocalizationStatus l;
  l.ground_level_m = 3.2f;
  l.ceiling_level_m = 6.2f;
  vehicle.setLocalization(l);
  EXPECT_EQ(panel.altitudeText().toStdString(), "1.30  (z 4.50; ground 3.20, ceiling 6.20)");
  l.ceiling_level_m = NAN;  // no ceiling seen above this spot
  vehicle.setLocalization(l);
  EXPECT_EQ(panel.altitudeText().toStdString(), "1.30  (z 4.50; ground 3.20, ceiling ?)");
}

// The link row follows the link: its state, round trip, loss and rate, red when lost.
TEST(VehiclePanelTest, ShowsTheLinksQuality) {
  const protocol::Key key = protocol::GenerateKey();
  testing::FakeAgent agent(testing::FakeAgentOptions(), key);
  ASSERT_TRUE(agent.ok());
  model::LinkClient link;
  Time now{0};
  link.SetClock([&now] { return now; });
  model::VehicleStateModel vehicle;
  VehiclePanel panel(&vehicle, &link);
  EXPECT_TRUE(panel.linkText().startsWith(QStringLiteral("DISCONNECTED")))
      << panel.linkText().toStdString();
  model::VehicleLinkOptions options;
  options.agent = *protocol::PeerAddress::Parse("127.0.0.1", agent.port());
  QString error;
  ASSERT_TRUE(link.Connect(options, key, &error)) << error.toStdString();
  link.SetPollingEnabled(false);
  auto run = [&](Duration d) {
    for (const Time end = now + d; now < end;) {
      now += milliseconds(10);
      agent.Poll(now);
      link.Poll(now);
    }
  };
  run(Seconds(1.5));
  EXPECT_TRUE(panel.linkText().startsWith(QStringLiteral("UP "))) << panel.linkText().toStdString();
  EXPECT_TRUE(panel.linkText().contains(QStringLiteral(" 0 % lost")))
      << panel.linkText().toStdString();
  agent.SetSilent(true);
  run(Seconds(1.5));
  EXPECT_TRUE(panel.linkText().startsWith(QStringLiteral("LOST")))
      << panel.linkText().toStdString();
  EXPECT_TRUE(panel.linkText().contains(QStringLiteral("100 % lost")))
      << panel.linkText().toStdString();
  link.Disconnect();
}

}  // namespace
}  // namespace kestrel::ocu::widgets
