#include "ocu/widgets/alarm_sound.h"

#include <gtest/gtest.h>

#include <QCoreApplication>
#include <QFile>
#include <QSignalSpy>
#include <QtEndian>

namespace kestrel::ocu::widgets {
namespace {

using model::AlarmSound;

constexpr AlarmSound kAllSounds[] = {
    AlarmSound::kTtcBeep,      AlarmSound::kTtcTone, AlarmSound::kLinkLost, AlarmSound::kFailsafe,
    AlarmSound::kLocalization, AlarmSound::kBattery, AlarmSound::kNotice};

TEST(AlarmSoundTest, EverySoundIsA16BitMonoWavInTheResources) {
  AlarmSoundPlayer player;  // registers the resources
  for (AlarmSound sound : kAllSounds) {
    const QUrl url = AlarmSoundPlayer::SourceOf(sound);
    ASSERT_EQ(url.scheme(), QStringLiteral("qrc"));
    QFile file(QStringLiteral(":") + url.path());
    ASSERT_TRUE(file.open(QIODevice::ReadOnly)) << url.toString().toStdString();
    const QByteArray wav = file.readAll();
    ASSERT_GT(wav.size(), 44 + 1000) << url.toString().toStdString();
    EXPECT_EQ(wav.mid(0, 4), QByteArray("RIFF"));
    EXPECT_EQ(wav.mid(8, 4), QByteArray("WAVE"));
    const auto* h = reinterpret_cast<const uchar*>(wav.constData());
    EXPECT_EQ(qFromLittleEndian<quint16>(h + 20), 1);   // PCM
    EXPECT_EQ(qFromLittleEndian<quint16>(h + 22), 1);   // mono
    EXPECT_EQ(qFromLittleEndian<quint16>(h + 34), 16);  // bits per sample
  }
  EXPECT_TRUE(AlarmSoundPlayer::SourceOf(AlarmSound::kNone).isEmpty());
}

TEST(AlarmSoundTest, PlaysWhatTheModelSaysIsDue) {
  model::AlarmModel alarms;
  AlarmSoundPlayer player;
  QSignalSpy started(&player, &AlarmSoundPlayer::soundStarted);
  QSignalSpy loops(&player, &AlarmSoundPlayer::loopChanged);

  protocol::Telemetry t;
  t.mode = protocol::FlightMode::kVelocity;
  alarms.OnTelemetry(t, Seconds(0));
  protocol::CollisionStatus s;
  protocol::GuardState g;
  g.width_rad = 0.78f;
  g.level = protocol::AlarmLevel::kWarning;
  g.clearance_m = 0.9f;
  g.ttc_s = 1.4f;
  s.guards.push_back(g);
  alarms.OnCollisionStatus(s, Seconds(0));

  player.Service(&alarms, Seconds(0));
  ASSERT_EQ(started.count(), 1);
  EXPECT_EQ(started.at(0).at(0).toUrl(), QUrl(QStringLiteral("qrc:/sounds/ttc_beep.wav")));
  player.Service(&alarms, Seconds(0.1));  // not due yet
  EXPECT_EQ(started.count(), 1);
  EXPECT_EQ(loops.count(), 0);

  // Under a second: the continuous tone loops, once started.
  s.guards[0].level = protocol::AlarmLevel::kDanger;
  s.guards[0].ttc_s = 0.7f;
  alarms.OnCollisionStatus(s, Seconds(0.2));
  player.Service(&alarms, Seconds(0.2));
  player.Service(&alarms, Seconds(0.3));
  ASSERT_EQ(loops.count(), 1);
  EXPECT_EQ(loops.at(0).at(0).toUrl(), QUrl(QStringLiteral("qrc:/sounds/ttc_tone.wav")));
  EXPECT_EQ(player.looping(), AlarmSound::kTtcTone);
  EXPECT_EQ(started.count(), 1);

  // Acknowledged: the loop stops.
  alarms.AcknowledgeAll();
  player.Service(&alarms, Seconds(0.4));
  ASSERT_EQ(loops.count(), 2);
  EXPECT_TRUE(loops.at(1).at(0).toUrl().isEmpty());
  EXPECT_EQ(player.looping(), AlarmSound::kNone);

  player.Apply({AlarmSound::kNotice, AlarmSound::kNone});
  ASSERT_EQ(started.count(), 2);
  EXPECT_EQ(started.at(1).at(0).toUrl(), QUrl(QStringLiteral("qrc:/sounds/notice.wav")));
}

}  // namespace
}  // namespace kestrel::ocu::widgets

int main(int argc, char** argv) {
  QCoreApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
