// End to end over loopback UDP: the agent in lockstep sim time with its real socket, and OCU
// clients from the OCU's model layer with theirs. Both sides step the same sim clock.

#include <gtest/gtest.h>

#include "agent/app/agent.h"
#include "ocu/model/vehicle_link.h"
#include "shared/testing/test_files.h"

namespace kestrel {
namespace {

using ocu::model::VehicleLink;
using protocol::AckResult;
using protocol::CommandAck;
using protocol::FlightMode;
using protocol::LinkState;

std::string RoomWorld() { return testing::SourcePath("resources/worlds/room.yaml"); }

class EndToEndTest : public ::testing::Test {
 protected:
  void StartAgent(agent::app::ParamStore params) {
    key_.fill(42);
    params.Set("link.port", 0, /*at_start=*/true);
    agent::app::AgentSetup setup;
    setup.world_path = RoomWorld();
    setup.seed = 3;
    setup.bind_address = "127.0.0.1";
    setup.key = key_;
    setup.log = [](const std::string&) {};
    std::string error;
    agent_ = agent::app::Agent::Create(setup, std::move(params), &error);
    ASSERT_TRUE(agent_) << error;
  }
  std::unique_ptr<VehicleLink> Connect() {
    ocu::model::VehicleLinkOptions o;
    o.agent = protocol::PeerAddress{0x7F000001, agent_->socket()->port()};
    o.bind_address = "127.0.0.1";
    auto link = std::make_unique<VehicleLink>(o, key_, [](const std::string&) {});
    EXPECT_TRUE(link->ok()) << link->error();
    return link;
  }
  // Steps the agent and the connected clients in 5 ms of sim time, for seconds. Cut clients
  // neither send nor receive: their datagrams stay unread and they run no timers.
  void Run(double seconds, const std::function<void()>& every_50ms = nullptr) {
    const int steps = static_cast<int>(seconds * 200 + 0.5);
    for (int i = 0; i < steps; ++i) {
      now_ += Seconds(0.005);
      agent_->RunUntil(now_);
      for (VehicleLink* c : clients_) {
        if (c) c->Poll(now_);
      }
      if (every_50ms && i % 10 == 0) every_50ms();
    }
  }
  CommandAck TakeControl(VehicleLink& c) {
    std::optional<CommandAck> ack;
    c.TakeControl(now_, [&](protocol::RequestOutcome, const CommandAck* a) {
      if (a) ack = *a;
    });
    Run(0.1);
    return ack.value_or(CommandAck{0, AckResult::kFailed, "no answer"});
  }

