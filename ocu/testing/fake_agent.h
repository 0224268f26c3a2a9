#pragma once
// A simulated agent for OCU tests, in the spirit of QGroundControl's MockLink: the real link
// protocol on a real loopback UDP socket, a vehicle that integrates velocity setpoints in a
// rectangular room, laser scans ray-cast against the room's walls, and failure modes (refusals,
// silence) to exercise the OCU's error paths. Qt-free; time is passed in.

#include <optional>
#include <string>
#include <vector>

#include "shared/protocol/link_endpoint.h"
#include "shared/protocol/udp_socket.h"
#include "shared/time/time.h"

namespace kestrel::ocu::testing {

// An axis-aligned room [0, width_m] x [0, depth_m] and a planar laser scanner in it.
struct RoomScanOptions {
  double width_m = 10.0;  // along world x
  double depth_m = 8.0;   // along world y
  int beams = 1081;
  double field_of_view_rad = 4.71238898038469;  // 270 degrees, centred on the vehicle's x axis
  double range_min_m = 0.05;
  double range_max_m = 30.0;
};

// Returns the scan a scanner at (x_m, y_m) with heading yaw_rad sees in the room: beam i has
// bearing angle_min_rad + i * angle_increment_rad in the vehicle frame.
protocol::LaserScan RoomScan(const RoomScanOptions& room, double x_m, double y_m, double yaw_rad);

// Returns the exact range in metres from (x_m, y_m) to the room's walls along world angle
// angle_rad.
double RangeToWall(const RoomScanOptions& room, double x_m, double y_m, double angle_rad);

struct FakeAgentOptions {
  std::string bind_address = "127.0.0.1";
  uint16_t port = 0;  // 0: any free port
  RoomScanOptions room;
  double start_x_m = 2.0;
  double start_y_m = 2.0;
  double start_yaw_rad = 0.0;
  double start_altitude_m = 1.0;
  bool start_flying = true;  // hovering at start_altitude_m, in hold
  double telemetry_rate_hz = 20.0;
  double scan_rate_hz = 10.0;
  double velocity_timeout_s = 0.5;   // deadman: a velocity setpoint older than this means hold
  bool refuse_take_control = false;  // failure mode: the lease is never granted
  bool refuse_all_commands = false;  // failure mode: every command is refused
};

class FakeAgent {
 public:
  // Binds the socket; ok() tells whether that worked.
  FakeAgent(const FakeAgentOptions& options, const protocol::Key& key);

  // True when the socket is bound.
  bool ok() const { return socket_.ok(); }
  // The UDP port the fake listens on.
  uint16_t port() const { return socket_.port(); }

  // Receives and answers every waiting datagram, moves the vehicle and sends what is due at now.
  void Poll(Time now);

  // Sends an event to every connected OCU.
  void SendEvent(protocol::Severity severity, const std::string& text, Time now);
  // Sends a localization status to every connected OCU.
  void SendLocalization(const protocol::LocalizationStatus& status, Time now);

  // While silent the agent neither receives nor sends anything, as if the radio were off.
  void SetSilent(bool silent) { silent_ = silent; }

  // The simulated vehicle's true pose and mode.
  double x_m() const { return x_m_; }
  double y_m() const { return y_m_; }
  double yaw_rad() const { return yaw_rad_; }
  protocol::FlightMode mode() const { return mode_; }
  // Every command received, in order, including refused ones.
  const std::vector<protocol::Command>& commands() const { return commands_; }
  // The agent side of the link, for its statistics.
  const protocol::LinkEndpoint& endpoint() const { return endpoint_; }

 private:
  protocol::CommandAck Execute(const protocol::PeerAddress& from, const protocol::Command& c,
                               Time now);
  void Integrate(Time now);

  const FakeAgentOptions options_;
  protocol::UdpSocket socket_;
  protocol::LinkEndpoint endpoint_;
  bool silent_ = false;
  std::optional<protocol::PeerAddress> controller_;
  double x_m_;
  double y_m_;
  double yaw_rad_;
  double altitude_m_;
  double velocity_body_mps_[3] = {0, 0, 0};
  double yaw_rate_radps_ = 0;
  protocol::FlightMode mode_;
  std::optional<Time> last_velocity_;
  std::optional<Time> last_integrate_;
  std::optional<Time> next_telemetry_;
  std::optional<Time> next_scan_;
  uint32_t scan_id_ = 0;
  std::vector<protocol::Command> commands_;
};

}  // namespace kestrel::ocu::testing
