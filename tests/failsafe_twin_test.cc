// The agent in the twin with an OCU over loopback UDP, in lockstep: collision alarms reach the
// link in time (ALARM mode), hovering near a wall stays quiet, and a link cut in mid-flight holds,
// returns to the takeoff point without contact, lands, and hands control back when the operator
// takes it again.

#include <gtest/gtest.h>

#include <cmath>

#include "agent/app/agent.h"
#include "ocu/model/vehicle_link.h"
#include "shared/testing/test_files.h"

namespace kestrel {
namespace {

using agent::app::Agent;
using ocu::model::VehicleLink;
using protocol::AckResult;
using protocol::CommandAck;
using protocol::FailsafeState;
using protocol::FlightMode;

class TwinWithOcuTest : public ::testing::Test {
 protected:
  void Start(const std::string& world, std::optional<agent::sim::StartPose> start,
             agent::app::ParamStore params, uint64_t seed = 1) {
    key_.fill(7);
    ASSERT_EQ(params.Set("link.port", 0, true), "");
    agent::app::AgentSetup setup;
    setup.world_path = testing::SourcePath("resources/worlds/" + world + ".yaml");
    setup.seed = seed;
    setup.bind_address = "127.0.0.1";
    setup.key = key_;
    setup.start = start;
    setup.log = [](const std::string&) {};
    std::string error;
    agent_ = Agent::Create(setup, std::move(params), &error);
    ASSERT_TRUE(agent_) << error;
    ocu::model::VehicleLinkOptions o;
    o.agent = protocol::PeerAddress{0x7F000001, agent_->socket()->port()};
    o.bind_address = "127.0.0.1";
    ocu_ = std::make_unique<VehicleLink>(o, key_, [](const std::string&) {});
    ASSERT_TRUE(ocu_->ok()) << ocu_->error();
  }
  // Steps 5 ms of sim time at a time; a cut OCU neither sends nor receives.
  void Run(double seconds, const std::function<void()>& every_step = nullptr) {
    const int steps = static_cast<int>(seconds * 200 + 0.5);
    for (int i = 0; i < steps; ++i) {
      now_ += Seconds(0.005);
      agent_->RunUntil(now_);
      if (connected_) ocu_->Poll(now_);
      if (every_step) every_step();
    }
  }
  void RunUntil(const std::function<bool()>& done, double limit_s) {
    for (int i = 0; i < limit_s * 200 && !done(); ++i) Run(0.005);
  }
  CommandAck Send(protocol::Command c) {
    std::optional<CommandAck> ack;
    ocu_->SendCommand(c, now_, [&](protocol::RequestOutcome, const CommandAck* a) {
      if (a) ack = *a;
    });
    RunUntil([&] { return ack.has_value(); }, 1.0);
    return ack.value_or(CommandAck{0, AckResult::kFailed, "no answer"});
  }
  CommandAck TakeControl() {
    std::optional<CommandAck> ack;
    ocu_->TakeControl(now_, [&](protocol::RequestOutcome, const CommandAck* a) {
      if (a) ack = *a;
    });
    RunUntil([&] { return ack.has_value(); }, 1.0);
    return ack.value_or(CommandAck{0, AckResult::kFailed, "no answer"});
  }
  static protocol::Command Type(protocol::CommandType t) {
    protocol::Command c;
    c.type = t;
    return c;
  }
  static protocol::Command GoTo(double x, double y, double z, double yaw_deg) {
    protocol::Command c = Type(protocol::CommandType::kGoTo);
    c.position_m[0] = static_cast<float>(x);
    c.position_m[1] = static_cast<float>(y);
    c.position_m[2] = static_cast<float>(z);
    c.yaw_rad = static_cast<float>(yaw_deg * M_PI / 180);
    return c;
  }
  // Takes off from the platform and flies the onboard go-to to (x, y, z, yaw): as a real flight,
  // the accelerometer's bias is learned on the ground first.
  void TakeOffAndGoTo(double x, double y, double z, double yaw_deg) {
    Run(0.3);
    ASSERT_EQ(TakeControl().result, AckResult::kAccepted);
    ASSERT_EQ(Send(Type(protocol::CommandType::kTakeoff)).result, AckResult::kAccepted);
    RunUntil([&] { return agent_->mode() == FlightMode::kHold; }, 15);
    ASSERT_EQ(Send(GoTo(x, y, z, yaw_deg)).result, AckResult::kAccepted);
    RunUntil([&] { return agent_->mode() == FlightMode::kHold; }, 40);
    ASSERT_EQ(agent_->mode(), FlightMode::kHold);
  }
  bool EventSeen(const std::string& text) const {
    for (const auto& r : agent_->operator_link().records()) {
      if (r.text.find(text) != std::string::npos) return true;
    }
    return false;
  }