  protocol::Key key_;
  std::unique_ptr<agent::app::Agent> agent_;
  std::vector<VehicleLink*> clients_;
  Time now_{};
};

TEST_F(EndToEndTest, ScansAndTelemetryArriveAndTheLinkComesUp) {
  StartAgent(agent::app::ParamStore(agent::app::AgentParamSpecs()));
  auto ocu = Connect();
  clients_ = {ocu.get()};
  Run(1.5);
  EXPECT_EQ(ocu->state(), LinkState::kUp);
  EXPECT_GE(ocu->scans_received(), 55u);      // 40 Hz
  EXPECT_GE(ocu->telemetry_received(), 28u);  // 20 Hz
  ASSERT_TRUE(ocu->scan());
  ASSERT_EQ(ocu->scan()->ranges_mm.size(), 1081u);
  // The far wall, straight ahead, 8 m from the start; the twin's pitch bias makes the vehicle drift
  // while the velocity controller's integrator learns it, by centimetres.
  const double x = agent_->vehicle_state().position_m.x();
  EXPECT_NEAR(*ocu->scan()->RangeMeters(540), 10.0 - x, 0.08);
  ASSERT_TRUE(ocu->telemetry());
  EXPECT_NEAR(ocu->telemetry()->position_m[0], 2.0, 0.2);
  EXPECT_GT(ocu->status().rtt_ms, 0.0);
  EXPECT_LT(ocu->status().rtt_ms, 20.0);
  EXPECT_TRUE(ocu->status().remote.has_value());  // the agent's own view of the link
  EXPECT_EQ(ocu->endpoint().rejected()[static_cast<int>(protocol::RejectReason::kAuthFailed)], 0u);
}

TEST_F(EndToEndTest, AVelocityCommandMovesTheVehicleTheExpectedDistance) {
  StartAgent(agent::app::ParamStore(agent::app::AgentParamSpecs()));
  auto ocu = Connect();
  clients_ = {ocu.get()};
  Run(0.3);
  ASSERT_EQ(TakeControl(*ocu).result, AckResult::kAccepted);
  Run(0.2);
  EXPECT_TRUE(ocu->has_control());
  const Eigen::Vector3d start = agent_->vehicle_state().position_m;
  int accepted = 0;
  // 0.5 m/s forward for 2 s at 20 Hz, as a held key would send it, then hold.
  Run(2.0, [&] {
    ocu->SendVelocity(0.5f, 0, 0, 0, now_, [&](protocol::RequestOutcome, const CommandAck* a) {
      accepted += a && a->result == AckResult::kAccepted;
    });
  });
  EXPECT_EQ(agent_->mode(), FlightMode::kVelocity);
  protocol::Command hold;
  hold.type = protocol::CommandType::kHold;
  ocu->SendCommand(hold, now_);
  for (int i = 0; i < 20 && agent_->mode() != FlightMode::kHold; ++i) Run(0.005);
  ASSERT_EQ(agent_->mode(), FlightMode::kHold);
  const Eigen::Vector3d held_at = agent_->vehicle_state().position_m;
  Run(4.0);
  EXPECT_GE(accepted, 38);
  // 0.5 m/s for 2 s is 1 m; the vehicle tilts into it with its attitude and velocity lags, so it
  // covers somewhat less before the hold, straight ahead at constant altitude.
  const Eigen::Vector3d moved = held_at - start;
  EXPECT_GT(moved.x(), 0.45);
  EXPECT_LT(moved.x(), 1.0);
  EXPECT_NEAR(moved.y(), 0.0, 0.05);
  EXPECT_NEAR(moved.z(), 0.0, 0.05);
  // It coasts on, and the position hold brings it back to where it held.
  EXPECT_NEAR((agent_->vehicle_state().position_m - held_at).norm(), 0.0, 0.06);
  EXPECT_EQ(agent_->figures().contacts, 0u);
}

TEST_F(EndToEndTest, CuttingTheLinkMakesTheAgentHoldWithinOneSecond) {
  agent::app::ParamStore params(agent::app::AgentParamSpecs());
  params.Set("control.deadman_s", 5.0);  // so that the hold comes from the link supervision alone
  StartAgent(std::move(params));
  auto ocu = Connect();
  clients_ = {ocu.get()};
  Run(0.3);
  ASSERT_EQ(TakeControl(*ocu).result, AckResult::kAccepted);
  ocu->SendVelocity(0.3f, 0, 0, 0, now_);
  Run(0.2);
  ASSERT_EQ(agent_->mode(), FlightMode::kVelocity);
  const Time cut = now_;
  clients_ = {};  // the OCU falls silent
  std::optional<Time> held;
  for (int i = 0; i < 400 && !held; ++i) {
    Run(0.005);
    if (agent_->mode() == FlightMode::kHold) held = now_;
  }
  ASSERT_TRUE(held);
  // The failsafe holds once the controller has been silent failsafe.link_hold_after_s (0.75 s),
  // counted from the last datagram heard (heartbeats at 10 Hz), before the link's LOST at 1 s.
  EXPECT_LE(ToSeconds(*held - cut), 0.75 + 0.02);
  EXPECT_GE(ToSeconds(*held - cut), 0.75 - 0.1 - 0.02);
  bool announced = false;
  for (const auto& r : agent_->operator_link().records())
    announced |= r.text.find("lost") != std::string::npos;
  EXPECT_TRUE(announced);
  // The OCU comes back: it sees the link come up again and the events about the loss (after the
  // statistics window that spans the silence has rolled).
  clients_ = {ocu.get()};
  Run(2.0);
  EXPECT_EQ(ocu->state(), LinkState::kUp);
  bool told = false;
  for (const auto& e : ocu->events())
    told |= e.text.find("failsafe: controlling OCU silent") != std::string::npos;
  EXPECT_TRUE(told);
}

TEST_F(EndToEndTest, ASecondClientCannotCommandWithoutTakingTheLease) {
  StartAgent(agent::app::ParamStore(agent::app::AgentParamSpecs()));
  auto pilot = Connect();
  auto watcher = Connect();
  clients_ = {pilot.get(), watcher.get()};
  Run(0.3);
  ASSERT_EQ(TakeControl(*pilot).result, AckResult::kAccepted);
  std::optional<CommandAck> ack;
  watcher->SendVelocity(1.0f, 0, 0, 0, now_, [&](protocol::RequestOutcome, const CommandAck* a) {
    if (a) ack = *a;
  });
  Run(0.1);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->result, AckResult::kRefused);
  EXPECT_NE(ack->reason.find("watch only"), std::string::npos);
  EXPECT_EQ(agent_->mode(), FlightMode::kHold);
  EXPECT_EQ(TakeControl(*watcher).result, AckResult::kRefused);
  // The watcher sees everything the pilot sees.
  EXPECT_GT(watcher->scans_received(), 10u);
  EXPECT_FALSE(watcher->has_control());
  // Released, the lease can be taken.
  pilot->ReleaseControl(now_);
  Run(0.1);
  EXPECT_EQ(TakeControl(*watcher).result, AckResult::kAccepted);
}

TEST_F(EndToEndTest, ParametersAreListedAndRangeChecked) {
  StartAgent(agent::app::ParamStore(agent::app::AgentParamSpecs()));
  auto ocu = Connect();
  clients_ = {ocu.get()};
  Run(0.3);
  ASSERT_EQ(TakeControl(*ocu).result, AckResult::kAccepted);
  ocu->RequestParams(now_);
  Run(0.2);  // the list is larger than one datagram: it arrives fragmented
  EXPECT_EQ(ocu->params().size(), agent::app::AgentParamSpecs().size());
  std::optional<CommandAck> refused, accepted;
  ocu->SetParam("control.max_speed_mps", 7.0, now_,
                [&](protocol::RequestOutcome, const CommandAck* a) {
                  if (a) refused = *a;
                });
  ocu->SetParam("control.max_speed_mps", 0.7, now_,
                [&](protocol::RequestOutcome, const CommandAck* a) {
                  if (a) accepted = *a;
                });
  Run(0.2);
  ASSERT_TRUE(refused && accepted);
  EXPECT_EQ(refused->result, AckResult::kRefused);
  EXPECT_EQ(refused->reason, "control.max_speed_mps: 7 is outside [0.05, 3] m/s");
  EXPECT_EQ(accepted->result, AckResult::kAccepted);
  EXPECT_DOUBLE_EQ(agent_->params().Get("control.max_speed_mps"), 0.7);
  EXPECT_DOUBLE_EQ(ocu->params().at("control.max_speed_mps").value, 0.7);
}

TEST_F(EndToEndTest, AWrongKeyIsRejectedAndCounted) {
  StartAgent(agent::app::ParamStore(agent::app::AgentParamSpecs()));
  ocu::model::VehicleLinkOptions o;
  o.agent = protocol::PeerAddress{0x7F000001, agent_->socket()->port()};
  o.bind_address = "127.0.0.1";
  protocol::Key wrong;
  wrong.fill(1);
  VehicleLink intruder(o, wrong, [](const std::string&) {});
  clients_ = {&intruder};
  Run(1.0);
  intruder.TakeControl(now_);
  Run(0.5);
  EXPECT_EQ(intruder.state(), LinkState::kConnecting);
  EXPECT_FALSE(agent_->operator_link().controller());
  EXPECT_GE(agent_->operator_link()
                .endpoint()
                .rejected()[static_cast<int>(protocol::RejectReason::kAuthFailed)],
            10u);
  EXPECT_TRUE(agent_->operator_link().endpoint().Peers().empty());
}

}  // namespace
}  // namespace kestrel
