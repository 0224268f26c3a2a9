#include "ocu/model/link_client.h"

#include <gtest/gtest.h>

#include <QCoreApplication>
#include <QSignalSpy>

#include "ocu/model/vehicle_state_model.h"
#include "ocu/testing/fake_agent.h"

namespace kestrel::ocu::model {
namespace {

using State = LinkClient::State;
using std::chrono::milliseconds;

// A LinkClient and a FakeAgent stepped together on a manual clock.
class LinkClientTest : public ::testing::Test {
 protected:
  void SetUp() override { key_ = protocol::GenerateKey(); }

  void Start(testing::FakeAgentOptions agent_options = testing::FakeAgentOptions()) {
    agent_ = std::make_unique<testing::FakeAgent>(agent_options, key_);
    ASSERT_TRUE(agent_->ok());
    client_.SetClock([this] { return now_; });
    VehicleLinkOptions options;
    options.agent = *protocol::PeerAddress::Parse("127.0.0.1", agent_->port());
    QString error;
    ASSERT_TRUE(client_.Connect(options, key_, &error)) << error.toStdString();
    client_.SetPollingEnabled(false);  // the test steps time itself
  }

  // Advances both sides by duration in 10 ms steps.
  void Run(Duration duration) {
    const Time end = now_ + duration;
    while (now_ < end) {
      now_ += milliseconds(10);
      agent_->Poll(now_);
      client_.Poll(now_);
    }
  }

