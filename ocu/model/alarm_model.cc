#include "ocu/model/alarm_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>

namespace kestrel::ocu::model {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

std::string CollisionKey(size_t guard) { return "collision/" + std::to_string(guard); }
std::string FailsafeKey(protocol::FailsafeState s) {
  return "failsafe/" + std::to_string(static_cast<int>(s));
}
const std::string kLinkLostKey = "link/lost";
const std::string kLinkDegradedKey = "link/degraded";
const std::string kLinkRegainedKey = "link/regained";
const std::string kFailsafeEndedKey = "failsafe/ended";
const std::string kLocalizationKey = "localization";
const std::string kBatteryKey = "battery";

QString FailsafeText(protocol::FailsafeState s) {
  switch (s) {
    case protocol::FailsafeState::kLinkLostHold:
      return QStringLiteral("Failsafe: link lost - holding (take control to resume)");
    case protocol::FailsafeState::kLinkLostLanding:
      return QStringLiteral("Failsafe: link lost - landing");
    case protocol::FailsafeState::kLinkLostReturning:
      return QStringLiteral("Failsafe: link lost - returning home");
    case protocol::FailsafeState::kBatteryCritical:
      return QStringLiteral("Failsafe: battery critical - returning or landing");
    case protocol::FailsafeState::kLocalizationLost:
      return QStringLiteral("Failsafe: localization lost - holding on the velocity estimate");
    case protocol::FailsafeState::kNoScan:
      return QStringLiteral("Failsafe: no laser scan - holding");
    case protocol::FailsafeState::kNominal:
      break;
  }
  return QStringLiteral("Failsafe");
}

// Whether the TTC is short enough for the continuous tone instead of beeps.
bool Looped(const Alarm& a, const AlarmOptions& o) {
  return a.kind == AlarmKind::kCollision && a.ttc_s >= 0 && a.ttc_s < o.continuous_tone_below_ttc_s;
}

bool MoreUrgent(const Alarm& a, const Alarm& b) {
  const double ttc_a = a.ttc_s >= 0 ? a.ttc_s : kInfinity;
  const double ttc_b = b.ttc_s >= 0 ? b.ttc_s : kInfinity;
  return std::make_tuple(!a.active, -static_cast<int>(a.severity), a.acknowledged, ttc_a,
                         -a.raised.count(),
                         -a.id) < std::make_tuple(!b.active, -static_cast<int>(b.severity),
                                                  b.acknowledged, ttc_b, -b.raised.count(), -b.id);
}

}  // namespace

const char* SoundFileName(AlarmSound sound) {
  switch (sound) {
    case AlarmSound::kTtcBeep:
      return "ttc_beep.wav";
    case AlarmSound::kTtcTone:
      return "ttc_tone.wav";
    case AlarmSound::kLinkLost:
      return "link_lost.wav";
    case AlarmSound::kFailsafe:
      return "failsafe.wav";
    case AlarmSound::kLocalization:
      return "localization.wav";
    case AlarmSound::kBattery:
      return "battery.wav";
    case AlarmSound::kNotice:
      return "notice.wav";
    case AlarmSound::kNone:
      break;
  }
  return "";
}

