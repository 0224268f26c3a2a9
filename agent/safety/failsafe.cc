#include "agent/safety/failsafe.h"

#include <cmath>
#include <stdexcept>

namespace kestrel::agent::safety {
namespace {
using protocol::FailsafeState;
using protocol::Severity;

std::string Seconds1(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", s);
  return b;
}

bool LinkState(FailsafeState s) {
  return s == FailsafeState::kLinkLostHold || s == FailsafeState::kLinkLostLanding ||
         s == FailsafeState::kLinkLostReturning;
}
}  // namespace

std::string ValidateFailsafeOptions(const FailsafeOptions& o) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(o.link_hold_after_s)) return "failsafe.link_hold_after_s must be > 0";
  if (!(std::isfinite(o.link_action_after_s) && o.link_action_after_s >= 0)) {
    return "failsafe.link_action_after_s must be >= 0";
  }
  if (!(o.battery_critical_percent >= 0 && o.battery_critical_percent < o.battery_low_percent &&
        o.battery_low_percent <= 100)) {
    return "failsafe battery thresholds must satisfy 0 <= critical < low <= 100";
  }
  if (!(std::isfinite(o.localization_lost_after_s) && o.localization_lost_after_s >= 0)) {
    return "failsafe.localization_lost_after_s must be >= 0";
  }
  return "";
}

Failsafe::Failsafe(const FailsafeOptions& options) : options_(options) {
  const std::string problem = ValidateFailsafeOptions(options);
  if (!problem.empty()) throw std::invalid_argument(problem);
}

void Failsafe::Enter(FailsafeState state, Severity severity, const std::string& text) {
  state_ = state;
  events_.push_back({severity, std::string("failsafe: ") + text});
}

FailsafeAction Failsafe::Update(const FailsafeInputs& in) {
  FailsafeAction action = pending_;
  pending_ = FailsafeAction::kNone;
  const bool silent = in.controller_present && in.controller_silent_s >= options_.link_hold_after_s;
  // Once in a link failsafe, a controller the link forgot is still unheard.
  const bool heard = in.controller_present && in.controller_silent_s < options_.link_hold_after_s;

  // The battery, whatever else is going on: it only gets worse.
  if (in.airborne && in.battery_percent <= options_.battery_critical_percent &&
      state_ != FailsafeState::kBatteryCritical) {
    Enter(FailsafeState::kBatteryCritical, Severity::kCritical,
          "battery critical (" + Seconds1(in.battery_percent) + " %): " +
              (options_.battery_critical_return ? "returning to the takeoff point" : "landing"));
    return options_.battery_critical_return ? FailsafeAction::kReturn : FailsafeAction::kLand;
  }
  if (in.battery_percent <= options_.battery_low_percent && !battery_low_warned_) {
    battery_low_warned_ = true;
    events_.push_back({Severity::kWarning,
                       "battery low (" + Seconds1(in.battery_percent) + " %): finish and land"});
  }
  if (state_ == FailsafeState::kBatteryCritical) return action;

  if (LinkState(state_)) {
    if (heard && !link_heard_again_) {
      link_heard_again_ = true;
      events_.push_back(
          {Severity::kInfo, "failsafe: link regained; take control to resume flying"});
    } else if (!heard && link_heard_again_) {
      link_heard_again_ = false;
    }
    if (state_ == FailsafeState::kLinkLostHold && in.airborne &&
        ToSeconds(in.now - link_hold_start_) >= options_.link_action_after_s) {
      if (options_.link_lost_return) {
        Enter(FailsafeState::kLinkLostReturning, Severity::kCritical,
              "no control for " + Seconds1(options_.link_action_after_s) +
                  " s: returning to the takeoff point");
        return FailsafeAction::kReturn;
      }
      Enter(FailsafeState::kLinkLostLanding, Severity::kCritical,
            "no control for " + Seconds1(options_.link_action_after_s) + " s: landing");
      return FailsafeAction::kLand;
    }
    return action;
  }

  if (silent && in.airborne) {
    link_hold_start_ = in.now;
    link_heard_again_ = false;
    Enter(FailsafeState::kLinkLostHold, Severity::kCritical,
          "controlling OCU silent for " + Seconds1(in.controller_silent_s) + " s: holding; " +
              (options_.link_lost_return ? "returning" : "landing") + " in " +
              Seconds1(options_.link_action_after_s) + " s unless control is taken");
    return FailsafeAction::kHold;
  }

  if (in.localization_lost) {
    if (!localization_lost_since_) localization_lost_since_ = in.now;
  } else {
    localization_lost_since_.reset();
  }
  const bool lost_long =
      localization_lost_since_ &&
      ToSeconds(in.now - *localization_lost_since_) >= options_.localization_lost_after_s;
  if (in.airborne && in.scan_hold_required) {
    if (state_ != FailsafeState::kNoScan) {
      Enter(FailsafeState::kNoScan, Severity::kCritical,
            "no valid laser scan: holding on the velocity estimate and the range sensors");
      return FailsafeAction::kHold;
    }
    return action;
  }
  if (in.airborne && lost_long) {
    if (state_ != FailsafeState::kLocalizationLost) {
      Enter(FailsafeState::kLocalizationLost, Severity::kCritical,
            "localization lost: holding on the velocity estimate and the range sensors");
      return FailsafeAction::kHold;
    }
    return action;
  }
  if (state_ == FailsafeState::kNoScan || state_ == FailsafeState::kLocalizationLost) {
    Enter(FailsafeState::kNominal, Severity::kInfo,
          state_ == FailsafeState::kNoScan ? "laser scans back: ended"
                                           : "localization regained: ended");
  }
  return action;
}

void Failsafe::ReturnRefused(const std::string& why, Time now) {
  (void)now;
  if (state_ == FailsafeState::kLinkLostReturning) state_ = FailsafeState::kLinkLostLanding;
  events_.push_back({Severity::kCritical, "failsafe: cannot return (" + why + "): landing"});
}

void Failsafe::OnControlTaken(Time now) {
  (void)now;
  if (!LinkState(state_)) return;
  Enter(FailsafeState::kNominal, Severity::kInfo,
        std::string("operator took control: ") + protocol::ToString(state_) + " ended, holding");
  pending_ = FailsafeAction::kHold;
}

std::string Failsafe::RefusalFor(protocol::CommandType type) const {
  using protocol::CommandType;
  if (type == CommandType::kTakeControl || type == CommandType::kReleaseControl) return "";
  if (LinkState(state_)) {
    return std::string(protocol::ToString(type)) + " refused: failsafe '" +
           protocol::ToString(state_) + "' active; take control to resume";
  }
  if (state_ == protocol::FailsafeState::kBatteryCritical && type != CommandType::kHold &&
      type != CommandType::kLand) {
    return std::string(protocol::ToString(type)) +
           " refused: battery critical; only hold and land are accepted";
  }
  return "";
}

std::vector<FailsafeEvent> Failsafe::TakeEvents() {
  std::vector<FailsafeEvent> out;
  out.swap(events_);
  return out;
}

}  // namespace kestrel::agent::safety
