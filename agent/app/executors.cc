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

void RunRealTime(Agent& agent, Duration duration, const std::atomic<bool>& stop) {
  const auto start = std::chrono::steady_clock::now();
  auto now = [&] { return std::chrono::duration_cast<Time>(std::chrono::steady_clock::now() - start); };
  while (!stop.load(std::memory_order_relaxed)) {
    const Time t = now();
    if (duration.count() > 0 && t > duration) break;
    if (t >= agent.next_tick()) {
      agent.RunUntil(t);
      continue;
    }
    const auto wait_ms = std::max<int64_t>(
        0, std::chrono::duration_cast<std::chrono::milliseconds>(agent.next_tick() - t).count());
    if (const protocol::UdpSocket* socket = agent.socket()) {
      if (socket->WaitReadable(static_cast<int>(wait_ms))) agent.ServiceLink(now());
    } else {
      std::this_thread::sleep_for(agent.next_tick() - t);
    }
  }
}

}  // namespace kestrel::agent::app
