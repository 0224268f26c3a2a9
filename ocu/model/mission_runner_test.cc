#include "ocu/model/mission_runner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "ocu/testing/fake_agent.h"
#include "shared/protocol/key_file.h"

namespace kestrel::ocu::model {
namespace {

using ::testing::HasSubstr;

std::string ParseError(const std::string& yaml) {
  std::string error;
  EXPECT_FALSE(ParseMission(yaml, &error)) << "parsed: " << yaml;
  return error;
}

TEST(MissionParseTest, ParsesEveryAction) {
  std::string error;
  const std::optional<Mission> m = ParseMission(R"(
mission:
  - {action: take_control}
  - {action: takeoff, duration_s: 2}
  - {action: velocity, forward_mps: 0.5, left_mps: -0.25, up_mps: 0.1, yaw_rate_radps: 0.2, duration_s: 3}
  - {action: hold, duration_s: 1}
  - action: velocity
    left_mps: 0.5
    duration_s: 1.5
  - {action: land}
)",
                                                &error);
  ASSERT_TRUE(m) << error;
  ASSERT_EQ(m->steps.size(), 6u);
  EXPECT_EQ(m->steps[0].action, MissionAction::kTakeControl);
  EXPECT_EQ(m->steps[1].action, MissionAction::kTakeoff);
  EXPECT_DOUBLE_EQ(m->steps[1].duration_s, 2);
  const MissionStep& v = m->steps[2];
  EXPECT_EQ(v.action, MissionAction::kVelocity);
  EXPECT_DOUBLE_EQ(v.forward_mps, 0.5);
  EXPECT_DOUBLE_EQ(v.left_mps, -0.25);
  EXPECT_DOUBLE_EQ(v.up_mps, 0.1);
  EXPECT_DOUBLE_EQ(v.yaw_rate_radps, 0.2);
  EXPECT_DOUBLE_EQ(v.duration_s, 3);
  EXPECT_EQ(v.line, 5);
  EXPECT_EQ(m->steps[3].action, MissionAction::kHold);
  EXPECT_DOUBLE_EQ(m->steps[4].forward_mps, 0.0);  // absent speeds are zero
  EXPECT_DOUBLE_EQ(m->steps[4].left_mps, 0.5);
  EXPECT_EQ(m->steps[5].action, MissionAction::kLand);
  EXPECT_DOUBLE_EQ(m->steps[5].duration_s, 0.0);
}

TEST(MissionParseTest, ErrorsNameTheStepAndTheKey) {
  EXPECT_EQ(ParseError("mission:\n  - {action: take_control}\n  - {action: velocity, forwad_mps: "
                       "0.5, duration_s: 1}\n"),
            "step 2 (line 3): unknown key 'forwad_mps' for action 'velocity' (allowed: action, "
            "forward_mps, left_mps, up_mps, yaw_rate_radps, duration_s)");
  EXPECT_THAT(ParseError("mission:\n  - {action: hover}\n"),
              HasSubstr("step 1 (line 2): unknown action 'hover' (one of take_control, velocity, "
                        "hold, takeoff, land)"));
  EXPECT_THAT(ParseError("mission:\n  - {duration_s: 1}\n"),
              HasSubstr("step 1 (line 2): missing key 'action'"));
  EXPECT_THAT(ParseError("mission:\n  - {action: velocity, forward_mps: 0.5}\n"),
              HasSubstr("step 1 (line 2): missing key 'duration_s' for action 'velocity'"));
  EXPECT_THAT(ParseError("mission:\n  - {action: hold}\n  - {action: velocity, forward_mps: fast, "
                         "duration_s: 1}\n"),
              HasSubstr("step 2 (line 3): 'forward_mps' must be a number, got 'fast'"));
  EXPECT_THAT(ParseError("mission:\n  - {action: velocity, forward_mps: .nan, duration_s: 1}\n"),
              HasSubstr("'forward_mps' must be a number"));
  EXPECT_THAT(ParseError("mission:\n  - {action: velocity, forward_mps: 5, duration_s: 1}\n"),
              HasSubstr("step 1 (line 2): 'forward_mps' = 5 is outside [-2, 2]"));
  EXPECT_THAT(
      ParseError(
          "mission:\n  - {action: velocity, forward_mps: 1.8, left_mps: 1.8, duration_s: 1}\n"),
      HasSubstr("step 1 (line 2): planar speed 2.55 m/s"));
  EXPECT_THAT(ParseError("mission:\n  - {action: velocity, forward_mps: 0.5, duration_s: 0}\n"),
              HasSubstr("step 1 (line 2): 'duration_s' must be greater than 0"));
  EXPECT_THAT(ParseError("mission:\n  - {action: hold, duration_s: -1}\n"),
              HasSubstr("step 1 (line 2): 'duration_s' = -1 is outside [0, 600]"));
  EXPECT_THAT(ParseError("mission:\n  - {action: land, forward_mps: 1}\n"),
              HasSubstr("step 1 (line 2): unknown key 'forward_mps' for action 'land' (allowed: "
                        "action, duration_s)"));
  EXPECT_THAT(ParseError("mission:\n  - hold\n"), HasSubstr("step 1 (line 2): must be a mapping"));
  EXPECT_THAT(ParseError("mission:\n  - {action: [hold]}\n"),
              HasSubstr("step 1 (line 2): 'action' must be a name"));
}

TEST(MissionParseTest, ErrorsInTheFileStructure) {
  EXPECT_THAT(ParseError(""), HasSubstr("must be a mapping with the key 'mission'"));
  EXPECT_THAT(ParseError("steps: []\n"), HasSubstr("unknown top-level key 'steps'"));
  EXPECT_THAT(ParseError("mission: {action: hold}\n"),
              HasSubstr("'mission' must be a list of steps"));
  EXPECT_THAT(ParseError("mission: []\n"), HasSubstr("'mission' has no steps"));
  EXPECT_THAT(ParseError("mission:\n  - {action: hold\n"), HasSubstr("YAML syntax error at line"));
}

TEST(MissionParseTest, LoadFileNamesThePath) {
  std::string error;
  EXPECT_FALSE(LoadMissionFile("/nonexistent/mission.yaml", &error));
  EXPECT_EQ(error, "cannot read mission file /nonexistent/mission.yaml");
}

std::string SourceDir() {
  const char* dir = std::getenv("KESTREL_SOURCE_DIR");
  return dir ? dir : ".";
}

TEST(MissionParseTest, EveryShippedMissionLoads) {
  const std::filesystem::path dir = std::filesystem::path(SourceDir()) / "resources" / "missions";
  ASSERT_TRUE(std::filesystem::is_directory(dir)) << dir << " (set KESTREL_SOURCE_DIR)";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    std::string error;
    EXPECT_TRUE(LoadMissionFile(entry.path().string(), &error)) << error;
    ++count;
  }
  EXPECT_GE(count, 1);
}

