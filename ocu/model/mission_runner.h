#pragma once
// Scripted missions for the headless OCU: a YAML list of steps (take control, fly a body-frame
// velocity for a while, hold, take off, land), validated once, then run through a VehicleLink
// with time passed in. Velocity steps resend their setpoint at a fixed rate so the agent's
// deadman never fires mid-step. Qt-free.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ocu/model/vehicle_link.h"

namespace kestrel::ocu::model {

enum class MissionAction { kTakeControl, kVelocity, kHold, kTakeoff, kLand };

// Returns the action's name as written in mission files ("take_control", ...).
const char* ToString(MissionAction action);

struct MissionStep {
  MissionAction action = MissionAction::kHold;
  double forward_mps = 0;  // body frame, velocity steps only
  double left_mps = 0;
  double up_mps = 0;
  double yaw_rate_radps = 0;  // counter-clockwise
  double duration_s = 0;      // velocity: how long to fly; others: least time the step lasts
  int line = 0;               // 1-based line in the mission file, 0 when unknown
};

struct Mission {
  std::vector<MissionStep> steps;
};

// What a mission may ask of the vehicle; anything beyond is a validation error.
struct MissionLimits {
  double max_planar_speed_mps = 2.0;
  double max_vertical_speed_mps = 1.0;
  double max_yaw_rate_radps = 2.0;
  double max_duration_s = 600.0;
};

// Parses a mission from YAML text; on error returns nothing and sets *error to a message naming
// the step number (1-based), its line and the offending key.
std::optional<Mission> ParseMission(const std::string& yaml_text, std::string* error,
                                    const MissionLimits& limits = MissionLimits());

// Reads and parses the mission file at path; errors start with the path.
std::optional<Mission> LoadMissionFile(const std::string& path, std::string* error,
                                       const MissionLimits& limits = MissionLimits());

struct MissionRunnerOptions {
  double link_timeout_s = 5.0;     // the link must come UP within this, or the mission fails
  double setpoint_rate_hz = 20.0;  // velocity steps resend their setpoint at this rate
};

class MissionRunner {
 public:
  // Receives one progress or summary line, without the newline.
  using PrintFn = std::function<void(const std::string& line)>;

  // Prepares to run mission over link (which must outlive this runner), printing progress lines.
  MissionRunner(Mission mission, VehicleLink* link, PrintFn print,
                MissionRunnerOptions options = MissionRunnerOptions());
  ~MissionRunner();

  // Advances the mission to now; call after every link Poll(now). The first call starts the clock.
  void Tick(Time now);

  // True once the mission completed or failed; succeeded() tells which.
  bool finished() const { return phase_ == Phase::kDone || phase_ == Phase::kFailed; }
  bool succeeded() const { return phase_ == Phase::kDone; }
  // 0 when the mission completed, 1 when it failed (no link, refusal, timeout, link lost).
  int exit_code() const { return phase_ == Phase::kFailed ? 1 : 0; }
  // Why the mission failed; empty otherwise.
  const std::string& failure() const { return failure_; }
  // Distance along the telemetry track since the mission started, in metres.
  double distance_flown_m() const { return distance_m_; }
  // Number of steps that completed.
  size_t steps_completed() const { return steps_completed_; }
  // Velocity setpoints sent over the whole mission.
  uint64_t setpoints_sent() const { return setpoints_sent_; }

 private:
  enum class Phase { kWaitingForLink, kStepStarting, kStepRunning, kDone, kFailed };
  struct AckLog;

  void StartStep(Time now);
  void RunStep(Time now);
  void Fail(const std::string& why, Time now);
  void Finish(Time now);
  void TrackTelemetry();
  void PrintNewEvents();
  void PrintSummary(Time now);
  void Print(Time now, const std::string& text);
  std::string StepLabel() const;

  const Mission mission_;
  VehicleLink* const link_;
  const PrintFn print_;
  const MissionRunnerOptions options_;
  std::shared_ptr<AckLog> acks_;  // shared with the link's callbacks, which may outlive a step

  Phase phase_ = Phase::kWaitingForLink;
  std::optional<Time> start_;
  size_t step_ = 0;
  size_t steps_completed_ = 0;
  Time step_start_{};
  Time next_setpoint_{};
  bool step_acked_ = false;
  uint64_t step_setpoints_ = 0;
  uint64_t setpoints_sent_ = 0;
  std::string failure_;
  uint64_t telemetry_seen_ = 0;
  uint64_t events_seen_ = 0;
  std::optional<protocol::Telemetry> last_telemetry_;
  double distance_m_ = 0;
  bool link_was_up_ = false;
};

}  // namespace kestrel::ocu::model
