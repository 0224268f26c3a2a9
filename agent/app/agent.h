#pragma once
// The agent: the link to the OCUs, the localization, the collision guard, the failsafes, the flight
// modes, the control loops and the drivers (here the digital twin's), stepped on one schedule.
// Control flies on the localization's estimate, never on the twin's truth (which only scores it).
// Time comes from the executor; the agent never reads a clock, so the same world and seed give the
// same run.

#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "agent/app/agent_map.h"
#include "agent/app/estimate_log.h"
#include "agent/app/mission_executor.h"
#include "agent/app/parameters.h"
#include "agent/camera/camera_pipeline.h"
#include "agent/control/mode_manager.h"
#include "agent/control/position_loop.h"
#include "agent/control/velocity_loop.h"
#include "agent/link/operator_link.h"
#include "agent/safety/collision_guard.h"
#include "agent/safety/failsafe.h"
#include "agent/sim/twin.h"
#include "agent/slam/localization.h"
#include "shared/protocol/udp_socket.h"

namespace kestrel::agent::app {

struct AgentSetup {
  std::string world_path;
  std::string twin_config_path =
      std::string(KESTREL_RESOURCE_DIR) + "/config/twin.yaml";  // the devices
  std::string localization_config_path =
      std::string(KESTREL_RESOURCE_DIR) + "/config/localization.yaml";
  std::string truth_log_path;     // where the twin writes its ground truth; empty: nowhere
  std::string estimate_log_path;  // where the localization's estimate goes; empty: nowhere
  std::optional<mission::Mission> mission;  // flown without an OCU when set
  std::optional<sim::StartPose> start;      // where the vehicle starts instead of the world's start
  bool camera = false;  // run the camera pipeline on the twin's camera (Aravis "Fake_1")
  std::string camera_archive_dir = "kestrel-archive";  // where recorded detail sessions go
  uint64_t seed = 1;
  bool serve_link = true;  // false: no socket (headless runs)
  std::string bind_address = "0.0.0.0";
  protocol::Key key{};
  protocol::LinkEndpoint::LogFn log;  // where log lines go (stderr by default)
};

// How far the localization's estimate was from the twin's truth over a run (from the first valid
// estimate on), and how it judged itself.
struct LocalizationFigures {
  uint64_t samples = 0;  // ticks compared
  double planar_rms_m = 0, planar_max_m = 0;
  double yaw_rms_deg = 0, yaw_max_deg = 0;
  double altitude_rms_m = 0, altitude_max_m = 0;
  uint64_t scans_used = 0;
  uint64_t ticks_degraded = 0, ticks_lost = 0;
  size_t cloud_points = 0;
  uint64_t cloud_dropped = 0;
  size_t levels = 0;
  size_t walls = 0;
  int map_layers = 0;  // the SLAM's altitude bands with a map (layer_height_m)
};

// Figures of a run, for the report.
struct RunFigures {
  double duration_s = 0;
  size_t contacts = 0;
  double min_obstacle_distance_m = 0;
  uint64_t collision_alarms = 0;        // alarm level rises sent to the OCUs
  uint64_t velocity_limited_ticks = 0;  // control ticks whose velocity the guard cut
  double pitch_bias_estimate_rad = 0;   // learned after takeoff (the twin's truth beside it)
  double pitch_bias_truth_rad = 0;
  double path_length_m = 0;
  uint64_t scans = 0;
  uint64_t imu_samples = 0;
  uint64_t range_readings = 0;
  uint64_t ir_reports = 0;
  uint64_t telemetry_messages = 0;
  uint64_t physics_steps = 0;
  LocalizationFigures localization;
};

class Agent : public link::OperatorHandler {
 public:
  static constexpr int kMaxDatagramsPerService = 256;

  // Builds the agent; returns nullptr and sets *error when the world, config or socket is bad.
  static std::unique_ptr<Agent> Create(const AgentSetup& setup, ParamStore params,
                                       std::string* error);
  ~Agent();

