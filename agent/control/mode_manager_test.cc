#include "agent/control/mode_manager.h"

#include <gtest/gtest.h>

#include <cmath>

namespace kestrel::agent::control {
namespace {

using protocol::Command;
using protocol::CommandType;
using protocol::FlightMode;

control::VehicleState Hovering(double x = 2, double y = 2, double z = 1, double yaw = 0) {
  control::VehicleState s;
  s.position_m = {x, y, z};
  s.yaw_rad = yaw;
  return s;
}

Command Velocity(float fwd, float left, float up = 0, float yaw_rate = 0) {
  Command c;
  c.type = CommandType::kVelocity;
  c.velocity_mps[0] = fwd;
  c.velocity_mps[1] = left;
  c.velocity_mps[2] = up;
  c.yaw_rate_radps = yaw_rate;
  return c;
}

TEST(ModeManagerTest, BodyVelocityIsRotatedIntoTheWorldAndClamped) {
  const auto s = Hovering(2, 2, 1, M_PI / 2);  // facing +y
  ModeManager m(ModeOptions{}, s);
  EXPECT_EQ(m.HandleCommand(Velocity(0.5, 0, 0, 0.2f), s, Seconds(1)), "");
  Setpoint sp = m.Update(s, Seconds(1.1));
  EXPECT_EQ(m.mode(), FlightMode::kVelocity);
  EXPECT_NEAR(sp.velocity_mps_world.x(), 0.0, 1e-9);
  EXPECT_NEAR(sp.velocity_mps_world.y(), 0.5, 1e-6);
  EXPECT_NEAR(sp.yaw_rate_radps, 0.2, 1e-6);
  EXPECT_EQ(m.HandleCommand(Velocity(3, 4, 2, 9), s, Seconds(1.2)), "");
  sp = m.Update(s, Seconds(1.2));
  EXPECT_NEAR(sp.velocity_mps_world.head<2>().norm(), 1.0, 1e-9);  // max_speed_mps
  EXPECT_NEAR(sp.velocity_mps_world.z(), 0.5, 1e-9);               // max_climb_mps
  EXPECT_NEAR(sp.yaw_rate_radps, 1.0, 1e-9);                       // max_yaw_rate_radps
}

TEST(ModeManagerTest, AStaleVelocityCommandExpiresIntoHold) {
  const auto s = Hovering();
  ModeManager m(ModeOptions{}, s);
  ASSERT_EQ(m.HandleCommand(Velocity(0.5, 0), s, Seconds(1)), "");
  m.Update(s, Seconds(1.5));
  EXPECT_EQ(m.mode(), FlightMode::kVelocity);
  EXPECT_TRUE(m.TakeEvents().empty());
  const Setpoint sp = m.Update(s, Seconds(1.51));
  EXPECT_EQ(m.mode(), FlightMode::kHold);
  EXPECT_NEAR(sp.velocity_mps_world.norm(), 0.0, 1e-9);  // holding where it is
  const auto events = m.TakeEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_NE(events[0].text.find("expired"), std::string::npos);
}

TEST(ModeManagerTest, HoldKeepsTheHoldPointAndHeading) {
  auto s = Hovering(2, 2, 1, 0.3);
  ModeManager m(ModeOptions{}, s);
  ASSERT_EQ(
      m.HandleCommand(Command{0, CommandType::kHold, {}, 0, FlightMode::kHold}, s, Seconds(1)), "");
  s.position_m.x() += 0.2;  // drifted
  s.yaw_rad = 0.5;
  const Setpoint sp = m.Update(s, Seconds(2));
  EXPECT_EQ(sp.kind, Setpoint::Kind::kPosition);
  EXPECT_NEAR(sp.position_m.x(), 2.0, 1e-9);
  EXPECT_NEAR(sp.yaw_rad, 0.3, 1e-9);
}

TEST(ModeManagerTest, LandedRefusesMotionUntilTakeoffThenLands) {
  auto s = Hovering(2, 2, 0);
  s.on_ground = true;
  ModeManager m(ModeOptions{}, s);
  EXPECT_EQ(m.mode(), FlightMode::kLanded);
  EXPECT_EQ(m.HandleCommand(Velocity(0.5, 0), s, Seconds(1)), "landed: take off first");
  EXPECT_EQ(
      m.HandleCommand(Command{0, CommandType::kLand, {}, 0, FlightMode::kHold}, s, Seconds(1)),
      "already landed");
  ASSERT_EQ(
      m.HandleCommand(Command{0, CommandType::kTakeoff, {}, 0, FlightMode::kHold}, s, Seconds(1)),
      "");
  EXPECT_EQ(m.mode(), FlightMode::kTakingOff);
  // Fly the setpoint as a perfect vehicle would.
  Time now = Seconds(1);
  for (int i = 0; i < 1000 && m.mode() == FlightMode::kTakingOff; ++i) {
    now += Seconds(0.01);
    const Setpoint sp = m.Update(s, now);
    ASSERT_FALSE(std::isnan(sp.climb_mps));
    EXPECT_TRUE(sp.floor_allowed);
    s.position_m.z() += sp.climb_mps * 0.01;
    s.on_ground = false;
  }
  EXPECT_EQ(m.mode(), FlightMode::kHold);
  EXPECT_NEAR(s.position_m.z(), 1.0, 0.06);
  ASSERT_TRUE(m.home());
  EXPECT_NEAR(m.home()->z(), 1.0, 1e-9);  // home is the hover point above the pad
  ASSERT_EQ(m.HandleCommand(Command{0, CommandType::kLand, {}, 0, FlightMode::kHold}, s, now), "");
  for (int i = 0; i < 2000 && m.mode() == FlightMode::kLanding; ++i) {
    now += Seconds(0.01);
    const Setpoint sp = m.Update(s, now);
    s.position_m.z() += (std::isnan(sp.climb_mps) ? 0.0 : sp.climb_mps) * 0.01;
    if (s.position_m.z() <= 0) {
      s.position_m.z() = 0;
      s.on_ground = true;
    }
  }
  EXPECT_EQ(m.mode(), FlightMode::kLanded);
  EXPECT_EQ(m.Update(s, now).kind, Setpoint::Kind::kMotorsOff);
}

TEST(ModeManagerTest, RefusesNonFiniteVelocityAndUnsettableModes) {
  const auto s = Hovering();
  ModeManager m(ModeOptions{}, s);
  EXPECT_EQ(m.HandleCommand(Velocity(NAN, 0), s, Seconds(1)), "velocity must be finite");
  Command set_mode{0, CommandType::kSetMode, {}, 0, FlightMode::kVelocity};
  EXPECT_NE(m.HandleCommand(set_mode, s, Seconds(1)).find("cannot be set directly"),
            std::string::npos);
  EXPECT_EQ(m.mode(), FlightMode::kHold);
}

TEST(ModeManagerTest, FailsafeHoldIsReportedOnce) {
  const auto s = Hovering();
  ModeManager m(ModeOptions{}, s);
  ASSERT_EQ(m.HandleCommand(Velocity(0.5, 0), s, Seconds(1)), "");
  m.Hold(s, "link lost");
  m.Hold(s, "link lost");
  EXPECT_EQ(m.mode(), FlightMode::kHold);
  const auto events = m.TakeEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].text, "holding position: link lost");
}

