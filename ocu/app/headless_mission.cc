#include "ocu/app/headless_mission.h"

#include <QCoreApplication>
#include <QTimer>
#include <cstdio>

#include "ocu/model/link_client.h"
#include "ocu/model/mission_runner.h"

namespace kestrel::ocu::app {
namespace {

constexpr int kLingerMs = 300;

}  // namespace

int RunHeadlessMission(const CommandLine& command_line) {
  std::string error;
  std::optional<model::Mission> mission =
      model::LoadMissionFile(command_line.mission_path.toStdString(), &error);
  if (!mission) {
    std::fprintf(stderr, "kestrel-ocu: %s\n", error.c_str());
    return kExitBadInput;
  }
  model::LinkClient link;
  QString why;
  if (!ConnectLink(&link, command_line.connection, &why)) {
    std::fprintf(stderr, "kestrel-ocu: cannot connect: %s\n", qPrintable(why));
    return kExitBadInput;
  }
  std::printf("kestrel-ocu: mission %s against %s:%u\n", qPrintable(command_line.mission_path),
              qPrintable(command_line.connection.host), command_line.connection.port);
  model::MissionRunner runner(std::move(*mission), link.link(), [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);  // progress must show while it happens, also through a pipe
  });
  bool exiting = false;
  QObject::connect(&link, &model::LinkClient::polled, &link, [&runner, &exiting](qint64 now_ns) {
    runner.Tick(Time(now_ns));
    if (!runner.finished() || exiting) return;
    exiting = true;
    // A little longer on the link, so the last command (or a failure's hold) is acknowledged.
    QTimer::singleShot(kLingerMs, [code = runner.exit_code()] { QCoreApplication::exit(code); });
  });
  const int code = QCoreApplication::exec();
  // Stop polling first: the runner's acknowledgement callbacks must not run after it is gone.
  link.SetPollingEnabled(false);
  return code;
}

}  // namespace kestrel::ocu::app
