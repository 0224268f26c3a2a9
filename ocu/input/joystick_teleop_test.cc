#include "ocu/input/joystick_teleop.h"

#include <gtest/gtest.h>

#include <QApplication>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QTest>
#include <cmath>
#include <memory>
#include <optional>

#include "ocu/input/joystick_settings.h"
#include "ocu/input/joystick_test_helpers.h"

namespace kestrel::ocu::input {
namespace {

using std::chrono::milliseconds;
using Gate = JoystickTeleop::Gate;

// The game controller's axes and buttons in SDL's order.
constexpr int kLeftX = 0, kLeftY = 1, kRightX = 2, kRightY = 3;
constexpr int kButtonA = 0, kButtonB = 1, kDpadLeft = 13, kDpadRight = 14;

class JoystickTeleopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(devices_.ok()) << devices_.error().toStdString();
    devices_.SetPollingEnabled(false);
    settings_ =
        std::make_unique<QSettings>(dir_.filePath(QStringLiteral("ocu.ini")), QSettings::IniFormat);
    window_.resize(200, 100);
    window_.show();
    window_.activateWindow();
    ASSERT_TRUE(QTest::qWaitForWindowActive(&window_));
    teleop_ = std::make_unique<JoystickTeleop>(&devices_, &window_, settings_.get());
    teleop_->SetClock([this] { return now_; });
  }

  // Advances the manual clock by step and polls, as the poll timer would.
  void Step(Time step = milliseconds(10)) {
    now_ += step;
    devices_.Poll();
  }

  // Polls until the device appears or disappears (SDL delivers hotplug as events).
  bool PollUntilPresent(bool present) {
    for (int i = 0; i < 100 && devices_.present() != present; ++i) Step();
    return devices_.present() == present;
  }

  JoystickDevices devices_;
  QTemporaryDir dir_;
  std::unique_ptr<QSettings> settings_;
  QWidget window_;
  std::unique_ptr<JoystickTeleop> teleop_;
  Time now_{0};
};

TEST_F(JoystickTeleopTest, HotplugAndGameControllerIdentity) {
  QSignalSpy connected(&devices_, &JoystickDevices::deviceConnected);
  QSignalSpy gate(teleop_.get(), &JoystickTeleop::gateChanged);
  Step();
  EXPECT_FALSE(devices_.present());
  EXPECT_EQ(teleop_->gate(), Gate::kNoDevice);
  EXPECT_EQ(teleop_->gateText(), QStringLiteral("No joystick"));

  VirtualSdlJoystick pad("Kestrel test pad", true, 6, 15);
  ASSERT_TRUE(PollUntilPresent(true));
  ASSERT_EQ(connected.count(), 1);
  const JoystickDeviceInfo& info = devices_.device();
  EXPECT_TRUE(info.game_controller);
  EXPECT_EQ(info.guid.size(), 32);
  EXPECT_FALSE(info.name.isEmpty());
  EXPECT_EQ(info.axis_count, SDL_CONTROLLER_AXIS_MAX);
  EXPECT_EQ(teleop_->gate(), Gate::kOpen);
  ASSERT_GE(gate.count(), 1);
  EXPECT_EQ(gate.last().at(0).value<Gate>(), Gate::kOpen);
  // No mapping stored yet: the game controller default.
  EXPECT_EQ(teleop_->mapping().channel_axis[static_cast<int>(JoystickChannel::kForward)], kLeftY);
}

TEST_F(JoystickTeleopTest, RawJoystickWithoutMapping) {
  VirtualSdlJoystick stick("Kestrel test flight stick", false, 3, 4);
  ASSERT_TRUE(PollUntilPresent(true));
  EXPECT_FALSE(devices_.device().game_controller);
  EXPECT_EQ(devices_.device().axis_count, 3);
  EXPECT_EQ(devices_.device().button_count, 4);
  QSignalSpy velocity(teleop_.get(), &JoystickTeleop::velocityCommand);
  stick.SetAxis(1, kAxisRawMin);  // pushed forward
  Step();
  ASSERT_EQ(velocity.count(), 1);
  EXPECT_DOUBLE_EQ(velocity.at(0).at(0).toDouble(), 0.5);
}