Command GoTo(float x, float y, float z, float yaw, CommandType type = CommandType::kGoTo) {
  Command c;
  c.type = type;
  c.position_m[0] = x;
  c.position_m[1] = y;
  c.position_m[2] = z;
  c.yaw_rad = yaw;
  return c;
}

TEST(ModeManagerTest, GoToFliesToTheTargetAndHoldsThere) {
  auto s = Hovering(2, 2, 1, 0);
  ModeManager m(ModeOptions{}, s);
  ASSERT_EQ(m.HandleCommand(GoTo(4, 3, 2, 1.0f), s, Seconds(1)), "");
  EXPECT_EQ(m.mode(), FlightMode::kGoTo);
  Setpoint sp = m.Update(s, Seconds(1.01));
  EXPECT_EQ(sp.kind, Setpoint::Kind::kPosition);
  EXPECT_NEAR(sp.position_m.z(), 2, 1e-6);  // the climb first (GoToClimbsBefore...)
  EXPECT_NEAR(sp.yaw_rad, 1.0, 1e-6);
  s.position_m.z() = 2.0;
  sp = m.Update(s, Seconds(2));
  EXPECT_NEAR(sp.position_m.x(), 4, 1e-6);
  s.position_m = {3.97, 3.02, 2.0};  // within goto_tolerance_m
  s.yaw_rad = 0.98;
  m.Update(s, Seconds(5));
  EXPECT_EQ(m.mode(), FlightMode::kHold);
  sp = m.Update(s, Seconds(5.01));
  EXPECT_NEAR(sp.position_m.x(), 4, 1e-6);  // holds the target, not where it stopped
  const auto events = m.TakeEvents();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().text, "go-to reached: holding");
}