std::string ValidateAlarmOptions(const AlarmOptions& o) {
  auto positive = [](const char* name, double v) -> std::string {
    if (std::isfinite(v) && v > 0) return "";
    return std::string(name) + " must be > 0, got " + std::to_string(v);
  };
  for (const std::string& e : {positive("ttc_beep_interval_per_ttc", o.ttc_beep_interval_per_ttc),
                               positive("ttc_beep_min_interval_s", o.ttc_beep_min_interval_s),
                               positive("ttc_beep_max_interval_s", o.ttc_beep_max_interval_s),
                               positive("link_lost_repeat_s", o.link_lost_repeat_s),
                               positive("link_degraded_repeat_s", o.link_degraded_repeat_s),
                               positive("failsafe_repeat_s", o.failsafe_repeat_s),
                               positive("localization_repeat_s", o.localization_repeat_s),
                               positive("battery_repeat_s", o.battery_repeat_s),
                               positive("cleared_shown_s", o.cleared_shown_s),
                               positive("battery_critical_percent", o.battery_critical_percent)}) {
    if (!e.empty()) return e;
  }
  if (!(o.ttc_beep_min_interval_s <= o.ttc_beep_max_interval_s))
    return "ttc_beep_min_interval_s must not exceed ttc_beep_max_interval_s";
  if (!(std::isfinite(o.continuous_tone_below_ttc_s) && o.continuous_tone_below_ttc_s >= 0))
    return "continuous_tone_below_ttc_s must be >= 0";
  if (!(std::isfinite(o.battery_low_percent) && o.battery_low_percent > o.battery_critical_percent))
    return "battery_low_percent must exceed battery_critical_percent";
  if (!(std::isfinite(o.battery_hysteresis_percent) && o.battery_hysteresis_percent >= 0))
    return "battery_hysteresis_percent must be >= 0";
  return "";
}

AlarmModel::AlarmModel(const AlarmOptions& options, QObject* parent)
    : QObject(parent), options_(options) {
  const std::string error = ValidateAlarmOptions(options);
  if (!error.empty()) throw std::invalid_argument("AlarmOptions: " + error);
}

QString AlarmModel::DirectionName(const protocol::GuardState& guard) {
  if (guard.kind == protocol::GuardKind::kUp) return QStringLiteral("above");
  if (guard.kind == protocol::GuardKind::kDown) return QStringLiteral("below");
  const double deg = std::remainder(static_cast<double>(guard.center_rad), 2 * M_PI) * 180 / M_PI;
  const double off = std::abs(deg);
  const QString side = deg > 0 ? QStringLiteral("left") : QStringLiteral("right");
  if (off <= 10) return QStringLiteral("front");
  if (off < 45) return QStringLiteral("front-") + side;
  if (off <= 100) return side;
  if (off < 170) return QStringLiteral("rear-") + side;
  return QStringLiteral("rear");
}

bool AlarmModel::Assert(const std::string& key, const Alarm& proposed, Time now) {
  auto it = entries_.find(key);
  if (it == entries_.end()) {
    Entry entry;
    entry.alarm = proposed;
    entry.alarm.id = next_id_++;
    entry.alarm.active = true;
    entry.alarm.acknowledged = false;
    entry.alarm.raised = now;
    entries_.emplace(key, entry);
    return true;
  }
  Entry& e = it->second;
  Alarm& a = e.alarm;
  // Back after clearing, or worse than what was acknowledged: the operator must hear it again.
  if (!a.active || proposed.severity > a.severity) {
    a.active = true;
    a.acknowledged = false;
    a.raised = now;
    e.last_played.reset();
  } else if (a.severity == proposed.severity && a.text == proposed.text &&
             a.sound == proposed.sound && a.ttc_s == proposed.ttc_s &&
             a.clearance_m == proposed.clearance_m) {
    return false;
  }
  a.severity = proposed.severity;
  a.text = proposed.text;
  a.sound = proposed.sound;
  a.ttc_s = proposed.ttc_s;
  a.clearance_m = proposed.clearance_m;
  a.guard = proposed.guard;
  return true;
}

bool AlarmModel::Clear(const std::string& key, Time now) {
  auto it = entries_.find(key);
  if (it == entries_.end() || !it->second.alarm.active) return false;
  if (it->second.alarm.acknowledged) {
    entries_.erase(it);
  } else {
    it->second.alarm.active = false;
    it->second.alarm.cleared = now;
  }
  return true;
}

void AlarmModel::Notice(const std::string& key, AlarmKind kind, const QString& text, Time now) {
  Entry entry;
  entry.alarm.id = next_id_++;
  entry.alarm.kind = kind;
  entry.alarm.severity = AlarmSeverity::kInfo;
  entry.alarm.text = text;
  entry.alarm.active = false;
  entry.alarm.raised = now;
  entry.alarm.cleared = now;
  entry.alarm.sound = AlarmSound::kNotice;
  entries_[key] = entry;
}

