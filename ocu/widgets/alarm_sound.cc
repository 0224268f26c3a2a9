#include "ocu/widgets/alarm_sound.h"

// The resources live in a static library: nothing references them, so the linker would drop them.
static void InitSoundResources() { Q_INIT_RESOURCE(sounds); }

namespace kestrel::ocu::widgets {

AlarmSoundPlayer::AlarmSoundPlayer(QObject* parent) : QObject(parent) {
  InitSoundResources();
  for (model::AlarmSound sound :
       {model::AlarmSound::kTtcBeep, model::AlarmSound::kTtcTone, model::AlarmSound::kLinkLost,
        model::AlarmSound::kFailsafe, model::AlarmSound::kLocalization, model::AlarmSound::kBattery,
        model::AlarmSound::kNotice}) {
    auto* effect = new QSoundEffect(this);
    effect->setSource(SourceOf(sound));
    effects_[sound] = effect;
  }
}

QUrl AlarmSoundPlayer::SourceOf(model::AlarmSound sound) {
  if (sound == model::AlarmSound::kNone) return QUrl();
  return QUrl(QStringLiteral("qrc:/sounds/") + QString::fromLatin1(model::SoundFileName(sound)));
}

QSoundEffect* AlarmSoundPlayer::Effect(model::AlarmSound sound) {
  auto it = effects_.find(sound);
  return it == effects_.end() ? nullptr : it->second;
}

void AlarmSoundPlayer::Service(model::AlarmModel* model, Time now) {
  Apply(model->TakeDueSounds(now));
}

void AlarmSoundPlayer::Apply(const model::SoundCue& cue) {
  if (cue.loop != loop_) {
    if (QSoundEffect* old = Effect(loop_)) old->stop();
    loop_ = cue.loop;
    if (QSoundEffect* effect = Effect(loop_)) {
      effect->setLoopCount(QSoundEffect::Infinite);
      effect->play();
    }
    Q_EMIT loopChanged(SourceOf(loop_));
  }
  if (QSoundEffect* effect = Effect(cue.play)) {
    effect->play();
    Q_EMIT soundStarted(SourceOf(cue.play));
  }
}

}  // namespace kestrel::ocu::widgets
