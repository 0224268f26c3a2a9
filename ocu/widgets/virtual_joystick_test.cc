#include "ocu/widgets/virtual_joystick.h"

#include <gtest/gtest.h>

#include <QApplication>
#include <QMouseEvent>
#include <QSignalSpy>
#include <QTest>
#include <cmath>

namespace kestrel::ocu::widgets {
namespace {

using std::chrono::milliseconds;
using Stick = VirtualJoystick::Stick;

class VirtualJoystickTest : public ::testing::Test {
 protected:
  void SetUp() override {
    joystick_.resize(400, 200);
    joystick_.SetTimerEnabled(false);
    joystick_.SetClock([this] { return now_; });
    joystick_.show();
    joystick_.activateWindow();
    ASSERT_TRUE(QTest::qWaitForWindowActive(&joystick_));
  }

  void Mouse(QEvent::Type type, const QPointF& at) {
    const Qt::MouseButton button = type == QEvent::MouseMove ? Qt::NoButton : Qt::LeftButton;
    const Qt::MouseButtons held =
        type == QEvent::MouseButtonRelease ? Qt::NoButton : Qt::LeftButton;
    QMouseEvent event(type, at, button, held, Qt::NoModifier);
    QApplication::sendEvent(&joystick_, &event);
  }

  VirtualJoystick joystick_;
  Time now_{0};
};

TEST_F(VirtualJoystickTest, DragGivesTheCommandAndSpringsBack) {
  QSignalSpy velocity(&joystick_, &VirtualJoystick::velocityCommand);
  QSignalSpy hold(&joystick_, &VirtualJoystick::holdCommand);
  const QPointF centre = joystick_.StickCentre(Stick::kTranslation);
  const double radius = joystick_.StickRadius();
  Mouse(QEvent::MouseButtonPress, centre);
  EXPECT_EQ(velocity.count(), 0);  // a touch at the centre is no motion
  // Dragged up by the full radius and beyond: full forward, clamped.
  Mouse(QEvent::MouseMove, centre + QPointF(0, -1.5 * radius));
  ASSERT_EQ(velocity.count(), 1);
  EXPECT_NEAR(velocity.last().at(0).toDouble(), 0.5, 1e-4);
  EXPECT_NEAR(velocity.last().at(1).toDouble(), 0, 1e-9);
  EXPECT_NEAR(joystick_.deflection(Stick::kTranslation).y(), -1, 1e-9);

  // Resent at 20 Hz while held.
  for (int i = 0; i < 100; ++i) {
    now_ += milliseconds(10);
    joystick_.Tick();
  }
  EXPECT_EQ(velocity.count(), 21);

  // Half right: the command goes right (negative left) through the deadband.
  Mouse(QEvent::MouseMove, centre + QPointF(0.5 * radius, 0));
  now_ += milliseconds(50);
  joystick_.Tick();
  EXPECT_NEAR(velocity.last().at(0).toDouble(), 0, 1e-9);
  EXPECT_NEAR(velocity.last().at(1).toDouble(), -0.5 * (0.5 - 0.08) / 0.92, 1e-3);

  Mouse(QEvent::MouseButtonRelease, centre + QPointF(0.5 * radius, 0));
  EXPECT_EQ(hold.count(), 1);
  EXPECT_EQ(joystick_.deflection(Stick::kTranslation), QPointF());
  EXPECT_TRUE(input::IsStill(joystick_.Current()));
  const int sent = velocity.count();
  now_ += milliseconds(500);
  joystick_.Tick();
  EXPECT_EQ(velocity.count(), sent);
}

TEST_F(VirtualJoystickTest, TwoFingersOnBothSticks) {
  QSignalSpy velocity(&joystick_, &VirtualJoystick::velocityCommand);
  QSignalSpy hold(&joystick_, &VirtualJoystick::holdCommand);
  QTouchDevice* screen = QTest::createTouchDevice();
  const QPointF translation = joystick_.StickCentre(Stick::kTranslation);
  const QPointF altitude_yaw = joystick_.StickCentre(Stick::kAltitudeYaw);
  const double radius = joystick_.StickRadius();
  QTest::touchEvent(&joystick_, screen)
      .press(0, translation.toPoint(), &joystick_)
      .press(1, altitude_yaw.toPoint(), &joystick_);
  QTest::touchEvent(&joystick_, screen)
      .move(0, (translation + QPointF(-radius, 0)).toPoint(), &joystick_)
      .move(1, (altitude_yaw + QPointF(-radius, -radius)).toPoint(), &joystick_);
  now_ += milliseconds(50);  // the second finger's motion goes out with the next resend
  joystick_.Tick();
  ASSERT_EQ(velocity.count(), 2);
  const QList<QVariant> c = velocity.last();
  EXPECT_NEAR(c.at(1).toDouble(), 0.5, 1e-3);  // left
  // Up and counter-clockwise, the diagonal clamped to the unit circle.
  EXPECT_NEAR(c.at(2).toDouble(), 0.3 * (std::sqrt(0.5) - 0.08) / 0.92, 2e-3);
  EXPECT_NEAR(c.at(3).toDouble(), 0.5 * (std::sqrt(0.5) - 0.08) / 0.92, 2e-3);

  QTest::touchEvent(&joystick_, screen).release(0, translation.toPoint(), &joystick_).stationary(1);
  EXPECT_EQ(joystick_.deflection(Stick::kTranslation), QPointF());
  EXPECT_NE(joystick_.deflection(Stick::kAltitudeYaw), QPointF());
  EXPECT_EQ(hold.count(), 0);
  QTest::touchEvent(&joystick_, screen).release(1, altitude_yaw.toPoint(), &joystick_);
  EXPECT_EQ(hold.count(), 1);
}

TEST_F(VirtualJoystickTest, HidingReleasesTheSticks) {
  QSignalSpy hold(&joystick_, &VirtualJoystick::holdCommand);
  const QPointF centre = joystick_.StickCentre(Stick::kAltitudeYaw);
  Mouse(QEvent::MouseButtonPress, centre + QPointF(0, -joystick_.StickRadius()));
  joystick_.hide();  // the release will never arrive
  EXPECT_EQ(hold.count(), 1);
  EXPECT_EQ(joystick_.deflection(Stick::kAltitudeYaw), QPointF());
}

}  // namespace
}  // namespace kestrel::ocu::widgets

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
