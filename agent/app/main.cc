// kestrel-agent: the onboard agent. See README.md for the options.

#include <sys/stat.h>

#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "agent/app/agent.h"
#include "agent/app/executors.h"
#include "agent/app/run_report.h"
#include "shared/protocol/key_file.h"

namespace {

using namespace kestrel;
using namespace kestrel::agent::app;

std::atomic<bool> g_stop{false};

void OnSignal(int) { g_stop = true; }

constexpr const char* kUsage = R"(usage:
  kestrel-agent keygen PATH                 create a new link key file (mode 0600)
  kestrel-agent --sim WORLD [options]       run against the simulation, serving the OCU link
options:
  --sim WORLD        world file, or a name from resources/worlds (boiler, multifloor, room)
  --config FILE      agent config (default: the shipped resources/config/agent.yaml)
  --twin FILE        the twin's device list (default: the shipped resources/config/twin.yaml)
  --localization FILE  the localization's options (default: resources/config/localization.yaml)
  --mission FILE     fly this mission (docs/missions.md) without an OCU
  --camera           run the camera pipeline on the twin's inspection camera (Aravis, Fake_1):
                     interleaved overview and detail frames to the OCU
  --archive DIR      where recorded detail sessions go (default ./kestrel-archive)
  --key FILE         link key file (needed unless --headless)
  --port P           UDP port (overrides link.port)
  --bind ADDR        local address to listen on (default 0.0.0.0)
  --headless         no link: run in lockstep sim time, faster than real time
  --duration S       stop after S seconds (sim time in lockstep; needed with --headless)
  --seed N           seed of the simulation's noise (default 1)
  --report FILE      write a JSON report of the run at the end, and the twin's ground truth
                     beside it (FILE.json -> FILE.truth.csv)
  --help             this text
exit codes: 0 done, 1 internal error, 2 bad command line, config, world, mission or key,
            3 the mission failed
)";

bool FileExists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}

std::string ResolveWorld(const std::string& world) {
  if (FileExists(world)) return world;
  const std::string shipped = std::string(KESTREL_RESOURCE_DIR) + "/worlds/" + world + ".yaml";
  return FileExists(shipped) ? shipped : world;
}

