#include "ocu/app/command_line.h"

#include <cstring>

namespace kestrel::ocu::app {

QString UsageText() {
  return QStringLiteral(
             "usage: kestrel-ocu [--host H] [--port P] [--key FILE] [--watch]\n"
             "       kestrel-ocu --headless --mission FILE [--host H] [--port P] --key FILE\n"
             "  --host H        agent address (default %1)\n"
             "  --port P        agent UDP port (default %2)\n"
             "  --key FILE      pre-shared key file; without it the GUI asks in a dialog\n"
             "  --watch         watch only: do not ask for the control lease on connecting\n"
             "  --headless      no window: run --mission through the link and exit\n"
             "  --mission FILE  mission YAML (see resources/missions/demo.yaml)\n")
      .arg(QLatin1String(kDefaultHost))
      .arg(kDefaultPort);
}

bool WantsHeadless(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--headless") == 0) return true;
  }
  return false;
}

CommandLine ParseCommandLine(const QStringList& arguments) {
  CommandLine cl;
  auto value = [&](int* i, const QString& name) -> QString {
    if (*i + 1 >= arguments.size()) {
      cl.error = QStringLiteral("%1 needs a value").arg(name);
      return QString();
    }
    return arguments[++*i];
  };
  for (int i = 1; i < arguments.size() && cl.error.isEmpty(); ++i) {
    const QString& a = arguments[i];
    if (a == QLatin1String("--host")) {
      cl.connection.host = value(&i, a);
    } else if (a == QLatin1String("--port")) {
      const QString v = value(&i, a);
      bool ok = false;
      const uint port = v.toUInt(&ok);
      if (cl.error.isEmpty() && (!ok || port == 0 || port > 65535)) {
        cl.error = QStringLiteral("--port must be a number from 1 to 65535, got '%1'").arg(v);
      }
      cl.connection.port = static_cast<uint16_t>(port);
    } else if (a == QLatin1String("--key")) {
      cl.connection.key_path = value(&i, a);
    } else if (a == QLatin1String("--mission")) {
      cl.mission_path = value(&i, a);
    } else if (a == QLatin1String("--headless")) {
      cl.headless = true;
    } else if (a == QLatin1String("--watch")) {
      cl.connection.watch_only = true;
    } else if (a == QLatin1String("--help") || a == QLatin1String("-h")) {
      cl.help = true;
    } else {
      cl.error = QStringLiteral("unknown argument '%1'").arg(a);
    }
  }
  if (cl.error.isEmpty() && cl.headless && cl.mission_path.isEmpty()) {
    cl.error = QStringLiteral("--headless needs --mission FILE");
  }
  if (cl.error.isEmpty() && cl.headless && cl.connection.key_path.isEmpty()) {
    cl.error = QStringLiteral("--headless needs --key FILE (there is no dialog to ask for it)");
  }
  if (cl.error.isEmpty() && !cl.headless && !cl.mission_path.isEmpty()) {
    cl.error = QStringLiteral("--mission only runs with --headless");
  }
  return cl;
}

}  // namespace kestrel::ocu::app
