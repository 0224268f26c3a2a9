#pragma once
// Plays the alarm model's sounds with QSoundEffect from the WAVs in resources/sounds (":/sounds").
// The model decides when a sound is due; this only plays it. Without an audio device QSoundEffect
// fails silently, so the requests are also announced as signals.

#include <QObject>
#include <QSoundEffect>
#include <QUrl>
#include <map>

#include "ocu/model/alarm_model.h"

namespace kestrel::ocu::widgets {

class AlarmSoundPlayer : public QObject {
  Q_OBJECT

 public:
  // Loads every sound from the resources.
  explicit AlarmSoundPlayer(QObject* parent = nullptr);

  // Returns the resource URL of sound ("qrc:/sounds/ttc_beep.wav"); empty for kNone.
  static QUrl SourceOf(model::AlarmSound sound);

  // Plays what model says is due at now (call it every few tens of milliseconds).
  void Service(model::AlarmModel* model, Time now);
  // Starts cue.play once and makes cue.loop the one looping sound (kNone: none).
  void Apply(const model::SoundCue& cue);

  // The sound looping now, kNone when silent.
  model::AlarmSound looping() const { return loop_; }

 Q_SIGNALS:
  // A sound was asked to play once.
  void soundStarted(const QUrl& source);
  // The looping sound changed; an empty URL: the loop stopped.
  void loopChanged(const QUrl& source);

 private:
  QSoundEffect* Effect(model::AlarmSound sound);

  std::map<model::AlarmSound, QSoundEffect*> effects_;
  model::AlarmSound loop_ = model::AlarmSound::kNone;
};

}  // namespace kestrel::ocu::widgets