TEST(ModeManagerTest, GoToClimbsBeforeMovingOffAndDescendsOverTheTarget) {
  auto s = Hovering(2, 2, 1, 0);
  ModeManager m(ModeOptions{}, s);
  ASSERT_EQ(m.HandleCommand(GoTo(5, 2, 3, 0), s, Seconds(1)), "");
  Setpoint sp = m.Update(s, Seconds(1.01));
  EXPECT_NEAR(sp.position_m.x(), 2, 1e-9);  // straight up first
  EXPECT_NEAR(sp.position_m.z(), 3, 1e-9);
  s.position_m.z() = 2.9;
  sp = m.Update(s, Seconds(2));
  EXPECT_NEAR(sp.position_m.x(), 5, 1e-9);  // then across
  s.position_m = {5, 2, 2.9};
  ASSERT_EQ(m.HandleCommand(GoTo(2, 2, 1, 0), s, Seconds(3)), "");
  sp = m.Update(s, Seconds(3.01));
  EXPECT_NEAR(sp.position_m.x(), 2, 1e-9);  // across at the height it is
  EXPECT_NEAR(sp.position_m.z(), 2.9, 1e-9);
  s.position_m = {2.05, 2, 2.9};
  sp = m.Update(s, Seconds(4));
  EXPECT_NEAR(sp.position_m.z(), 1, 1e-9);  // then down over the target
}

TEST(ModeManagerTest, EveryRefusalSaysWhy) {
  auto s = Hovering();
  ModeManager m(ModeOptions{}, s);
  EXPECT_EQ(m.HandleCommand(GoTo(NAN, 0, 1, 0), s, Seconds(1)),
            "go-to refused: position must be finite");
  EXPECT_EQ(m.HandleCommand(GoTo(1, 1, 1, INFINITY), s, Seconds(1)),
            "go-to refused: heading must be finite");
  EXPECT_NE(m.HandleCommand(GoTo(500, 0, 1, 0), s, Seconds(1)).find("go-to refused: target"),
            std::string::npos);
  auto lost = s;
  lost.position_valid = false;
  EXPECT_EQ(m.HandleCommand(GoTo(3, 3, 1, 0), lost, Seconds(1)),
            "go-to refused: localization lost");
  EXPECT_EQ(m.HandleCommand(GoTo(3, 3, 1, 0, CommandType::kVirtualPoint), lost, Seconds(1)),
            "virtual point refused: localization lost");
  EXPECT_EQ(m.HandleCommand(Command{0, CommandType::kReturnHome, {}, 0, FlightMode::kHold}, lost,
                            Seconds(1)),
            "return refused: localization lost");
  EXPECT_EQ(
      m.HandleCommand(Command{0, CommandType::kTakeoff, {}, 0, FlightMode::kHold}, s, Seconds(1)),
      "already flying");
  EXPECT_EQ(m.HandleCommand(Command{0, CommandType::kTakeControl, {}, 0, FlightMode::kHold}, s,
                            Seconds(1)),
            "lease commands are handled by the link");
  EXPECT_EQ(m.mode(), FlightMode::kHold);
  auto ground = Hovering(2, 2, 0);
  ground.on_ground = true;
  ModeManager landed(ModeOptions{}, ground);
  EXPECT_EQ(landed.HandleCommand(GoTo(3, 3, 1, 0), ground, Seconds(1)),
            "go-to refused: landed, take off first");
  EXPECT_EQ(landed.HandleCommand(Command{0, CommandType::kHold, {}, 0, FlightMode::kHold}, ground,
                                 Seconds(1)),
            "landed: nothing to hold");
  EXPECT_EQ(landed.HandleCommand(Command{0, CommandType::kReturnHome, {}, 0, FlightMode::kHold},
                                 ground, Seconds(1)),
            "landed: nothing to return");
  ASSERT_EQ(landed.HandleCommand(Command{0, CommandType::kTakeoff, {}, 0, FlightMode::kHold},
                                 ground, Seconds(1)),
            "");
  EXPECT_EQ(landed.HandleCommand(Velocity(0.5, 0), ground, Seconds(1)),
            "busy taking off: hold first");
  EXPECT_EQ(landed.HandleCommand(GoTo(3, 3, 1, 0), ground, Seconds(1)),
            "go-to refused: busy taking off, hold first");
}

