#pragma once
// The two ways to run the agent: lockstep (sim time, one thread, as fast as the machine allows,
// bit-identical for the same world and seed) and real time (paced by the monotonic clock, waking
// as soon as a datagram arrives so commands are answered without waiting for the next tick).

#include <atomic>
#include <functional>

#include "agent/app/agent.h"
#include "agent/app/loop_counters.h"

namespace kestrel::agent::app {

// Runs the agent in sim time from 0 until duration has passed or stop is set.
void RunLockstep(Agent& agent, Duration duration, const std::atomic<bool>& stop);

// Runs the agent against the monotonic clock until duration has passed (forever when zero) or
// stop is set, on a thread of its own; the calling thread waits. Agent time starts at 0 when the
// call starts. Returns the loops' performance counters.
LoopCounters RunRealTime(Agent& agent, Duration duration, const std::atomic<bool>& stop);

}  // namespace kestrel::agent::app
