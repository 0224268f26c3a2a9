#include "ocu/widgets/alarm_banner.h"

#include <gtest/gtest.h>

#include <QApplication>
#include <QImage>
#include <QPixmap>
#include <QTest>

namespace kestrel::ocu::widgets {
namespace {

protocol::CollisionStatus FrontLeftDanger() {
  protocol::CollisionStatus s;
  for (int i = 0; i < 6; ++i) {
    protocol::GuardState g;
    g.center_rad = static_cast<float>((-112.5 + 45 * i) * M_PI / 180);
    g.width_rad = static_cast<float>(M_PI / 4);
    g.clearance_m = 2.0f;
    s.guards.push_back(g);
  }
  s.guards[3].level = protocol::AlarmLevel::kDanger;
  s.guards[3].clearance_m = 0.42f;
  s.guards[3].ttc_s = 0.8f;
  return s;
}

protocol::Telemetry Flying(float battery_percent) {
  protocol::Telemetry t;
  t.mode = protocol::FlightMode::kVelocity;
  t.battery_v = 15.0f;
  t.battery_percent = battery_percent;
  return t;
}

QRgb CornerPixel(AlarmBanner& banner) {
  return banner.grab().toImage().convertToFormat(QImage::Format_RGB32).pixel(2, 2);
}

TEST(AlarmBannerTest, ShowsTheMostUrgentAlarmAndAcknowledgesIt) {
  model::AlarmModel alarms;
  AlarmBanner banner(&alarms);
  banner.resize(800, 60);
  EXPECT_EQ(banner.text().toStdString(), "No alarms");
  EXPECT_FALSE(banner.acknowledgeButton()->isEnabled());
  EXPECT_EQ(banner.backgroundColor(), QColor(AlarmBanner::kNoAlarmColor));

  alarms.OnTelemetry(Flying(25), Seconds(1));  // battery low: a warning
  EXPECT_TRUE(banner.text().startsWith(QStringLiteral("Battery low")))
      << banner.text().toStdString();
  EXPECT_EQ(banner.backgroundColor(), QColor(AlarmBanner::kWarningColor));
  EXPECT_EQ(CornerPixel(banner), AlarmBanner::kWarningColor);
  EXPECT_EQ(banner.othersText(), QString());

  alarms.OnCollisionStatus(FrontLeftDanger(), Seconds(2));
  EXPECT_EQ(banner.text().toStdString(), "Collision danger front-left (23°): 0.42 m, TTC 0.8 s");
  EXPECT_EQ(banner.backgroundColor(), QColor(AlarmBanner::kDangerColor));
  EXPECT_EQ(CornerPixel(banner), AlarmBanner::kDangerColor);
  EXPECT_EQ(banner.othersText().toStdString(), "+1 more");
  ASSERT_TRUE(banner.acknowledgeButton()->isEnabled());

  // Acknowledged: still shown (the condition lasts), marked, the button spent.
  const int danger_id = banner.shownAlarmId();
  QTest::mouseClick(banner.acknowledgeButton(), Qt::LeftButton);
  EXPECT_TRUE(alarms.Top()->acknowledged);
  EXPECT_EQ(banner.shownAlarmId(), danger_id);
  EXPECT_TRUE(banner.text().endsWith(QStringLiteral("(acknowledged)")));
  EXPECT_FALSE(banner.acknowledgeButton()->isEnabled());
  EXPECT_EQ(alarms.TakeDueSounds(Seconds(2.1)).loop, model::AlarmSound::kNone);

  // The danger ends: acknowledged, it goes; the battery warning is shown and can be acked.
  alarms.OnCollisionStatus(protocol::CollisionStatus(), Seconds(3));
  EXPECT_TRUE(banner.text().startsWith(QStringLiteral("Battery low")));
  EXPECT_TRUE(banner.acknowledgeButton()->isEnabled());
  EXPECT_EQ(banner.othersText(), QString());
}

TEST(AlarmBannerTest, ClearedUnacknowledgedAlarmIsShownAsCleared) {
  model::AlarmModel alarms;
  AlarmBanner banner(&alarms);
  alarms.OnTelemetry(Flying(80), Seconds(0));
  alarms.OnCollisionStatus(FrontLeftDanger(), Seconds(1));
  alarms.OnCollisionStatus(protocol::CollisionStatus(), Seconds(1.2));
  EXPECT_TRUE(banner.text().startsWith(QStringLiteral("Cleared: Collision danger")))
      << banner.text().toStdString();
  EXPECT_EQ(banner.backgroundColor(), QColor(AlarmBanner::kClearedColor));
  QTest::mouseClick(banner.acknowledgeButton(), Qt::LeftButton);
  EXPECT_EQ(banner.text().toStdString(), "No alarms");
}

TEST(AlarmBannerTest, ListsEveryAlarmOnDemand) {
  model::AlarmModel alarms;
  AlarmBanner banner(&alarms);
  banner.show();
  alarms.OnTelemetry(Flying(25), Seconds(1));
  alarms.OnCollisionStatus(FrontLeftDanger(), Seconds(2));
  alarms.OnLinkState(model::LinkClient::State::Up, Seconds(2));
  alarms.OnLinkState(model::LinkClient::State::Lost, Seconds(3));
  EXPECT_FALSE(banner.list()->isVisible());
  QTest::mouseClick(banner.listButton(), Qt::LeftButton);
  EXPECT_TRUE(banner.list()->isVisible());
  ASSERT_EQ(banner.list()->count(), 3);
  // Most urgent first: among the dangers the one with a TTC, then the link, then the warning.
  EXPECT_TRUE(banner.list()->item(0)->text().contains(QStringLiteral("front-left")));
  EXPECT_TRUE(banner.list()->item(1)->text().startsWith(QStringLiteral("[DANGER] Link lost")));
  EXPECT_TRUE(banner.list()->item(2)->text().startsWith(QStringLiteral("[WARNING] Battery low")));
  EXPECT_TRUE(banner.list()->item(2)->text().endsWith(QStringLiteral("active")));
  EXPECT_EQ(banner.listButton()->text().toStdString(), "All alarms (3)");

  banner.setListVisible(false);
  EXPECT_FALSE(banner.list()->isVisible());
  EXPECT_FALSE(banner.listButton()->isChecked());
  alarms.AcknowledgeAll();
  EXPECT_EQ(alarms.UnacknowledgedCount(), 0);
  EXPECT_TRUE(banner.list()->item(2)->text().endsWith(QStringLiteral("acknowledged")));
}

}  // namespace
}  // namespace kestrel::ocu::widgets

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
