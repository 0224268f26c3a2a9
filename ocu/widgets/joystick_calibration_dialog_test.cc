#include "ocu/widgets/joystick_calibration_dialog.h"

#include <gtest/gtest.h>

#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QSignalSpy>
#include <QTemporaryDir>

#include "ocu/input/joystick_settings.h"
#include "ocu/input/joystick_test_helpers.h"

namespace kestrel::ocu::widgets {
namespace {

using input::JoystickAction;
using input::JoystickChannel;

class JoystickCalibrationDialogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(devices_.ok()) << devices_.error().toStdString();
    devices_.SetPollingEnabled(false);
    settings_ =
        std::make_unique<QSettings>(dir_.filePath(QStringLiteral("ocu.ini")), QSettings::IniFormat);
    stick_ = std::make_unique<input::VirtualSdlJoystick>("Kestrel test flight stick", false, 3, 4);
    for (int i = 0; i < 100 && !devices_.present(); ++i) devices_.Poll();
    ASSERT_TRUE(devices_.present());
  }

  void Poll(int times = 1) {
    for (int i = 0; i < times; ++i) devices_.Poll();
  }

  input::JoystickDevices devices_;
  QTemporaryDir dir_;
  std::unique_ptr<QSettings> settings_;
  std::unique_ptr<input::VirtualSdlJoystick> stick_;
};

