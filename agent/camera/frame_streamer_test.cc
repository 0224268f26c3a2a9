#include "agent/camera/frame_streamer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <stdexcept>
#include <vector>

namespace kestrel::agent::camera {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;

EncodedFrame Frame(FrameMode mode, uint64_t id, Time capture_time, size_t bytes) {
  EncodedFrame frame;
  frame.metadata.frame_id = id;
  frame.metadata.mode = mode;
  frame.metadata.capture_time = capture_time;
  frame.jpeg.assign(bytes, 0xab);
  return frame;
}

EncodedFrame Overview(uint64_t id, Time capture_time, size_t bytes) {
  return Frame(FrameMode::kOverview, id, capture_time, bytes);
}

EncodedFrame Detail(uint64_t id, Time capture_time, size_t bytes) {
  return Frame(FrameMode::kDetail, id, capture_time, bytes);
}

std::vector<uint64_t> Ids(const std::vector<EncodedFrame>& frames) {
  std::vector<uint64_t> ids;
  for (const EncodedFrame& f : frames) ids.push_back(f.metadata.frame_id);
  return ids;
}

// 1 Mbit/s (125 bytes per ms), a 1000-byte burst and no extra delay: the arithmetic in the
// comments below is exact.
FrameStreamerOptions SlowLink() {
  FrameStreamerOptions options;
  options.bucket.rate_bps = 1e6;
  options.bucket.burst_bytes = 1000;
  options.link_delay_s = 0;
  return options;
}

TEST(FrameStreamerTest, SendsAFrameAtOnceWhenTheBudgetAllows) {
  FrameStreamer streamer{FrameStreamerOptions()};
  const Time now = milliseconds(10);
  EXPECT_EQ(streamer.Offer(Overview(1, Time{}, 30000), now), std::nullopt);
  EXPECT_TRUE(streamer.HasPending(FrameMode::kOverview));
  EXPECT_EQ(Ids(streamer.TakeDue(now)), std::vector<uint64_t>{1});
  EXPECT_FALSE(streamer.HasPending(FrameMode::kOverview));
  EXPECT_EQ(streamer.NextSendTime(now), std::nullopt);
  const FrameStreamerStats stats = streamer.Stats(now);
  EXPECT_EQ(stats.of(FrameMode::kOverview).offered, 1u);
  EXPECT_EQ(stats.of(FrameMode::kOverview).sent, 1u);
  EXPECT_EQ(stats.of(FrameMode::kOverview).sent_bytes, 30000u);
  EXPECT_EQ(stats.achieved_bit_rate_bps, 30000 * 8.0);  // over the 1 s window
  EXPECT_EQ(stats.budget_bit_rate_bps, 20e6);
}

TEST(FrameStreamerTest, ANewerFrameSupersedesTheWaitingOne) {
  FrameStreamer streamer(SlowLink());
  // A leaves at once and puts the bucket 9000 bytes in debt: the next frame waits until 80 ms.
  streamer.Offer(Overview(1, Time{}, 10000), Time{});
  ASSERT_EQ(Ids(streamer.TakeDue(Time{})), std::vector<uint64_t>{1});

  streamer.Offer(Overview(2, milliseconds(10), 5000), milliseconds(10));
  EXPECT_TRUE(streamer.TakeDue(milliseconds(10)).empty());
  streamer.Offer(Overview(3, milliseconds(20), 5000), milliseconds(20));
  EXPECT_TRUE(streamer.TakeDue(milliseconds(20)).empty());
  EXPECT_EQ(streamer.NextSendTime(milliseconds(20)), milliseconds(80));

  EXPECT_TRUE(streamer.TakeDue(milliseconds(79)).empty());
  EXPECT_EQ(Ids(streamer.TakeDue(milliseconds(80))), std::vector<uint64_t>{3});
  const ModeStreamStats stats = streamer.Stats(milliseconds(80)).of(FrameMode::kOverview);
  EXPECT_EQ(stats.Dropped(DropReason::kSuperseded), 1u);
  EXPECT_EQ(stats.sent, 2u);
  // Sent at 80 ms when A has just left the link, 40 ms on the link, captured at 20 ms.
  EXPECT_NEAR(stats.last_latency_s, 0.100, 1e-9);
}

TEST(FrameStreamerTest, NeverSendsAnOlderFrameAfterANewerOneOfItsMode) {
  FrameStreamer streamer{FrameStreamerOptions()};
  streamer.Offer(Overview(5, milliseconds(100), 1000), milliseconds(110));
  ASSERT_EQ(Ids(streamer.TakeDue(milliseconds(110))), std::vector<uint64_t>{5});

  EXPECT_EQ(streamer.Offer(Overview(4, milliseconds(50), 1000), milliseconds(120)),
            DropReason::kStale);
  EXPECT_EQ(streamer.Offer(Overview(6, milliseconds(100), 1000), milliseconds(120)),
            DropReason::kStale);  // the same capture time is not newer
  EXPECT_TRUE(streamer.TakeDue(milliseconds(120)).empty());

  // Nor older than the waiting one, which stays.
  streamer.Offer(Overview(8, milliseconds(200), 1000), milliseconds(210));
  EXPECT_EQ(streamer.Offer(Overview(7, milliseconds(150), 1000), milliseconds(210)),
            DropReason::kStale);
  EXPECT_EQ(Ids(streamer.TakeDue(milliseconds(210))), std::vector<uint64_t>{8});

  // The modes are independent: a detail older than the newest overview is fine.
  EXPECT_EQ(streamer.Offer(Detail(3, milliseconds(20), 1000), milliseconds(210)), std::nullopt);
  EXPECT_EQ(streamer.Stats(milliseconds(210)).of(FrameMode::kOverview).Dropped(DropReason::kStale),
            3u);
}

TEST(FrameStreamerTest, DropsAFrameThatWouldArriveLate) {
  FrameStreamer streamer(SlowLink());
  // 50 kB take 400 ms on a 1 Mbit/s link: more than an overview's 300 ms.
  streamer.Offer(Overview(1, Time{}, 50000), Time{});
  EXPECT_TRUE(streamer.TakeDue(Time{}).empty());
  EXPECT_FALSE(streamer.HasPending(FrameMode::kOverview));
  // Its budget stays free: the next small frame goes at once.
  streamer.Offer(Overview(2, milliseconds(1), 500), milliseconds(1));
  EXPECT_EQ(Ids(streamer.TakeDue(milliseconds(1))), std::vector<uint64_t>{2});

  // A detail offered 1.2 s after its capture is late before it starts.
  streamer.Offer(Detail(3, milliseconds(100), 100), milliseconds(1300));
  EXPECT_TRUE(streamer.TakeDue(milliseconds(1300)).empty());

  const FrameStreamerStats stats = streamer.Stats(milliseconds(1300));
  EXPECT_EQ(stats.of(FrameMode::kOverview).Dropped(DropReason::kLate), 1u);
  EXPECT_EQ(stats.of(FrameMode::kDetail).Dropped(DropReason::kLate), 1u);
  EXPECT_EQ(stats.of(FrameMode::kDetail).sent, 0u);
}

TEST(FrameStreamerTest, DetailsGoBeforeOverviews) {
  FrameStreamer streamer{FrameStreamerOptions()};  // 20 Mbit/s, a 64 KiB burst
  const Time now = milliseconds(30);
  streamer.Offer(Overview(1, milliseconds(10), 40000), now);
  streamer.Offer(Detail(2, milliseconds(20), 60000), now);
  // The burst holds one of them: the detail, though offered last.
  EXPECT_EQ(Ids(streamer.TakeDue(now)), std::vector<uint64_t>{2});
  // The overview follows once 40000 - 5536 bytes have come in at 2.5 MB/s: 13.79 ms.
  const std::optional<Time> next = streamer.NextSendTime(now);
  ASSERT_TRUE(next);
  EXPECT_NEAR(ToSeconds(*next - now), (40000.0 - 5536) / 2.5e6, 1e-9);
  EXPECT_TRUE(streamer.TakeDue(*next - microseconds(1)).empty());
  EXPECT_EQ(Ids(streamer.TakeDue(*next)), std::vector<uint64_t>{1});
}

TEST(FrameStreamerTest, AWaitingDetailHoldsBackAnOverviewThatWouldFit) {
  FrameStreamer streamer(SlowLink());
  streamer.Offer(Overview(1, Time{}, 10000), Time{});
  ASSERT_EQ(streamer.TakeDue(Time{}).size(), 1u);  // 9000 bytes of debt
  streamer.Offer(Detail(2, milliseconds(10), 2000), milliseconds(10));
  streamer.Offer(Overview(3, milliseconds(10), 100), milliseconds(10));
  // The overview's 100 bytes would fit at 72.8 ms, the detail's full bucket only at 80 ms.
  EXPECT_TRUE(streamer.TakeDue(milliseconds(75)).empty());
  EXPECT_EQ(streamer.NextSendTime(milliseconds(75)), milliseconds(80));
  EXPECT_EQ(Ids(streamer.TakeDue(milliseconds(80))), std::vector<uint64_t>{2});
  // Then the overview repays the detail's 1000-byte debt and its own 100 bytes: 8.8 ms.
  EXPECT_EQ(streamer.NextSendTime(milliseconds(80)), microseconds(88800));
  EXPECT_EQ(Ids(streamer.TakeDue(microseconds(88800))), std::vector<uint64_t>{3});
}

TEST(FrameStreamerTest, AnOverviewBehindADetailIsDroppedWhenItCanNoLongerMakeIt) {
  FrameStreamer streamer(SlowLink());
  streamer.Offer(Overview(1, Time{}, 10000), Time{});
  ASSERT_EQ(streamer.TakeDue(Time{}).size(), 1u);  // on the link until 80 ms
  // Alone, the overview goes at 80 ms and arrives at 160 ms: in time.
  streamer.Offer(Overview(2, milliseconds(10), 10000), milliseconds(10));
  EXPECT_TRUE(streamer.TakeDue(milliseconds(10)).empty());
  EXPECT_TRUE(streamer.HasPending(FrameMode::kOverview));
  // A 20 kB detail goes first, at 80 ms, and holds the link until 240 ms; the overview would then
  // arrive at 320 ms, 310 ms after its capture.
  streamer.Offer(Detail(3, milliseconds(30), 20000), milliseconds(30));
  EXPECT_TRUE(streamer.TakeDue(milliseconds(30)).empty());
  EXPECT_FALSE(streamer.HasPending(FrameMode::kOverview));
  EXPECT_EQ(streamer.Stats(milliseconds(30)).of(FrameMode::kOverview).Dropped(DropReason::kLate),
            1u);
  EXPECT_EQ(Ids(streamer.TakeDue(milliseconds(80))), std::vector<uint64_t>{3});
}

TEST(FrameStreamerTest, StaysWithinTheBudgetOverALongScriptedRun) {
  FrameStreamerOptions options;
  options.bucket.rate_bps = 3e6;  // tighter than the offered ~3.1 Mbit/s, so frames must drop
  FrameStreamer streamer(options);

  // The paper's interleave (§4.3): six overviews and one detail a second, offered after encoding.
  struct Offer {
    Time at;
    EncodedFrame frame;
  };
  std::vector<Offer> script;
  std::mt19937 rng(11);
  std::uniform_int_distribution<size_t> overview_bytes(20000, 60000);
  std::uniform_int_distribution<size_t> detail_bytes(80000, 220000);
  uint64_t id = 0;
  const int seconds = 60;
  for (int s = 0; s < seconds; ++s) {
    for (int k = 0; k < 6; ++k) {
      const Time capture = milliseconds(1000 * s + 150 * k);
      script.push_back({capture + milliseconds(20), Overview(++id, capture, overview_bytes(rng))});
    }
    const Time capture = milliseconds(1000 * s + 900);
    script.push_back({capture + milliseconds(40), Detail(++id, capture, detail_bytes(rng))});
  }
  std::sort(script.begin(), script.end(),
            [](const Offer& a, const Offer& b) { return a.at < b.at; });

  struct Sent {
    Time time;
    FrameMetadata metadata;
    size_t bytes;
  };
  std::vector<Sent> sent;
  size_t next = 0;
  double max_achieved_bps = 0;
  const Time end = Seconds(seconds + 2.0);
  for (Time now{}; now <= end; now += milliseconds(1)) {
    for (; next < script.size() && script[next].at <= now; ++next) {
      streamer.Offer(script[next].frame, now);
    }
    for (EncodedFrame& frame : streamer.TakeDue(now)) {
      sent.push_back({now, frame.metadata, frame.jpeg.size()});
    }
    max_achieved_bps = std::max(max_achieved_bps, streamer.Stats(now).achieved_bit_rate_bps);
  }
  ASSERT_EQ(next, script.size());

  // Per mode, capture times only increase; every frame makes its deadline even on its own.
  std::map<FrameMode, Time> last_capture;
  size_t largest_bytes = 0;
  for (const Sent& s : sent) {
    const FrameMode mode = s.metadata.mode;
    if (last_capture.count(mode)) {
      EXPECT_GT(s.metadata.capture_time, last_capture[mode]) << "frame " << s.metadata.frame_id;
    }
    last_capture[mode] = s.metadata.capture_time;
    const double max_latency_s =
        mode == FrameMode::kDetail ? options.detail_max_latency_s : options.overview_max_latency_s;
    EXPECT_LE(ToSeconds(s.time - s.metadata.capture_time) + s.bytes * 8 / options.bucket.rate_bps,
              max_latency_s)
        << "frame " << s.metadata.frame_id;
    largest_bytes = std::max(largest_bytes, s.bytes);
  }

  // Over any stretch, no more than the budget plus the bucket's slack.
  const double slack_bytes =
      options.bucket.burst_bytes +
      std::max(0.0, static_cast<double>(largest_bytes) - options.bucket.burst_bytes);
  for (size_t i = 0; i < sent.size(); ++i) {
    double sum_bytes = 0;
    for (size_t j = i; j < sent.size(); ++j) {
      sum_bytes += sent[j].bytes;
      ASSERT_LE(
          sum_bytes,
          slack_bytes + options.bucket.rate_bps / 8 * ToSeconds(sent[j].time - sent[i].time) + 1e-3)
          << "sends " << i << ".." << j;
    }
  }
  EXPECT_LE(max_achieved_bps, options.bucket.rate_bps + slack_bytes * 8 / options.rate_window_s);

  const FrameStreamerStats stats = streamer.Stats(end);
  for (FrameMode mode : {FrameMode::kOverview, FrameMode::kDetail}) {
    const ModeStreamStats& m = stats.of(mode);
    EXPECT_EQ(m.offered, m.sent + m.DroppedTotal()) << FrameModeName(mode);
    EXPECT_LE(m.max_latency_s, mode == FrameMode::kDetail ? options.detail_max_latency_s
                                                          : options.overview_max_latency_s);
  }
  // Details have priority and a second of latency: all of them get through...
  EXPECT_EQ(stats.of(FrameMode::kDetail).sent, static_cast<uint64_t>(seconds));
  // ...while the congestion falls on the overviews, most of which still go.
  const ModeStreamStats& overview = stats.of(FrameMode::kOverview);
  EXPECT_GT(overview.DroppedTotal(), 0u);
  EXPECT_GT(overview.sent, overview.offered / 2);
  EXPECT_EQ(overview.Dropped(DropReason::kStale) + overview.Dropped(DropReason::kInvalid), 0u);
}

TEST(FrameStreamerTest, RefusesInvalidFramesAndCountsThem) {
  FrameStreamer streamer{FrameStreamerOptions()};
  EXPECT_EQ(streamer.Offer(Overview(1, Time{}, 0), Time{}), DropReason::kInvalid);
  EXPECT_EQ(streamer.Offer(Frame(static_cast<FrameMode>(7), 2, Time{}, 10), Time{}),
            DropReason::kInvalid);
  EXPECT_TRUE(streamer.TakeDue(Time{}).empty());
  const FrameStreamerStats stats = streamer.Stats(Time{});
  EXPECT_EQ(stats.of(FrameMode::kOverview).Dropped(DropReason::kInvalid), 1u);
  EXPECT_EQ(stats.dropped_unknown_mode, 1u);
  EXPECT_STREQ(DropReasonName(DropReason::kInvalid), "invalid");
}

TEST(FrameStreamerTest, SetBudgetChangesThePace) {
  FrameStreamer streamer(SlowLink());
  streamer.Offer(Overview(1, Time{}, 10000), Time{});
  ASSERT_EQ(streamer.TakeDue(Time{}).size(), 1u);
  EXPECT_EQ(streamer.SetBudget(2e6, Time{}), "");
  streamer.Offer(Overview(2, Time{} + milliseconds(1), 1000), milliseconds(1));
  // 9000 bytes of debt and 1000 for a full bucket to earn, at 250 bytes per ms from 0.
  EXPECT_EQ(streamer.NextSendTime(milliseconds(1)), milliseconds(40));
  EXPECT_NE(streamer.SetBudget(-1, milliseconds(1)), "");
  EXPECT_EQ(streamer.Stats(milliseconds(1)).budget_bit_rate_bps, 2e6);
}

TEST(FrameStreamerTest, InvalidOptionsThrowNamingEveryProblem) {
  FrameStreamerOptions options;
  options.overview_max_latency_s = 0;
  options.link_delay_s = -1;
  const std::string problems = CheckFrameStreamerOptions(options);
  EXPECT_NE(problems.find("overview_max_latency_s"), std::string::npos) << problems;
  EXPECT_NE(problems.find("link_delay_s"), std::string::npos) << problems;
  EXPECT_THROW(FrameStreamer{options}, std::invalid_argument);
  options = FrameStreamerOptions();
  options.bucket.rate_bps = 0;
  EXPECT_THROW(FrameStreamer{options}, std::invalid_argument);
  EXPECT_EQ(CheckFrameStreamerOptions(FrameStreamerOptions()), "");
}

}  // namespace
}  // namespace kestrel::agent::camera
