#include "agent/app/mission_executor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "shared/testing/test_files.h"

namespace kestrel::agent::app {
namespace {

using protocol::CommandType;
using protocol::FlightMode;

constexpr double kPi = 3.14159265358979323846;

// A point vehicle with the agent's flight modes (agent/control/mode_manager.h), enough to fly a
// mission: the commanded body velocity, rotated by the heading, is tracked with a first-order lag;
// takeoff climbs takeoff_height_m above the ground, land descends to it, hold flies back to where
// it was entered, a velocity setpoint older than the deadman means hold. It refuses what the agent
// refuses: velocity while landed or busy, hold while landed, takeoff while flying.
class PointVehicle {
 public:
  struct Options {
    Eigen::Vector3d start_m = Eigen::Vector3d(2, 2, 0);
    double start_yaw_rad = 0;
    bool landed = true;
    double ground_z_m = 0;
    double takeoff_height_m = 1.0;
    double climb_mps = 0.5;
    double descend_mps = 0.3;
    double lag_s = 0.2;
    double deadman_s = 0.5;
    double hold_gain_per_s = 1.0;
    double max_speed_mps = 1.0;
    double max_yaw_rate_radps = 1.0;
    bool frozen = false;  // accepts everything and never moves (a stuck vehicle)
  };

  explicit PointVehicle(const Options& o)
      : o_(o),
        p_(o.start_m),
        yaw_(o.start_yaw_rad),
        mode_(o.landed ? FlightMode::kLanded : FlightMode::kHold),
        hold_(o.start_m) {}

  std::string Execute(const protocol::Command& c, Time now) {
    commands_.push_back(c);
    switch (c.type) {
      case CommandType::kVelocity:
        if (mode_ == FlightMode::kLanded) return "landed: take off first";
        if (mode_ == FlightMode::kTakingOff || mode_ == FlightMode::kLanding)
          return std::string("busy ") + protocol::ToString(mode_) + ": hold first";
        if (mode_ == FlightMode::kVelocity && last_velocity_)
          max_velocity_gap_s_ = std::max(max_velocity_gap_s_, ToSeconds(now - *last_velocity_));
        body_sp_ = {c.velocity_mps[0], c.velocity_mps[1], c.velocity_mps[2]};
        yaw_rate_sp_ =
            std::clamp<double>(c.yaw_rate_radps, -o_.max_yaw_rate_radps, o_.max_yaw_rate_radps);
        last_velocity_ = now;
        mode_ = FlightMode::kVelocity;
        return "";
      case CommandType::kHold:
        if (mode_ == FlightMode::kLanded) return "landed: nothing to hold";
        EnterHold();
        return "";
      case CommandType::kTakeoff:
        if (mode_ != FlightMode::kLanded) return "already flying";
        mode_ = FlightMode::kTakingOff;
        hold_ = p_;
        hold_.z() = o_.ground_z_m + o_.takeoff_height_m;
        return "";
      case CommandType::kLand:
        if (mode_ == FlightMode::kLanded) return "already landed";
        mode_ = FlightMode::kLanding;
        hold_ = p_;
        return "";
      default:
        return "not a flight command";
    }
  }

