#include "ocu/model/mission_runner.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace kestrel::ocu::model {
namespace {

struct ActionSpec {
  MissionAction action;
  const char* name;
  std::vector<const char*> keys;  // allowed besides "action"
  bool duration_required;
};

const std::vector<ActionSpec>& ActionSpecs() {
  static const std::vector<ActionSpec> specs = {
      {MissionAction::kTakeControl, "take_control", {"duration_s"}, false},
      {MissionAction::kVelocity,
       "velocity",
       {"forward_mps", "left_mps", "up_mps", "yaw_rate_radps", "duration_s"},
       true},
      {MissionAction::kHold, "hold", {"duration_s"}, false},
      {MissionAction::kTakeoff, "takeoff", {"duration_s"}, false},
      {MissionAction::kLand, "land", {"duration_s"}, false},
  };
  return specs;
}

std::string Join(const std::vector<const char*>& names) {
  std::string out;
  for (const char* n : names) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

std::string Format(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a);
  return buf;
}

// Thrown inside the parser only; ParseMission turns it into an error value.
struct ParseError {
  std::string message;
};

class StepParser {
 public:
  StepParser(const YAML::Node& node, size_t index, const MissionLimits& limits)
      : node_(node), limits_(limits) {
    step_.line = node.Mark().line >= 0 ? node.Mark().line + 1 : 0;
    prefix_ = "step " + std::to_string(index + 1) +
              (step_.line > 0 ? " (line " + std::to_string(step_.line) + ")" : std::string()) +
              ": ";
  }

  MissionStep Parse() {
    if (!node_.IsMap()) Throw("must be a mapping such as {action: hold, duration_s: 1}");
    const YAML::Node action = node_["action"];
    if (!action) Throw("missing key 'action' (one of " + ActionNames() + ")");
    if (!action.IsScalar()) Throw("'action' must be a name (one of " + ActionNames() + ")");
    const std::string name = action.Scalar();
    const ActionSpec* spec = nullptr;
    for (const ActionSpec& s : ActionSpecs()) {
      if (name == s.name) spec = &s;
    }
    if (!spec) Throw("unknown action '" + name + "' (one of " + ActionNames() + ")");
    step_.action = spec->action;
    for (const auto& kv : node_) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("<non-scalar>");
      if (key == "action") continue;
      bool allowed = false;
      for (const char* k : spec->keys) allowed = allowed || key == k;
      if (!allowed) {
        Throw("unknown key '" + key + "' for action '" + name + "' (allowed: action, " +
              Join(spec->keys) + ")");
      }
    }
    if (step_.action == MissionAction::kVelocity) {
      step_.forward_mps =
          Number("forward_mps", -limits_.max_planar_speed_mps, limits_.max_planar_speed_mps);
      step_.left_mps =
          Number("left_mps", -limits_.max_planar_speed_mps, limits_.max_planar_speed_mps);
      step_.up_mps =
          Number("up_mps", -limits_.max_vertical_speed_mps, limits_.max_vertical_speed_mps);
      step_.yaw_rate_radps =
          Number("yaw_rate_radps", -limits_.max_yaw_rate_radps, limits_.max_yaw_rate_radps);
      if (std::hypot(step_.forward_mps, step_.left_mps) > limits_.max_planar_speed_mps + 1e-9) {
        Throw("planar speed " + Format("%.2f", std::hypot(step_.forward_mps, step_.left_mps)) +
              " m/s of forward_mps and left_mps exceeds the limit of " +
              Format("%.2f", limits_.max_planar_speed_mps) + " m/s");
      }
    }
    if (spec->duration_required && !node_["duration_s"]) {
      Throw("missing key 'duration_s' for action '" + name + "'");
    }
    step_.duration_s = Number("duration_s", 0, limits_.max_duration_s);
    if (spec->duration_required && step_.duration_s <= 0)
      Throw("'duration_s' must be greater than 0");
    return step_;
  }

 private:
  static std::string ActionNames() {
    std::vector<const char*> names;
    for (const ActionSpec& s : ActionSpecs()) names.push_back(s.name);
    return Join(names);
  }

  [[noreturn]] void Throw(const std::string& what) const { throw ParseError{prefix_ + what}; }

