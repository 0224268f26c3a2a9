#pragma once
// The JSON report of a run (`--report FILE.json`).

#include <string>

#include "agent/app/agent.h"

namespace kestrel::agent::app {

// Returns the report of the agent's run as JSON text.
std::string RunReportJson(const Agent& agent, const std::string& world_path, uint64_t seed);

}  // namespace kestrel::agent::app
