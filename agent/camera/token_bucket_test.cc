#include "agent/camera/token_bucket.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace kestrel::agent::camera {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;

// 8 Mbit/s: one byte per microsecond, so expected times are easy to read.
TokenBucketOptions OneBytePerMicrosecond(double burst_bytes) {
  TokenBucketOptions options;
  options.rate_bps = 8e6;
  options.burst_bytes = burst_bytes;
  return options;
}

TEST(TokenBucketTest, StartsFullAndLetsTheBurstGo) {
  TokenBucket bucket(OneBytePerMicrosecond(10000));
  const Time t0 = Seconds(5.0);
  EXPECT_EQ(bucket.WhenAvailable(10000, t0), t0);
  EXPECT_TRUE(bucket.Reserve(10000, t0));
  EXPECT_FALSE(bucket.Reserve(1, t0));
  EXPECT_NEAR(bucket.TokensBytes(t0), 0.0, 1e-9);
}

TEST(TokenBucketTest, RefillsAtTheRate) {
  TokenBucket bucket(OneBytePerMicrosecond(10000));
  const Time t0{};
  ASSERT_TRUE(bucket.Reserve(10000, t0));
  EXPECT_EQ(bucket.WhenAvailable(1000, t0), t0 + milliseconds(1));
  EXPECT_FALSE(bucket.Reserve(1000, t0 + microseconds(999)));
  EXPECT_TRUE(bucket.Reserve(1000, t0 + milliseconds(1)));
  // Never beyond the burst, however long the link was idle.
  EXPECT_NEAR(bucket.TokensBytes(t0 + Seconds(100.0)), 10000.0, 1e-9);
}

TEST(TokenBucketTest, PacesBackToBackSendsAtTheConfiguredRate) {
  const double burst_bytes = 6000;
  TokenBucket bucket(OneBytePerMicrosecond(burst_bytes));
  const size_t packet_bytes = 1500;
  const int packets = 1000;
  Time now{};
  std::vector<Time> sends;
  for (int i = 0; i < packets; ++i) {
    now = bucket.WhenAvailable(packet_bytes, now);
    ASSERT_TRUE(bucket.Reserve(packet_bytes, now)) << "packet " << i;
    sends.push_back(now);
  }
  // The burst goes at once, then one packet per 1.5 ms.
  for (int i = 0; i < 4; ++i) EXPECT_EQ(sends[i], Time{}) << i;
  for (int i = 5; i < packets; ++i) {
    EXPECT_NEAR(ToSeconds(sends[i] - sends[i - 1]), 1.5e-3, 2e-9) << i;
  }
  const double expected_s = (packets * packet_bytes - burst_bytes) / 1e6;
  EXPECT_NEAR(ToSeconds(sends.back()), expected_s, 1e-6);
}

TEST(TokenBucketTest, AReservationLargerThanTheBurstWaitsForAFullBucketThenOwes) {
  TokenBucket bucket(OneBytePerMicrosecond(1000));
  const Time t0{};
  ASSERT_TRUE(bucket.Reserve(600, t0));
  // 5000 bytes never fit in 1000; they go once the bucket is full again (600 µs later)...
  EXPECT_EQ(bucket.WhenAvailable(5000, t0), t0 + microseconds(600));
  EXPECT_FALSE(bucket.Reserve(5000, t0 + microseconds(599)));
  const Time t1 = t0 + microseconds(600);
  EXPECT_TRUE(bucket.Reserve(5000, t1));
  // ...and leave a debt of 4000 bytes, repaid before the next byte goes.
  EXPECT_NEAR(bucket.TokensBytes(t1), -4000.0, 1e-6);
  EXPECT_EQ(bucket.WhenAvailable(1, t1), t1 + microseconds(4001));
}

TEST(TokenBucketTest, StaysWithinTheRateOverALongRandomRun) {
  TokenBucketOptions options;
  options.rate_bps = 20e6;
  options.burst_bytes = 64 * 1024;
  TokenBucket bucket(options);
  std::mt19937 rng(7);
  std::uniform_int_distribution<size_t> size_bytes(100, 200000);
  std::uniform_int_distribution<int> think_us(0, 20000);
  Time now{};
  struct Send {
    Time time;
    size_t bytes;
  };
  std::vector<Send> sends;
  size_t largest_bytes = 0;
  while (now < Seconds(30.0)) {
    const size_t bytes = size_bytes(rng);
    now = bucket.WhenAvailable(bytes, now + microseconds(think_us(rng)));
    ASSERT_TRUE(bucket.Reserve(bytes, now));
    sends.push_back({now, bytes});
    largest_bytes = std::max(largest_bytes, bytes);
  }
  const double slack_bytes =
      options.burst_bytes + std::max(0.0, static_cast<double>(largest_bytes) - options.burst_bytes);
  for (size_t i = 0; i < sends.size(); ++i) {
    double sum_bytes = 0;
    for (size_t j = i; j < sends.size(); ++j) {
      sum_bytes += sends[j].bytes;
      const double allowed_bytes =
          slack_bytes + options.rate_bps / 8 * ToSeconds(sends[j].time - sends[i].time);
      ASSERT_LE(sum_bytes, allowed_bytes + 1e-3) << "sends " << i << ".." << j;
    }
  }
}

TEST(TokenBucketTest, ATimeBeforeTheLastAddsNothing) {
  TokenBucket bucket(OneBytePerMicrosecond(1000));
  ASSERT_TRUE(bucket.Reserve(1000, Seconds(1.0)));
  EXPECT_FALSE(bucket.Reserve(1, Seconds(0.5)));
  EXPECT_EQ(bucket.WhenAvailable(10, Seconds(0.5)), Seconds(1.0) + microseconds(10));
}

TEST(TokenBucketTest, SetRateChangesThePaceAndRefusesNonsense) {
  TokenBucket bucket(OneBytePerMicrosecond(1000));
  const Time t0{};
  ASSERT_TRUE(bucket.Reserve(1000, t0));
  EXPECT_EQ(bucket.SetRate(16e6, t0), "");
  EXPECT_EQ(bucket.WhenAvailable(1000, t0), t0 + microseconds(500));
  EXPECT_NE(bucket.SetRate(0, t0).find("rate_bps"), std::string::npos);
  EXPECT_NE(bucket.SetRate(std::nan(""), t0), "");
  EXPECT_EQ(bucket.options().rate_bps, 16e6);
}

TEST(TokenBucketTest, InvalidOptionsThrow) {
  TokenBucketOptions options;
  options.rate_bps = -1;
  EXPECT_THROW(TokenBucket{options}, std::invalid_argument);
  options = TokenBucketOptions();
  options.burst_bytes = 0;
  EXPECT_NE(CheckTokenBucketOptions(options).find("burst_bytes"), std::string::npos);
  EXPECT_THROW(TokenBucket{options}, std::invalid_argument);
  EXPECT_EQ(CheckTokenBucketOptions(TokenBucketOptions()), "");
}

}  // namespace
}  // namespace kestrel::agent::camera
