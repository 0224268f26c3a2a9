#pragma once
// The operator's alarms: one state machine over the collision guard's sectors (TTC), the link, the
// failsafes, the localization and the battery, and when each alarm's sound is due
// (confined-space-lrf-inspection.md, "Collision avoidance": with the operator in control, the
// system fires an alarm on the operator GUI). Qt Core only; time is passed in, never read.

#include <QObject>
#include <QString>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ocu/model/link_client.h"
#include "shared/protocol/messages.h"
#include "shared/time/time.h"

namespace kestrel::ocu::model {

// Lowest first; the banner's colour and the list's order follow it.
enum class AlarmSeverity { kInfo = 0, kWarning = 1, kDanger = 2 };

// The sounds the player knows, one WAV each in resources/sounds.
enum class AlarmSound {
  kNone,
  kTtcBeep,       // one short beep, repeated faster as the TTC shrinks
  kTtcTone,       // looped while the TTC is under continuous_tone_below_ttc_s
  kLinkLost,      // falling two-tone
  kFailsafe,      // warble
  kLocalization,  // double beep
  kBattery,       // low tone
  kNotice,        // rising chime, once: link regained, failsafe ended
};

// Returns the sound's file name in resources/sounds ("ttc_beep.wav"), "" for kNone.
const char* SoundFileName(AlarmSound sound);

enum class AlarmKind { kCollision, kLink, kFailsafe, kLocalization, kBattery };

struct AlarmOptions {
  // TTC beeps: the interval is ttc_beep_interval_per_ttc * TTC, within the bounds; a warning or
  // danger without a TTC (close but not closing, or stale) beeps at the slowest or fastest rate.
  double ttc_beep_interval_per_ttc = 0.25;
  double ttc_beep_min_interval_s = 0.2;
  double ttc_beep_max_interval_s = 1.2;
  double continuous_tone_below_ttc_s = 1.0;
  double link_lost_repeat_s = 2.0;
  double link_degraded_repeat_s = 10.0;
  double failsafe_repeat_s = 3.0;
  double localization_repeat_s = 4.0;
  double battery_repeat_s = 15.0;
  // A cleared alarm nobody acknowledged stays listed this long, so nothing flashes by unseen.
  double cleared_shown_s = 30.0;
  // The agent's failsafe thresholds (agent/safety/failsafe.h); an alarm clears hysteresis above.
  double battery_low_percent = 30.0;
  double battery_critical_percent = 15.0;
  double battery_hysteresis_percent = 2.0;
};

// Returns "" or what is wrong with options ("ttc_beep_min_interval_s must be > 0, got 0").
std::string ValidateAlarmOptions(const AlarmOptions& options);

struct Alarm {
  int id = 0;  // unique over the model's life, for Acknowledge
  AlarmKind kind = AlarmKind::kCollision;
  AlarmSeverity severity = AlarmSeverity::kInfo;
  QString text;  // what the banner shows
  bool active = true;
  bool acknowledged = false;
  Time raised{};
  Time cleared{};           // when active went false
  double ttc_s = -1;        // collision: the guard's TTC, negative when not closing
  double clearance_m = -1;  // collision: hull to obstacle, negative without data
  int guard = -1;           // collision: index into CollisionStatus::guards
  AlarmSound sound = AlarmSound::kNone;
};

// What the player should do at a TakeDueSounds call.
struct SoundCue {
  AlarmSound play = AlarmSound::kNone;  // start this once now
  AlarmSound loop = AlarmSound::kNone;  // keep this looping; kNone: stop any loop
};

// Raises an alarm when a condition starts, keeps it while it lasts (an acknowledgement silences
// it but keeps it listed) and clears it when it ends; a cleared alarm never acknowledged stays
// listed until acknowledged or cleared_shown_s later. A condition that worsens (a higher
// severity) is raised again, unacknowledged. The sound is the first unacknowledged active alarm's
// in Alarms() order (collision alarms not while the link is lost: their TTC is frozen), else an
// unplayed notice's, once.
class AlarmModel : public QObject {
  Q_OBJECT

 public:
  // Throws std::invalid_argument with ValidateAlarmOptions' message when options are bad.
  explicit AlarmModel(const AlarmOptions& options = AlarmOptions(), QObject* parent = nullptr);

  // Takes the collision guard's status: a TTC alarm per guard at warning or danger, named by the
  // guard's bearing, with its clearance and TTC; the others clear.
  void OnCollisionStatus(const protocol::CollisionStatus& status, Time now);
  // Takes the telemetry: an alarm per failsafe state (a transition clears the old state's and
  // raises the new one's; the return to nominal is a notice) and the battery levels.
  void OnTelemetry(const protocol::Telemetry& telemetry, Time now);
  // Takes the localization health: degraded is a warning, lost a danger, with the agent's reason.
  void OnLocalization(const protocol::LocalizationStatus& localization, Time now);
  // Takes the link state: lost is a danger, degraded a warning; lost then up again is a notice.
  // Disconnecting (the operator's choice) clears the link alarms without a notice.
  void OnLinkState(LinkClient::State state, Time now);

  // Acknowledges the alarm with id: silences it; a cleared one is forgotten. False if unknown.
  bool Acknowledge(int id);
  // Acknowledges every alarm.
  void AcknowledgeAll();
  // Forgets the cleared alarms shown longer than cleared_shown_s at now.
  void Update(Time now);

  // Returns what the player must do at now: a sound to start when the sounding alarm's repeat
  // interval has passed since it last played (at once for a newly sounding one), and the loop.
  SoundCue TakeDueSounds(Time now);
  // Returns the repeat interval of alarm's sound, s; infinite for a sound played once or looped.
  double RepeatIntervalS(const Alarm& alarm) const;

  // Returns every listed alarm, most urgent first: active before cleared, then higher severity,
  // unacknowledged before acknowledged, shorter TTC, newer.
  std::vector<Alarm> Alarms() const;
  // Returns the most urgent alarm, if any.
  std::optional<Alarm> Top() const;
  // Returns the number of active alarms not yet acknowledged.
  int UnacknowledgedCount() const;

  // Returns the name of a guard's direction: "front-left", "rear", "above", ... from its kind and
  // bearing (counter-clockwise from forward).
  static QString DirectionName(const protocol::GuardState& guard);

  const AlarmOptions& options() const { return options_; }

 Q_SIGNALS:
  // Any alarm was raised, changed, acknowledged, cleared or forgotten.
  void alarmsChanged();

 private:
  struct Entry {
    Alarm alarm;
    std::optional<Time> last_played;
  };

  // Raises key's alarm as proposed (kind, severity, text, sound, collision fields) or refreshes
  // it, returning true when something changed.
  bool Assert(const std::string& key, const Alarm& proposed, Time now);
  // Clears key's alarm if active; an acknowledged one is forgotten at once.
  bool Clear(const std::string& key, Time now);
  // Raises a notice: shown cleared at once, played once, listed until acknowledged or timed out.
  void Notice(const std::string& key, AlarmKind kind, const QString& text, Time now);

  const AlarmOptions options_;
  std::map<std::string, Entry> entries_;  // by condition ("collision/2", "link/lost", ...)
  int next_id_ = 1;
  LinkClient::State link_state_ = LinkClient::State::Disconnected;
  bool link_was_lost_ = false;
  std::optional<protocol::FailsafeState> failsafe_;  // none before the first telemetry
  std::optional<protocol::FlightMode> flight_mode_;
};

}  // namespace kestrel::ocu::model