  // Reads an optional number (0 when absent) and checks it against [min, max].
  double Number(const char* key, double min, double max) const {
    const YAML::Node n = node_[key];
    if (!n) return 0;
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
      Throw(std::string("'") + key + "' must be a number, got '" +
            (n.IsScalar() ? n.Scalar() : std::string("<not a scalar>")) + "'");
    }
    if (v < min || v > max) {
      Throw(std::string("'") + key + "' = " + Format("%g", v) + " is outside [" +
            Format("%g", min) + ", " + Format("%g", max) + "]");
    }
    return v;
  }

  const YAML::Node& node_;
  const MissionLimits& limits_;
  MissionStep step_;
  std::string prefix_;
};

struct Outcome {
  bool accepted = false;
  std::string reason;
};

}  // namespace

const char* ToString(MissionAction action) {
  for (const ActionSpec& s : ActionSpecs()) {
    if (s.action == action) return s.name;
  }
  return "unknown";
}

std::optional<Mission> ParseMission(const std::string& yaml_text, std::string* error,
                                    const MissionLimits& limits) {
  try {
    const YAML::Node root = YAML::Load(yaml_text);
    if (!root.IsMap()) throw ParseError{"the file must be a mapping with the key 'mission'"};
    for (const auto& kv : root) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("<non-scalar>");
      if (key != "mission")
        throw ParseError{"unknown top-level key '" + key + "' (expected 'mission')"};
    }
    const YAML::Node steps = root["mission"];
    if (!steps) throw ParseError{"missing top-level key 'mission'"};
    if (!steps.IsSequence()) throw ParseError{"'mission' must be a list of steps"};
    if (steps.size() == 0) throw ParseError{"'mission' has no steps"};
    Mission mission;
    for (size_t i = 0; i < steps.size(); ++i)
      mission.steps.push_back(StepParser(steps[i], i, limits).Parse());
    return mission;
  } catch (const ParseError& e) {
    if (error) *error = e.message;
  } catch (const YAML::Exception& e) {
    if (error) {
      *error = "YAML syntax error" +
               (e.mark.line >= 0 ? " at line " + std::to_string(e.mark.line + 1) : std::string()) +
               ": " + e.msg;
    }
  }
  return std::nullopt;
}

std::optional<Mission> LoadMissionFile(const std::string& path, std::string* error,
                                       const MissionLimits& limits) {
  std::ifstream in(path);
  if (!in) {
    if (error) *error = "cannot read mission file " + path;
    return std::nullopt;
  }
  std::ostringstream text;
  text << in.rdbuf();
  std::string why;
  std::optional<Mission> mission = ParseMission(text.str(), &why, limits);
  if (!mission && error) *error = path + ": " + why;
  return mission;
}

struct MissionRunner::AckLog {
  size_t step_token = 0;  // the step whose command result is awaited
  std::optional<Outcome> step_result;
  std::optional<std::string> velocity_refusal;
  uint64_t velocity_accepted = 0;
};

MissionRunner::MissionRunner(Mission mission, VehicleLink* link, PrintFn print,
                             MissionRunnerOptions options)
    : mission_(std::move(mission)),
      link_(link),
      print_(std::move(print)),
      options_(options),
      acks_(std::make_shared<AckLog>()) {}

MissionRunner::~MissionRunner() = default;

void MissionRunner::Print(Time now, const std::string& text) {
  const double t = start_ ? ToSeconds(now - *start_) : 0.0;
  print_(Format("[%7.2f s] ", t) + text);
}

std::string MissionRunner::StepLabel() const {
  return "step " + std::to_string(step_ + 1) + "/" + std::to_string(mission_.steps.size());
}

void MissionRunner::Tick(Time now) {
  if (finished()) return;
  if (!start_) {
    start_ = now;
    Print(now,
          "mission of " + std::to_string(mission_.steps.size()) + " steps; waiting for the link");
  }
  TrackTelemetry();
  PrintNewEvents();

  const protocol::LinkState state = link_->state();
  if (phase_ == Phase::kWaitingForLink) {
    if (state == protocol::LinkState::kUp) {
      link_was_up_ = true;
      Print(now, "link UP with " + link_->agent().ToString());
      phase_ = Phase::kStepStarting;
    } else if (ToSeconds(now - *start_) > options_.link_timeout_s) {
      return Fail("the link did not come up within " + Format("%g", options_.link_timeout_s) +
                      " s (state " + protocol::ToString(state) +
                      "): is the agent running, with the same key?",
                  now);
    } else {
      return;
    }
  }
  if (state == protocol::LinkState::kLost) return Fail("link LOST during " + StepLabel(), now);
  if (acks_->velocity_refusal) return Fail("velocity setpoint " + *acks_->velocity_refusal, now);

  if (phase_ == Phase::kStepStarting) StartStep(now);
  if (phase_ == Phase::kStepRunning) RunStep(now);
}