TEST(ModeManagerTest, VirtualPointFollowsTheOperatorsPoint) {
  auto s = Hovering();
  ModeManager m(ModeOptions{}, s);
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(m.HandleCommand(GoTo(2 + 0.1f * i, 2, 1, 0, CommandType::kVirtualPoint), s,
                              Seconds(1 + 0.05 * i)),
              "");
    const Setpoint sp = m.Update(s, Seconds(1 + 0.05 * i));
    EXPECT_NEAR(sp.position_m.x(), 2 + 0.1 * i, 1e-6);
  }
  EXPECT_EQ(m.mode(), FlightMode::kVirtualPoint);
  m.Update(s, Seconds(10));  // no deadman: the point stays where the operator left it
  EXPECT_EQ(m.mode(), FlightMode::kVirtualPoint);
}

TEST(ModeManagerTest, LosingThePositionHoldsOnTheVelocityEstimate) {
  auto s = Hovering();
  ModeManager m(ModeOptions{}, s);
  ASSERT_EQ(m.HandleCommand(GoTo(4, 2, 1, 0), s, Seconds(1)), "");
  s.position_valid = false;
  Setpoint sp = m.Update(s, Seconds(1.1));
  EXPECT_EQ(m.mode(), FlightMode::kHold);
  EXPECT_EQ(sp.kind, Setpoint::Kind::kVelocity);
  EXPECT_NEAR(sp.velocity_mps_world.norm(), 0, 1e-12);
  s.position_valid = true;
  s.position_m.x() = 2.3;
  sp = m.Update(s, Seconds(1.2));
  EXPECT_EQ(sp.kind, Setpoint::Kind::kPosition);
  EXPECT_NEAR(sp.position_m.x(), 2.3, 1e-9);  // holds where it is now
}

TEST(ModeManagerTest, ReturnFliesBackAlongThePathAndLands) {
  auto s = Hovering(0, 0, 0);
  s.on_ground = true;
  ModeManager m(ModeOptions{}, s);
  ASSERT_EQ(
      m.HandleCommand(Command{0, CommandType::kTakeoff, {}, 0, FlightMode::kHold}, s, Seconds(0)),
      "");
  s.on_ground = false;
  s.position_m.z() = 1.0;
  m.Update(s, Seconds(1));
  ASSERT_EQ(m.mode(), FlightMode::kHold);
  // Out along an L: 4 m east, then 3 m north.
  for (double x = 0; x <= 4.0; x += 0.1) {
    s.position_m = {x, 0, 1};
    m.Update(s, Seconds(2));
  }
  for (double y = 0; y <= 3.0; y += 0.1) {
    s.position_m = {4, y, 1};
    m.Update(s, Seconds(3));
  }
  ASSERT_EQ(m.HandleCommand(Command{0, CommandType::kReturnHome, {}, 0, FlightMode::kHold}, s,
                            Seconds(4)),
            "");
  EXPECT_EQ(m.mode(), FlightMode::kReturning);
  // A perfect vehicle that jumps to each target: the route goes back through the corner.
  bool passed_corner = false;
  for (int i = 0; i < 200 && m.mode() == FlightMode::kReturning; ++i) {
    const Setpoint sp = m.Update(s, Seconds(5 + i));
    if (m.mode() != FlightMode::kReturning) break;
    EXPECT_LE(sp.max_speed_mps, 0.5);
    if ((sp.position_m - Eigen::Vector3d(4, 0, 1)).norm() < 0.45)
      passed_corner = true;  // a crumb per 0.5 m
    s.position_m = sp.position_m;
  }
  EXPECT_TRUE(passed_corner);
  EXPECT_EQ(m.mode(), FlightMode::kLanding);
  EXPECT_LT(s.position_m.head<2>().norm(), 0.31);
}

TEST(FlownPathTest, DropsCrumbsAndCutsLoops) {
  FlownPath p;
  p.Start({0, 0, 1});
  for (int i = 0; i <= 100; ++i) p.Add({0.05 * i, 0, 1});
  EXPECT_EQ(p.crumbs().size(), 11u);
  EXPECT_NEAR(p.length_m(), 5.0, 1e-9);
  // A loop out and back: coming back near x = 2 cuts it.
  for (int i = 0; i <= 40; ++i) p.Add({5, 0.05 * i, 1});
  for (int i = 0; i <= 60; ++i) p.Add({5 - 0.05 * i, 2, 1});
  for (int i = 0; i <= 40; ++i) p.Add({2, 2 - 0.05 * i, 1});
  EXPECT_LE(p.length_m(), 2.6) << p.crumbs().size()
                               << " crumbs";  // straight back along the first leg
  EXPECT_NEAR(p.crumbs().back().x(), 2.0, 0.5);
  p.Add({NAN, 0, 1});
  EXPECT_TRUE(p.crumbs().back().allFinite());
}

}  // namespace
}  // namespace kestrel::agent::control