int Usage(const std::string& problem) {
  std::cerr << "kestrel-agent: " << problem << "\n" << kUsage;
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string world, config, twin_path, localization_path, mission_path, key_path, report_path,
      bind = "0.0.0.0";
  std::optional<long> port;
  bool headless = false;
  bool camera = false;
  std::string archive_dir = "kestrel-archive";
  double duration_s = 0;
  uint64_t seed = 1;

  if (argc >= 2 && std::string(argv[1]) == "keygen") {
    if (argc != 3) return Usage("keygen takes exactly one PATH");
    const std::string error = protocol::CreateKeyFile(argv[2]);
    if (!error.empty()) {
      std::cerr << "kestrel-agent: " << error << "\n";
      return 2;
    }
    std::cout << "created key file " << argv[2] << "\n";
    return 0;
  }
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) return false;
      *out = argv[++i];
      return true;
    };
    std::string v;
    try {
      if (a == "--help" || a == "-h") {
        std::cout << kUsage;
        return 0;
      } else if (a == "--sim") {
        if (!value(&world)) return Usage("--sim needs a WORLD");
      } else if (a == "--config") {
        if (!value(&config)) return Usage("--config needs a FILE");
      } else if (a == "--twin") {
        if (!value(&twin_path)) return Usage("--twin needs a FILE");
      } else if (a == "--localization") {
        if (!value(&localization_path)) return Usage("--localization needs a FILE");
      } else if (a == "--mission") {
        if (!value(&mission_path)) return Usage("--mission needs a FILE");
      } else if (a == "--key") {
        if (!value(&key_path)) return Usage("--key needs a FILE");
      } else if (a == "--report") {
        if (!value(&report_path)) return Usage("--report needs a FILE");
      } else if (a == "--bind") {
        if (!value(&bind)) return Usage("--bind needs an ADDR");
      } else if (a == "--port") {
        if (!value(&v)) return Usage("--port needs a number");
        port = std::stol(v);
      } else if (a == "--duration") {
        if (!value(&v)) return Usage("--duration needs seconds");
        duration_s = std::stod(v);
        if (!(duration_s > 0)) return Usage("--duration must be positive");
      } else if (a == "--seed") {
        if (!value(&v)) return Usage("--seed needs a number");
        seed = std::stoull(v);
      } else if (a == "--headless") {
        headless = true;
      } else if (a == "--camera") {
        camera = true;
      } else if (a == "--archive") {
        if (!value(&v)) return Usage("--archive needs a directory");
        archive_dir = v;
      } else {
        return Usage("unknown option '" + a + "'");
      }
    } catch (const std::exception&) {
      return Usage("bad value '" + v + "' for " + a);
    }
  }
  if (world.empty()) return Usage("no hardware drivers in this build yet: use --sim WORLD");
  if (headless && duration_s <= 0 && mission_path.empty())
    return Usage("--headless needs --duration S or --mission FILE");
  if (headless && duration_s <= 0)
    duration_s = 3600;  // a mission ends the run; this bounds a stuck one

  ParamStore params(AgentParamSpecs());
  const std::string config_path =
      config.empty() ? std::string(KESTREL_RESOURCE_DIR) + "/config/agent.yaml" : config;
  if (!config.empty() || FileExists(config_path)) {
    const std::string problems = params.LoadYaml(config_path);
    if (!problems.empty()) {
      std::cerr << "kestrel-agent: bad config:\n" << problems << "\n";
      return 2;
    }
  }
  if (port) {
    const std::string problem =
        params.Set("link.port", static_cast<double>(*port), /*at_start=*/true);
    if (!problem.empty()) return Usage("--port: " + problem);
  }

  AgentSetup setup;
  setup.world_path = ResolveWorld(world);
  setup.twin_config_path =
      twin_path.empty() ? std::string(KESTREL_RESOURCE_DIR) + "/config/twin.yaml" : twin_path;
  if (!localization_path.empty()) setup.localization_config_path = localization_path;
  if (!report_path.empty()) {
    setup.truth_log_path = ReportSidecarPath(report_path, ".truth.csv");
    setup.estimate_log_path = ReportSidecarPath(report_path, ".estimate.csv");
  }
  if (!mission_path.empty()) {
    std::string problem;
    setup.mission = mission::LoadMissionFile(mission_path, &problem);
    if (!setup.mission) {
      std::cerr << "kestrel-agent: bad mission:\n" << problem << "\n";
      return 2;
    }
  }
  setup.seed = seed;
  setup.camera = camera;
  setup.camera_archive_dir = archive_dir;
  setup.serve_link = !headless;
  setup.bind_address = bind;
  if (!headless) {
    if (key_path.empty())
      return Usage(
          "--key FILE is needed to serve the link (create one with: kestrel-agent keygen FILE)");
    const std::string error = protocol::LoadKeyFile(key_path, &setup.key);
    if (!error.empty()) {
      std::cerr << "kestrel-agent: " << error << "\n";
      return 2;
    }
  }
  std::string error;
  std::unique_ptr<Agent> agent = Agent::Create(setup, std::move(params), &error);
  if (!agent) {
    std::cerr << "kestrel-agent: " << error << "\n";
    return 2;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  if (headless) {
    RunLockstep(*agent, Seconds(duration_s), g_stop);
  } else {
    std::cerr << "kestrel-agent: simulating " << setup.world_path << ", listening on UDP " << bind
              << ":" << agent->socket()->port() << " (receive buffer "
              << agent->socket()->receive_buffer_bytes() / 1024 << " KiB)\n";
    const LoopCounters counters = RunRealTime(*agent, Seconds(duration_s), g_stop);
    std::cerr << "kestrel-agent: loops: " << counters.Summary() << "\n";
  }
  const MissionExecutor* m = agent->mission();
  const bool mission_failed = m && (!m->finished() || !m->succeeded());
  if (mission_failed) {
    std::cerr << "kestrel-agent: mission "
              << (m->finished() ? "failed: " + m->failure() : "did not finish in time") << "\n";
  }
  if (!report_path.empty()) {
    std::ofstream out(report_path);
    out << RunReportJson(*agent, setup.world_path, seed, setup.truth_log_path,
                         setup.estimate_log_path);
    if (!out) {
      std::cerr << "kestrel-agent: cannot write report " << report_path << "\n";
      return 1;
    }
  }
  return mission_failed ? 3 : 0;
}