  protocol::Key key_;
  std::unique_ptr<Agent> agent_;
  std::unique_ptr<VehicleLink> ocu_;
  bool connected_ = true;
  Time now_{};
};

agent::sim::StartPose Airborne(double x, double y, double z, double yaw_deg) {
  agent::sim::StartPose s;
  s.position_m = {x, y, z};
  s.yaw_rad = yaw_deg * M_PI / 180;
  return s;
}

// Flying at 1 m/s at the boiler's y_min tube wall in ALARM mode: the first CollisionStatus with a
// caution or worse reaches the OCU no later than one scan period (25 ms) after the true time to
// collision (hull to the tubes, over the closing speed) drops under TTC_max = 3 s.
TEST_F(TwinWithOcuTest, InAlarmModeTheAlarmReachesTheLinkWithinOneScanOfTheTrueTtc) {
  agent::app::ParamStore params(agent::app::AgentParamSpecs());
  ASSERT_EQ(params.Set("collision.mode", 0, true), "");
  Start("boiler", std::nullopt, std::move(params));
  TakeOffAndGoTo(3.8, 6.5, 8.0, -90);
  Run(0.5);
  const Time push_start = now_;
  std::optional<Time> true_cross, received;
  std::optional<protocol::CollisionStatus> first_alarm;
  const agent::sim::World& world = agent_->twin().world();
  Run(7.0, [&] {
    if (static_cast<int>(ToSeconds(now_) * 200 + 0.5) % 10 == 0) {
      ocu_->SendVelocity(1.0f, 0, 0, 0, now_);
    }
    const agent::sim::BodyState& t = agent_->twin().truth();
    const Eigen::Vector3d front =
        t.position_world + Eigen::Vector3d(std::cos(t.yaw_rad), std::sin(t.yaw_rad), 0) * 0.345;
    const agent::sim::Proximity p = world.Nearest(front, ToSeconds(now_));
    const double closing = -t.velocity_world.dot(p.away_world);
    if (!true_cross && closing > 0.2 && p.distance_m / closing < 3.0) true_cross = now_;
    // A laser sector's alarm in a status computed during the push.
    const auto& c = ocu_->collision();
    if (!received && c && c->time_us >= ToMicros(push_start)) {
      for (const protocol::GuardState& g : c->guards) {
        if (g.kind == protocol::GuardKind::kLaserSector &&
            g.level >= protocol::AlarmLevel::kCaution) {
          received = now_;
          first_alarm = *c;
        }
      }
    }
  });
  ASSERT_TRUE(true_cross);
  ASSERT_TRUE(received);
  const double late_s = ToSeconds(*received - *true_cross);
  RecordProperty("alarm_after_true_ttc_s", std::to_string(late_s));
  std::printf("alarm received %.3f s after the true TTC crossed 3 s\n", late_s);
  EXPECT_LE(late_s, 0.025 + 0.005);  // one scan, plus the 5 ms lockstep step of the link
  // Not a false alarm far ahead of time: early by what the commanded velocity (and its margin)
  // foresees while the vehicle still speeds up.
  EXPECT_GE(late_s, -1.0);
  // The message says which sector, how far and how soon.
  const protocol::CollisionStatus& status = *first_alarm;
  EXPECT_EQ(status.avoid, 0);
  ASSERT_EQ(status.guards.size(), 8u);  // six sectors, up, down
  // The alarming sector is one of the two either side of straight ahead.
  const protocol::GuardState& ahead =
      status.guards[2].level >= status.guards[3].level ? status.guards[2] : status.guards[3];
  EXPECT_LT(std::abs(ahead.center_rad), 0.5);
  EXPECT_GE(ahead.level, protocol::AlarmLevel::kCaution);
  EXPECT_GT(ahead.ttc_s, 0.0f);
  EXPECT_LT(ahead.ttc_s, 3.0f);
  EXPECT_GT(ahead.clearance_m, 2.0f);
  EXPECT_NEAR(ahead.closing_speed_mps, 1.0, 0.2);
  // And then, in ALARM mode too, the distance limit stopped the vehicle short of d_min.
  EXPECT_EQ(agent_->figures().contacts, 0u);
  EXPECT_GE(agent_->figures().min_obstacle_distance_m, 0.5);
}

// Hovering 1 m from a tube wall (body centre to the tubes' crest) for 60 s, facing it, with the
// laser's noise, dust and the boiler's draught: nothing above the lowest alarm level.
TEST_F(TwinWithOcuTest, HoveringOneMetreFromAWallForAMinuteRaisesNoAlarmAboveCaution) {
  Start("boiler", std::nullopt, agent::app::ParamStore(agent::app::AgentParamSpecs()));
  TakeOffAndGoTo(3.8, 1.06, 8.0, -90);
  Run(3.0);  // the approach's end: closing on the wall, the warnings are due
  const size_t rises_before = agent_->alarm_records().size();
  Run(60.0);
  protocol::AlarmLevel worst = protocol::AlarmLevel::kClear;
  std::string rises;
  for (size_t i = rises_before; i < agent_->alarm_records().size(); ++i) {
    const Agent::AlarmRecord& r = agent_->alarm_records()[i];
    worst = std::max(worst, r.level);
    rises += " guard " + std::to_string(r.guard) + " " + protocol::ToString(r.level) + " at " +
             std::to_string(ToSeconds(r.time)) + " s;";
  }
  EXPECT_LE(worst, protocol::AlarmLevel::kCaution) << rises;
  EXPECT_EQ(agent_->figures().contacts, 0u);
  EXPECT_EQ(agent_->mode(), FlightMode::kHold);
  // It held where it was sent.
  EXPECT_NEAR((agent_->twin().truth().position_world - Eigen::Vector3d(3.8, 1.06, 8.0)).norm(), 0,
              0.1);
}

// Take off from the platform, fly out to the y_min wall, cut the link: the agent holds within a
// second, returns along the flown path after failsafe.link_action_after_s, lands on the platform
// without touching anything, and hands control back when the OCU takes it again.
TEST_F(TwinWithOcuTest, ALinkCutInFlightHoldsReturnsLandsAndHandsControlBack) {
  agent::app::ParamStore params(agent::app::AgentParamSpecs());
  ASSERT_EQ(params.Set("failsafe.link_action_after_s", 5, true), "");
  Start("boiler", std::nullopt, std::move(params), 2);
  const Eigen::Vector3d pad = agent_->twin().truth().position_world;
  Run(0.3);
  ASSERT_EQ(TakeControl().result, AckResult::kAccepted);
  ASSERT_EQ(Send(Type(protocol::CommandType::kTakeoff)).result, AckResult::kAccepted);
  RunUntil([&] { return agent_->mode() == FlightMode::kHold; }, 15);
  for (const auto& [x, y, z, yaw] :
       {std::tuple{3.8, 5.3, 6.6, 90.0}, std::tuple{3.8, 2.5, 6.6, -90.0},
        std::tuple{2.2, 1.5, 7.2, -90.0}}) {
    ASSERT_EQ(Send(GoTo(x, y, z, yaw)).result, AckResult::kAccepted);
    RunUntil([&] { return agent_->mode() == FlightMode::kHold; }, 30);
    ASSERT_EQ(agent_->mode(), FlightMode::kHold) << x << " " << y;
  }
  // Cut it while flying a velocity toward the wall.
  ocu_->SendVelocity(0.0f, -0.3f, 0, 0, now_);
  Run(0.2);
  ASSERT_EQ(agent_->mode(), FlightMode::kVelocity);
  const Time cut = now_;
  connected_ = false;
  RunUntil([&] { return agent_->failsafe().state() == FailsafeState::kLinkLostHold; }, 2.0);
  ASSERT_EQ(agent_->failsafe().state(), FailsafeState::kLinkLostHold);
  EXPECT_EQ(agent_->mode(), FlightMode::kHold);
  EXPECT_LE(ToSeconds(now_ - cut), 1.0);
  // Returning after 5 s, back along the path, landing on the platform.
  RunUntil([&] { return agent_->mode() == FlightMode::kReturning; }, 6.0);
  ASSERT_EQ(agent_->failsafe().state(), FailsafeState::kLinkLostReturning);
  RunUntil([&] { return agent_->mode() == FlightMode::kLanded; }, 90.0);
  ASSERT_EQ(agent_->mode(), FlightMode::kLanded);
  EXPECT_EQ(agent_->figures().contacts, 0u);
  EXPECT_GE(agent_->figures().min_obstacle_distance_m, 0.5);
  const Eigen::Vector3d landed = agent_->twin().truth().position_world;
  EXPECT_LT((landed - pad).head<2>().norm(), 0.3);
  EXPECT_NEAR(landed.z(), pad.z(), 0.05);
  EXPECT_TRUE(EventSeen("failsafe: controlling OCU silent"));
  EXPECT_TRUE(EventSeen("returning to the takeoff point"));
  // The OCU comes back: commands are refused until it takes control again.
  connected_ = true;
  Run(2.0);
  EXPECT_TRUE(EventSeen("link regained; take control to resume"));
  const CommandAck refused = Send(Type(protocol::CommandType::kTakeoff));
  EXPECT_EQ(refused.result, AckResult::kRefused);
  EXPECT_NE(refused.reason.find("take control to resume"), std::string::npos) << refused.reason;
  ASSERT_EQ(TakeControl().result, AckResult::kAccepted);
  EXPECT_EQ(agent_->failsafe().state(), FailsafeState::kNominal);
  EXPECT_EQ(Send(Type(protocol::CommandType::kTakeoff)).result, AckResult::kAccepted);
  EXPECT_EQ(agent_->mode(), FlightMode::kTakingOff);
}

// A critical battery (here: the threshold raised above the charge, live, from the OCU) returns the
// vehicle to the platform; meanwhile only hold and land are accepted.
TEST_F(TwinWithOcuTest, ACriticalBatteryReturnsToTheTakeoffPoint) {
  Start("boiler", std::nullopt, agent::app::ParamStore(agent::app::AgentParamSpecs()), 3);
  const Eigen::Vector3d pad = agent_->twin().truth().position_world;
  TakeOffAndGoTo(3.8, 3.0, 7.0, -90);
  auto set = [&](const std::string& name, double value) {
    std::optional<CommandAck> ack;
    ocu_->SetParam(name, value, now_, [&](protocol::RequestOutcome, const CommandAck* a) {
      if (a) ack = *a;
    });
    RunUntil([&] { return ack.has_value(); }, 1.0);
    return ack.value_or(CommandAck{0, AckResult::kFailed, "no answer"});
  };
  // A critical level above the low one is refused as a set, with the reason.
  const CommandAck inconsistent = set("failsafe.battery_critical_percent", 50);
  EXPECT_EQ(inconsistent.result, AckResult::kRefused);
  EXPECT_NE(inconsistent.reason.find("critical < low"), std::string::npos) << inconsistent.reason;
  // Some of the charge has gone into the takeoff and the flight out: the critical level just
  // above what is left.
  RunUntil([&] { return agent_->vehicle_state().battery_percent < 98.9; }, 30.0);
  const double left = agent_->vehicle_state().battery_percent;
  ASSERT_LT(left, 99.0);
  ASSERT_EQ(set("failsafe.battery_low_percent", 100).result, AckResult::kAccepted);
  ASSERT_EQ(set("failsafe.battery_critical_percent", std::min(99.0, left + 0.5)).result,
            AckResult::kAccepted);
  RunUntil([&] { return agent_->mode() == FlightMode::kReturning; }, 1.0);
  EXPECT_EQ(agent_->failsafe().state(), FailsafeState::kBatteryCritical);
  const CommandAck goto_ack = Send(GoTo(3.8, 2.0, 7.0, -90));
  EXPECT_EQ(goto_ack.result, AckResult::kRefused);
  EXPECT_NE(goto_ack.reason.find("battery critical"), std::string::npos) << goto_ack.reason;
  RunUntil([&] { return agent_->mode() == FlightMode::kLanded; }, 60.0);
  ASSERT_EQ(agent_->mode(), FlightMode::kLanded);
  EXPECT_LT((agent_->twin().truth().position_world - pad).head<2>().norm(), 0.3);
  EXPECT_EQ(agent_->figures().contacts, 0u);
  EXPECT_TRUE(EventSeen("battery critical"));
}

// Go-to, virtual point and return refuse with the reason while the localization is lost... is in
// control_test; here: a go-to far out of the boiler is refused with its distance, over the link.
TEST_F(TwinWithOcuTest, AGoToBeyondReachIsRefusedWithTheReason) {
  Start("boiler", Airborne(3.8, 5.0, 8.0, 90),
        agent::app::ParamStore(agent::app::AgentParamSpecs()));
  Run(0.3);
  ASSERT_EQ(TakeControl().result, AckResult::kAccepted);
  const CommandAck ack = Send(GoTo(3.8, 500, 8, 0));
  EXPECT_EQ(ack.result, AckResult::kRefused);
  EXPECT_NE(ack.reason.find("go-to refused: target"), std::string::npos) << ack.reason;
  EXPECT_EQ(agent_->mode(), FlightMode::kHold);
}

}  // namespace
}  // namespace kestrel