// Runs a mission against a FakeAgent on loopback in lockstep simulated time.
class MissionRunTest : public ::testing::Test {
 protected:
  void SetUp() override { key_ = protocol::GenerateKey(); }

  // Runs mission until it ends or max_s of simulated time pass; returns the runner's exit code.
  int Run(const Mission& mission, testing::FakeAgent* agent, double max_s = 120) {
    VehicleLinkOptions options;
    options.agent =
        *protocol::PeerAddress::Parse("127.0.0.1", agent ? agent->port() : unused_port_);
    VehicleLink link(options, key_, [](const std::string&) {});
    EXPECT_TRUE(link.ok()) << link.error();
    MissionRunner runner(mission, &link,
                         [this](const std::string& line) { lines_.push_back(line); });
    for (Time t{0}; t < Seconds(max_s) && !runner.finished(); t += std::chrono::milliseconds(10)) {
      if (agent) agent->Poll(t);
      link.Poll(t);
      runner.Tick(t);
    }
    EXPECT_TRUE(runner.finished());
    distance_m_ = runner.distance_flown_m();
    failure_ = runner.failure();
    steps_completed_ = runner.steps_completed();
    return runner.exit_code();
  }

  std::string Output() const {
    std::string out;
    for (const auto& l : lines_) out += l + "\n";
    return out;
  }

  protocol::Key key_;
  std::vector<std::string> lines_;
  double distance_m_ = 0;
  std::string failure_;
  size_t steps_completed_ = 0;
  uint16_t unused_port_ = 9;  // discard: nothing answers there
};

TEST_F(MissionRunTest, DemoMissionFliesTheSquareAndComesBack) {
  std::string error;
  const std::optional<Mission> mission =
      LoadMissionFile(SourceDir() + "/resources/missions/demo.yaml", &error);
  ASSERT_TRUE(mission) << error;
  testing::FakeAgent agent(testing::FakeAgentOptions(), key_);
  ASSERT_TRUE(agent.ok());
  EXPECT_EQ(Run(*mission, &agent), 0) << Output();
  EXPECT_EQ(steps_completed_, mission->steps.size());
  // Four 1.5 m legs; the fake has no inertia, the deadman is not hit between setpoints.
  EXPECT_NEAR(distance_m_, 6.0, 0.15) << Output();
  EXPECT_NEAR(agent.x_m(), 2.0, 0.1);
  EXPECT_NEAR(agent.y_m(), 2.0, 0.1);
  EXPECT_EQ(agent.mode(), protocol::FlightMode::kHold);
  // 20 Hz setpoints for 4 x 3 s.
  int velocity = 0;
  for (const auto& c : agent.commands()) velocity += c.type == protocol::CommandType::kVelocity;
  EXPECT_NEAR(velocity, 4 * 60, 4);
  EXPECT_THAT(Output(), HasSubstr("mission complete"));
  EXPECT_THAT(Output(), HasSubstr("distance flown: "));
  EXPECT_THAT(Output(), HasSubstr("link: UP"));
  EXPECT_THAT(Output(), HasSubstr("events received: "));
}