  void Step(Time now, double dt_s) {
    if (o_.frozen) return;
    Eigen::Vector3d sp = Eigen::Vector3d::Zero();
    double yaw_rate = 0;
    if (mode_ == FlightMode::kVelocity && ToSeconds(now - *last_velocity_) > o_.deadman_s) {
      ++deadman_expiries_;
      EnterHold();
    }
    switch (mode_) {
      case FlightMode::kLanded:
        v_.setZero();
        return;
      case FlightMode::kVelocity: {
        const double c = std::cos(yaw_), s = std::sin(yaw_);
        sp = {c * body_sp_.x() - s * body_sp_.y(), s * body_sp_.x() + c * body_sp_.y(),
              body_sp_.z()};
        yaw_rate = yaw_rate_sp_;
        break;
      }
      case FlightMode::kHold:
        sp = o_.hold_gain_per_s * (hold_ - p_);
        break;
      case FlightMode::kTakingOff:
        sp = o_.hold_gain_per_s * (hold_ - p_);
        sp.z() = o_.climb_mps;
        if (p_.z() >= hold_.z() - 0.05) EnterHold();
        break;
      case FlightMode::kLanding:
        sp = o_.hold_gain_per_s * (hold_ - p_);
        sp.z() = -o_.descend_mps;
        break;
      case FlightMode::kGoTo:  // missions fly go-to steps with velocity commands
      case FlightMode::kVirtualPoint:
      case FlightMode::kReturning:
        sp = o_.hold_gain_per_s * (hold_ - p_);
        break;
    }
    if (sp.head<2>().norm() > o_.max_speed_mps)
      sp.head<2>() *= o_.max_speed_mps / sp.head<2>().norm();
    v_ += (sp - v_) * std::min(1.0, dt_s / o_.lag_s);
    p_ += v_ * dt_s;
    yaw_ = std::remainder(yaw_ + yaw_rate * dt_s, 2 * kPi);
    path_m_ += v_.norm() * dt_s;
    if (mode_ == FlightMode::kLanding && p_.z() <= o_.ground_z_m) {
      p_.z() = o_.ground_z_m;
      v_.setZero();
      mode_ = FlightMode::kLanded;
    }
  }

  const Eigen::Vector3d& position() const { return p_; }
  double yaw() const { return yaw_; }
  FlightMode mode() const { return mode_; }
  int deadman_expiries() const { return deadman_expiries_; }
  double max_velocity_gap_s() const { return max_velocity_gap_s_; }
  const std::vector<protocol::Command>& commands() const { return commands_; }

 private:
  void EnterHold() {
    mode_ = FlightMode::kHold;
    hold_ = p_;
  }

  const Options o_;
  Eigen::Vector3d p_;
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero();
  double yaw_;
  FlightMode mode_;
  Eigen::Vector3d hold_;
  Eigen::Vector3d body_sp_ = Eigen::Vector3d::Zero();
  double yaw_rate_sp_ = 0;
  std::optional<Time> last_velocity_;
  double max_velocity_gap_s_ = 0;
  int deadman_expiries_ = 0;
  double path_m_ = 0;
  std::vector<protocol::Command> commands_;
};

mission::Mission Parse(const std::string& yaml) {
  std::string error;
  std::optional<mission::Mission> m = mission::ParseMission(yaml, &error);
  EXPECT_TRUE(m) << error;
  return m ? *m : mission::Mission();
}

// Flies a mission on a PointVehicle the way the agent does: Tick every control tick, the command
// executed at once and its result reported, then physics.
class MissionExecutorTest : public ::testing::Test {
 protected:
  // Runs until the mission ends or max_s pass; calls after_tick after each tick.
  void Fly(MissionExecutor* ex, PointVehicle* v, double max_s = 120, double tick_s = 0.005,
           bool pass_mode = true, const std::function<void(Time)>& after_tick = nullptr) {
    const Duration tick = Seconds(tick_s);
    for (t_ = Time{0}; t_ < Seconds(max_s) && !ex->finished(); t_ += tick) {
      const std::optional<protocol::Command> c =
          ex->Tick(t_, v->position(), v->yaw(),
                   pass_mode ? std::optional<FlightMode>(v->mode()) : std::nullopt);
      if (c) ex->OnCommandResult(v->Execute(*c, t_), t_);
      v->Step(t_, tick_s);
      if (after_tick) after_tick(t_);
    }
  }

  MissionExecutor Make(const std::string& yaml) {
    return MissionExecutor(Parse(yaml), [this](const std::string& l) { lines_.push_back(l); });
  }

  std::string Output() const {
    std::string out;
    for (const auto& l : lines_) out += l + "\n";
    return out;
  }

