#include "ocu/input/joystick_pipeline.h"

#include <gtest/gtest.h>

#include <cmath>

namespace kestrel::ocu::input {
namespace {

using std::chrono::milliseconds;

AxisCalibration Linear() {
  AxisCalibration c;
  c.deadband = 0;
  return c;
}

TEST(ShapeAxisTest, CentreAndExtentsMapToZeroAndOne) {
  const AxisCalibration c = Linear();
  EXPECT_DOUBLE_EQ(ShapeAxis(0, c), 0);
  EXPECT_DOUBLE_EQ(ShapeAxis(kAxisRawMax, c), 1);
  EXPECT_DOUBLE_EQ(ShapeAxis(kAxisRawMin, c), -1);
  EXPECT_NEAR(ShapeAxis(16384, c), 0.5, 1e-4);
}

TEST(ShapeAxisTest, OffCentreRestScalesEachSideOnItsOwn) {
  AxisCalibration c = Linear();
  c.centre_raw = 2000;  // a worn stick resting off zero
  c.min_raw = -30000;
  c.max_raw = 30000;
  EXPECT_DOUBLE_EQ(ShapeAxis(2000, c), 0);
  EXPECT_DOUBLE_EQ(ShapeAxis(30000, c), 1);
  EXPECT_DOUBLE_EQ(ShapeAxis(-30000, c), -1);
  EXPECT_DOUBLE_EQ(ShapeAxis(16000, c), 0.5);      // half of 28000 above centre
  EXPECT_DOUBLE_EQ(ShapeAxis(-14000, c), -0.5);    // half of 32000 below centre
  EXPECT_DOUBLE_EQ(ShapeAxis(kAxisRawMax, c), 1);  // beyond the calibrated extent: clamped
}

TEST(ShapeAxisTest, DeadbandIsZeroThenRisesWithoutAJump) {
  AxisCalibration c = Linear();
  c.deadband = 0.1;
  c.min_raw = -10000;
  c.max_raw = 10000;
  EXPECT_DOUBLE_EQ(ShapeAxis(999, c), 0);
  EXPECT_DOUBLE_EQ(ShapeAxis(-1000, c), 0);
  EXPECT_NEAR(ShapeAxis(1001, c), 0.0001 / 0.9, 1e-9);
  EXPECT_DOUBLE_EQ(ShapeAxis(5500, c), 0.5);
  EXPECT_DOUBLE_EQ(ShapeAxis(10000, c), 1);
  EXPECT_DOUBLE_EQ(ShapeAxis(-10000, c), -1);
}

TEST(ShapeAxisTest, ReverseAndExpo) {
  AxisCalibration c = Linear();
  c.min_raw = -10000;
  c.max_raw = 10000;
  c.reversed = true;
  EXPECT_DOUBLE_EQ(ShapeAxis(5000, c), -0.5);
  c.expo = 1;  // cubic
  EXPECT_DOUBLE_EQ(ShapeAxis(5000, c), -0.125);
  c.expo = 0.5;
  EXPECT_DOUBLE_EQ(ShapeAxis(-5000, c), 0.5 * 0.5 + 0.5 * 0.125);
  EXPECT_DOUBLE_EQ(ShapeAxis(-10000, c), 1);  // the extents stay the extents
}

TEST(ShapeAxisTest, ADegenerateSideNeverDeflects) {
  AxisCalibration c = Linear();
  c.centre_raw = 500;
  c.max_raw = 500;  // never moved up during calibration
  EXPECT_DOUBLE_EQ(ShapeAxis(20000, c), 0);
  EXPECT_LT(ShapeAxis(-20000, c), 0);
}

TEST(CommandFromAxesTest, DefaultGameControllerMapping) {
  const JoystickMapping mapping = DefaultJoystickMapping(true, 6);
  const KeyboardTeleopOptions limits;
  // Left stick pushed fully up, right stick fully left.
  const TeleopCommand up_left =
      CommandFromAxes({0, kAxisRawMin, kAxisRawMin, 0, 0, 0}, mapping, limits);
  EXPECT_DOUBLE_EQ(up_left.forward_mps, 0.5);
  EXPECT_DOUBLE_EQ(up_left.left_mps, 0);
  EXPECT_DOUBLE_EQ(up_left.yaw_rate_radps, 0.5);  // counter-clockwise
  EXPECT_DOUBLE_EQ(up_left.up_mps, 0);
  EXPECT_FALSE(up_left.hold);
  // Right stick pulled fully down, left stick fully right.
  const TeleopCommand down_right =
      CommandFromAxes({kAxisRawMax, 0, 0, kAxisRawMax, 0, 0}, mapping, limits);
  EXPECT_DOUBLE_EQ(down_right.up_mps, -0.3);
  EXPECT_DOUBLE_EQ(down_right.left_mps, -0.5);
  EXPECT_TRUE(IsStill(CommandFromAxes({100, -200, 300, -400, 0, 0}, mapping, limits)));
}

TEST(CommandFromAxesTest, DiagonalIsNoFasterAndMissingAxesAreCentred) {
  JoystickMapping mapping = DefaultJoystickMapping(false, 2);
  for (AxisCalibration& a : mapping.axes) a.deadband = 0;
  const TeleopCommand c = CommandFromAxes({kAxisRawMin, kAxisRawMin}, mapping, {});
  EXPECT_NEAR(std::hypot(c.forward_mps, c.left_mps), 0.5, 1e-9);
  EXPECT_NEAR(c.forward_mps, c.left_mps, 1e-9);
  EXPECT_DOUBLE_EQ(c.up_mps, 0);  // axes 2 and 3 do not exist on this device
  EXPECT_DOUBLE_EQ(c.yaw_rate_radps, 0);
  EXPECT_DOUBLE_EQ(CommandFromAxes({}, mapping, {}).forward_mps, 0);
}

TEST(CommandFromAxesTest, CustomChannelsAndCalibration) {
  JoystickMapping mapping;
  mapping.axes.resize(3);
  mapping.channel_axis[static_cast<int>(JoystickChannel::kUp)] = 2;
  mapping.axes[2].centre_raw = -32768;  // a throttle resting at one end...
  mapping.axes[2].min_raw = -32768;
  mapping.axes[2].deadband = 0;
  KeyboardTeleopOptions limits;
  limits.vertical_speed_mps = 0.4;
  // ...only climbs, proportionally.
  EXPECT_DOUBLE_EQ(CommandFromAxes({0, 0, -32768}, mapping, limits).up_mps, 0);
  EXPECT_NEAR(CommandFromAxes({0, 0, 0}, mapping, limits).up_mps, 0.2, 1e-4);
  EXPECT_DOUBLE_EQ(CommandFromAxes({0, 0, kAxisRawMax}, mapping, limits).up_mps, 0.4);
  EXPECT_DOUBLE_EQ(CommandFromAxes({kAxisRawMax, kAxisRawMax, 0}, mapping, limits).forward_mps,
                   0);  // unmapped
}

TEST(JoystickMappingTest, ActionsForAButton) {
  JoystickMapping mapping;
  mapping.action_button[static_cast<int>(JoystickAction::kLand)] = 4;
  mapping.action_button[static_cast<int>(JoystickAction::kHold)] = 4;
  EXPECT_EQ(mapping.ActionsFor(4),
            (std::vector<JoystickAction>{JoystickAction::kHold, JoystickAction::kLand}));
  EXPECT_TRUE(mapping.ActionsFor(3).empty());
  EXPECT_TRUE(mapping.ActionsFor(-1).empty());  // -1 means unbound, not a button
}

TEST(ButtonDebouncerTest, EdgesOnceAndBounceIgnored) {
  ButtonDebouncer debouncer(milliseconds(30));
  EXPECT_TRUE(debouncer.Update({false, true}, Time{0}).empty());  // held at connect: no press
  EXPECT_EQ(debouncer.Update({true, true}, milliseconds(10)), std::vector<int>{0});
  EXPECT_TRUE(debouncer.Update({true, true}, milliseconds(20)).empty());   // held: no repeat
  EXPECT_TRUE(debouncer.Update({false, true}, milliseconds(25)).empty());  // bounce
  EXPECT_TRUE(debouncer.Update({true, true}, milliseconds(30)).empty());
  EXPECT_TRUE(debouncer.Update({false, false}, milliseconds(50)).empty());  // real releases
  EXPECT_EQ(debouncer.Update({true, true}, milliseconds(90)), (std::vector<int>{0, 1}));
  debouncer.Reset();
  EXPECT_TRUE(debouncer.Update({true, true}, milliseconds(200)).empty());
}

TEST(CommandStreamTest, SendsAtOnceThenAt20HzThenOneHold) {
  CommandStream stream(20);
  TeleopCommand forward;
  forward.forward_mps = 0.25;
  std::vector<Time> sent;
  for (Time t{0}; t < milliseconds(1000); t += milliseconds(1)) {
    if (auto c = stream.Update(forward, t)) {
      EXPECT_FALSE(c->hold);
      EXPECT_DOUBLE_EQ(c->forward_mps, 0.25);
      sent.push_back(t);
    }
  }
  ASSERT_EQ(sent.size(), 20u);
  for (size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(sent[i], milliseconds(50) * i);
  auto hold = stream.Update(TeleopCommand{}, milliseconds(1000));
  ASSERT_TRUE(hold);
  EXPECT_TRUE(hold->hold);
  EXPECT_FALSE(stream.Update(TeleopCommand{}, milliseconds(1050)));  // at rest: silent
  EXPECT_FALSE(stream.Stop());
  ASSERT_TRUE(stream.Update(forward, milliseconds(1100)));
  EXPECT_TRUE(stream.Stop()->hold);
  EXPECT_FALSE(stream.streaming());
}

}  // namespace
}  // namespace kestrel::ocu::input