TEST_F(MissionRunTest, ReportsEventsFromTheAgent) {
  std::string error;
  const std::optional<Mission> mission = ParseMission(
      "mission:\n  - {action: take_control}\n  - {action: hold, duration_s: 1}\n", &error);
  ASSERT_TRUE(mission) << error;
  testing::FakeAgent agent(testing::FakeAgentOptions(), key_);
  VehicleLinkOptions options;
  options.agent = *protocol::PeerAddress::Parse("127.0.0.1", agent.port());
  VehicleLink link(options, key_, [](const std::string&) {});
  MissionRunner runner(*mission, &link,
                       [this](const std::string& line) { lines_.push_back(line); });
  bool sent = false;
  for (Time t{0}; t < Seconds(10) && !runner.finished(); t += std::chrono::milliseconds(10)) {
    agent.Poll(t);
    link.Poll(t);
    runner.Tick(t);
    // Once the agent has heard this OCU prove its session (take_control went through).
    if (!sent && runner.steps_completed() >= 1) {
      agent.SendEvent(protocol::Severity::kWarning, "battery getting low", t);
      sent = true;
    }
  }
  ASSERT_TRUE(runner.succeeded()) << Output();
  EXPECT_THAT(Output(), HasSubstr("event [warning] battery getting low"));
  EXPECT_THAT(Output(), HasSubstr("events received: 1"));
}

TEST_F(MissionRunTest, FailsWhenTheLinkNeverComesUp) {
  std::string error;
  const std::optional<Mission> mission =
      ParseMission("mission:\n  - {action: take_control}\n", &error);
  ASSERT_TRUE(mission) << error;
  EXPECT_EQ(Run(*mission, nullptr), 1);
  EXPECT_THAT(failure_, HasSubstr("did not come up within 5 s"));
  EXPECT_THAT(Output(), HasSubstr("mission FAILED"));
}

TEST_F(MissionRunTest, FailsWhenAgentHasAnotherKey) {
  std::string error;
  const std::optional<Mission> mission =
      ParseMission("mission:\n  - {action: take_control}\n", &error);
  ASSERT_TRUE(mission) << error;
  testing::FakeAgent agent(testing::FakeAgentOptions(), protocol::GenerateKey());
  EXPECT_EQ(Run(*mission, &agent), 1);
  EXPECT_THAT(failure_, HasSubstr("did not come up"));
}

TEST_F(MissionRunTest, FailsWhenTakeControlIsRefused) {
  std::string error;
  const std::optional<Mission> mission = ParseMission(
      "mission:\n  - {action: take_control}\n  - {action: velocity, forward_mps: 0.5, duration_s: "
      "2}\n",
      &error);
  ASSERT_TRUE(mission) << error;
  testing::FakeAgentOptions o;
  o.refuse_take_control = true;
  testing::FakeAgent agent(o, key_);
  EXPECT_EQ(Run(*mission, &agent), 1);
  EXPECT_THAT(failure_,
              HasSubstr("step 1/2 (take_control) refused: another operator holds control"));
  EXPECT_EQ(steps_completed_, 0u);
  EXPECT_NEAR(agent.x_m(), 2.0, 1e-9);  // never flew
}

TEST_F(MissionRunTest, FailsWhenAVelocitySetpointIsRefused) {
  std::string error;
  // Without take_control the fake refuses the setpoints.
  const std::optional<Mission> mission =
      ParseMission("mission:\n  - {action: velocity, forward_mps: 0.5, duration_s: 2}\n", &error);
  ASSERT_TRUE(mission) << error;
  testing::FakeAgent agent(testing::FakeAgentOptions(), key_);
  EXPECT_EQ(Run(*mission, &agent), 1);
  EXPECT_THAT(failure_, HasSubstr("velocity setpoint refused: this OCU does not hold control"));
}

TEST_F(MissionRunTest, FailsWhenTheLinkIsLostMidMission) {
  std::string error;
  const std::optional<Mission> mission = ParseMission(
      "mission:\n  - {action: take_control}\n  - {action: velocity, forward_mps: 0.5, duration_s: "
      "10}\n",
      &error);
  ASSERT_TRUE(mission) << error;
  testing::FakeAgent agent(testing::FakeAgentOptions(), key_);
  VehicleLinkOptions options;
  options.agent = *protocol::PeerAddress::Parse("127.0.0.1", agent.port());
  VehicleLink link(options, key_, [](const std::string&) {});
  MissionRunner runner(*mission, &link,
                       [this](const std::string& line) { lines_.push_back(line); });
  Time t{0};
  for (; t < Seconds(30) && !runner.finished(); t += std::chrono::milliseconds(10)) {
    if (t == Seconds(3)) agent.SetSilent(true);
    agent.Poll(t);
    link.Poll(t);
    runner.Tick(t);
  }
  ASSERT_TRUE(runner.finished());
  EXPECT_EQ(runner.exit_code(), 1);
  EXPECT_THAT(runner.failure(), HasSubstr("link LOST during step 2/2"));
  // Lost after 1 s of silence (the link's threshold), not at the end of the 10 s step.
  EXPECT_LT(t, Seconds(4.5));
}

}  // namespace
}  // namespace kestrel::ocu::model
