#pragma once
// Decides which encoded frames go onto the lossy link, and when (ARCHITECTURE.md, "The link":
// images are bulk, dropped when late). Passive: frames are offered with the current time and
// TakeDue(now) hands back what to send now; the caller wraps those into messages and fragments.
//
// Rules, per mode (overview, detail):
// - Latest wins: at most one frame waits per mode and a newer one supersedes it. A frame not newer
//   (by capture time) than one accepted before (sent, waiting, or dropped after waiting) is refused
//   as stale. So an older frame is never sent after a newer one of its mode, and nothing queues
//   behind newer ones.
// - Late frames are dropped, not sent. A frame's predicted arrival is the time the token bucket
//   releases its bytes, plus its serialization at the budget rate behind the bytes already on the
//   link, plus link_delay_s; it goes only if that is within its mode's max latency of its capture
//   time. The prediction is redone at every TakeDue, so a frame is dropped as soon as it can no
//   longer make it, and its budget stays free for others.
// - Details go first: while a detail waits, no overview is sent, and an overview is judged late
//   against a link that carries the detail before it. Details are the inspection product and come
//   at ~1 Hz (paper §4.3), so losing one costs the operator a second; an overview is replaced in
//   ~1/6 s. At the default budget a 600 × 480 detail holds overviews back by ~50 ms.
//
// Capture times and `now` must be on the same clock. Not thread-safe: one thread owns it.

#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "agent/camera/frame_metadata.h"
#include "agent/camera/token_bucket.h"
#include "shared/time/time.h"

namespace kestrel::agent::camera {

struct FrameStreamerOptions {
  TokenBucketOptions bucket;            // the link budget for images
  double overview_max_latency_s = 0.3;  // capture to arrival at the operator
  double detail_max_latency_s = 1.0;
  double link_delay_s = 0.005;  // one-way delay on top of serialization (WiFi, OCU reassembly)
  double rate_window_s = 1.0;   // the window of the achieved bit rate
};

// Returns an empty string when options are usable, else every problem.
std::string CheckFrameStreamerOptions(const FrameStreamerOptions& options);

// Why a frame offered to the streamer was not sent.
enum class DropReason : uint8_t {
  kSuperseded = 0,  // a newer frame of its mode arrived while it waited
  kLate = 1,        // it could no longer arrive within its mode's max latency
  kStale = 2,       // not newer than a frame of its mode accepted before
  kInvalid = 3,     // no JPEG bytes, or a mode that is neither overview nor detail
};
constexpr int kDropReasonCount = 4;
const char* DropReasonName(DropReason reason);

// Counters of one mode, for telemetry.
struct ModeStreamStats {
  uint64_t offered = 0;
  uint64_t sent = 0;
  uint64_t sent_bytes = 0;
  std::array<uint64_t, kDropReasonCount> dropped{};  // indexed by DropReason
  double last_latency_s = 0;  // predicted capture-to-arrival latency of the last frame sent
  double max_latency_s = 0;   // the largest such latency so far

  uint64_t Dropped(DropReason reason) const { return dropped[static_cast<int>(reason)]; }
  uint64_t DroppedTotal() const;
};

struct FrameStreamerStats {
  std::array<ModeStreamStats, 2> modes{};  // indexed by FrameMode
  uint64_t dropped_unknown_mode = 0;       // frames whose mode is neither: counted nowhere else
  double achieved_bit_rate_bps = 0;        // bytes sent in the last rate_window_s, as bit/s
  double budget_bit_rate_bps = 0;          // the token bucket's rate

  const ModeStreamStats& of(FrameMode mode) const { return modes[static_cast<int>(mode)]; }
};

class FrameStreamer {
 public:
  // Keeps a copy of options; throws std::invalid_argument with CheckFrameStreamerOptions' message
  // when they are invalid.
  explicit FrameStreamer(const FrameStreamerOptions& options);

  const FrameStreamerOptions& options() const { return options_; }

  // Takes frame (its mode and capture time from frame.metadata) to be sent when the budget allows;
  // returns nothing when it waits, else why it was dropped on the spot (stale, invalid). A waiting
  // frame of the same mode is superseded.
  std::optional<DropReason> Offer(EncodedFrame frame, Time now);

  // Returns the frames to send at now, details before overviews, having drawn their bytes from
  // the budget; drops the waiting frames that can no longer arrive in time.
  std::vector<EncodedFrame> TakeDue(Time now);

  // Returns the earliest time the first waiting frame (details first) could be sent, or nothing
  // when none waits: after TakeDue(now), when the caller should call TakeDue next.
  std::optional<Time> NextSendTime(Time now) const;

  // Returns whether a frame of mode waits.
  bool HasPending(FrameMode mode) const { return pending_[static_cast<int>(mode)].has_value(); }

  // Changes the link budget from now on (e.g. on the link's measured throughput); returns an
  // empty string, or what is wrong with rate_bps, which is then ignored.
  std::string SetBudget(double rate_bps, Time now);

  // Returns the counters and the bit rate achieved over the rate window ending at now.
  FrameStreamerStats Stats(Time now) const;

 private:
  // Counts frame as dropped for reason.
  void Drop(const EncodedFrame& frame, DropReason reason);
  // Returns the mode's max latency.
  Duration MaxLatency(FrameMode mode) const;
  // Returns the time bytes take on the link at the budget rate.
  Duration SerializationTime(size_t bytes) const;

  const FrameStreamerOptions options_;
  TokenBucket bucket_;
  std::array<std::optional<EncodedFrame>, 2> pending_;    // indexed by FrameMode
  std::array<std::optional<Time>, 2> last_capture_time_;  // of the newest frame not refused
  Time link_busy_until_{};  // when the bytes already sent have left, at the budget rate
  std::deque<std::pair<Time, size_t>> recent_sends_;  // (send time, bytes) in the rate window
  std::array<ModeStreamStats, 2> stats_{};
  uint64_t dropped_unknown_mode_ = 0;
};

}  // namespace kestrel::agent::camera
