#pragma once
// The failsafes, one state machine: a silent controlling OCU (hold at once, then land or return to
// the takeoff point), a low and a critical battery, a lost localization, no laser scan. It decides;
// the agent acts through the flight modes. Every transition is an event for the operator, and the
// link failsafe hands control back only when the operator takes control again.

#include <optional>
#include <string>
#include <vector>

#include "shared/protocol/messages.h"
#include "shared/time/time.h"

namespace kestrel::agent::safety {

enum class FailsafeAction { kNone, kHold, kLand, kReturn };

struct FailsafeOptions {
  double link_hold_after_s = 0.75;  // controller silent this long: hold (before the link's LOST)
  double link_action_after_s = 30;  // then, still no control taken: the link action
  bool link_lost_return = true;     // true: return to the takeoff point; false: land where it is
  double battery_low_percent = 30;  // warn
  double battery_critical_percent = 15;
  bool battery_critical_return = true;     // true: return; false: land
  double localization_lost_after_s = 0.5;  // lost this long: hold on the velocity estimate
};

// Returns "" or what is wrong with the options.
std::string ValidateFailsafeOptions(const FailsafeOptions& options);

// What the failsafes look at, each tick.
struct FailsafeInputs {
  Time now{};
  bool airborne = false;            // not landed
  bool controller_present = false;  // an OCU holds the control lease
  double controller_silent_s = 0;   // since its last authentic datagram
  double battery_percent = 100;
  bool localization_lost = false;
  bool scan_hold_required = false;  // the collision guard has had no valid scan for too long
};

struct FailsafeEvent {
  protocol::Severity severity;
  std::string text;
};

class Failsafe {
 public:
  explicit Failsafe(const FailsafeOptions& options);

  // Advances the state machine to inputs.now and returns what the agent must do now (kNone most
  // ticks: an action is returned once, at the transition that calls for it).
  FailsafeAction Update(const FailsafeInputs& inputs);
  // The agent could not return (no path, no position): it lands instead; the state says so.
  void ReturnRefused(const std::string& why, Time now);
  // The operator took control: a link failsafe ends, and the vehicle holds (returned by Update).
  void OnControlTaken(Time now);

  protocol::FailsafeState state() const { return state_; }
  // Why an operator command must be refused now, or "" when it may run. The link failsafe refuses
  // everything until control is taken; a critical battery accepts only hold and land.
  std::string RefusalFor(protocol::CommandType type) const;
  // Returns and clears the events produced since the last call.
  std::vector<FailsafeEvent> TakeEvents();
  void SetOptions(const FailsafeOptions& options) { options_ = options; }

 private:
  void Enter(protocol::FailsafeState state, protocol::Severity severity, const std::string& text);

  FailsafeOptions options_;
  protocol::FailsafeState state_ = protocol::FailsafeState::kNominal;
  Time link_hold_start_{};
  bool link_heard_again_ = false;
  bool battery_low_warned_ = false;
  std::optional<Time> localization_lost_since_;
  FailsafeAction pending_ = FailsafeAction::kNone;
  std::vector<FailsafeEvent> events_;
};

}  // namespace kestrel::agent::safety