TEST_F(JoystickTeleopTest, AxesStreamAt20HzThenOneHold) {
  VirtualSdlJoystick pad("Kestrel test pad", true, 6, 15);
  ASSERT_TRUE(PollUntilPresent(true));
  QSignalSpy velocity(teleop_.get(), &JoystickTeleop::velocityCommand);
  QSignalSpy hold(teleop_.get(), &JoystickTeleop::holdCommand);
  for (int i = 0; i < 20; ++i) Step();
  EXPECT_EQ(velocity.count(), 0);  // sticks at rest send nothing
  EXPECT_EQ(hold.count(), 0);

  pad.SetAxis(kLeftY, kAxisRawMin);       // full forward
  pad.SetAxis(kRightX, kAxisRawMax / 2);  // half right: clockwise
  pad.SetAxis(kRightY, kAxisRawMin);      // full up
  for (int i = 0; i < 100; ++i) Step();   // one second in 10 ms polls
  ASSERT_EQ(velocity.count(), 20);
  for (const QList<QVariant>& c : velocity) {
    EXPECT_DOUBLE_EQ(c.at(0).toDouble(), 0.5);
    EXPECT_DOUBLE_EQ(c.at(1).toDouble(), 0);
    EXPECT_DOUBLE_EQ(c.at(2).toDouble(), 0.3);
    // Half deflection through the default 5 % deadband.
    EXPECT_NEAR(c.at(3).toDouble(), -0.5 * (0.5 - 0.05) / 0.95, 1e-3);
  }
  pad.SetAxis(kLeftY, 0);
  pad.SetAxis(kRightX, 0);
  pad.SetAxis(kRightY, 0);
  Step();
  EXPECT_EQ(hold.count(), 1);
  for (int i = 0; i < 20; ++i) Step();
  EXPECT_EQ(velocity.count(), 20);
  EXPECT_EQ(hold.count(), 1);
}

TEST_F(JoystickTeleopTest, ButtonsTriggerActionsOncePerPress) {
  VirtualSdlJoystick pad("Kestrel test pad", true, 6, 15);
  ASSERT_TRUE(PollUntilPresent(true));
  QSignalSpy actions(teleop_.get(), &JoystickTeleop::actionTriggered);
  pad.SetButton(kButtonA, true);
  for (int i = 0; i < 10; ++i) Step();
  pad.SetButton(kButtonA, false);
  for (int i = 0; i < 10; ++i) Step();
  ASSERT_EQ(actions.count(), 1);
  EXPECT_EQ(actions.at(0).at(0).value<JoystickAction>(), JoystickAction::kCaptureStill);

  // While another window is active only the safety actions act.
  QWidget other;
  other.show();
  other.activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(&other));
  Step();
  EXPECT_EQ(teleop_->gate(), Gate::kWindowInactive);
  pad.SetButton(kButtonA, true);
  pad.SetButton(kButtonB, true);
  Step();
  ASSERT_EQ(actions.count(), 2);
  EXPECT_EQ(actions.at(1).at(0).value<JoystickAction>(), JoystickAction::kHold);
}

TEST_F(JoystickTeleopTest, DetachStopsSendingWithTheReason) {
  auto pad = std::make_unique<VirtualSdlJoystick>("Kestrel test pad", true, 6, 15);
  ASSERT_TRUE(PollUntilPresent(true));
  QSignalSpy velocity(teleop_.get(), &JoystickTeleop::velocityCommand);
  QSignalSpy hold(teleop_.get(), &JoystickTeleop::holdCommand);
  QSignalSpy gate(teleop_.get(), &JoystickTeleop::gateChanged);
  QSignalSpy disconnected(&devices_, &JoystickDevices::deviceDisconnected);
  pad->SetAxis(kLeftX, kAxisRawMin);
  Step();
  ASSERT_EQ(velocity.count(), 1);
  EXPECT_DOUBLE_EQ(velocity.at(0).at(1).toDouble(), 0.5);

  pad.reset();
  ASSERT_TRUE(PollUntilPresent(false));
  EXPECT_EQ(disconnected.count(), 1);
  EXPECT_EQ(hold.count(), 1);
  ASSERT_EQ(gate.count(), 1);
  EXPECT_EQ(gate.at(0).at(0).value<Gate>(), Gate::kNoDevice);
  EXPECT_TRUE(gate.at(0).at(1).toString().startsWith(QStringLiteral("Joystick disconnected")));
  const int sent = velocity.count();
  for (int i = 0; i < 20; ++i) Step();
  EXPECT_EQ(velocity.count(), sent);
}

TEST_F(JoystickTeleopTest, FocusLossAndMinimizingStopSending) {
  VirtualSdlJoystick pad("Kestrel test pad", true, 6, 15);
  ASSERT_TRUE(PollUntilPresent(true));
  QSignalSpy velocity(teleop_.get(), &JoystickTeleop::velocityCommand);
  QSignalSpy hold(teleop_.get(), &JoystickTeleop::holdCommand);
  QSignalSpy gate(teleop_.get(), &JoystickTeleop::gateChanged);
  pad.SetAxis(kLeftY, kAxisRawMin);
  Step();
  ASSERT_EQ(velocity.count(), 1);

  QWidget other;
  other.show();
  other.activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(&other));
  Step();
  EXPECT_EQ(hold.count(), 1);
  ASSERT_EQ(gate.count(), 1);
  EXPECT_EQ(gate.at(0).at(0).value<Gate>(), Gate::kWindowInactive);
  for (int i = 0; i < 10; ++i) Step();
  EXPECT_EQ(velocity.count(), 1);

  window_.activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(&window_));
  Step();
  EXPECT_EQ(teleop_->gate(), Gate::kOpen);
  EXPECT_EQ(velocity.count(), 2);  // the stick still deflected: sending resumes

  window_.showMinimized();
  Step();
  EXPECT_EQ(teleop_->gate(), Gate::kWindowMinimized);
  EXPECT_EQ(hold.count(), 2);

  window_.showNormal();
  window_.activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(&window_));
  teleop_->SetEnabled(false);
  EXPECT_EQ(teleop_->gate(), Gate::kDisabled);
  const int sent = velocity.count();
  for (int i = 0; i < 10; ++i) Step();
  EXPECT_EQ(velocity.count(), sent);
}

