#include "ocu/input/joystick_settings.h"

#include <gtest/gtest.h>

#include <QTemporaryDir>

namespace kestrel::ocu::input {
namespace {

class JoystickSettingsTest : public ::testing::Test {
 protected:
  QString Path() const { return dir_.filePath(QStringLiteral("ocu.ini")); }
  QTemporaryDir dir_;
};

TEST_F(JoystickSettingsTest, RoundTripPerDevice) {
  JoystickMapping mapping = DefaultJoystickMapping(false, 4);
  mapping.axes[1] = {1200, -31000, 30500, 0.12, false, 0.4};
  mapping.channel_axis[static_cast<int>(JoystickChannel::kUp)] = -1;
  mapping.action_button[static_cast<int>(JoystickAction::kEmergencyLand)] = 7;
  const QString guid = QStringLiteral("03000000091200000200000000000000");
  {
    QSettings settings(Path(), QSettings::IniFormat);
    SaveJoystickMapping(settings, guid, QStringLiteral("Flight stick / rev. B"), mapping);
  }
  QSettings settings(Path(), QSettings::IniFormat);
  QString error;
  const auto loaded =
      LoadJoystickMapping(settings, guid, QStringLiteral("Flight stick / rev. B"), &error);
  ASSERT_TRUE(loaded) << error.toStdString();
  ASSERT_EQ(loaded->axes.size(), 4u);
  const AxisCalibration& a = loaded->axes[1];
  EXPECT_EQ(a.centre_raw, 1200);
  EXPECT_EQ(a.min_raw, -31000);
  EXPECT_EQ(a.max_raw, 30500);
  EXPECT_DOUBLE_EQ(a.deadband, 0.12);
  EXPECT_FALSE(a.reversed);
  EXPECT_DOUBLE_EQ(a.expo, 0.4);
  EXPECT_TRUE(loaded->axes[0].reversed);
  EXPECT_EQ(loaded->channel_axis, mapping.channel_axis);
  EXPECT_EQ(loaded->action_button, mapping.action_button);
  // Another device, or the same GUID under another name, has nothing stored.
  EXPECT_FALSE(LoadJoystickMapping(settings, QStringLiteral("0300000009120000010000000000000"),
                                   QStringLiteral("Flight stick / rev. B"), &error));
  EXPECT_FALSE(LoadJoystickMapping(settings, guid, QStringLiteral("Pad"), &error));
  EXPECT_TRUE(error.isEmpty());
  EXPECT_TRUE(JoystickSettingsGroup(guid, QStringLiteral("a/b")).count('/') == 1);
}

TEST_F(JoystickSettingsTest, InvalidValuesAreReportedNotUsed) {
  const QString guid = QStringLiteral("05000000091200000100000000000000");
  const QString name = QStringLiteral("Pad");
  QSettings settings(Path(), QSettings::IniFormat);
  SaveJoystickMapping(settings, guid, name, DefaultJoystickMapping(true, 6));
  const QString group = JoystickSettingsGroup(guid, name);
  QString error;

  settings.setValue(group + QStringLiteral("/axes/2/deadband"), 1.5);
  EXPECT_FALSE(LoadJoystickMapping(settings, guid, name, &error));
  EXPECT_TRUE(error.contains(QStringLiteral("axis 1: deadband 1.5"))) << error.toStdString();

  settings.setValue(group + QStringLiteral("/axes/2/deadband"), QStringLiteral("wide"));
  EXPECT_FALSE(LoadJoystickMapping(settings, guid, name, &error));
  EXPECT_TRUE(error.contains(QStringLiteral("\"wide\" is not a number"))) << error.toStdString();

  settings.setValue(group + QStringLiteral("/axes/2/deadband"), 0.1);
  settings.setValue(group + QStringLiteral("/channels/up"), 9);
  EXPECT_FALSE(LoadJoystickMapping(settings, guid, name, &error));
  EXPECT_TRUE(error.contains(QStringLiteral("channel up: axis 9"))) << error.toStdString();

  settings.setValue(group + QStringLiteral("/channels/up"), 3);
  EXPECT_TRUE(LoadJoystickMapping(settings, guid, name, &error)) << error.toStdString();
}

}  // namespace
}  // namespace kestrel::ocu::input
