#include "agent/app/executors.h"

#include <algorithm>
#include <chrono>
#include <thread>

namespace kestrel::agent::app {

void RunLockstep(Agent& agent, Duration duration, const std::atomic<bool>& stop) {
  while (!stop.load(std::memory_order_relaxed) && agent.next_tick() <= Time{duration}) {
    agent.RunUntil(agent.next_tick());
  }
}

LoopCounters RunRealTime(Agent& agent, Duration duration, const std::atomic<bool>& stop) {
  LoopCounters counters;
  // The agent's loop gets a thread of its own so that the caller's thread (signals, a benchmark's
  // client) never delays it; the agent is touched by this thread only.
  std::thread loop([&] {
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    auto now = [&] { return std::chrono::duration_cast<Time>(Clock::now() - start); };
    auto micros = [](Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); };
    while (!stop.load(std::memory_order_relaxed)) {
      const Time t = now();
      if (duration.count() > 0 && t > duration) break;
      if (t >= agent.next_tick()) {
        if (t - agent.next_tick() > agent.tick_period()) ++counters.overruns;
        const auto begin = Clock::now();
        agent.RunUntil(t);
        counters.tick.Add(micros(Clock::now() - begin));
        continue;
      }
      const auto wait_ms = std::max<int64_t>(
          0, std::chrono::duration_cast<std::chrono::milliseconds>(agent.next_tick() - t).count());
      if (const protocol::UdpSocket* socket = agent.socket()) {
        if (socket->WaitReadable(static_cast<int>(wait_ms))) {
          const auto begin = Clock::now();
          agent.ServiceLink(now());
          counters.link_service.Add(micros(Clock::now() - begin));
        }
      } else {
        std::this_thread::sleep_for(agent.next_tick() - t);
      }
    }
  });
  loop.join();
  return counters;
}

}  // namespace kestrel::agent::app
