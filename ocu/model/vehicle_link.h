#pragma once
// The OCU's side of the link to one agent, free of Qt so that end-to-end tests drive it in sim
// time: a UDP socket and a LinkEndpoint, the latest vehicle state, the events, the parameters and
// the control lease. The Qt models (link_client.h) wrap it for the widgets.

#include <array>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "shared/protocol/link_endpoint.h"
#include "shared/protocol/udp_socket.h"

namespace kestrel::ocu::model {

struct VehicleLinkOptions {
  protocol::PeerAddress agent;  // where the agent listens
  std::string bind_address = "0.0.0.0";
  uint16_t bind_port = 0;              // 0: any free port
  protocol::EndpointOptions endpoint;  // direction is forced to OCU-to-agent
  size_t max_events = 500;             // events kept for the log
  size_t max_map_points = 2000000;     // the wall cloud kept (12 MB); points beyond are counted
};

// What changed during one Poll.
struct PollChanges {
  bool telemetry = false;
  bool scan = false;
  bool localization = false;
  bool collision = false;
  bool events = false;
  bool params = false;
  bool overview = false;    // a new overview frame
  bool detail = false;      // a new detail frame
  bool camera = false;      // a new CameraStatus
  bool map_cloud = false;   // wall cloud points added, or a new epoch (the cloud starts over)
  bool wall_lines = false;  // the latest scan's wall lines
};

// The agent's wall cloud as received (MapUpdate): its points in the order they arrived (the log's
// gaps fill in later, out of order) and how much of the agent's log they cover.
struct MapCloud {
  uint32_t epoch = 0;  // 0 until the first update
  std::vector<protocol::MapPoint> points;
  uint32_t agent_points = 0;  // in the agent's log at its latest update
  uint64_t updates = 0;       // accepted in this epoch
  uint64_t rejected = 0;      // malformed or stale updates, all epochs
  uint64_t dropped = 0;       // points of the agent's log beyond max_map_points, never kept
  std::string last_error;     // why the last rejected update was rejected

  // Points of the agent's log not received yet (lost, or not resent yet), counting the dropped.
  size_t missing() const { return agent_points > points.size() ? agent_points - points.size() : 0; }
};

// Sum of a per-channel rate (bytes/s), for displays that show one figure.
inline double TotalBytesPerSecond(const std::array<double, protocol::kChannelCount>& rates) {
  double total = 0;
  for (double v : rates) total += v;
  return total;
}

class VehicleLink {
 public:
  static constexpr int kMaxDatagramsPerPoll = 256;

  using AckFn = std::function<void(protocol::RequestOutcome, const protocol::CommandAck*)>;

  VehicleLink(const VehicleLinkOptions& options, const protocol::Key& key,
              protocol::LinkEndpoint::LogFn log);

  // True when the socket is bound; error() says why not.
  bool ok() const { return socket_.ok(); }
  const std::string& error() const { return socket_.error(); }
  uint16_t local_port() const { return socket_.port(); }
  // The agent this link talks to.
  const protocol::PeerAddress& agent() const { return options_.agent; }
  // The socket's file descriptor, for an event loop to watch for readability.
  int socket_fd() const { return socket_.fd(); }
  // Waits up to timeout_ms for a datagram from the network; true when one is waiting.
  bool WaitReadable(int timeout_ms) const { return socket_.WaitReadable(timeout_ms); }

  // Receives every waiting datagram, runs the link's timers and updates the vehicle state.
  PollChanges Poll(Time now);

  // Sends a body-frame velocity setpoint (latest wins: an unanswered older one is not retried).
  void SendVelocity(float forward_mps, float left_mps, float up_mps, float yaw_rate_radps, Time now,
                    AckFn done = nullptr);
  // Sends a command of any type (hold, takeoff, land, take/release control, ...).
  void SendCommand(protocol::Command command, Time now, AckFn done = nullptr);
  void TakeControl(Time now, AckFn done = nullptr);
  void ReleaseControl(Time now, AckFn done = nullptr);
  // Asks for every parameter; the answer fills params().
  void RequestParams(Time now);
  // Sets one parameter; done tells whether the agent accepted it (and why not).
  void SetParam(const std::string& name, double value, Time now, AckFn done = nullptr);
  // Sends a camera request (select or clear the AOI, its size, exposure, interleave, recording, a
  // still); done tells whether the agent accepted it and why not (e.g. no map points there).
  void SendCameraCommand(protocol::CameraCommand command, Time now, AckFn done = nullptr);
  // Asks the agent to take the object inside the overview-pixel rectangle as the detail's target.
  void SelectAoi(float x0_px, float y0_px, float x1_px, float y1_px, Time now,
                 AckFn done = nullptr);