// The mode buttons switch the sticks between velocity and a virtual point: the point starts on the
// vehicle, moves at the stick's speed in the vehicle's heading frame, streams at 20 Hz, stops on
// its leash; letting go holds; without a vehicle position the switch is refused with the reason.
TEST_F(JoystickTeleopTest, ModeButtonsSteerAVirtualPoint) {
  VirtualSdlJoystick pad("Kestrel test pad", true, 6, 15);
  ASSERT_TRUE(PollUntilPresent(true));
  std::optional<PointPose> vehicle;
  teleop_->SetVehiclePose([&] { return vehicle; });
  QSignalSpy velocity(teleop_.get(), &JoystickTeleop::velocityCommand);
  QSignalSpy point(teleop_.get(), &JoystickTeleop::virtualPointCommand);
  QSignalSpy hold(teleop_.get(), &JoystickTeleop::holdCommand);
  QSignalSpy steering(teleop_.get(), &JoystickTeleop::steeringChanged);
  auto press = [&](int button) {
    pad.SetButton(button, true);
    for (int i = 0; i < 5; ++i) Step();
    pad.SetButton(button, false);
    for (int i = 0; i < 5; ++i) Step();
  };
  press(kDpadRight);  // no telemetry yet
  EXPECT_EQ(teleop_->steering(), JoystickTeleop::Steering::kVelocity);
  ASSERT_EQ(steering.count(), 1);
  EXPECT_TRUE(steering.last().at(1).toString().contains(QStringLiteral("not known")));

  vehicle = PointPose{2, 3, 1.5, M_PI / 2};  // facing world +y
  press(kDpadRight);
  ASSERT_EQ(teleop_->steering(), JoystickTeleop::Steering::kVirtualPoint);
  pad.SetAxis(kLeftY, kAxisRawMin);      // full forward: 0.5 m/s
  for (int i = 0; i < 100; ++i) Step();  // one second
  EXPECT_EQ(velocity.count(), 0);
  ASSERT_EQ(point.count(), 20);
  EXPECT_NEAR(point.at(0).at(1).toDouble(), 3.025, 1e-6);  // one 50 ms step
  EXPECT_NEAR(point.last().at(0).toDouble(), 2.0, 1e-6);
  EXPECT_NEAR(point.last().at(1).toDouble(), 3.5, 1e-6);
  EXPECT_NEAR(point.last().at(2).toDouble(), 1.5, 1e-6);
  EXPECT_NEAR(point.last().at(3).toDouble(), M_PI / 2, 1e-6);
  for (int i = 0; i < 200; ++i) Step();  // the vehicle has not moved: the leash holds the point
  EXPECT_NEAR(point.last().at(1).toDouble(), 4.0, 1e-6);
  pad.SetAxis(kLeftY, 0);
  Step();
  EXPECT_EQ(hold.count(), 1);

  press(kDpadLeft);
  EXPECT_EQ(teleop_->steering(), JoystickTeleop::Steering::kVelocity);
  pad.SetAxis(kLeftY, kAxisRawMin);
  Step();
  EXPECT_EQ(velocity.count(), 1);
}

TEST_F(JoystickTeleopTest, StoredMappingIsUsedForItsDevice) {
  VirtualSdlJoystick pad("Kestrel test pad", true, 6, 15);
  ASSERT_TRUE(PollUntilPresent(true));
  JoystickMapping mapping = DefaultJoystickMapping(true, SDL_CONTROLLER_AXIS_MAX);
  mapping.axes[kLeftY].reversed = false;  // an operator who flies "inverted"
  mapping.axes[kLeftY].deadband = 0;
  mapping.action_button[static_cast<int>(JoystickAction::kTakeoff)] = kButtonB;
  SaveJoystickMapping(*settings_, devices_.device().guid, devices_.device().name, mapping);
  teleop_->ReloadMapping();
  EXPECT_TRUE(teleop_->mappingError().isEmpty());

  QSignalSpy velocity(teleop_.get(), &JoystickTeleop::velocityCommand);
  QSignalSpy actions(teleop_.get(), &JoystickTeleop::actionTriggered);
  pad.SetAxis(kLeftY, kAxisRawMin / 2);
  pad.SetButton(kButtonB, true);
  Step();
  ASSERT_EQ(velocity.count(), 1);
  EXPECT_NEAR(velocity.at(0).at(0).toDouble(), -0.25, 1e-4);
  ASSERT_EQ(actions.count(), 2);
  EXPECT_EQ(actions.at(0).at(0).value<JoystickAction>(), JoystickAction::kHold);
  EXPECT_EQ(actions.at(1).at(0).value<JoystickAction>(), JoystickAction::kTakeoff);
}

}  // namespace
}  // namespace kestrel::ocu::input

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
