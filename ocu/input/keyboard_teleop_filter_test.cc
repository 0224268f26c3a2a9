#include "ocu/input/keyboard_teleop_filter.h"

#include <gtest/gtest.h>

#include <QApplication>
#include <QElapsedTimer>
#include <QKeyEvent>
#include <QLineEdit>
#include <QPushButton>
#include <QSignalSpy>
#include <QTest>
#include <QVBoxLayout>
#include <QWidget>

namespace kestrel::ocu::input {
namespace {

// Sends a key event as the window system would, to the widget with focus.
void SendKey(QWidget* target, QEvent::Type type, int key, bool auto_repeat = false) {
  QKeyEvent event(type, key, Qt::NoModifier, QString(), auto_repeat);
  QApplication::sendEvent(target, &event);
}

class KeyboardTeleopFilterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto* layout = new QVBoxLayout(&window_);
    button_ = new QPushButton(QStringLiteral("Land"), &window_);
    layout->addWidget(button_);
    filter_ = std::make_unique<KeyboardTeleopFilter>(&window_);
    qApp->installEventFilter(filter_.get());
  }
  void TearDown() override { qApp->removeEventFilter(filter_.get()); }

  QWidget window_;
  QPushButton* button_ = nullptr;
  std::unique_ptr<KeyboardTeleopFilter> filter_;
};

TEST_F(KeyboardTeleopFilterTest, MapsTheKeys) {
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_W), TeleopKey::kForward);
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_Up), TeleopKey::kForward);
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_S), TeleopKey::kBack);
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_Down), TeleopKey::kBack);
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_A), TeleopKey::kLeft);
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_Left), TeleopKey::kLeft);
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_D), TeleopKey::kRight);
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_Right), TeleopKey::kRight);
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_Q), TeleopKey::kYawLeft);
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_E), TeleopKey::kYawRight);
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_R), TeleopKey::kUp);
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_F), TeleopKey::kDown);
  EXPECT_EQ(KeyboardTeleopFilter::MapKey(Qt::Key_Space), TeleopKey::kHold);
  EXPECT_FALSE(KeyboardTeleopFilter::MapKey(Qt::Key_X));
}

TEST_F(KeyboardTeleopFilterTest, KeysToCommandsIgnoringAutoRepeat) {
  QSignalSpy velocity(filter_.get(), &KeyboardTeleopFilter::velocityCommand);
  QSignalSpy hold(filter_.get(), &KeyboardTeleopFilter::holdCommand);
  SendKey(button_, QEvent::KeyPress, Qt::Key_W);  // a child of the window has the focus
  ASSERT_EQ(velocity.count(), 1);
  EXPECT_DOUBLE_EQ(velocity.at(0).at(0).toDouble(), 0.5);
  SendKey(button_, QEvent::KeyRelease, Qt::Key_W, true);  // auto-repeat pairs: not a release
  SendKey(button_, QEvent::KeyPress, Qt::Key_W, true);
  EXPECT_EQ(hold.count(), 0);
  EXPECT_EQ(velocity.count(), 1);
  // The resend timer keeps the stream going while the key is held (its 20 Hz cadence is tested
  // on a manual clock in keyboard_teleop_test; a loaded machine may starve this event loop).
  QElapsedTimer held;
  held.start();
  QTest::qWait(230);
  const double at_most = 1 + held.elapsed() / 50.0;  // the press itself, then every 50 ms
  EXPECT_GE(velocity.count(), 2);
  EXPECT_LE(velocity.count(), at_most + 0.5);
  SendKey(button_, QEvent::KeyRelease, Qt::Key_W);
  EXPECT_EQ(hold.count(), 1);
  const int after_release = velocity.count();
  QTest::qWait(120);
  EXPECT_EQ(velocity.count(), after_release);
}

TEST_F(KeyboardTeleopFilterTest, SpaceIsConsumedAndHolds) {
  QSignalSpy hold(filter_.get(), &KeyboardTeleopFilter::holdCommand);
  QSignalSpy clicked(button_, &QPushButton::clicked);
  SendKey(button_, QEvent::KeyPress, Qt::Key_Space);
  SendKey(button_, QEvent::KeyRelease, Qt::Key_Space);
  EXPECT_EQ(hold.count(), 1);
  EXPECT_EQ(clicked.count(), 0);  // Space must not also press the focused button
}

TEST_F(KeyboardTeleopFilterTest, DeactivationHolds) {
  QSignalSpy hold(filter_.get(), &KeyboardTeleopFilter::holdCommand);
  SendKey(button_, QEvent::KeyPress, Qt::Key_A);
  QEvent deactivate(QEvent::WindowDeactivate);
  QApplication::sendEvent(&window_, &deactivate);
  EXPECT_EQ(hold.count(), 1);
  SendKey(button_, QEvent::KeyRelease, Qt::Key_A);  // arrives later: nothing more
  EXPECT_EQ(hold.count(), 1);

  SendKey(button_, QEvent::KeyPress, Qt::Key_D);
  QApplicationStateChangeEvent inactive(Qt::ApplicationInactive);
  QApplication::sendEvent(qApp, &inactive);
  EXPECT_EQ(hold.count(), 2);
}

TEST_F(KeyboardTeleopFilterTest, ReleaseWithAModifierStillStops) {
  QSignalSpy velocity(filter_.get(), &KeyboardTeleopFilter::velocityCommand);
  QSignalSpy hold(filter_.get(), &KeyboardTeleopFilter::holdCommand);
  SendKey(button_, QEvent::KeyPress, Qt::Key_W);
  QKeyEvent release(QEvent::KeyRelease, Qt::Key_W, Qt::ControlModifier);  // Ctrl went down meanwhile
  QApplication::sendEvent(button_, &release);
  EXPECT_EQ(hold.count(), 1);
  const int after_release = velocity.count();
  QTest::qWait(120);
  EXPECT_EQ(velocity.count(), after_release);  // the key is no longer held
}

TEST_F(KeyboardTeleopFilterTest, OtherWindowsKeepTheirKeys) {
  QSignalSpy velocity(filter_.get(), &KeyboardTeleopFilter::velocityCommand);
  QLineEdit dialog_field;  // e.g. the connect dialog's host field: typing "w" is not flying
  SendKey(&dialog_field, QEvent::KeyPress, Qt::Key_W);
  SendKey(&dialog_field, QEvent::KeyRelease, Qt::Key_W);
  EXPECT_EQ(velocity.count(), 0);
  filter_->SetEnabled(false);
  SendKey(button_, QEvent::KeyPress, Qt::Key_W);
  EXPECT_EQ(velocity.count(), 0);
}

}  // namespace
}  // namespace kestrel::ocu::input

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
