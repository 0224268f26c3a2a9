#include "agent/camera/frame_streamer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace kestrel::agent::camera {
namespace {

// The order in which waiting frames get the link.
constexpr std::array<FrameMode, 2> kPriorityOrder = {FrameMode::kDetail, FrameMode::kOverview};

int Index(FrameMode mode) { return static_cast<int>(mode); }

bool KnownMode(FrameMode mode) {
  return mode == FrameMode::kOverview || mode == FrameMode::kDetail;
}

void CheckPositive(const char* name, double value, std::string* problems) {
  if (std::isfinite(value) && value > 0) return;
  if (!problems->empty()) *problems += "; ";
  *problems += std::string("frame streamer: ") + name + " is " + std::to_string(value) +
               ", must be finite and > 0";
}

}  // namespace

const char* DropReasonName(DropReason reason) {
  switch (reason) {
    case DropReason::kSuperseded:
      return "superseded";
    case DropReason::kLate:
      return "late";
    case DropReason::kStale:
      return "stale";
    case DropReason::kInvalid:
      return "invalid";
  }
  return "unknown";
}

uint64_t ModeStreamStats::DroppedTotal() const {
  uint64_t total = 0;
  for (uint64_t n : dropped) total += n;
  return total;
}

std::string CheckFrameStreamerOptions(const FrameStreamerOptions& options) {
  std::string problems = CheckTokenBucketOptions(options.bucket);
  CheckPositive("overview_max_latency_s", options.overview_max_latency_s, &problems);
  CheckPositive("detail_max_latency_s", options.detail_max_latency_s, &problems);
  CheckPositive("rate_window_s", options.rate_window_s, &problems);
  if (!std::isfinite(options.link_delay_s) || options.link_delay_s < 0) {
    if (!problems.empty()) problems += "; ";
    problems += "frame streamer: link_delay_s is " + std::to_string(options.link_delay_s) +
                ", must be finite and >= 0";
  }
  return problems;
}

namespace {

// Validates before bucket_ is built, so the streamer's message wins over the bucket's.
const FrameStreamerOptions& Checked(const FrameStreamerOptions& options) {
  const std::string problems = CheckFrameStreamerOptions(options);
  if (!problems.empty()) throw std::invalid_argument(problems);
  return options;
}

}  // namespace

FrameStreamer::FrameStreamer(const FrameStreamerOptions& options)
    : options_(Checked(options)), bucket_(options.bucket) {}

Duration FrameStreamer::MaxLatency(FrameMode mode) const {
  return Seconds(mode == FrameMode::kDetail ? options_.detail_max_latency_s
                                            : options_.overview_max_latency_s);
}

Duration FrameStreamer::SerializationTime(size_t bytes) const {
  return Seconds(static_cast<double>(bytes) * 8.0 / bucket_.options().rate_bps);
}

void FrameStreamer::Drop(const EncodedFrame& frame, DropReason reason) {
  ++stats_[Index(frame.metadata.mode)].dropped[static_cast<int>(reason)];
}

std::optional<DropReason> FrameStreamer::Offer(EncodedFrame frame, Time now) {
  (void)now;  // Lateness is judged in TakeDue, against the budget as it then is.
  const FrameMode mode = frame.metadata.mode;
  if (!KnownMode(mode)) {
    ++dropped_unknown_mode_;
    return DropReason::kInvalid;
  }
  const int m = Index(mode);
  ++stats_[m].offered;
  if (frame.jpeg.empty()) {
    Drop(frame, DropReason::kInvalid);
    return DropReason::kInvalid;
  }
  const Time capture = frame.metadata.capture_time;
  if (last_capture_time_[m] && capture <= *last_capture_time_[m]) {
    Drop(frame, DropReason::kStale);
    return DropReason::kStale;
  }
  if (pending_[m]) Drop(*pending_[m], DropReason::kSuperseded);
  last_capture_time_[m] = capture;
  pending_[m] = std::move(frame);
  return std::nullopt;
}

std::vector<EncodedFrame> FrameStreamer::TakeDue(Time now) {
  std::vector<EncodedFrame> due;
  // Plans every waiting frame in priority order on a copy of the bucket and the link; the frames
  // planned for now, before any that must wait, are sent and the plan becomes the state.
  TokenBucket plan = bucket_;
  Time link_free = std::max(link_busy_until_, now);
  Time floor = now;
  bool sending = true;
  for (FrameMode mode : kPriorityOrder) {
    std::optional<EncodedFrame>& slot = pending_[Index(mode)];
    if (!slot) continue;
    const size_t bytes = slot->jpeg.size();
    const Time release = plan.WhenAvailable(bytes, floor);
    const Time start = std::max(release, link_free);
    const Duration on_link = SerializationTime(bytes);
    const Time arrival = start + on_link + Seconds(options_.link_delay_s);
    const Time capture = slot->metadata.capture_time;
    if (arrival - capture > MaxLatency(mode)) {
      Drop(*slot, DropReason::kLate);
      slot.reset();
      continue;
    }
    plan.Reserve(bytes, release);
    link_free = start + on_link;
    floor = release;
    sending = sending && release <= now;
    if (!sending) continue;
    bucket_ = plan;
    link_busy_until_ = link_free;
    ModeStreamStats& stats = stats_[Index(mode)];
    ++stats.sent;
    stats.sent_bytes += bytes;
    stats.last_latency_s = ToSeconds(arrival - capture);
    stats.max_latency_s = std::max(stats.max_latency_s, stats.last_latency_s);
    recent_sends_.emplace_back(now, bytes);
    due.push_back(std::move(*slot));
    slot.reset();
  }
  const Time window_start = now - Seconds(options_.rate_window_s);
  while (!recent_sends_.empty() && recent_sends_.front().first <= window_start) {
    recent_sends_.pop_front();
  }
  return due;
}

std::optional<Time> FrameStreamer::NextSendTime(Time now) const {
  for (FrameMode mode : kPriorityOrder) {
    const std::optional<EncodedFrame>& slot = pending_[Index(mode)];
    if (slot) return bucket_.WhenAvailable(slot->jpeg.size(), now);
  }
  return std::nullopt;
}

std::string FrameStreamer::SetBudget(double rate_bps, Time now) {
  return bucket_.SetRate(rate_bps, now);
}

FrameStreamerStats FrameStreamer::Stats(Time now) const {
  FrameStreamerStats out;
  out.modes = stats_;
  out.dropped_unknown_mode = dropped_unknown_mode_;
  out.budget_bit_rate_bps = bucket_.options().rate_bps;
  const Time window_start = now - Seconds(options_.rate_window_s);
  uint64_t bytes = 0;
  for (const auto& [time, n] : recent_sends_) {
    if (time > window_start && time <= now) bytes += n;
  }
  out.achieved_bit_rate_bps = static_cast<double>(bytes) * 8.0 / options_.rate_window_s;
  return out;
}

}  // namespace kestrel::agent::camera