  // Runs every tick due up to and including now.
  void RunUntil(Time now);
  // Receives waiting datagrams and answers them at once (the real-time executor calls this as
  // soon as the socket is readable, between ticks).
  void ServiceLink(Time now);
  // Time of the next tick.
  Time next_tick() const { return next_tick_; }
  Duration tick_period() const { return tick_period_; }
  // The socket, when serving the link (for the executor to wait on).
  const protocol::UdpSocket* socket() const { return socket_.get(); }

  // What control works from: the localization's position, velocity and heading (the takeoff pose
  // before its first estimate) with the flight controller's attitude, battery and ground contact.
  control::VehicleState vehicle_state() const;
  protocol::FlightMode mode() const { return modes_->mode(); }
  const sim::Twin& twin() const { return *twin_; }
  const MissionExecutor* mission() const { return mission_.get(); }
  const slam::Localization& localization() const { return *localization_; }
  const safety::CollisionGuard& collision_guard() const { return *guard_; }
  const safety::Failsafe& failsafe() const { return *failsafe_; }
  const control::ModeManager& modes() const { return *modes_; }
  const control::VelocityLoop& velocity_loop() const { return *velocity_loop_; }
  // The guard's last limit of the commanded velocity.
  const safety::LimitResult& last_limit() const { return last_limit_; }
  // The time of every collision alarm sent to the OCUs (a level rise), with the guard and level.
  struct AlarmRecord {
    Time time{};
    int guard = 0;
    protocol::AlarmLevel level = protocol::AlarmLevel::kClear;
  };
  const std::vector<AlarmRecord>& alarm_records() const { return alarm_records_; }
  // True once a mission given at start has finished (succeeded or failed): a headless run ends.
  bool mission_done() const { return mission_ && mission_->finished(); }
  // Problems met while running (the truth log failing), for the report; empty when none.
  const std::string& run_error() const { return run_error_; }
  const link::OperatorLink& operator_link() const { return *link_; }
  // The map as sent to the OCUs.
  const MapStream& map_stream() const { return *map_stream_; }
  const ParamStore& params() const { return params_; }
  RunFigures figures() const;

  // OperatorHandler.
  std::string ExecuteCommand(const protocol::Command& command, Time now) override;
  std::string SetParam(const std::string& name, double value) override;
  std::vector<protocol::ParamInfo> DescribeParams(const std::string& name) override;
  void OnControllerLost(Time now) override;
  void OnControlTaken(Time now) override;
  std::string ExecuteCameraCommand(const protocol::CameraCommand& command, Time now) override;

  // The camera pipeline, when the agent runs one (setup.camera); null otherwise.
  const camera::CameraPipeline* camera() const { return camera_.get(); }

 private:
  Agent(const AgentSetup& setup, ParamStore params);
  void Tick(Time now);
  void PublishScan(const drivers::RangeScan& scan, Time now);
  void ReadSensors(Time now);
  void RunMission(const control::VehicleState& state, Time now);
  void RunFailsafes(const control::VehicleState& state, Time now);
  // Turns the setpoint into an attitude command: position loop (outer), collision guard on the
  // velocity reference, velocity loop (inner).
  drivers::AttitudeCommand Fly(const control::Setpoint& sp, const control::VehicleState& state,
                               Time now, double dt_s);
  void PublishCollision(Time now, bool alarm_rose);
  // Records the guard's alarm rises and tells the OCUs of warnings and dangers; returns whether an
  // alarm rose this tick.
  bool ForwardCollisionAlarms(Time now);
  Eigen::Vector2d OwnVelocityBody(const control::VehicleState& state) const;
  // The horizontal part of a world-frame velocity in the levelled body (heading) frame.
  static Eigen::Vector2d HeadingFrame(const Eigen::Vector3d& v_world, double yaw_rad);
  void ReportGuardInput(const std::string& problem, Time now);
  protocol::CollisionStatus CollisionStatusMessage() const;
  void PublishTelemetry(Time now);
  void CompareWithTruth(Time now);
  void ForwardModeEvents(Time now);
  control::ModeOptions ModeOptionsFromParams() const;
  // Opens the twin's camera through Aravis and starts the pipeline; returns "" or the problem.
  std::string StartCamera();
  // Gives the pipeline this tick's camera pose, sends the frames due and the camera's events.
  void ServiceCamera(Time now);
  // The twin's camera lockstep: waits until the camera has served every frame due by now and the
  // driver has taken them all and waits for the next, so that which frames the pipeline sees
  // does not depend on the machine's speed (docs/camera.md).
  void WaitForCamera(Time now);
  // world_T_camera from this tick's estimate and the head's tilt.
  Eigen::Isometry3d CameraPoseEstimate() const;
  safety::CollisionOptions CollisionOptionsFromParams() const;
  // Sends the OCUs a MapUpdate when one is due: the cloud's new points or a slice resent, with the
  // latest scan's wall lines (agent_map.cc).
  void ServiceMap(Time now);
  safety::FailsafeOptions FailsafeOptionsFromParams() const;