TEST_F(JoystickCalibrationDialogTest, WalksThroughAndSavesForTheDevice) {
  QWidget window;
  input::JoystickTeleop teleop(&devices_, &window, settings_.get());
  auto dialog_owner =
      std::make_unique<JoystickCalibrationDialog>(&devices_, settings_.get(), &teleop);
  JoystickCalibrationDialog& dialog = *dialog_owner;
  EXPECT_EQ(teleop.gate(), input::JoystickTeleop::Gate::kDisabled);
  QSignalSpy actions(&teleop, &input::JoystickTeleop::actionTriggered);
  QSignalSpy saved(&dialog, &JoystickCalibrationDialog::mappingSaved);
  EXPECT_EQ(dialog.page(), JoystickCalibrationDialog::kCentrePage);

  // Centre: axis 0 rests off centre, axis 2 (a throttle) at its low end.
  stick_->SetAxis(0, 1500);
  stick_->SetAxis(2, input::kAxisRawMin);
  Poll(5);
  dialog.Next();
  EXPECT_EQ(dialog.mapping().axes[0].centre_raw, 1500);
  EXPECT_EQ(dialog.mapping().axes[1].centre_raw, 0);

  // Extents: axis 0 moved to both ends (short of SDL's range), the throttle only up, axis 1 not.
  ASSERT_EQ(dialog.page(), JoystickCalibrationDialog::kExtentsPage);
  for (int value : {-30000, 31000, 1500}) {
    stick_->SetAxis(0, value);
    Poll();
  }
  stick_->SetAxis(2, 32000);
  Poll();
  stick_->SetAxis(2, input::kAxisRawMin);
  Poll();
  dialog.Next();
  const input::AxisCalibration& x = dialog.mapping().axes[0];
  EXPECT_EQ(x.min_raw, -30000);
  EXPECT_EQ(x.max_raw, 31000);
  EXPECT_EQ(dialog.mapping().axes[1].min_raw, input::kAxisRawMin);  // untouched: full range
  EXPECT_EQ(dialog.mapping().axes[2].min_raw, input::kAxisRawMin);
  EXPECT_EQ(dialog.mapping().axes[2].max_raw, 32000);

  // Axes: the throttle climbs, not reversed, with expo; axis 0 moves from left to yaw.
  ASSERT_EQ(dialog.page(), JoystickCalibrationDialog::kAxesPage);
  auto* throttle = dialog.findChild<QComboBox*>(QStringLiteral("channel_2"));
  ASSERT_TRUE(throttle);
  throttle->setCurrentIndex(throttle->findData(static_cast<int>(JoystickChannel::kUp)));
  dialog.findChild<QCheckBox*>(QStringLiteral("reversed_2"))->setChecked(false);
  dialog.findChild<QDoubleSpinBox*>(QStringLiteral("expo_2"))->setValue(0.5);
  dialog.findChild<QDoubleSpinBox*>(QStringLiteral("deadband_0"))->setValue(10);
  auto* x_channel = dialog.findChild<QComboBox*>(QStringLiteral("channel_0"));
  x_channel->setCurrentIndex(x_channel->findData(static_cast<int>(JoystickChannel::kYawRate)));
  const auto& channels = dialog.mapping().channel_axis;
  EXPECT_EQ(channels[static_cast<int>(JoystickChannel::kUp)], 2);
  EXPECT_EQ(channels[static_cast<int>(JoystickChannel::kYawRate)], 0);  // taken from axis 2
  EXPECT_EQ(channels[static_cast<int>(JoystickChannel::kLeft)], -1);
  EXPECT_EQ(dialog.findChild<QComboBox*>(QStringLiteral("channel_2"))->currentData().toInt(),
            static_cast<int>(JoystickChannel::kUp));
  dialog.Next();

  // Buttons: "press the button for Capture still", then recording and zoom in; the rest kept.
  ASSERT_EQ(dialog.page(), JoystickCalibrationDialog::kButtonsPage);
  EXPECT_EQ(dialog.currentAction(), static_cast<int>(JoystickAction::kCaptureStill));
  EXPECT_TRUE(dialog.findChild<QLabel*>(QStringLiteral("button_prompt"))
                  ->text()
                  .contains(QStringLiteral("Capture still")));
  stick_->SetButton(3, true);
  Poll();
  stick_->SetButton(3, false);
  Poll();
  EXPECT_EQ(dialog.currentAction(), static_cast<int>(JoystickAction::kToggleRecording));
  stick_->SetButton(2, true);
  Poll();
  EXPECT_EQ(dialog.currentAction(), static_cast<int>(JoystickAction::kZoomIn));
  stick_->SetButton(1, true);  // also Hold's: the paused teleop must not hold
  Poll();
  EXPECT_EQ(dialog.currentAction(), static_cast<int>(JoystickAction::kZoomOut));
  ASSERT_TRUE(dialog.Save());
  EXPECT_EQ(saved.count(), 1);

  QString error;
  const auto stored = input::LoadJoystickMapping(*settings_, devices_.device().guid,
                                                 devices_.device().name, &error);
  ASSERT_TRUE(stored) << error.toStdString();
  EXPECT_EQ(stored->axes[0].centre_raw, 1500);
  EXPECT_DOUBLE_EQ(stored->axes[0].deadband, 0.1);
  EXPECT_DOUBLE_EQ(stored->axes[2].expo, 0.5);
  EXPECT_FALSE(stored->axes[2].reversed);
  EXPECT_EQ(stored->channel_axis, dialog.mapping().channel_axis);
  EXPECT_EQ(stored->action_button[static_cast<int>(JoystickAction::kCaptureStill)], 3);
  EXPECT_EQ(stored->action_button[static_cast<int>(JoystickAction::kToggleRecording)], 2);
  EXPECT_EQ(stored->action_button[static_cast<int>(JoystickAction::kZoomIn)], 1);
  EXPECT_EQ(stored->action_button[static_cast<int>(JoystickAction::kHold)], 1);  // default kept
  // The buttons pressed here did nothing; the teleop flies with the new mapping again.
  EXPECT_EQ(actions.count(), 0);
  EXPECT_EQ(teleop.mapping().channel_axis, stored->channel_axis);
  dialog_owner.reset();
  EXPECT_NE(teleop.gate(), input::JoystickTeleop::Gate::kDisabled);
  // The throttle at mid travel, through the calibrated range, the deadband and the expo.
  const double d = (32768.0 / (32000 + 32768) - 0.05) / 0.95;
  EXPECT_NEAR(input::ShapeAxis(0, stored->axes[2]), 0.5 * d + 0.5 * d * d * d, 1e-9);
}

TEST_F(JoystickCalibrationDialogTest, UnpluggingBlocksSaving) {
  JoystickCalibrationDialog dialog(&devices_, settings_.get(), nullptr);
  stick_.reset();
  for (int i = 0; i < 100 && devices_.present(); ++i) devices_.Poll();
  ASSERT_FALSE(devices_.present());
  EXPECT_FALSE(dialog.Save());
  EXPECT_FALSE(input::LoadJoystickMapping(*settings_, devices_.device().guid,
                                          devices_.device().name, nullptr));
}

}  // namespace
}  // namespace kestrel::ocu::widgets

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