void AlarmModel::OnCollisionStatus(const protocol::CollisionStatus& status, Time now) {
  bool changed = false;
  const bool landed = flight_mode_ == protocol::FlightMode::kLanded;
  const bool near_ground_by_choice = landed || flight_mode_ == protocol::FlightMode::kTakingOff ||
                                     flight_mode_ == protocol::FlightMode::kLanding;
  for (size_t i = 0; i < status.guards.size(); ++i) {
    const protocol::GuardState& g = status.guards[i];
    const std::string key = CollisionKey(i);
    // As the agent's events: nothing with the motors off, and the floor not on the way up or down.
    const bool suppressed =
        landed || (g.kind == protocol::GuardKind::kDown && near_ground_by_choice);
    if (g.level < protocol::AlarmLevel::kWarning || suppressed) {
      changed |= Clear(key, now);
      continue;
    }
    Alarm a;
    a.kind = AlarmKind::kCollision;
    a.severity =
        g.level == protocol::AlarmLevel::kDanger ? AlarmSeverity::kDanger : AlarmSeverity::kWarning;
    a.guard = static_cast<int>(i);
    a.ttc_s = g.ttc_s >= 0 ? g.ttc_s : -1;
    a.clearance_m = g.clearance_m >= 0 ? g.clearance_m : -1;
    a.sound = AlarmSound::kTtcBeep;
    QString where = DirectionName(g);
    if (g.kind == protocol::GuardKind::kLaserSector)
      where += QStringLiteral(" (%1°)").arg(std::lround(g.center_rad * 180 / M_PI));
    QString detail;
    if (g.stale) {
      detail = QStringLiteral("no fresh data");
    } else {
      detail = a.clearance_m >= 0 ? QStringLiteral("%1 m").arg(a.clearance_m, 0, 'f', 2)
                                  : QStringLiteral("no distance");
      detail += a.ttc_s >= 0 ? QStringLiteral(", TTC %1 s").arg(a.ttc_s, 0, 'f', 1)
                             : QStringLiteral(", not closing");
    }
    a.text = QStringLiteral("Collision %1 %2: %3")
                 .arg(a.severity == AlarmSeverity::kDanger ? QStringLiteral("danger")
                                                           : QStringLiteral("warning"),
                      where, detail);
    changed |= Assert(key, a, now);
  }
  // Guards the status no longer has (the agent's sectors were reconfigured).
  std::vector<std::string> gone;
  for (const auto& [key, entry] : entries_) {
    if (entry.alarm.kind == AlarmKind::kCollision &&
        entry.alarm.guard >= static_cast<int>(status.guards.size()))
      gone.push_back(key);
  }
  for (const std::string& key : gone) changed |= Clear(key, now);
  if (changed) Q_EMIT alarmsChanged();
}

void AlarmModel::OnTelemetry(const protocol::Telemetry& telemetry, Time now) {
  bool changed = false;
  flight_mode_ = telemetry.mode;

  const protocol::FailsafeState state = telemetry.failsafe;
  if (!failsafe_ || *failsafe_ != state) {
    if (failsafe_ && *failsafe_ != protocol::FailsafeState::kNominal) {
      changed |= Clear(FailsafeKey(*failsafe_), now);
      if (state == protocol::FailsafeState::kNominal) {
        Notice(kFailsafeEndedKey, AlarmKind::kFailsafe,
               QStringLiteral("Failsafe ended (was: %1)").arg(protocol::ToString(*failsafe_)), now);
        changed = true;
      }
    }
    if (state != protocol::FailsafeState::kNominal) {
      Alarm a;
      a.kind = AlarmKind::kFailsafe;
      a.severity = AlarmSeverity::kDanger;
      a.text = FailsafeText(state);
      a.sound = AlarmSound::kFailsafe;
      changed |= Assert(FailsafeKey(state), a, now);
    }
    failsafe_ = state;
  }

  // A flight controller without a battery monitor reports zeros.
  if (telemetry.battery_v > 0 || telemetry.battery_percent > 0) {
    const double percent = telemetry.battery_percent;
    auto it = entries_.find(kBatteryKey);
    const bool active = it != entries_.end() && it->second.alarm.active;
    const bool was_critical = active && it->second.alarm.severity == AlarmSeverity::kDanger;
    const double hysteresis = options_.battery_hysteresis_percent;
    const bool critical =
        percent < options_.battery_critical_percent ||
        (was_critical && percent < options_.battery_critical_percent + hysteresis);
    const bool low = critical || percent < options_.battery_low_percent ||
                     (active && percent < options_.battery_low_percent + hysteresis);
    if (low) {
      Alarm a;
      a.kind = AlarmKind::kBattery;
      a.severity = critical ? AlarmSeverity::kDanger : AlarmSeverity::kWarning;
      a.text = QStringLiteral("Battery %1: %2 % (%3 V)")
                   .arg(critical ? QStringLiteral("critical") : QStringLiteral("low"))
                   .arg(std::lround(percent))
                   .arg(static_cast<double>(telemetry.battery_v), 0, 'f', 1);
      a.sound = AlarmSound::kBattery;
      changed |= Assert(kBatteryKey, a, now);
    } else {
      changed |= Clear(kBatteryKey, now);
    }
  }
  if (changed) Q_EMIT alarmsChanged();
}

