#pragma once
// A token bucket that paces bytes onto the link at a budget rate (the WiFi link's share for
// images). Passive: time is passed in, so tests step it. Tokens are bytes; they refill at
// rate_bps / 8 per second up to burst_bytes.
//
// A reservation larger than the burst would never fit; instead it waits for a full bucket and then
// drives the tokens negative, a debt the refill repays before anything else goes. So a frame of
// any size gets through, and over any interval T the bytes reserved stay within
// burst_bytes + rate_bps T / 8 + (largest reservation - burst_bytes, when positive).

#include <cstddef>
#include <cstdint>
#include <string>

#include "shared/time/time.h"

namespace kestrel::agent::camera {

struct TokenBucketOptions {
  double rate_bps = 20e6;            // the link budget, bit/s
  double burst_bytes = 64.0 * 1024;  // about one overview frame of credit for an idle link
};

// Returns an empty string when options are usable (finite, positive rate and burst), else what is
// wrong.
std::string CheckTokenBucketOptions(const TokenBucketOptions& options);

class TokenBucket {
 public:
  // Starts full; the clock starts at the first call that passes a time. Throws
  // std::invalid_argument with CheckTokenBucketOptions' message when options are invalid.
  explicit TokenBucket(const TokenBucketOptions& options);

  const TokenBucketOptions& options() const { return options_; }

  // Returns the time at or after now when Reserve(bytes, that time) will succeed, given no other
  // reservation in between.
  Time WhenAvailable(size_t bytes, Time now) const;

  // Returns whether bytes can go at now; when they can, takes their tokens.
  bool Reserve(size_t bytes, Time now);

  // Returns the tokens (bytes) at now; negative while a reservation larger than the burst is being
  // repaid.
  double TokensBytes(Time now) const;

  // Changes the rate from now on (tokens earned so far are kept); returns an empty string, or what
  // is wrong with rate_bps, which is then ignored.
  std::string SetRate(double rate_bps, Time now);

 private:
  // Returns the tokens at now, refilled since last_time_; a now before last_time_ adds nothing.
  double RefilledAt(Time now) const;
  // Brings tokens_bytes_ and last_time_ forward to now.
  void Advance(Time now);

  TokenBucketOptions options_;
  double tokens_bytes_;
  Time last_time_{};
  bool started_ = false;
};

}  // namespace kestrel::agent::camera