void MissionRunner::StartStep(Time now) {
  if (step_ >= mission_.steps.size()) return Finish(now);
  const MissionStep& s = mission_.steps[step_];
  step_start_ = now;
  step_acked_ = false;
  step_setpoints_ = 0;
  phase_ = Phase::kStepRunning;
  acks_->step_token = step_ + 1;
  acks_->step_result.reset();
  if (s.action == MissionAction::kVelocity) {
    Print(now, StepLabel() + ": velocity forward " + Format("%.2f", s.forward_mps) + " left " +
                   Format("%.2f", s.left_mps) + " up " + Format("%.2f", s.up_mps) +
                   " m/s, yaw rate " + Format("%.2f", s.yaw_rate_radps) + " rad/s for " +
                   Format("%.1f", s.duration_s) + " s");
    next_setpoint_ = now;
    return;
  }
  Print(now, StepLabel() + ": " + ToString(s.action) +
                 (s.duration_s > 0 ? " (at least " + Format("%.1f", s.duration_s) + " s)"
                                   : std::string()));
  protocol::Command c;
  switch (s.action) {
    case MissionAction::kTakeControl:
      c.type = protocol::CommandType::kTakeControl;
      break;
    case MissionAction::kHold:
      c.type = protocol::CommandType::kHold;
      break;
    case MissionAction::kTakeoff:
      c.type = protocol::CommandType::kTakeoff;
      break;
    case MissionAction::kLand:
      c.type = protocol::CommandType::kLand;
      break;
    case MissionAction::kVelocity:
      break;
  }
  std::weak_ptr<AckLog> weak = acks_;
  const size_t token = acks_->step_token;
  link_->SendCommand(
      c, now, [weak, token](protocol::RequestOutcome outcome, const protocol::CommandAck* ack) {
        auto log = weak.lock();
        if (!log || log->step_token != token) return;
        Outcome o;
        if (outcome == protocol::RequestOutcome::kTimedOut) {
          o.reason = "no answer from the agent";
        } else if (!ack) {
          o.reason = "unexpected answer from the agent";
        } else {
          o.accepted = ack->result == protocol::AckResult::kAccepted;
          o.reason = std::string(protocol::ToString(ack->result)) +
                     (ack->reason.empty() ? "" : ": " + ack->reason);
        }
        log->step_result = o;
      });
}

void MissionRunner::RunStep(Time now) {
  const MissionStep& s = mission_.steps[step_];
  const Time end = step_start_ + Seconds(s.duration_s);
  if (s.action == MissionAction::kVelocity) {
    // Setpoints on a fixed grid from the step's start, so that polling jitter does not add up.
    const Duration period = Seconds(1.0 / options_.setpoint_rate_hz);
    while (next_setpoint_ <= now && next_setpoint_ < end) {
      std::weak_ptr<AckLog> weak = acks_;
      link_->SendVelocity(
          static_cast<float>(s.forward_mps), static_cast<float>(s.left_mps),
          static_cast<float>(s.up_mps), static_cast<float>(s.yaw_rate_radps), now,
          [weak](protocol::RequestOutcome outcome, const protocol::CommandAck* ack) {
            auto log = weak.lock();
            if (!log || outcome != protocol::RequestOutcome::kAnswered || !ack) return;
            if (ack->result == protocol::AckResult::kAccepted) {
              ++log->velocity_accepted;
            } else if (!log->velocity_refusal) {
              log->velocity_refusal = std::string(protocol::ToString(ack->result)) +
                                      (ack->reason.empty() ? "" : ": " + ack->reason);
            }
          });
      ++step_setpoints_;
      ++setpoints_sent_;
      next_setpoint_ += period;
    }
    if (now < end) return;
    std::string where;
    if (last_telemetry_) {
      where = ", at (" + Format("%.2f", last_telemetry_->position_m[0]) + ", " +
              Format("%.2f", last_telemetry_->position_m[1]) + ", " +
              Format("%.2f", last_telemetry_->position_m[2]) + ") m";
    }
    Print(now,
          StepLabel() + " done: " + std::to_string(step_setpoints_) + " setpoints sent" + where);
  } else {
    if (!step_acked_) {
      if (!acks_->step_result) return;
      if (!acks_->step_result->accepted) {
        return Fail(StepLabel() + " (" + ToString(s.action) + ") " + acks_->step_result->reason,
                    now);
      }
      step_acked_ = true;
      Print(now, StepLabel() + ": " + ToString(s.action) + " accepted");
    }
    if (now < end) return;
  }
  ++steps_completed_;
  ++step_;
  phase_ = Phase::kStepStarting;
  StartStep(now);
}

