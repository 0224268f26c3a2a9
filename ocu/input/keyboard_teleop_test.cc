#include "ocu/input/keyboard_teleop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace kestrel::ocu::input {
namespace {

using std::chrono::milliseconds;

struct Sent {
  Time at;
  TeleopCommand command;
};

// Steps the teleop every millisecond from `from` to `to` (exclusive), collecting what it sends.
std::vector<Sent> RunTicks(KeyboardTeleop& teleop, Time from, Time to) {
  std::vector<Sent> sent;
  for (Time t = from; t < to; t += milliseconds(1)) {
    if (auto c = teleop.Tick(t)) sent.push_back({t, *c});
  }
  return sent;
}

TEST(KeyboardTeleopTest, PressSendsAtOnceThenAt20Hz) {
  KeyboardTeleop teleop;
  const auto first = teleop.Press(TeleopKey::kForward, Time{0});
  ASSERT_TRUE(first);
  EXPECT_FALSE(first->hold);
  EXPECT_DOUBLE_EQ(first->forward_mps, 0.5);

  const std::vector<Sent> sent = RunTicks(teleop, Time{0}, milliseconds(1000));
  // 0 ms was sent by Press; then 50, 100, ..., 950 ms.
  ASSERT_EQ(sent.size(), 19u);
  for (size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(sent[i].at, milliseconds(50 * (i + 1))) << i;
    EXPECT_FALSE(sent[i].command.hold);
    EXPECT_DOUBLE_EQ(sent[i].command.forward_mps, 0.5);
    EXPECT_DOUBLE_EQ(sent[i].command.left_mps, 0.0);
  }
}

TEST(KeyboardTeleopTest, CadenceSurvivesCoarseTicks) {
  KeyboardTeleop teleop;
  teleop.Press(TeleopKey::kUp, Time{0});
  int count = 0;
  // A 7 ms timer never hits the 50 ms grid exactly; the rate must still be 20 Hz over 10 s.
  for (Time t = milliseconds(7); t < milliseconds(10000); t += milliseconds(7)) {
    if (teleop.Tick(t)) ++count;
  }
  EXPECT_NEAR(count, 199, 1);
}

TEST(KeyboardTeleopTest, ReleasingAllKeysSendsExactlyOneHold) {
  KeyboardTeleop teleop;
  teleop.Press(TeleopKey::kForward, Time{0});
  teleop.Press(TeleopKey::kYawLeft, milliseconds(10));
  RunTicks(teleop, milliseconds(10), milliseconds(200));

  // One key still held: a new setpoint (yaw only), no hold.
  const auto after_first_release = teleop.Release(TeleopKey::kForward, milliseconds(200));
  ASSERT_TRUE(after_first_release);
  EXPECT_FALSE(after_first_release->hold);
  EXPECT_DOUBLE_EQ(after_first_release->forward_mps, 0.0);
  EXPECT_DOUBLE_EQ(after_first_release->yaw_rate_radps, 0.5);

  const auto last = teleop.Release(TeleopKey::kYawLeft, milliseconds(300));
  ASSERT_TRUE(last);
  EXPECT_TRUE(last->hold);
  EXPECT_TRUE(RunTicks(teleop, milliseconds(300), milliseconds(2000)).empty());
  // A stray second release of the same key sends nothing more.
  EXPECT_FALSE(teleop.Release(TeleopKey::kYawLeft, milliseconds(2000)));
}

TEST(KeyboardTeleopTest, FocusLossSendsHoldAndForgetsKeys) {
  KeyboardTeleop teleop;
  teleop.Press(TeleopKey::kLeft, Time{0});
  teleop.Press(TeleopKey::kUp, Time{0});
  const auto hold = teleop.FocusLost(milliseconds(120));
  ASSERT_TRUE(hold);
  EXPECT_TRUE(hold->hold);
  EXPECT_FALSE(teleop.active());
  EXPECT_TRUE(RunTicks(teleop, milliseconds(120), milliseconds(1000)).empty());
  // The releases that arrive after focus returns are for keys already forgotten.
  EXPECT_FALSE(teleop.Release(TeleopKey::kLeft, milliseconds(1000)));
  EXPECT_FALSE(teleop.Release(TeleopKey::kUp, milliseconds(1000)));
  // Even with no key held: an operator who left the window is not watching the vehicle.
  const auto idle_hold = teleop.FocusLost(milliseconds(1100));
  ASSERT_TRUE(idle_hold);
  EXPECT_TRUE(idle_hold->hold);
}

TEST(KeyboardTeleopTest, DiagonalKeepsTheConfiguredSpeed) {
  KeyboardTeleop teleop;
  teleop.Press(TeleopKey::kForward, Time{0});
  const auto c = teleop.Press(TeleopKey::kLeft, Time{0});
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->forward_mps, 0.5 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(c->left_mps, 0.5 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(std::hypot(c->forward_mps, c->left_mps), 0.5, 1e-12);

  KeyboardTeleop back_right;
  back_right.Press(TeleopKey::kBack, Time{0});
  const auto d = back_right.Press(TeleopKey::kRight, Time{0});
  ASSERT_TRUE(d);
  EXPECT_LT(d->forward_mps, 0);
  EXPECT_LT(d->left_mps, 0);
  EXPECT_NEAR(std::hypot(d->forward_mps, d->left_mps), 0.5, 1e-12);
}

TEST(KeyboardTeleopTest, AxesAndConfigurableSpeeds) {
  KeyboardTeleopOptions o;
  o.planar_speed_mps = 1.0;
  o.vertical_speed_mps = 0.2;
  o.yaw_rate_radps = 0.8;
  KeyboardTeleop teleop(o);
  EXPECT_DOUBLE_EQ(teleop.Press(TeleopKey::kBack, Time{0})->forward_mps, -1.0);
  EXPECT_DOUBLE_EQ(teleop.Press(TeleopKey::kDown, Time{0})->up_mps, -0.2);
  EXPECT_DOUBLE_EQ(teleop.Press(TeleopKey::kYawRight, Time{0})->yaw_rate_radps, -0.8);
  // Opposite keys cancel, while the setpoint keeps flowing (keys are still held).
  const auto c = teleop.Press(TeleopKey::kForward, Time{0});
  ASSERT_TRUE(c);
  EXPECT_FALSE(c->hold);
  EXPECT_DOUBLE_EQ(c->forward_mps, 0.0);
  EXPECT_DOUBLE_EQ(c->up_mps, -0.2);
  // A second press of a held key (a missed release) changes nothing.
  EXPECT_FALSE(teleop.Press(TeleopKey::kForward, milliseconds(1)));
}

TEST(KeyboardTeleopTest, SpaceHoldsAndStopsTheStream) {
  KeyboardTeleop teleop;
  teleop.Press(TeleopKey::kForward, Time{0});
  const auto hold = teleop.Press(TeleopKey::kHold, milliseconds(30));
  ASSERT_TRUE(hold);
  EXPECT_TRUE(hold->hold);
  EXPECT_TRUE(RunTicks(teleop, milliseconds(30), milliseconds(500)).empty());
  EXPECT_FALSE(teleop.Release(TeleopKey::kForward, milliseconds(500)));
  // Space pressed with nothing held still sends a hold: it is the stop key.
  ASSERT_TRUE(teleop.Press(TeleopKey::kHold, milliseconds(600)));
}

}  // namespace
}  // namespace kestrel::ocu::input
