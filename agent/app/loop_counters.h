#pragma once
// Performance counters of the agent's loops (PX4's perf counters): how often each ran and how long
// it took on the wall clock. Only the real-time executor fills them: wall time would make lockstep
// runs differ from one another.

#include <cstdint>
#include <string>

namespace kestrel::agent::app {

struct LoopCounter {
  uint64_t count = 0;
  double total_us = 0;
  double max_us = 0;

  // Adds one run that took elapsed_us.
  void Add(double elapsed_us) {
    ++count;
    total_us += elapsed_us;
    if (elapsed_us > max_us) max_us = elapsed_us;
  }
  double mean_us() const { return count ? total_us / static_cast<double>(count) : 0; }
};

struct LoopCounters {
  LoopCounter tick;          // one scheduler tick: link, control, physics, laser, telemetry
  LoopCounter link_service;  // answering datagrams between ticks
  uint64_t overruns = 0;     // ticks that started later than one period after they were due

  // One line per loop, for the log.
  std::string Summary() const;
};

}  // namespace kestrel::agent::app