void MissionRunner::TrackTelemetry() {
  if (link_->telemetry_received() == telemetry_seen_ || !link_->telemetry()) return;
  telemetry_seen_ = link_->telemetry_received();
  const protocol::Telemetry& t = *link_->telemetry();
  // The track only counts while the mission runs, so waiting for the link adds nothing.
  if (last_telemetry_ && phase_ != Phase::kWaitingForLink) {
    const double dx = t.position_m[0] - last_telemetry_->position_m[0];
    const double dy = t.position_m[1] - last_telemetry_->position_m[1];
    const double dz = t.position_m[2] - last_telemetry_->position_m[2];
    distance_m_ += std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  last_telemetry_ = t;
}

void MissionRunner::PrintNewEvents() {
  for (const protocol::Event& e : link_->EventsSince(&events_seen_)) {
    print_(std::string("event [") + protocol::ToString(e.severity) + "] " + e.text);
  }
}

void MissionRunner::Fail(const std::string& why, Time now) {
  failure_ = why;
  Print(now, "mission FAILED: " + why);
  // A vehicle left flying a velocity setpoint would drift until its deadman: ask it to hold.
  if (link_was_up_ && link_->state() != protocol::LinkState::kLost) {
    protocol::Command hold;
    hold.type = protocol::CommandType::kHold;
    link_->SendCommand(hold, now);
  }
  phase_ = Phase::kFailed;
  PrintSummary(now);
}

void MissionRunner::Finish(Time now) {
  phase_ = Phase::kDone;
  Print(now, "mission complete");
  PrintSummary(now);
}

void MissionRunner::PrintSummary(Time now) {
  const protocol::PeerStatus& s = link_->status();
  const double rx = TotalBytesPerSecond(s.rx_bytes_per_s);
  const double tx = TotalBytesPerSecond(s.tx_bytes_per_s);
  print_("summary:");
  print_(std::string("  result: ") +
         (phase_ == Phase::kDone ? "completed" : "FAILED (" + failure_ + ")") + ", " +
         std::to_string(steps_completed_) + "/" + std::to_string(mission_.steps.size()) +
         " steps in " + Format("%.1f", start_ ? ToSeconds(now - *start_) : 0.0) + " s");
  print_("  distance flown: " + Format("%.2f", distance_m_) + " m (from telemetry), " +
         std::to_string(setpoints_sent_) + " velocity setpoints sent, " +
         std::to_string(acks_->velocity_accepted) + " acknowledged");
  print_(std::string("  link: ") + protocol::ToString(s.state) + ", rtt " +
         Format("%.1f", s.rtt_ms) + " ms, loss " + Format("%.1f", s.loss_percent) + " %, rx " +
         Format("%.1f", rx / 1000) + " kB/s, tx " + Format("%.1f", tx / 1000) + " kB/s, " +
         std::to_string(s.datagrams_received) + " datagrams received, " +
         std::to_string(s.datagrams_sent) + " sent, " + std::to_string(s.requests_timed_out) +
         " requests timed out");
  print_("  received: " + std::to_string(link_->telemetry_received()) + " telemetry, " +
         std::to_string(link_->scans_received()) + " scans");
  print_("  events received: " + std::to_string(link_->events_received()));
  for (const protocol::Event& e : link_->events()) {
    print_(std::string("    [") + protocol::ToString(e.severity) + "] " + e.text);
  }
}

}  // namespace kestrel::ocu::model
