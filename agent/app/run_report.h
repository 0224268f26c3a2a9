#pragma once
// The JSON report of a run (`--report FILE.json`).

#include <string>

#include "agent/app/agent.h"

namespace kestrel::agent::app {

// Returns the report of the agent's run as JSON text; truth_log_path and estimate_log_path name
// the ground truth and the localization's estimate beside it.
std::string RunReportJson(const Agent& agent, const std::string& world_path, uint64_t seed,
                          const std::string& truth_log_path = "",
                          const std::string& estimate_log_path = "");

// A file beside a report: FILE.json → FILE + suffix (".truth.csv", ".estimate.csv").
std::string ReportSidecarPath(const std::string& report_path, const std::string& suffix);

}  // namespace kestrel::agent::app