void AlarmModel::OnLocalization(const protocol::LocalizationStatus& localization, Time now) {
  bool changed = false;
  if (localization.state == protocol::LocalizationState::kOk) {
    changed = Clear(kLocalizationKey, now);
  } else {
    const bool lost = localization.state == protocol::LocalizationState::kLost;
    Alarm a;
    a.kind = AlarmKind::kLocalization;
    a.severity = lost ? AlarmSeverity::kDanger : AlarmSeverity::kWarning;
    a.text = lost ? QStringLiteral("Localization lost") : QStringLiteral("Localization degraded");
    if (!localization.reason.empty())
      a.text += QStringLiteral(": ") + QString::fromStdString(localization.reason);
    a.sound = AlarmSound::kLocalization;
    changed = Assert(kLocalizationKey, a, now);
  }
  if (changed) Q_EMIT alarmsChanged();
}

void AlarmModel::OnLinkState(LinkClient::State state, Time now) {
  if (state == link_state_) return;
  link_state_ = state;
  bool changed = false;
  using State = LinkClient::State;
  if (state == State::Lost) {
    Alarm a;
    a.kind = AlarmKind::kLink;
    a.severity = AlarmSeverity::kDanger;
    a.text = QStringLiteral("Link lost: nothing heard from the vehicle");
    a.sound = AlarmSound::kLinkLost;
    changed |= Clear(kLinkDegradedKey, now);
    changed |= Assert(kLinkLostKey, a, now);
    link_was_lost_ = true;
  } else {
    changed |= Clear(kLinkLostKey, now);
    if (state == State::Degraded) {
      Alarm a;
      a.kind = AlarmKind::kLink;
      a.severity = AlarmSeverity::kWarning;
      a.text = QStringLiteral("Link degraded: datagrams lost");
      a.sound = AlarmSound::kLinkLost;
      changed |= Assert(kLinkDegradedKey, a, now);
    } else {
      changed |= Clear(kLinkDegradedKey, now);
    }
    if (link_was_lost_ && (state == State::Up || state == State::Degraded)) {
      Notice(kLinkRegainedKey, AlarmKind::kLink, QStringLiteral("Link regained"), now);
      changed = true;
    }
    if (state != State::Connecting) link_was_lost_ = false;
  }
  if (changed) Q_EMIT alarmsChanged();
}

bool AlarmModel::Acknowledge(int id) {
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    Alarm& a = it->second.alarm;
    if (a.id != id) continue;
    if (!a.active) {
      entries_.erase(it);
    } else if (a.acknowledged) {
      return true;
    } else {
      a.acknowledged = true;
    }
    Q_EMIT alarmsChanged();
    return true;
  }
  return false;
}

void AlarmModel::AcknowledgeAll() {
  if (entries_.empty()) return;
  for (auto it = entries_.begin(); it != entries_.end();) {
    if (it->second.alarm.active) {
      it->second.alarm.acknowledged = true;
      ++it;
    } else {
      it = entries_.erase(it);
    }
  }
  Q_EMIT alarmsChanged();
}

