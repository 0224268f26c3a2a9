#pragma once
// The agent's side of the link: the OCU sessions, the control lease, command dispatch and the
// detection of a lost controlling operator. One OCU holds the lease; others may watch. Commands
// from a watcher are refused with the reason. Transport-free (datagrams in and out by function).

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "shared/protocol/link_endpoint.h"

namespace kestrel::agent::link {

// What the link asks of the rest of the agent.
class OperatorHandler {
 public:
  virtual ~OperatorHandler() = default;
  // Executes a command from the controlling OCU; returns an empty string or why it was refused.
  virtual std::string ExecuteCommand(const protocol::Command& command, Time now) = 0;
  // Sets a parameter; returns an empty string or why it was refused.
  virtual std::string SetParam(const std::string& name, double value) = 0;
  // Describes one parameter by name, or all when name is empty.
  virtual std::vector<protocol::ParamInfo> DescribeParams(const std::string& name) = 0;
  // The controlling OCU's link went LOST.
  virtual void OnControllerLost(Time now) = 0;
  // An OCU took (or took again) the control lease: the operator is in charge from now on.
  virtual void OnControlTaken(Time now) { (void)now; }
  // Executes a camera request from any OCU (the inspector need not hold the control lease: the
  // camera does not move the vehicle); returns an empty string or why it was refused.
  virtual std::string ExecuteCameraCommand(const protocol::CameraCommand& command, Time now) {
    (void)now;
    return std::string(protocol::ToString(command.type)) + " refused: no camera on this agent";
  }
};

// A link-level happening, kept for the run report.
struct LinkEventRecord {
  Time time{};
  std::string text;
};

class OperatorLink {
 public:
  OperatorLink(const protocol::EndpointOptions& options, const protocol::Key& key,
               protocol::LinkEndpoint::SendFn send, protocol::LinkEndpoint::LogFn log);

  // Handles one datagram from the network.
  void OnDatagram(const protocol::PeerAddress& from, const uint8_t* data, size_t size, Time now);

  // Runs the link's timers, dispatches what arrived to handler and watches the controller's link.
  void Update(Time now, OperatorHandler& handler);

  // Sends a plain message (telemetry, scan) to every OCU.
  void Broadcast(const protocol::Message& message, Time now);

  // Sends an event reliably to every OCU and keeps it in the record.
  void SendEvent(protocol::Severity severity, const std::string& text, Time now);

  std::optional<protocol::PeerAddress> controller() const { return controller_; }
  // Seconds since the controlling OCU's last authentic datagram at now; 0 without a controller.
  double controller_silent_s(Time now) const;
  // True while the controlling OCU's link is LOST (or no OCU ever took control).
  bool controller_lost() const { return controller_lost_; }
  const std::vector<LinkEventRecord>& records() const { return records_; }
  const protocol::LinkEndpoint& endpoint() const { return endpoint_; }

 private:
  std::string HandleLease(const protocol::PeerAddress& from, const protocol::Command& command,
                          Time now);
  void WatchController(Time now, OperatorHandler& handler);

  protocol::LinkEndpoint endpoint_;
  protocol::LinkEndpoint::LogFn log_;
  std::optional<protocol::PeerAddress> controller_;
  bool controller_lost_ = true;
  // The newest motion command executed, by the controller's session: an older one that arrives
  // late (reordered, or a retry) must not undo it.
  uint64_t motion_session_ = 0;
  uint32_t last_motion_id_ = 0;
  std::vector<LinkEventRecord> records_;
};

}  // namespace kestrel::agent::link
