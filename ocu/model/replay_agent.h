#pragma once
// Plays a session file (session_file.h) back as an agent: the real link protocol on a loopback UDP
// socket, so an OCU connects an ordinary LinkClient to it and every window works unchanged. It
// sends the recorded messages at their recorded times on a replay clock (play, pause, seek,
// speed), answers ParamGet with the recorded parameters and refuses every command: a replay
// never flies anything. Qt-free; time is passed in.

#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "ocu/model/session_file.h"
#include "shared/protocol/link_endpoint.h"
#include "shared/protocol/udp_socket.h"
#include "shared/time/time.h"

namespace kestrel::ocu::model {

struct ReplayAgentOptions {
  std::string bind_address = "127.0.0.1";
  uint16_t port = 0;                   // 0: any free port
  protocol::EndpointOptions endpoint;  // direction is forced to agent-to-OCU
};

class ReplayAgent {
 public:
  static constexpr double kMinSpeed = 0.25;
  static constexpr double kMaxSpeed = 8.0;
  // The reason in the CommandAck of every refused request.
  static constexpr const char* kRefusal = "replay";

  // Opens the session at path and binds the socket; ok() tells whether both worked. The replay
  // starts paused at the beginning.
  ReplayAgent(const std::string& path, const ReplayAgentOptions& options, const protocol::Key& key);

  bool ok() const { return error_.empty(); }
  // Why the session could not be opened or the socket bound.
  const std::string& error() const { return error_; }
  uint16_t port() const { return socket_.port(); }
  // The session being played: its header, its index, and a cut or corrupt tail (problem()).
  const SessionReader& session() const { return reader_; }

  // Answers the OCUs' datagrams, runs the link, moves the replay clock on to now and sends the
  // records it passed. The clock waits while no OCU is connected.
  void Poll(Time now);

  // Plays from the position (from the start once the end was reached).
  void Play(Time now);
  void Pause(Time now);
  // Moves to position (clamped to the session) and resends the latest message of every kind
  // recorded up to it, so the windows show that moment at once.
  void Seek(Duration position, Time now);
  // Sets the replay speed, clamped to [kMinSpeed, kMaxSpeed].
  void SetSpeed(double speed, Time now);

  bool playing() const { return playing_; }
  // True when playback stopped at the end of the session.
  bool ended() const { return ended_; }
  double speed() const { return speed_; }
  // The replay clock: time since the start of the session.
  Duration position() const { return position_; }
  Duration duration() const { return reader_.duration(); }
  uint64_t records_sent() const { return records_sent_; }
  uint64_t requests_refused() const { return requests_refused_; }
  const protocol::LinkEndpoint& endpoint() const { return endpoint_; }

 private:
  void HandleRequests(Time now);
  void AdvanceClock(Time now);
  std::vector<protocol::PeerAddress> LivePeers() const;
  // Sends records [begin, end) to peers as they were received.
  void SendRecords(size_t begin, size_t end, const std::vector<protocol::PeerAddress>& peers,
                   Time now);
  void SendRecord(protocol::Message message, const std::vector<protocol::PeerAddress>& peers,
                  Time now);
  // Sends the latest record of every kind before next_record_, and the wall cloud up to there.
  void SendState(const std::vector<protocol::PeerAddress>& peers, Time now);
  void SendMapState(const std::vector<protocol::PeerAddress>& peers, Time now);
  void StartMapEpoch(uint32_t recorded_epoch);
  protocol::ParamList ParamsAtPosition();

  SessionReader reader_;
  protocol::UdpSocket socket_;
  protocol::LinkEndpoint endpoint_;
  std::string error_;
  std::set<protocol::PeerAddress> peers_seen_;

  bool playing_ = false;
  bool ended_ = false;
  double speed_ = 1.0;
  Duration position_{0};
  std::optional<Time> last_poll_;
  bool watched_ = false;    // an OCU is connected: the clock waits for one
  size_t next_record_ = 0;  // records before it have been passed (sent, or skipped by a seek)

  // Sent frames and map updates are renumbered, so that after a seek backwards the OCU does not
  // take them for late or stale ones.
  uint64_t frame_id_ = 0;
  uint32_t map_epoch_ = 0;
  uint32_t recorded_map_epoch_ = 0;  // of the last update sent
  uint32_t map_update_id_ = 0;

  uint64_t records_sent_ = 0;
  uint64_t requests_refused_ = 0;
};

}  // namespace kestrel::ocu::model