  const std::optional<protocol::Telemetry>& telemetry() const { return telemetry_; }
  const std::optional<protocol::LaserScan>& scan() const { return scan_; }
  const std::optional<protocol::LocalizationStatus>& localization() const { return localization_; }
  // The agent's collision guard: sectors, time to collision, alarm levels.
  const std::optional<protocol::CollisionStatus>& collision() const { return collision_; }
  const std::deque<protocol::Event>& events() const { return events_; }
  // The latest frame of each camera mode, and the camera pipeline's state.
  const std::optional<protocol::VideoFrame>& overview() const { return overview_; }
  const std::optional<protocol::VideoFrame>& detail() const { return detail_; }
  const std::optional<protocol::CameraStatus>& camera() const { return camera_; }
  uint64_t overviews_received() const { return overviews_received_; }
  uint64_t details_received() const { return details_received_; }
  const std::map<std::string, protocol::ParamInfo>& params() const { return params_; }
  // The accumulated wall cloud (world frame); a consumer that drew the first n points appends the
  // rest, and starts over when the epoch changes.
  const MapCloud& map_cloud() const { return map_cloud_; }
  // The latest scan's wall lines (vehicle frame) and that scan's time; empty before the first map.
  const std::vector<protocol::WallLine>& wall_lines() const { return wall_lines_; }
  uint64_t wall_lines_time_us() const { return wall_lines_time_us_; }
  // The link to the agent as this OCU sees it.
  const protocol::PeerStatus& status() const;
  protocol::LinkState state() const { return status().state; }
  // True when the agent's heartbeats say this OCU holds the control lease.
  bool has_control() const { return status().peer_says_we_have_control; }
  uint64_t scans_received() const { return scans_received_; }
  uint64_t telemetry_received() const { return telemetry_received_; }
  // Events received since construction, including ones already dropped from events().
  uint64_t events_received() const { return events_received_; }
  // Returns the events received since *seen events had been taken, and moves *seen on (events
  // older than the kept window are gone; what is returned is what is still kept).
  std::vector<protocol::Event> EventsSince(uint64_t* seen) const;
  const protocol::LinkEndpoint& endpoint() const { return endpoint_; }

 private:
  const VehicleLinkOptions options_;
  protocol::UdpSocket socket_;
  protocol::LinkEndpoint endpoint_;
  protocol::LinkEndpoint::LogFn log_;
  std::optional<protocol::Telemetry> telemetry_;
  std::optional<protocol::LaserScan> scan_;
  std::optional<protocol::LocalizationStatus> localization_;
  std::optional<protocol::CollisionStatus> collision_;
  std::deque<protocol::Event> events_;
  std::optional<protocol::VideoFrame> overview_;
  std::optional<protocol::VideoFrame> detail_;
  std::optional<protocol::CameraStatus> camera_;
  uint64_t overviews_received_ = 0;
  uint64_t details_received_ = 0;
  // Adds a map update to the cloud, or rejects it (logged, counted) when malformed or stale.
  void OnMapUpdate(protocol::MapUpdate& m, PollChanges* changes);

  std::map<std::string, protocol::ParamInfo> params_;
  bool params_changed_ = false;
  MapCloud map_cloud_;
  std::vector<bool> map_have_;  // by log index: received
  uint32_t map_last_update_id_ = 0;
  std::vector<protocol::WallLine> wall_lines_;
  uint64_t wall_lines_time_us_ = 0;
  uint64_t scans_received_ = 0;
  uint64_t telemetry_received_ = 0;
  uint64_t events_received_ = 0;
};

}  // namespace kestrel::ocu::model
