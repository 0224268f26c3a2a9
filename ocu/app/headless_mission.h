#pragma once
// `kestrel-ocu --headless`: runs a mission file through the model layer on a QCoreApplication, no
// widgets, printing progress to stdout, and returns the process exit code.

#include "ocu/app/command_line.h"

namespace kestrel::ocu::app {

// Exit codes: 0 mission completed, 1 mission failed (link, refusal, timeout), 2 bad mission file
// or connection settings.
inline constexpr int kExitMissionFailed = 1;
inline constexpr int kExitBadInput = 2;

// Loads the mission, connects, runs the event loop of the existing QCoreApplication until the
// mission ends, and returns the exit code.
int RunHeadlessMission(const CommandLine& command_line);

}  // namespace kestrel::ocu::app
