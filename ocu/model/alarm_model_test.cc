#include "ocu/model/alarm_model.h"

#include <gtest/gtest.h>

#include <QCoreApplication>
#include <cmath>
#include <stdexcept>

namespace kestrel::ocu::model {
namespace {

using protocol::AlarmLevel;
using State = LinkClient::State;

// The agent's default layout: six 45 degree sectors over 270 degrees, right to left, then up, down.
protocol::CollisionStatus SixSectors() {
  protocol::CollisionStatus s;
  const double width = 45 * M_PI / 180;
  for (int i = 0; i < 6; ++i) {
    protocol::GuardState g;
    g.center_rad = static_cast<float>(-135 * M_PI / 180 + (i + 0.5) * width);
    g.width_rad = static_cast<float>(width);
    g.clearance_m = 3.0f;
    s.guards.push_back(g);
  }
  protocol::GuardState up;
  up.kind = protocol::GuardKind::kUp;
  up.clearance_m = 1.0f;
  protocol::GuardState down = up;
  down.kind = protocol::GuardKind::kDown;
  s.guards.push_back(up);
  s.guards.push_back(down);
  return s;
}

// Sector 3 is front-left (centre +22.5 degrees).
constexpr int kFrontLeft = 3;

protocol::CollisionStatus Threat(int guard, AlarmLevel level, float clearance_m, float ttc_s) {
  protocol::CollisionStatus s = SixSectors();
  s.guards[guard].level = level;
  s.guards[guard].clearance_m = clearance_m;
  s.guards[guard].ttc_s = ttc_s;
  s.guards[guard].closing_speed_mps = ttc_s > 0 ? clearance_m / ttc_s : 0;
  return s;
}

protocol::Telemetry Flying() {
  protocol::Telemetry t;
  t.mode = protocol::FlightMode::kVelocity;
  t.battery_v = 15.8f;
  t.battery_percent = 80;
  return t;
}

Time At(double s) { return Seconds(s); }

// Counts alarmsChanged.
struct ChangeCounter {
  explicit ChangeCounter(AlarmModel* m) {
    QObject::connect(m, &AlarmModel::alarmsChanged, [this] { ++count; });
  }
  int count = 0;
};

// Returns the times at which a sound started over [from, to) polled every 10 ms, and the loops.
struct Played {
  std::vector<double> times_s;
  std::vector<AlarmSound> sounds;
  bool looped = false;
};
Played PollSounds(AlarmModel* m, double from_s, double to_s) {
  Played p;
  for (int i = 0; from_s + i * 0.01 < to_s - 1e-9; ++i) {
    const double t = from_s + i * 0.01;
    const SoundCue cue = m->TakeDueSounds(At(t));
    if (cue.play != AlarmSound::kNone) {
      p.times_s.push_back(t);
      p.sounds.push_back(cue.play);
    }
    if (cue.loop != AlarmSound::kNone) p.looped = true;
  }
  return p;
}

TEST(AlarmModelTest, RefusesBadOptions) {
  AlarmOptions o;
  o.ttc_beep_min_interval_s = 0;
  EXPECT_NE(ValidateAlarmOptions(o), "");
  EXPECT_THROW(AlarmModel{o}, std::invalid_argument);
  o = AlarmOptions();
  o.battery_low_percent = 10;  // under critical
  EXPECT_NE(ValidateAlarmOptions(o).find("battery_low_percent"), std::string::npos);
  EXPECT_EQ(ValidateAlarmOptions(AlarmOptions()), "");
}

TEST(AlarmModelTest, NamesGuardsByBearing) {
  const protocol::CollisionStatus s = SixSectors();
  const char* expected[] = {"rear-right", "right",     "front-right", "front-left",
                            "left",       "rear-left", "above",       "below"};
  for (size_t i = 0; i < s.guards.size(); ++i)
    EXPECT_EQ(AlarmModel::DirectionName(s.guards[i]).toStdString(), expected[i]) << i;
  protocol::GuardState ahead;
  EXPECT_EQ(AlarmModel::DirectionName(ahead).toStdString(), "front");
  ahead.center_rad = static_cast<float>(M_PI);
  EXPECT_EQ(AlarmModel::DirectionName(ahead).toStdString(), "rear");
}

TEST(AlarmModelTest, TtcAlarmIsRaisedAcknowledgedAndCleared) {
  AlarmModel m;
  ChangeCounter changes(&m);
  m.OnTelemetry(Flying(), At(0));
  m.OnCollisionStatus(SixSectors(), At(0));
  EXPECT_TRUE(m.Alarms().empty());
  EXPECT_EQ(changes.count, 0);

  m.OnCollisionStatus(Threat(kFrontLeft, AlarmLevel::kWarning, 0.9f, 1.4f), At(1));
  ASSERT_EQ(m.Alarms().size(), 1u);
  Alarm a = *m.Top();
  EXPECT_EQ(a.kind, AlarmKind::kCollision);
  EXPECT_EQ(a.severity, AlarmSeverity::kWarning);
  EXPECT_TRUE(a.active);
  EXPECT_FALSE(a.acknowledged);
  EXPECT_EQ(a.guard, kFrontLeft);
  EXPECT_EQ(a.raised, At(1));
  // The text says where, how far and how soon.
  EXPECT_TRUE(a.text.contains(QStringLiteral("front-left"))) << a.text.toStdString();
  EXPECT_TRUE(a.text.contains(QStringLiteral("0.90 m"))) << a.text.toStdString();
  EXPECT_TRUE(a.text.contains(QStringLiteral("TTC 1.4 s"))) << a.text.toStdString();
  EXPECT_EQ(m.UnacknowledgedCount(), 1);
  EXPECT_EQ(changes.count, 1);

  // The same condition again changes nothing; new numbers update the text, not the alarm.
  m.OnCollisionStatus(Threat(kFrontLeft, AlarmLevel::kWarning, 0.9f, 1.4f), At(1.05));
  EXPECT_EQ(changes.count, 1);
  m.OnCollisionStatus(Threat(kFrontLeft, AlarmLevel::kWarning, 0.8f, 1.3f), At(1.1));
  EXPECT_EQ(m.Top()->id, a.id);
  EXPECT_EQ(m.Top()->raised, At(1));
  EXPECT_TRUE(m.Top()->text.contains(QStringLiteral("0.80 m")));

  EXPECT_TRUE(m.Acknowledge(a.id));
  EXPECT_TRUE(m.Top()->acknowledged);
  EXPECT_TRUE(m.Top()->active);  // still shown while the condition lasts
  EXPECT_EQ(m.UnacknowledgedCount(), 0);
  EXPECT_FALSE(m.Acknowledge(a.id + 100));

  // Acknowledged, then cleared: gone at once.
  m.OnCollisionStatus(SixSectors(), At(2));
  EXPECT_TRUE(m.Alarms().empty());
}

TEST(AlarmModelTest, ClearedUnacknowledgedAlarmStaysUntilAckedOrTimedOut) {
  AlarmOptions o;
  o.cleared_shown_s = 20;
  AlarmModel m(o);
  m.OnTelemetry(Flying(), At(0));
  m.OnCollisionStatus(Threat(1, AlarmLevel::kDanger, 0.3f, 0.5f), At(1));
  m.OnCollisionStatus(SixSectors(), At(1.2));  // gone before the operator looked
  ASSERT_EQ(m.Alarms().size(), 1u);
  const Alarm cleared = *m.Top();
  EXPECT_FALSE(cleared.active);
  EXPECT_FALSE(cleared.acknowledged);
  EXPECT_EQ(cleared.cleared, At(1.2));
  EXPECT_EQ(cleared.severity, AlarmSeverity::kDanger);
  // Cleared alarms make no sound.
  EXPECT_EQ(m.TakeDueSounds(At(1.3)).play, AlarmSound::kNone);

  m.Update(At(21.1));
  EXPECT_EQ(m.Alarms().size(), 1u);
  m.Update(At(21.2));
  EXPECT_TRUE(m.Alarms().empty());  // timed out

  // Back while still listed as cleared: the same alarm, active and unacknowledged again.
  m.OnCollisionStatus(Threat(1, AlarmLevel::kWarning, 0.6f, 1.2f), At(30));
  m.OnCollisionStatus(SixSectors(), At(30.5));
  const int id = m.Top()->id;
  m.OnCollisionStatus(Threat(1, AlarmLevel::kWarning, 0.6f, 1.2f), At(31));
  EXPECT_EQ(m.Top()->id, id);
  EXPECT_TRUE(m.Top()->active);
  EXPECT_EQ(m.Top()->raised, At(31));

  // Acknowledging a cleared one removes it.
  m.OnCollisionStatus(SixSectors(), At(32));
  EXPECT_TRUE(m.Acknowledge(id));
  EXPECT_TRUE(m.Alarms().empty());
}

TEST(AlarmModelTest, WorseningRaisesAnAcknowledgedAlarmAgain) {
  AlarmModel m;
  m.OnTelemetry(Flying(), At(0));
  m.OnCollisionStatus(Threat(2, AlarmLevel::kWarning, 0.8f, 1.4f), At(1));
  m.Acknowledge(m.Top()->id);
  m.OnCollisionStatus(Threat(2, AlarmLevel::kDanger, 0.5f, 0.7f), At(1.5));
  EXPECT_EQ(m.Top()->severity, AlarmSeverity::kDanger);
  EXPECT_FALSE(m.Top()->acknowledged);
  EXPECT_TRUE(m.Top()->text.startsWith(QStringLiteral("Collision danger front-right")))
      << m.Top()->text.toStdString();
  // Easing back to a warning keeps the acknowledgement.
  m.Acknowledge(m.Top()->id);
  m.OnCollisionStatus(Threat(2, AlarmLevel::kWarning, 0.8f, 1.4f), At(2));
  EXPECT_EQ(m.Top()->severity, AlarmSeverity::kWarning);
  EXPECT_TRUE(m.Top()->acknowledged);
}

TEST(AlarmModelTest, CautionStaleAndLandedGuards) {
  AlarmModel m;
  m.OnTelemetry(Flying(), At(0));
  // Caution is the polar view's business, not an alarm.
  m.OnCollisionStatus(Threat(0, AlarmLevel::kCaution, 2.0f, 2.5f), At(1));
  EXPECT_TRUE(m.Alarms().empty());
  // A stale guard the agent counts as a warning says so.
  protocol::CollisionStatus stale = SixSectors();
  stale.guards[4].level = AlarmLevel::kWarning;
  stale.guards[4].stale = 1;
  m.OnCollisionStatus(stale, At(2));
  ASSERT_EQ(m.Alarms().size(), 1u);
  EXPECT_TRUE(m.Top()->text.contains(QStringLiteral("left")));
  EXPECT_TRUE(m.Top()->text.contains(QStringLiteral("no fresh data")));
  m.AcknowledgeAll();

  // Landing: the floor is no danger; landed: nothing is.
  protocol::Telemetry landing = Flying();
  landing.mode = protocol::FlightMode::kLanding;
  m.OnTelemetry(landing, At(3));
  m.OnCollisionStatus(Threat(7, AlarmLevel::kDanger, 0.05f, 0.3f), At(3));
  EXPECT_TRUE(m.Alarms().empty());
  m.OnCollisionStatus(Threat(6, AlarmLevel::kDanger, 0.05f, 0.3f), At(3.1));
  ASSERT_EQ(m.Alarms().size(), 1u);
  EXPECT_TRUE(m.Top()->text.contains(QStringLiteral("above")));
  protocol::Telemetry landed = Flying();
  landed.mode = protocol::FlightMode::kLanded;
  m.OnTelemetry(landed, At(4));
  m.OnCollisionStatus(Threat(kFrontLeft, AlarmLevel::kDanger, 0.1f, 0.3f), At(4));
  for (const Alarm& a : m.Alarms()) EXPECT_FALSE(a.active) << a.text.toStdString();
}

TEST(AlarmModelTest, OrdersBySeverityThenTtc) {
  AlarmModel m;
  m.OnTelemetry(Flying(), At(0));
  protocol::CollisionStatus s = SixSectors();
  s.guards[0].level = AlarmLevel::kWarning;
  s.guards[0].ttc_s = 1.4f;
  s.guards[2].level = AlarmLevel::kDanger;
  s.guards[2].ttc_s = 0.9f;
  s.guards[3].level = AlarmLevel::kDanger;
  s.guards[3].ttc_s = 0.6f;
  m.OnCollisionStatus(s, At(1));
  protocol::Telemetry low = Flying();
  low.battery_percent = 25;
  m.OnTelemetry(low, At(2));  // a newer warning

  const std::vector<Alarm> alarms = m.Alarms();
  ASSERT_EQ(alarms.size(), 4u);
  EXPECT_EQ(alarms[0].guard, 3);  // danger, shortest TTC
  EXPECT_EQ(alarms[1].guard, 2);
  EXPECT_EQ(alarms[2].guard, 0);  // warning with a TTC before the battery
  EXPECT_EQ(alarms[3].kind, AlarmKind::kBattery);
  EXPECT_EQ(m.Top()->id, alarms[0].id);

  // Acknowledged sorts after unacknowledged of the same severity; cleared after all active.
  m.Acknowledge(alarms[0].id);
  EXPECT_EQ(m.Alarms()[0].guard, 2);
  EXPECT_EQ(m.Alarms()[1].guard, 3);
  s.guards[2].level = AlarmLevel::kClear;
  m.OnCollisionStatus(s, At(3));
  EXPECT_FALSE(m.Alarms().back().active);
  EXPECT_EQ(m.Alarms().back().guard, 2);
}

TEST(AlarmModelTest, LinkLostAndRegained) {
  AlarmModel m;
  ChangeCounter changes(&m);
  m.OnLinkState(State::Connecting, At(0));
  m.OnLinkState(State::Up, At(1));
  EXPECT_TRUE(m.Alarms().empty());

  m.OnLinkState(State::Lost, At(5));
  ASSERT_EQ(m.Alarms().size(), 1u);
  EXPECT_EQ(m.Top()->kind, AlarmKind::kLink);
  EXPECT_EQ(m.Top()->severity, AlarmSeverity::kDanger);
  EXPECT_TRUE(m.Top()->text.startsWith(QStringLiteral("Link lost")));
  EXPECT_EQ(m.TakeDueSounds(At(5)).play, AlarmSound::kLinkLost);
  m.Acknowledge(m.Top()->id);

  // Back, degraded at first (the loss window still spans the silence): lost clears, a notice.
  m.OnLinkState(State::Degraded, At(8));
  std::vector<Alarm> alarms = m.Alarms();
  ASSERT_EQ(alarms.size(), 2u);
  EXPECT_TRUE(alarms[0].text.startsWith(QStringLiteral("Link degraded")));
  EXPECT_TRUE(alarms[0].active);
  EXPECT_EQ(alarms[1].text.toStdString(), "Link regained");
  EXPECT_EQ(alarms[1].severity, AlarmSeverity::kInfo);
  EXPECT_FALSE(alarms[1].active);  // a notice: listed as cleared until acknowledged
  m.OnLinkState(State::Up, At(9));
  alarms = m.Alarms();
  ASSERT_EQ(alarms.size(), 2u);  // degraded cleared but never acknowledged, and the notice
  for (const Alarm& a : alarms) EXPECT_FALSE(a.active);
  // The notice plays once.
  m.AcknowledgeAll();
  m.OnLinkState(State::Lost, At(10));
  m.OnLinkState(State::Up, At(11));
  m.AcknowledgeAll();  // the lost one, cleared: forgotten; the notice too
  EXPECT_TRUE(m.Alarms().empty());

  // Disconnecting is the operator's choice: no alarm, no notice.
  m.OnLinkState(State::Lost, At(12));
  m.OnLinkState(State::Disconnected, At(13));
  ASSERT_EQ(m.Alarms().size(), 1u);
  EXPECT_FALSE(m.Top()->active);
  EXPECT_TRUE(m.Top()->text.startsWith(QStringLiteral("Link lost")));
  EXPECT_GT(changes.count, 5);
}

TEST(AlarmModelTest, RegainedNoticePlaysOnce) {
  AlarmModel m;
  m.OnLinkState(State::Up, At(0));
  m.OnLinkState(State::Lost, At(1));
  m.OnLinkState(State::Up, At(2));
  // The lost alarm was cleared unacknowledged (silent); the notice plays once.
  const Played p = PollSounds(&m, 2, 10);
  ASSERT_EQ(p.sounds.size(), 1u);
  EXPECT_EQ(p.sounds[0], AlarmSound::kNotice);
  EXPECT_DOUBLE_EQ(p.times_s[0], 2);
}

TEST(AlarmModelTest, FailsafeTransitions) {
  AlarmModel m;
  protocol::Telemetry t = Flying();
  m.OnTelemetry(t, At(0));
  EXPECT_TRUE(m.Alarms().empty());

  t.failsafe = protocol::FailsafeState::kLinkLostHold;
  m.OnTelemetry(t, At(1));
  ASSERT_EQ(m.Alarms().size(), 1u);
  const Alarm hold = *m.Top();
  EXPECT_EQ(hold.kind, AlarmKind::kFailsafe);
  EXPECT_EQ(hold.severity, AlarmSeverity::kDanger);
  EXPECT_TRUE(hold.text.contains(QStringLiteral("holding"))) << hold.text.toStdString();
  m.Acknowledge(hold.id);

  // Holding becomes returning: a new alarm, unacknowledged; the acknowledged hold is gone.
  t.failsafe = protocol::FailsafeState::kLinkLostReturning;
  m.OnTelemetry(t, At(31));
  ASSERT_EQ(m.Alarms().size(), 1u);
  EXPECT_NE(m.Top()->id, hold.id);
  EXPECT_FALSE(m.Top()->acknowledged);
  EXPECT_TRUE(m.Top()->text.contains(QStringLiteral("returning home")));
  EXPECT_EQ(m.TakeDueSounds(At(31)).play, AlarmSound::kFailsafe);

  // Back to nominal: the returning alarm is listed cleared (never acknowledged), with a notice.
  t.failsafe = protocol::FailsafeState::kNominal;
  m.OnTelemetry(t, At(40));
  const std::vector<Alarm> alarms = m.Alarms();
  ASSERT_EQ(alarms.size(), 2u);
  for (const Alarm& a : alarms) EXPECT_FALSE(a.active);
  bool notice = false;
  for (const Alarm& a : alarms) notice |= a.text.startsWith(QStringLiteral("Failsafe ended"));
  EXPECT_TRUE(notice);
}

TEST(AlarmModelTest, Localization) {
  AlarmModel m;
  protocol::LocalizationStatus l;
  m.OnLocalization(l, At(0));
  EXPECT_TRUE(m.Alarms().empty());
  l.state = protocol::LocalizationState::kDegraded;
  l.reason = "few walls matched";
  m.OnLocalization(l, At(1));
  ASSERT_EQ(m.Alarms().size(), 1u);
  EXPECT_EQ(m.Top()->severity, AlarmSeverity::kWarning);
  EXPECT_EQ(m.Top()->text.toStdString(), "Localization degraded: few walls matched");
  m.Acknowledge(m.Top()->id);
  l.state = protocol::LocalizationState::kLost;
  l.reason = "no particle explains the scan";
  m.OnLocalization(l, At(2));
  EXPECT_EQ(m.Top()->severity, AlarmSeverity::kDanger);
  EXPECT_FALSE(m.Top()->acknowledged);  // worse: raised again
  EXPECT_EQ(m.Top()->text.toStdString(), "Localization lost: no particle explains the scan");
  l.state = protocol::LocalizationState::kOk;
  l.reason.clear();
  m.OnLocalization(l, At(3));
  ASSERT_EQ(m.Alarms().size(), 1u);
  EXPECT_FALSE(m.Top()->active);
}

TEST(AlarmModelTest, BatteryLowAndCriticalWithHysteresis) {
  AlarmModel m;  // low 30 %, critical 15 %, 2 % hysteresis
  protocol::Telemetry t = Flying();
  t.battery_percent = 31;
  m.OnTelemetry(t, At(0));
  EXPECT_TRUE(m.Alarms().empty());
  t.battery_percent = 29.5f;
  t.battery_v = 14.9f;
  m.OnTelemetry(t, At(1));
  ASSERT_EQ(m.Alarms().size(), 1u);
  EXPECT_EQ(m.Top()->severity, AlarmSeverity::kWarning);
  EXPECT_EQ(m.Top()->text.toStdString(), "Battery low: 30 % (14.9 V)");
  m.Acknowledge(m.Top()->id);
  t.battery_percent = 30.5f;  // noise around the threshold does not clear and raise it again
  m.OnTelemetry(t, At(2));
  EXPECT_TRUE(m.Top()->active);
  EXPECT_TRUE(m.Top()->acknowledged);
  t.battery_percent = 14;
  m.OnTelemetry(t, At(3));
  EXPECT_EQ(m.Top()->severity, AlarmSeverity::kDanger);
  EXPECT_FALSE(m.Top()->acknowledged);
  EXPECT_TRUE(m.Top()->text.startsWith(QStringLiteral("Battery critical")));
  t.battery_percent = 16;  // within the hysteresis: still critical
  m.OnTelemetry(t, At(4));
  EXPECT_EQ(m.Top()->severity, AlarmSeverity::kDanger);
  t.battery_percent = 40;  // a fresh battery
  m.OnTelemetry(t, At(5));
  EXPECT_FALSE(m.Top()->active);

  // No battery monitor (zeros): no alarm.
  AlarmModel none;
  protocol::Telemetry zeros = Flying();
  zeros.battery_v = 0;
  zeros.battery_percent = 0;
  none.OnTelemetry(zeros, At(0));
  EXPECT_TRUE(none.Alarms().empty());
}

TEST(AlarmModelTest, TtcBeepsFasterAsTheTtcShrinks) {
  AlarmModel slow_model;
  AlarmModel fast_model;
  slow_model.OnTelemetry(Flying(), At(0));
  fast_model.OnTelemetry(Flying(), At(0));
  slow_model.OnCollisionStatus(Threat(kFrontLeft, AlarmLevel::kWarning, 0.8f, 4.0f), At(0));
  fast_model.OnCollisionStatus(Threat(kFrontLeft, AlarmLevel::kWarning, 0.8f, 1.5f), At(0));
  EXPECT_NEAR(slow_model.RepeatIntervalS(*slow_model.Top()), 1.0, 1e-6);
  EXPECT_NEAR(fast_model.RepeatIntervalS(*fast_model.Top()), 0.375, 1e-6);

  const Played slow = PollSounds(&slow_model, 0, 6);
  const Played fast = PollSounds(&fast_model, 0, 6);
  EXPECT_FALSE(slow.looped);
  EXPECT_FALSE(fast.looped);
  for (AlarmSound s : slow.sounds) EXPECT_EQ(s, AlarmSound::kTtcBeep);
  for (AlarmSound s : fast.sounds) EXPECT_EQ(s, AlarmSound::kTtcBeep);
  ASSERT_EQ(slow.times_s.size(), 6u);         // 0, 1, ..., 5
  EXPECT_DOUBLE_EQ(slow.times_s.front(), 0);  // at once when raised
  EXPECT_NEAR(slow.times_s[1] - slow.times_s[0], 1.0, 0.011);
  EXPECT_EQ(fast.times_s.size(), 16u);  // 0, 0.38, ..., 5.70: every 0.38 s on the 10 ms poll
  EXPECT_NEAR(fast.times_s[1] - fast.times_s[0], 0.38, 0.011);

  // The interval follows the TTC between beeps, within its bounds.
  AlarmModel m;
  m.OnTelemetry(Flying(), At(0));
  m.OnCollisionStatus(Threat(0, AlarmLevel::kWarning, 3.0f, 30.0f), At(0));
  EXPECT_DOUBLE_EQ(m.RepeatIntervalS(*m.Top()), m.options().ttc_beep_max_interval_s);
  m.OnCollisionStatus(Threat(0, AlarmLevel::kDanger, 0.1f, -1.0f), At(0));  // inside d_min
  EXPECT_DOUBLE_EQ(m.RepeatIntervalS(*m.Top()), m.options().ttc_beep_min_interval_s);
}

TEST(AlarmModelTest, ContinuousToneUnderOneSecondAndAckSilences) {
  AlarmModel m;
  m.OnTelemetry(Flying(), At(0));
  m.OnCollisionStatus(Threat(kFrontLeft, AlarmLevel::kWarning, 0.9f, 1.5f), At(0));
  EXPECT_EQ(m.TakeDueSounds(At(0)).play, AlarmSound::kTtcBeep);
  m.OnCollisionStatus(Threat(kFrontLeft, AlarmLevel::kDanger, 0.5f, 0.8f), At(0.5));
  for (double t = 0.5; t < 2; t += 0.05) {
    const SoundCue cue = m.TakeDueSounds(At(t));
    EXPECT_EQ(cue.loop, AlarmSound::kTtcTone) << t;
    EXPECT_EQ(cue.play, AlarmSound::kNone) << t;
  }
  // Acknowledged: silent, though still active and shown.
  m.Acknowledge(m.Top()->id);
  const Played after_ack = PollSounds(&m, 2, 6);
  EXPECT_TRUE(after_ack.sounds.empty());
  EXPECT_FALSE(after_ack.looped);
  EXPECT_TRUE(m.Top()->active);

  // An acknowledged alarm does not drown a new one: the link loss is heard.
  m.OnLinkState(State::Up, At(6));
  m.OnLinkState(State::Lost, At(6));
  const Played lost = PollSounds(&m, 6, 10.5);
  ASSERT_EQ(lost.sounds.size(), 3u);  // 6, 8, 10
  for (AlarmSound s : lost.sounds) EXPECT_EQ(s, AlarmSound::kLinkLost);
  EXPECT_NEAR(lost.times_s[1] - lost.times_s[0], m.options().link_lost_repeat_s, 0.011);
}

TEST(AlarmModelTest, LinkLossIsHeardOverFrozenTtcAlarms) {
  AlarmModel m;
  m.OnTelemetry(Flying(), At(0));
  m.OnLinkState(State::Up, At(0));
  m.OnCollisionStatus(Threat(kFrontLeft, AlarmLevel::kDanger, 0.5f, 0.7f), At(0));
  EXPECT_EQ(m.TakeDueSounds(At(0)).loop, AlarmSound::kTtcTone);
  m.OnLinkState(State::Lost, At(1));
  EXPECT_TRUE(m.Top()->kind == AlarmKind::kCollision && m.Top()->active);  // still shown first
  const SoundCue cue = m.TakeDueSounds(At(1));
  EXPECT_EQ(cue.loop, AlarmSound::kNone);
  EXPECT_EQ(cue.play, AlarmSound::kLinkLost);
  m.OnLinkState(State::Up, At(2));
  EXPECT_EQ(m.TakeDueSounds(At(2)).loop, AlarmSound::kTtcTone);
}

TEST(AlarmModelTest, EveryAlarmHasItsOwnSound) {
  AlarmModel m;
  protocol::Telemetry t = Flying();
  t.battery_percent = 20;
  m.OnTelemetry(t, At(0));
  EXPECT_EQ(m.TakeDueSounds(At(0)).play, AlarmSound::kBattery);
  protocol::LocalizationStatus l;
  l.state = protocol::LocalizationState::kDegraded;
  m.OnLocalization(l, At(1));  // newer warning: heard first
  EXPECT_EQ(m.TakeDueSounds(At(1)).play, AlarmSound::kLocalization);
  for (AlarmSound s :
       {AlarmSound::kTtcBeep, AlarmSound::kTtcTone, AlarmSound::kLinkLost, AlarmSound::kFailsafe,
        AlarmSound::kLocalization, AlarmSound::kBattery, AlarmSound::kNotice}) {
    EXPECT_NE(std::string(SoundFileName(s)), "");
  }
  EXPECT_EQ(std::string(SoundFileName(AlarmSound::kNone)), "");
}

}  // namespace
}  // namespace kestrel::ocu::model

int main(int argc, char** argv) {
  QCoreApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
