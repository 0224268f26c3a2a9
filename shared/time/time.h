#pragma once
// Time as passed into every component: nanoseconds on the executor's clock (sim time in lockstep,
// the monotonic clock in real time). Components never read a clock themselves.

#include <chrono>
#include <cstdint>

namespace kestrel {

using Time = std::chrono::nanoseconds;
using Duration = std::chrono::nanoseconds;

// Converts seconds to a Duration, rounding to the nearest nanosecond.
inline Duration Seconds(double s) { return Duration(static_cast<int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5))); }

// Converts a Duration to seconds.
inline double ToSeconds(Duration d) { return static_cast<double>(d.count()) * 1e-9; }

// Converts a Time to whole microseconds, the unit of timestamps on the wire.
inline uint64_t ToMicros(Time t) {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(t).count());
}

}  // namespace kestrel
