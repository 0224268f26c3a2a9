#pragma once
// One side of the Kestrel link: sealing and opening datagrams, replay protection, fragmentation,
// acknowledged requests with retransmission and duplicate suppression, heartbeats, link statistics
// and the CONNECTING/UP/DEGRADED/LOST state of every peer. Transport-free: datagrams leave through
// a send function and arrive through OnDatagram, and time is passed in, so tests run it in lockstep.

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "shared/protocol/catalog.h"
#include "shared/protocol/datagram.h"
#include "shared/protocol/fragmenter.h"
#include "shared/protocol/peer_address.h"
#include "shared/protocol/replay_window.h"
#include "shared/time/time.h"

namespace kestrel::protocol {

struct LinkThresholds {
  double degraded_after_s = 0.3;       // silence that makes an UP link DEGRADED
  double degraded_loss_percent = 20;   // loss over the last second that makes it DEGRADED
  double lost_after_s = 1.0;           // silence that makes it LOST
};

struct RetryOptions {
  double initial_interval_s = 0.05;    // first retransmission of an unanswered request
  double backoff_factor = 2.0;
  double max_interval_s = 0.4;
  int max_attempts = 10;               // then the request fails as timed out
};

struct EndpointOptions {
  Direction direction = Direction::kOcuToAgent;  // of the datagrams this endpoint sends
  size_t max_datagram_bytes = 1200;
  double heartbeat_period_s = 0.1;
  double stats_period_s = 1.0;          // LinkStats to the peer and rate windows
  double forget_peer_after_s = 30.0;    // a LOST peer that joined by itself is forgotten after this
  size_t max_peers = 16;
  LinkThresholds thresholds;
  RetryOptions retry;
  ReassemblyOptions reassembly;
};

// What one endpoint knows about the link to one peer.
struct PeerStatus {
  LinkState state = LinkState::kConnecting;
  double rtt_ms = 0;                   // smoothed; 0 until the first echo
  double loss_percent = 0;             // over the last stats period
  std::array<double, kChannelCount> rx_bytes_per_s{};
  std::array<double, kChannelCount> tx_bytes_per_s{};
  std::optional<Time> last_heard;      // last authentic datagram
  uint64_t datagrams_received = 0;
  uint64_t datagrams_sent = 0;
  uint64_t duplicate_requests = 0;     // retransmissions answered from the cache
  uint64_t requests_timed_out = 0;
  std::array<uint64_t, kRejectReasonCount> rejected{};
  ReassemblyStats bulk;                // fragmented objects from the peer's current session
  std::optional<LinkStats> remote;     // the peer's own view, from its LinkStats
  bool peer_says_we_have_control = false;  // from the peer's heartbeats
};

// How a request ended.
enum class RequestOutcome : uint8_t { kAnswered, kTimedOut, kSuperseded };

struct ReceivedMessage {
  PeerAddress from;
  uint64_t session_id = 0;  // the sender's session: request ids are ordered within it
  Channel channel;
  Message message;
};

class LinkEndpoint {
 public:
  using SendFn = std::function<void(const PeerAddress& to, const std::vector<uint8_t>& datagram)>;
  using LogFn = std::function<void(const std::string& line)>;
  using ResponseFn = std::function<void(RequestOutcome outcome, const Message* response)>;

  // The endpoint sends every datagram through send and logs problems through log.
  LinkEndpoint(const EndpointOptions& options, const Key& key, SendFn send, LogFn log);
  ~LinkEndpoint();

  // Adds a peer to talk to before hearing from it (the OCU's agent); it starts CONNECTING.
  void AddPeer(const PeerAddress& peer, Time now);

  // Handles one received datagram: rejected ones are counted and logged, accepted messages queued.
  void OnDatagram(const PeerAddress& from, const uint8_t* data, size_t size, Time now);

  // Sends heartbeats and statistics, retransmits requests, expires fragments, updates link states.
  void Update(Time now);

  // Sends a plain message (telemetry, bulk) to peer, fragmenting it when it exceeds a datagram.
  void Send(const PeerAddress& peer, const Message& message, Time now);

  // Sends a request, retransmitting until a response arrives or the retries run out; done is called
  // exactly once. A request with a supersede_key cancels earlier pending ones with the same key
  // (latest-wins commands such as velocity). Returns the request's command_id.
  uint32_t SendRequest(const PeerAddress& peer, Message request, Time now, ResponseFn done,
                       int supersede_key = -1);

  // Answers a received request; the answer is cached so a retransmitted request is answered again
  // without being delivered twice.
  void Respond(const PeerAddress& peer, uint32_t request_id, Message response, Time now);

  // Returns and clears the messages received since the last call, in arrival order.
  std::vector<ReceivedMessage> TakeReceived();

  // Sets the has_control flag this endpoint puts in its heartbeats to peer.
  void SetControlFlag(const PeerAddress& peer, bool has_control);

  // The peers added by the application and those whose session proved live.
  std::vector<PeerAddress> Peers() const;
  // Status of one peer, or nullptr when unknown.
  const PeerStatus* Status(const PeerAddress& peer) const;
  // Rejections by reason, over all sources (including ones that never became peers).
  const std::array<uint64_t, kRejectReasonCount>& rejected() const { return rejected_; }
  const EndpointOptions& options() const { return options_; }

 private:
  struct Peer;
  Peer* FindPeer(const PeerAddress& addr);
  Peer& CreatePeer(const PeerAddress& addr, bool added_by_user, Time now);
  void Reject(const PeerAddress& from, Peer* peer, RejectReason reason, Time now);
  // A datagram of a session that has not proven live yet: held until it echoes our challenge.
  void OnCandidateDatagram(Peer& peer, const DatagramHeader& h, std::vector<uint8_t> payload,
                           size_t datagram_bytes, Time now);
  void PromoteCandidate(Peer& peer, Time now);
  void DropCandidate(Peer& peer, const std::string& why, Time now);
  void HandlePayload(Peer& peer, Channel channel, const std::vector<uint8_t>& payload, Time now);
  void HandleMessage(Peer& peer, Channel channel, Message message, Time now);
  void Transmit(Peer& peer, Channel channel, const std::vector<uint8_t>& encoded, Time now);
  void SendHeartbeat(Peer& peer, Time now);
  void SendStats(Peer& peer, Time now);
  void RollStatsWindow(Peer& peer, Time now);
  void UpdateState(Peer& peer, Time now);

  const EndpointOptions options_;
  const Key key_;
  const Direction expected_rx_direction_;
  SendFn send_;
  LogFn log_;
  void RetireSession(uint64_t session_id);

  std::map<PeerAddress, std::unique_ptr<Peer>> peers_;
  // A session belongs to the address it first came from: the same session from elsewhere, or a
  // session that ended because its peer restarted, is a replay. A forgotten peer's session keeps
  // its replay window, so the peer may come back but its old datagrams may not.
  std::map<uint64_t, PeerAddress> session_addresses_;
  std::deque<uint64_t> retired_order_;
  std::set<uint64_t> retired_sessions_;
  std::map<uint64_t, ReplayWindow> forgotten_windows_;
  std::deque<uint64_t> forgotten_order_;
  std::vector<ReceivedMessage> received_;
  std::array<uint64_t, kRejectReasonCount> rejected_{};
  std::array<uint64_t, kRejectReasonCount> rejected_since_log_{};
  std::array<std::optional<Time>, kRejectReasonCount> last_reject_log_{};
};

}  // namespace kestrel::protocol
