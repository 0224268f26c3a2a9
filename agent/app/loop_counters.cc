#include "agent/app/loop_counters.h"

#include <cstdio>

namespace kestrel::agent::app {

std::string LoopCounters::Summary() const {
  char line[256];
  std::snprintf(line, sizeof line,
                "tick: %llu runs, mean %.1f us, max %.1f us, %llu overruns; link service: %llu runs, "
                "mean %.1f us, max %.1f us",
                static_cast<unsigned long long>(tick.count), tick.mean_us(), tick.max_us,
                static_cast<unsigned long long>(overruns),
                static_cast<unsigned long long>(link_service.count), link_service.mean_us(),
                link_service.max_us);
  return line;
}

}  // namespace kestrel::agent::app
