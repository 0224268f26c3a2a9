#include "agent/safety/failsafe.h"

#include <gtest/gtest.h>

namespace kestrel::agent::safety {
namespace {

using protocol::CommandType;
using protocol::FailsafeState;

FailsafeInputs Flying(double t_s, double silent_s = 0) {
  FailsafeInputs in;
  in.now = Seconds(t_s);
  in.airborne = true;
  in.controller_present = true;
  in.controller_silent_s = silent_s;
  return in;
}

TEST(FailsafeTest, ASilentControllerMeansHoldThenReturnAndControlIsHandedBackOnTakeControl) {
  Failsafe f(FailsafeOptions{});
  EXPECT_EQ(f.Update(Flying(1.0, 0.7)), FailsafeAction::kNone);
  EXPECT_EQ(f.Update(Flying(1.05, 0.75)), FailsafeAction::kHold);
  EXPECT_EQ(f.state(), FailsafeState::kLinkLostHold);
  EXPECT_NE(f.RefusalFor(CommandType::kVelocity).find("take control to resume"), std::string::npos);
  EXPECT_EQ(f.RefusalFor(CommandType::kTakeControl), "");
  EXPECT_EQ(f.Update(Flying(30.0, 29.7)), FailsafeAction::kNone);
  EXPECT_EQ(f.Update(Flying(31.05, 30.75)), FailsafeAction::kReturn);  // 30 s after the hold
  EXPECT_EQ(f.state(), FailsafeState::kLinkLostReturning);
  // The link comes back: still returning until the operator takes control.
  EXPECT_EQ(f.Update(Flying(40.0, 0.05)), FailsafeAction::kNone);
  EXPECT_EQ(f.state(), FailsafeState::kLinkLostReturning);
  f.OnControlTaken(Seconds(41));
  EXPECT_EQ(f.state(), FailsafeState::kNominal);
  EXPECT_EQ(f.Update(Flying(41.01, 0.01)), FailsafeAction::kHold);
  EXPECT_EQ(f.RefusalFor(CommandType::kVelocity), "");
  const auto events = f.TakeEvents();
  ASSERT_EQ(events.size(), 4u);  // hold, return, regained, handed back
  EXPECT_NE(events[0].text.find("holding"), std::string::npos);
  EXPECT_NE(events[1].text.find("returning"), std::string::npos);
  EXPECT_NE(events[2].text.find("link regained"), std::string::npos);
  EXPECT_NE(events[3].text.find("operator took control"), std::string::npos);
}

TEST(FailsafeTest, LinkLossCanLandInsteadAndIgnoresAnOcuThatNeverTookControl) {
  FailsafeOptions o;
  o.link_lost_return = false;
  o.link_action_after_s = 5;
  Failsafe f(o);
  FailsafeInputs headless = Flying(1, 100);
  headless.controller_present = false;  // a mission without an OCU
  EXPECT_EQ(f.Update(headless), FailsafeAction::kNone);
  EXPECT_EQ(f.state(), FailsafeState::kNominal);
  EXPECT_EQ(f.Update(Flying(2, 1)), FailsafeAction::kHold);
  EXPECT_EQ(f.Update(Flying(7, 6)), FailsafeAction::kLand);
  EXPECT_EQ(f.state(), FailsafeState::kLinkLostLanding);
}

TEST(FailsafeTest, OnTheGroundALinkLossDoesNothing) {
  Failsafe f(FailsafeOptions{});
  FailsafeInputs in = Flying(5, 5);
  in.airborne = false;
  EXPECT_EQ(f.Update(in), FailsafeAction::kNone);
  EXPECT_EQ(f.state(), FailsafeState::kNominal);
}

TEST(FailsafeTest, BatteryWarnsOnceThenReturnsWhenCritical) {
  Failsafe f(FailsafeOptions{});
  FailsafeInputs in = Flying(1);
  in.battery_percent = 29;
  EXPECT_EQ(f.Update(in), FailsafeAction::kNone);
  in.battery_percent = 28;
  EXPECT_EQ(f.Update(in), FailsafeAction::kNone);
  auto events = f.TakeEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_NE(events[0].text.find("battery low"), std::string::npos);
  in.battery_percent = 15;
  EXPECT_EQ(f.Update(in), FailsafeAction::kReturn);
  EXPECT_EQ(f.state(), FailsafeState::kBatteryCritical);
  EXPECT_EQ(f.Update(in), FailsafeAction::kNone);  // once
  EXPECT_EQ(f.RefusalFor(CommandType::kLand), "");
  EXPECT_EQ(f.RefusalFor(CommandType::kHold), "");
  EXPECT_EQ(f.RefusalFor(CommandType::kGoTo),
            "go-to refused: battery critical; only hold and land are accepted");
  // A link loss on top does not take the battery's place.
  in.controller_silent_s = 5;
  EXPECT_EQ(f.Update(in), FailsafeAction::kNone);
  EXPECT_EQ(f.state(), FailsafeState::kBatteryCritical);
}

TEST(FailsafeTest, ABriefLocalizationLossIsToleratedALongOneHolds) {
  Failsafe f(FailsafeOptions{});
  FailsafeInputs in = Flying(1);
  in.localization_lost = true;
  EXPECT_EQ(f.Update(in), FailsafeAction::kNone);
  in.now = Seconds(1.3);
  EXPECT_EQ(f.Update(in), FailsafeAction::kNone);
  in.localization_lost = false;  // back after 0.3 s: nothing happened
  in.now = Seconds(1.35);
  EXPECT_EQ(f.Update(in), FailsafeAction::kNone);
  in.localization_lost = true;
  in.now = Seconds(2.0);
  EXPECT_EQ(f.Update(in), FailsafeAction::kNone);
  in.now = Seconds(2.5);
  EXPECT_EQ(f.Update(in), FailsafeAction::kHold);
  EXPECT_EQ(f.state(), FailsafeState::kLocalizationLost);
  EXPECT_EQ(f.RefusalFor(CommandType::kVelocity), "");  // the operator may fly on the guard
  in.localization_lost = false;
  in.now = Seconds(3);
  EXPECT_EQ(f.Update(in), FailsafeAction::kNone);
  EXPECT_EQ(f.state(), FailsafeState::kNominal);
  const auto events = f.TakeEvents();
  ASSERT_EQ(events.size(), 2u);
  EXPECT_NE(events[1].text.find("localization regained"), std::string::npos);
}

TEST(FailsafeTest, NoScanHoldsUntilScansReturn) {
  Failsafe f(FailsafeOptions{});
  FailsafeInputs in = Flying(1);
  in.scan_hold_required = true;
  EXPECT_EQ(f.Update(in), FailsafeAction::kHold);
  EXPECT_EQ(f.state(), FailsafeState::kNoScan);
  in.scan_hold_required = false;
  EXPECT_EQ(f.Update(in), FailsafeAction::kNone);
  EXPECT_EQ(f.state(), FailsafeState::kNominal);
}

TEST(FailsafeTest, AReturnThatCannotBeFlownLands) {
  FailsafeOptions o;
  o.link_action_after_s = 0;
  Failsafe f(o);
  EXPECT_EQ(f.Update(Flying(1, 1)), FailsafeAction::kHold);
  EXPECT_EQ(f.Update(Flying(1.01, 1.01)), FailsafeAction::kReturn);
  f.ReturnRefused("no flown path", Seconds(1.01));
  EXPECT_EQ(f.state(), FailsafeState::kLinkLostLanding);
}

TEST(FailsafeTest, BadOptionsAreRefusedWithTheReason) {
  FailsafeOptions o;
  o.battery_critical_percent = 40;
  EXPECT_EQ(ValidateFailsafeOptions(o),
            "failsafe battery thresholds must satisfy 0 <= critical < low <= 100");
  EXPECT_THROW(Failsafe{o}, std::invalid_argument);
  o = FailsafeOptions{};
  o.link_hold_after_s = 0;
  EXPECT_EQ(ValidateFailsafeOptions(o), "failsafe.link_hold_after_s must be > 0");
}

}  // namespace
}  // namespace kestrel::agent::safety
