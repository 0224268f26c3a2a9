#include "agent/camera/token_bucket.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace kestrel::agent::camera {
namespace {

// Absorbs the rounding of nanosecond steps, so a reservation at WhenAvailable() always succeeds.
constexpr double kEpsilonBytes = 1e-6;

std::string RateProblem(double rate_bps) {
  if (std::isfinite(rate_bps) && rate_bps > 0) return "";
  return "token bucket: rate_bps is " + std::to_string(rate_bps) + ", must be finite and > 0";
}

}  // namespace

std::string CheckTokenBucketOptions(const TokenBucketOptions& options) {
  std::string problem = RateProblem(options.rate_bps);
  if (!problem.empty()) return problem;
  if (!std::isfinite(options.burst_bytes) || options.burst_bytes < 1) {
    return "token bucket: burst_bytes is " + std::to_string(options.burst_bytes) +
           ", must be finite and >= 1";
  }
  return "";
}

TokenBucket::TokenBucket(const TokenBucketOptions& options)
    : options_(options), tokens_bytes_(options.burst_bytes) {
  const std::string problem = CheckTokenBucketOptions(options);
  if (!problem.empty()) throw std::invalid_argument(problem);
}

double TokenBucket::RefilledAt(Time now) const {
  if (!started_ || now <= last_time_) return tokens_bytes_;
  // In this order, whole rates and whole nanoseconds give whole bytes without rounding.
  const double earned_bytes =
      options_.rate_bps * static_cast<double>((now - last_time_).count()) / 8e9;
  return std::min(options_.burst_bytes, tokens_bytes_ + earned_bytes);
}

void TokenBucket::Advance(Time now) {
  tokens_bytes_ = RefilledAt(now);
  if (!started_ || now > last_time_) last_time_ = now;
  started_ = true;
}

double TokenBucket::TokensBytes(Time now) const { return RefilledAt(now); }

Time TokenBucket::WhenAvailable(size_t bytes, Time now) const {
  const double needed_bytes = std::min(static_cast<double>(bytes), options_.burst_bytes);
  const double missing_bytes = needed_bytes - RefilledAt(now);
  if (missing_bytes <= kEpsilonBytes) return now;
  // Counted from the later of now and the last update, which is where the refill starts.
  const Time from = started_ ? std::max(now, last_time_) : now;
  const double wait_ns = std::ceil(missing_bytes * 8e9 / options_.rate_bps);
  return from + Duration(static_cast<int64_t>(wait_ns));
}

bool TokenBucket::Reserve(size_t bytes, Time now) {
  Advance(now);
  const double needed_bytes = std::min(static_cast<double>(bytes), options_.burst_bytes);
  if (tokens_bytes_ + kEpsilonBytes < needed_bytes) return false;
  tokens_bytes_ -= static_cast<double>(bytes);
  return true;
}

std::string TokenBucket::SetRate(double rate_bps, Time now) {
  std::string problem = RateProblem(rate_bps);
  if (!problem.empty()) return problem;
  Advance(now);
  options_.rate_bps = rate_bps;
  return "";
}

}  // namespace kestrel::agent::camera