  Time t_{};
  std::vector<std::string> lines_;
};

TEST_F(MissionExecutorTest, FliesTakeoffVelocityGotoAndLanding) {
  MissionExecutor ex = Make(R"(
mission:
  - {action: take_control}
  - {action: takeoff}
  - {action: velocity, forward_mps: 0.5, duration_s: 2}
  - {action: goto, position_m: [3.0, 4.0, 1.5], yaw_deg: 0, tolerance_m: 0.1}
  - {action: hold, duration_s: 1}
  - {action: land}
)");
  PointVehicle::Options o;
  o.start_yaw_rad = kPi / 2;  // facing +y: the velocity leg flies along +y
  PointVehicle v(o);
  std::optional<Eigen::Vector3d> at_waypoint;
  std::optional<Eigen::Vector3d> after_leg;
  std::optional<Time> takeoff_over;
  Fly(&ex, &v, 120, 0.005, true, [&](Time t) {
    if (!takeoff_over && ex.steps_completed() == 2) takeoff_over = t;
    if (!after_leg && ex.steps_completed() == 3) after_leg = v.position();
    if (!at_waypoint && ex.steps_completed() == 4) at_waypoint = v.position();
  });
  ASSERT_TRUE(ex.finished()) << Output();
  EXPECT_TRUE(ex.succeeded()) << ex.failure() << "\n" << Output();
  EXPECT_EQ(ex.steps_completed(), 6u);
  EXPECT_EQ(ex.failure(), "");
  // The takeoff step waited for the climb (1 m at 0.5 m/s) instead of ending at once.
  ASSERT_TRUE(takeoff_over);
  EXPECT_GT(ToSeconds(*takeoff_over), 1.8);
  ASSERT_TRUE(after_leg);
  EXPECT_NEAR(after_leg->x(), 2.0, 0.05);
  EXPECT_NEAR(after_leg->y(), 2.0 + 0.5 * 2, 0.15);  // 2 s at 0.5 m/s, less the lag
  ASSERT_TRUE(at_waypoint);
  EXPECT_LE((*at_waypoint - Eigen::Vector3d(3.0, 4.0, 1.5)).norm(), 0.1);
  EXPECT_EQ(v.mode(), FlightMode::kLanded);
  EXPECT_NEAR(v.position().x(), 3.0, 0.15);  // landed below the waypoint
  EXPECT_NEAR(v.position().y(), 4.0, 0.15);
  EXPECT_NEAR(v.position().z(), 0.0, 1e-9);
  EXPECT_NEAR(v.yaw(), 0.0, 5 * kPi / 180);
  // Velocity commands came often enough that the deadman never fired.
  EXPECT_EQ(v.deadman_expiries(), 0);
  EXPECT_LE(v.max_velocity_gap_s(), 0.05 + 1e-9);
  EXPECT_GT(ex.setpoints_sent(), 40u);
  // take_control issued nothing: the first command is the takeoff.
  ASSERT_FALSE(v.commands().empty());
  EXPECT_EQ(v.commands().front().type, CommandType::kTakeoff);
  EXPECT_NE(Output().find("mission complete"), std::string::npos) << Output();
  EXPECT_NE(Output().find("step 4/6: goto (3.00, 4.00, 1.50) m, heading 0 deg"), std::string::npos)
      << Output();
}

TEST_F(MissionExecutorTest, VelocityIsResentWithinTheDeadmanAtAnyTickRate) {
  for (double tick_s : {0.001, 0.005, 0.007, 0.02, 0.04}) {
    MissionExecutor ex =
        Make("mission:\n  - {action: velocity, forward_mps: 0.4, duration_s: 3}\n");
    PointVehicle::Options o;
    o.landed = false;
    o.start_m = {2, 2, 1};
    PointVehicle v(o);
    Fly(&ex, &v, 10, tick_s);
    EXPECT_TRUE(ex.succeeded()) << ex.failure();
    EXPECT_EQ(v.deadman_expiries(), 0) << tick_s;
    // 20 Hz, never more than one tick late.
    EXPECT_LE(v.max_velocity_gap_s(), std::max(0.05, tick_s) + tick_s + 1e-9) << tick_s;
    EXPECT_NEAR(static_cast<double>(ex.setpoints_sent()), 3.0 / std::max(0.05, tick_s), 2.0)
        << tick_s;
    // The mission ended on a velocity step: its last command is a hold, so the vehicle stops at
    // once rather than when the deadman expires.
    EXPECT_EQ(v.commands().back().type, CommandType::kHold) << tick_s;
    EXPECT_EQ(v.mode(), FlightMode::kHold);
    EXPECT_NEAR(v.position().x(), 2 + 0.4 * 3, 0.1);
  }
}

TEST_F(MissionExecutorTest, ARefusalFailsTheMissionWithItsReason) {
  MissionExecutor ex = Make(
      "mission:\n  - {action: hold, duration_s: 1}\n  - {action: goto, position_m: [3, 3, 1]}\n");
  PointVehicle v(PointVehicle::Options{});  // landed: the hold is refused
  const std::optional<protocol::Command> c = ex.Tick(Time{0}, v.position(), v.yaw(), v.mode());
  ASSERT_TRUE(c);
  EXPECT_EQ(c->type, CommandType::kHold);
  ex.OnCommandResult(v.Execute(*c, Time{0}), Time{0});
  EXPECT_TRUE(ex.finished());  // at once, not at the next tick
  EXPECT_FALSE(ex.succeeded());
  EXPECT_EQ(ex.failure(), "step 1/2 (hold): hold command refused: landed: nothing to hold");
  EXPECT_EQ(ex.steps_completed(), 0u);
  EXPECT_FALSE(ex.Tick(Seconds(0.1), v.position(), v.yaw(), v.mode()));  // nothing more
  EXPECT_NE(Output().find("mission FAILED: step 1/2 (hold)"), std::string::npos) << Output();

  // A goto while landed: its first velocity setpoint is refused.
  lines_.clear();
  MissionExecutor ex2 = Make("mission:\n  - {action: goto, position_m: [3, 3, 1]}\n");
  PointVehicle v2(PointVehicle::Options{});
  Fly(&ex2, &v2, 5);
  EXPECT_FALSE(ex2.succeeded());
  EXPECT_EQ(ex2.failure(), "step 1/1 (goto): velocity command refused: landed: take off first");
  EXPECT_EQ(v2.commands().size(), 1u);  // no hold after a refusal
}

TEST_F(MissionExecutorTest, TakeoffAndLandingWaitForTheVehicle) {
  const std::string yaml =
      "mission:\n  - {action: takeoff, duration_s: 0.5}\n  - {action: velocity, up_mps: 0.2, "
      "duration_s: 1}\n  - {action: land}\n";
  {
    MissionExecutor ex = Make(yaml);
    PointVehicle v(PointVehicle::Options{});
    Fly(&ex, &v, 60);
    EXPECT_TRUE(ex.succeeded()) << ex.failure() << "\n" << Output();
    EXPECT_EQ(v.mode(), FlightMode::kLanded);  // the mission ended only once it had landed
  }
  {
    // Without the mode, takeoff lasts its duration_s only: 0.5 s is not enough to climb 1 m, and
    // the vehicle refuses the velocity setpoint while still taking off.
    MissionExecutor ex = Make(yaml);
    PointVehicle v(PointVehicle::Options{});
    Fly(&ex, &v, 60, 0.005, /*pass_mode=*/false);
    EXPECT_FALSE(ex.succeeded());
    EXPECT_EQ(ex.failure(),
              "step 2/3 (velocity): velocity command refused: busy taking off: hold first");
  }
  {
    // A vehicle that never finishes its takeoff fails the mission after the manoeuvre timeout.
    MissionExecutorOptions options;
    options.maneuver_timeout_s = 5;
    MissionExecutor ex(Parse(yaml), nullptr, options);
    PointVehicle::Options o;
    o.frozen = true;
    PointVehicle v(o);
    Fly(&ex, &v, 60);
    EXPECT_FALSE(ex.succeeded());
    EXPECT_NE(ex.failure().find("step 1/3 (takeoff) not over after 5 s (mode taking off)"),
              std::string::npos)
        << ex.failure();
    EXPECT_NEAR(ToSeconds(t_), 5.0, 0.01);
  }
}

TEST_F(MissionExecutorTest, GotoTimesOutAndHolds) {
  MissionExecutor ex = Make("mission:\n  - {action: goto, position_m: [5, 2, 1], timeout_s: 4}\n");
  PointVehicle::Options o;
  o.landed = false;
  o.start_m = {2, 2, 1};
  o.frozen = true;  // accepts the setpoints and goes nowhere
  PointVehicle v(o);
  Fly(&ex, &v, 60);
  EXPECT_FALSE(ex.succeeded());
  EXPECT_NE(ex.failure().find("step 1/1 (goto) did not reach the waypoint within 4 s: 3.00 m and "
                              "0 deg off, at (2.00, 2.00, 1.00) m"),
            std::string::npos)
      << ex.failure();
  EXPECT_NEAR(ToSeconds(t_), 4.0, 0.01);
  EXPECT_EQ(v.commands().back().type, CommandType::kHold);  // do not leave it drifting
}

TEST_F(MissionExecutorTest, GotoTurnsInPlace) {
  MissionExecutor ex = Make("mission:\n  - {action: goto, position_m: [2, 2, 1], yaw_deg: -90}\n");
  PointVehicle::Options o;
  o.landed = false;
  o.start_m = {2, 2, 1};
  o.start_yaw_rad = kPi / 2;
  PointVehicle v(o);
  Fly(&ex, &v, 60);
  EXPECT_TRUE(ex.succeeded()) << ex.failure();
  EXPECT_NEAR(std::abs(std::remainder(v.yaw() + kPi / 2, 2 * kPi)), 0, 5 * kPi / 180);
  EXPECT_LT((v.position() - Eigen::Vector3d(2, 2, 1)).norm(), 0.15);
  EXPECT_GT(ToSeconds(t_), kPi / 0.5 - 0.1);  // half a turn at the capped 0.5 rad/s
}

TEST_F(MissionExecutorTest, AnUnreportedResultFailsLoudly) {
  MissionExecutor ex = Make("mission:\n  - {action: hold, duration_s: 1}\n");
  ASSERT_TRUE(ex.Tick(Time{0}, Eigen::Vector3d(0, 0, 1), 0));
  ex.Tick(Seconds(0.01), Eigen::Vector3d(0, 0, 1), 0);
  EXPECT_TRUE(ex.finished());
  EXPECT_EQ(ex.failure(),
            "the result of the last hold command was never reported (OnCommandResult)");
}

// The shipped boiler demo on a point vehicle that starts landed on the platform: it completes in
// under 90 s, keeps 1 m from the chamber's walls and lands back on the platform.
TEST_F(MissionExecutorTest, BoilerDemoFliesOnAPointVehicle) {
  std::string error;
  std::optional<mission::Mission> m = mission::LoadMissionFile(
      kestrel::testing::SourcePath("resources/missions/boiler_demo.yaml"), &error);
  ASSERT_TRUE(m) << error;
  MissionExecutor ex(*m, [this](const std::string& l) { lines_.push_back(l); });
  PointVehicle::Options o;
  o.start_m = {3.8, 5.3, 5.10};
  o.ground_z_m = 5.10;
  o.start_yaw_rad = kPi / 2;
  o.lag_s = 0.4;
  PointVehicle v(o);
  double min_wall_m = 1e9, min_y_m = 1e9, max_z_m = 0;
  Fly(&ex, &v, 200, 0.005, true, [&](Time) {
    const Eigen::Vector3d& p = v.position();
    min_wall_m = std::min({min_wall_m, p.x(), 7.6 - p.x(), p.y(), 11.0 - p.y()});
    min_y_m = std::min(min_y_m, p.y());
    max_z_m = std::max(max_z_m, p.z());
  });
  EXPECT_TRUE(ex.succeeded()) << ex.failure() << "\n" << Output();
  EXPECT_LT(ToSeconds(t_), 90.0) << Output();
  EXPECT_GE(min_wall_m, 1.0);
  EXPECT_NEAR(min_y_m, 1.2, 0.16);
  EXPECT_NEAR(max_z_m, 6.5, 0.2);
  EXPECT_EQ(v.mode(), FlightMode::kLanded);
  EXPECT_NEAR(v.position().x(), 3.8, 0.2);
  EXPECT_NEAR(v.position().y(), 5.3, 0.2);
  EXPECT_EQ(v.deadman_expiries(), 0);
  RecordProperty("boiler_demo_sim_s", std::to_string(ToSeconds(t_)));
  std::printf("boiler demo on the point vehicle: %.1f s of sim time, %llu setpoints\n",
              ToSeconds(t_), static_cast<unsigned long long>(ex.setpoints_sent()));
}

}  // namespace
}  // namespace kestrel::agent::app
