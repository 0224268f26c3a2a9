#pragma once
// The OCU's command line: `kestrel-ocu [--host H] [--port P] [--key FILE] [--headless --mission
// FILE]`.

#include <QString>
#include <QStringList>

#include "ocu/app/connection.h"

namespace kestrel::ocu::app {

struct CommandLine {
  ConnectionSettings connection;
  bool headless = false;
  QString mission_path;
  bool help = false;
  QString error;  // non-empty when the arguments are unusable
};

// Parses arguments (arguments[0] is the program); sets error instead of exiting.
CommandLine ParseCommandLine(const QStringList& arguments);

// Returns the --help text.
QString UsageText();

// True when arguments ask for --headless, which decides the kind of application to construct
// before the full parse.
bool WantsHeadless(int argc, char** argv);

}  // namespace kestrel::ocu::app