void AlarmModel::Update(Time now) {
  bool changed = false;
  for (auto it = entries_.begin(); it != entries_.end();) {
    const Alarm& a = it->second.alarm;
    if (!a.active && ToSeconds(now - a.cleared) >= options_.cleared_shown_s) {
      it = entries_.erase(it);
      changed = true;
    } else {
      ++it;
    }
  }
  if (changed) Q_EMIT alarmsChanged();
}

double AlarmModel::RepeatIntervalS(const Alarm& a) const {
  switch (a.kind) {
    case AlarmKind::kCollision:
      if (Looped(a, options_)) return kInfinity;
      if (a.ttc_s >= 0) {
        return std::clamp(options_.ttc_beep_interval_per_ttc * a.ttc_s,
                          options_.ttc_beep_min_interval_s, options_.ttc_beep_max_interval_s);
      }
      return a.severity == AlarmSeverity::kDanger ? options_.ttc_beep_min_interval_s
                                                  : options_.ttc_beep_max_interval_s;
    case AlarmKind::kLink:
      if (a.severity == AlarmSeverity::kInfo) return kInfinity;
      return a.severity == AlarmSeverity::kDanger ? options_.link_lost_repeat_s
                                                  : options_.link_degraded_repeat_s;
    case AlarmKind::kFailsafe:
      return a.severity == AlarmSeverity::kInfo ? kInfinity : options_.failsafe_repeat_s;
    case AlarmKind::kLocalization:
      return options_.localization_repeat_s;
    case AlarmKind::kBattery:
      return options_.battery_repeat_s;
  }
  return kInfinity;
}

SoundCue AlarmModel::TakeDueSounds(Time now) {
  // An active alarm the operator has not acknowledged, else a notice not yet played.
  Entry* sounding = nullptr;
  Entry* notice = nullptr;
  // With the link lost the TTCs are frozen: the loss is what the operator must hear.
  const bool collision_frozen = link_state_ == LinkClient::State::Lost;
  for (auto& [key, entry] : entries_) {
    const Alarm& a = entry.alarm;
    if (a.acknowledged || a.sound == AlarmSound::kNone) continue;
    if (collision_frozen && a.kind == AlarmKind::kCollision) continue;
    if (a.active) {
      if (!sounding || MoreUrgent(a, sounding->alarm)) sounding = &entry;
    } else if (a.severity == AlarmSeverity::kInfo && !entry.last_played) {
      if (!notice || MoreUrgent(a, notice->alarm)) notice = &entry;
    }
  }
  if (!sounding) sounding = notice;
  SoundCue cue;
  if (!sounding) return cue;
  if (Looped(sounding->alarm, options_)) {
    cue.loop = AlarmSound::kTtcTone;
    sounding->last_played = now;
    return cue;
  }
  if (!sounding->last_played ||
      ToSeconds(now - *sounding->last_played) >= RepeatIntervalS(sounding->alarm)) {
    cue.play = sounding->alarm.sound;
    sounding->last_played = now;
  }
  return cue;
}

std::vector<Alarm> AlarmModel::Alarms() const {
  std::vector<Alarm> alarms;
  alarms.reserve(entries_.size());
  for (const auto& [key, entry] : entries_) alarms.push_back(entry.alarm);
  std::sort(alarms.begin(), alarms.end(), MoreUrgent);
  return alarms;
}

std::optional<Alarm> AlarmModel::Top() const {
  std::optional<Alarm> top;
  for (const auto& [key, entry] : entries_) {
    if (!top || MoreUrgent(entry.alarm, *top)) top = entry.alarm;
  }
  return top;
}

int AlarmModel::UnacknowledgedCount() const {
  return static_cast<int>(std::count_if(entries_.begin(), entries_.end(), [](const auto& kv) {
    return kv.second.alarm.active && !kv.second.alarm.acknowledged;
  }));
}

}  // namespace kestrel::ocu::model