  protocol::Key key_;
  Time now_{0};
  std::unique_ptr<testing::FakeAgent> agent_;
  LinkClient client_;
};

TEST_F(LinkClientTest, StartsDisconnected) {
  LinkClient idle;
  EXPECT_EQ(idle.linkState(), State::Disconnected);
  EXPECT_EQ(idle.linkStateText(), "DISCONNECTED");
  EXPECT_FALSE(idle.hasControl());
  EXPECT_FALSE(idle.telemetry());
  idle.takeControl();  // harmless without a link
}

TEST_F(LinkClientTest, PropertiesFollowTheLink) {
  QSignalSpy state(&client_, &LinkClient::linkStateChanged);
  Start();
  QSignalSpy telemetry(&client_, &LinkClient::telemetryChanged);
  QSignalSpy scan(&client_, &LinkClient::scanChanged);
  QSignalSpy rx(&client_, &LinkClient::rxBytesPerSecondChanged);
  QSignalSpy rtt(&client_, &LinkClient::rttMsChanged);
  EXPECT_EQ(client_.linkState(), State::Connecting);
  Run(Seconds(2.5));
  EXPECT_EQ(client_.linkState(), State::Up);
  EXPECT_EQ(client_.property("linkStateText").toString(), "UP");
  ASSERT_GE(state.count(), 2);
  EXPECT_EQ(state.at(0).at(0).value<State>(), State::Connecting);
  EXPECT_EQ(state.last().at(0).value<State>(), State::Up);
  // 20 Hz telemetry and 10 Hz scans from the fake for about 2.5 s.
  EXPECT_NEAR(telemetry.count(), 50, 3);
  EXPECT_NEAR(scan.count(), 25, 2);
  ASSERT_TRUE(client_.scan());
  EXPECT_EQ(client_.scan()->ranges_mm.size(), 1081u);
  EXPECT_GT(rx.count(), 0);
  EXPECT_GT(client_.rxBytesPerSecond(), 10000.0);  // scans alone are 2 kB at 10 Hz
  EXPECT_GT(client_.txBytesPerSecond(), 0.0);
  EXPECT_GT(rtt.count(), 0);
  EXPECT_GT(client_.rttMs(), 0.0);
  EXPECT_DOUBLE_EQ(client_.lossPercent(), 0.0);
  EXPECT_EQ(client_.agentAddress().toStdString(), "127.0.0.1:" + std::to_string(agent_->port()));
}

TEST_F(LinkClientTest, AutoTakeControlOnceTheLinkIsUp) {
  client_.SetAutoTakeControl(true);
  Start();
  QSignalSpy control(&client_, &LinkClient::hasControlChanged);
  Run(Seconds(1));
  EXPECT_TRUE(client_.hasControl());
  ASSERT_EQ(control.count(), 1);
  EXPECT_TRUE(control.at(0).at(0).toBool());
  int take_control = 0;
  for (const auto& c : agent_->commands())
    take_control += c.type == protocol::CommandType::kTakeControl;
  EXPECT_EQ(take_control, 1);
}

TEST_F(LinkClientTest, LostAndRegained) {
  Start();
  client_.takeControl();
  Run(Seconds(1));
  ASSERT_TRUE(client_.hasControl());
  QSignalSpy lost(&client_, &LinkClient::linkLost);
  QSignalSpy regained(&client_, &LinkClient::linkRegained);
  agent_->SetSilent(true);
  Run(Seconds(0.5));
  EXPECT_EQ(client_.linkState(), State::Degraded);
  EXPECT_EQ(lost.count(), 0);
  Run(Seconds(1));
  EXPECT_EQ(client_.linkState(), State::Lost);
  EXPECT_EQ(lost.count(), 1);
  EXPECT_FALSE(client_.hasControl());  // a lease seen over a lost link is not trusted
  Run(Seconds(2));
  EXPECT_EQ(lost.count(), 1);  // once per loss, not per poll
  EXPECT_EQ(regained.count(), 0);
  agent_->SetSilent(false);
  Run(Seconds(0.5));
  EXPECT_EQ(regained.count(), 1);
  EXPECT_NE(client_.linkState(), State::Lost);
  EXPECT_TRUE(client_.hasControl());  // the fake kept the lease
}

TEST_F(LinkClientTest, EventsAreEmittedOnce) {
  Start();
  Run(Seconds(1));
  QSignalSpy events(&client_, &LinkClient::eventReceived);
  agent_->SendEvent(protocol::Severity::kWarning, "wall close ahead", now_);
  agent_->SendEvent(protocol::Severity::kCritical, "battery critical", now_);
  Run(Seconds(1));
  ASSERT_EQ(events.count(), 2);
  EXPECT_EQ(events.at(0).at(0).toInt(), static_cast<int>(protocol::Severity::kWarning));
  EXPECT_EQ(events.at(0).at(1).toString(), "wall close ahead");
  EXPECT_EQ(events.at(1).at(1).toString(), "battery critical");
}

TEST_F(LinkClientTest, RefusedCommandsAreReported) {
  Start();
  Run(Seconds(1));
  QSignalSpy rejected(&client_, &LinkClient::commandRejected);
  client_.sendVelocity(0.5, 0, 0, 0);  // no lease yet
  Run(Seconds(0.2));
  ASSERT_EQ(rejected.count(), 1);
  EXPECT_EQ(rejected.at(0).at(0).toString(), "velocity");
  EXPECT_EQ(rejected.at(0).at(1).toString(), "refused: this OCU does not hold control");

  client_.takeControl();
  Run(Seconds(0.2));
  client_.sendVelocity(0.5, 0, 0, 0);
  client_.hold();
  client_.land();
  Run(Seconds(0.2));
  EXPECT_EQ(rejected.count(), 1);
  EXPECT_EQ(agent_->mode(), protocol::FlightMode::kLanding);
}

TEST_F(LinkClientTest, VehicleStateModelFollowsTelemetry) {
  VehicleStateModel vehicle(&client_);
  QSignalSpy changed(&vehicle, &VehicleStateModel::stateChanged);
  EXPECT_FALSE(vehicle.valid());
  EXPECT_EQ(vehicle.mode(), "unknown");
  Start();
  client_.takeControl();
  Run(Seconds(0.5));
  client_.sendVelocity(0.0, 0.4, 0, 0);  // left, heading +x: world +y
  Run(Seconds(0.2));
  EXPECT_GT(changed.count(), 5);
  EXPECT_TRUE(vehicle.valid());
  EXPECT_NEAR(vehicle.xM(), 2.0, 1e-3);
  EXPECT_GT(vehicle.yM(), 2.0);
  EXPECT_NEAR(vehicle.altitudeM(), 1.0, 1e-6);
  EXPECT_EQ(vehicle.mode(), "velocity");
  EXPECT_NEAR(vehicle.vyMps(), 0.4, 1e-6);
  EXPECT_NEAR(vehicle.batteryPercent(), 87.0, 1e-6);
  const auto [forward, left] = vehicle.BodyVelocityMps();
  EXPECT_NEAR(forward, 0.0, 1e-6);
  EXPECT_NEAR(left, 0.4, 1e-6);
}

TEST_F(LinkClientTest, VehicleStateModelFollowsTheLocalizationStatus) {
  VehicleStateModel vehicle(&client_);
  QSignalSpy changed(&vehicle, &VehicleStateModel::localizationChanged);
  EXPECT_EQ(vehicle.localizationState(), "unknown");
  Start();
  Run(Seconds(0.3));
  protocol::LocalizationStatus status;
  status.state = protocol::LocalizationState::kDegraded;
  status.position_sigma_m = 0.12f;
  status.reason = "scan match score 0.30 below 0.35";
  agent_->SendLocalization(status, now_);
  Run(Seconds(0.1));
  ASSERT_EQ(changed.count(), 1);
  EXPECT_TRUE(vehicle.localizationValid());
  EXPECT_EQ(vehicle.localizationState(), "degraded");
  EXPECT_EQ(vehicle.localizationReason(), "scan match score 0.30 below 0.35");
  EXPECT_NEAR(vehicle.positionSigmaM(), 0.12, 1e-6);
  status.state = protocol::LocalizationState::kLost;
  agent_->SendLocalization(status, now_);
  Run(Seconds(0.1));
  EXPECT_EQ(vehicle.localizationState(), "lost");
}

TEST(VehicleStateModelTest, BodyVelocityRotatesByYaw) {
  VehicleStateModel vehicle;
  protocol::Telemetry t;
  t.attitude_rad[2] = static_cast<float>(M_PI / 2);  // facing +y
  t.velocity_mps[0] = 1.0f;                          // moving +x: to the vehicle's right
  vehicle.setTelemetry(t);
  const auto [forward, left] = vehicle.BodyVelocityMps();
  EXPECT_NEAR(forward, 0.0, 1e-6);
  EXPECT_NEAR(left, -1.0, 1e-6);
}

}  // namespace
}  // namespace kestrel::ocu::model

int main(int argc, char** argv) {
  QCoreApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