  AgentSetup setup_;
  ParamStore params_;
  std::unique_ptr<sim::Twin> twin_;
  // After the twin: stopped (its thread joined) before the twin's camera bridge goes.
  std::unique_ptr<camera::CameraPipeline> camera_;
  std::atomic<int64_t> camera_clock_ns_{0};       // the last tick's time, for the camera driver
  std::atomic<uint64_t> camera_frames_taken_{0};  // by the driver when it last waited
  uint64_t camera_lockstep_stalls_ = 0;           // waits that gave up (reported in the log)
  std::optional<uint64_t> camera_stalled_at_;     // taken at the last give-up, until it moves
  std::unique_ptr<sim::TruthLog> truth_log_;
  std::unique_ptr<EstimateLog> estimate_log_;
  Duration estimate_log_period_{};
  Time next_estimate_row_{};
  std::unique_ptr<slam::Localization> localization_;
  // Sums for LocalizationFigures.
  double sum_planar2_ = 0, sum_yaw2_ = 0, sum_alt2_ = 0;
  LocalizationFigures loc_figures_;
  slam::PoseEstimate estimate_;  // this tick's
  Eigen::Vector3d start_position_m_ = Eigen::Vector3d::Zero();
  double start_yaw_rad_ = 0;
  std::unique_ptr<MapStream> map_stream_;
  size_t map_cloud_points_seen_ = 0;
  std::optional<Time> latest_scan_time_;  // of the scan whose wall lines go with the map
  std::unique_ptr<safety::CollisionGuard> guard_;
  safety::LimitResult last_limit_;
  uint64_t limited_ticks_ = 0;
  uint32_t last_scan_id_ = 0;
  std::vector<AlarmRecord> alarm_records_;
  std::vector<Time> last_alarm_event_;  // per guard: the last alarm Event (rate limit)
  std::string last_guard_error_;
  std::unique_ptr<safety::Failsafe> failsafe_;
  std::unique_ptr<control::ModeManager> modes_;
  std::unique_ptr<control::PositionLoop> position_loop_;
  std::unique_ptr<control::VelocityLoop> velocity_loop_;
  bool was_position_kind_ = false;
  Eigen::Vector3d last_velocity_command_ = Eigen::Vector3d::Zero();  // world frame, after the guard
  Eigen::Vector3d slewed_velocity_mps_ =
      Eigen::Vector3d::Zero();  // the reference, acceleration-limited
  std::unique_ptr<MissionExecutor> mission_;
  std::unique_ptr<protocol::UdpSocket> socket_;
  std::unique_ptr<link::OperatorLink> link_;
  Duration tick_period_{};
  Duration telemetry_period_{};
  Time next_tick_{};
  Time next_telemetry_{};
  Time last_tick_{};
  uint64_t scans_ = 0;
  uint64_t imu_samples_ = 0;
  uint64_t range_readings_ = 0;
  uint64_t ir_reports_ = 0;
  std::vector<sim::TimedInputReport> ir_buffer_;
  std::vector<sim::IrFrameTruth> ir_truth_buffer_;
  std::string run_error_;
  uint64_t telemetry_messages_ = 0;
  uint64_t send_errors_reported_ = 0;
  Time last_send_error_log_{};
};

}  // namespace kestrel::agent::app
