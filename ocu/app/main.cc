// kestrel-ocu: the operator control unit. With --headless it runs a mission file without any
// window; otherwise it opens the main window, connected directly when --key is given.

#include <QVTKOpenGLNativeWidget.h>

#include <QApplication>
#include <QCoreApplication>
#include <QSurfaceFormat>
#include <QTimer>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "ocu/app/command_line.h"
#include "ocu/app/connection.h"
#include "ocu/app/headless_mission.h"
#include "ocu/app/main_window.h"
#include "ocu/model/link_client.h"

namespace {

using kestrel::ocu::app::CommandLine;

// Prints the usage or the argument error; returns the exit code, or -1 to go on.
int CheckArguments(const CommandLine& cl) {
  if (cl.help) {
    std::printf("%s", qPrintable(kestrel::ocu::app::UsageText()));
    return 0;
  }
  if (!cl.error.isEmpty()) {
    std::fprintf(stderr, "kestrel-ocu: %s\n%s", qPrintable(cl.error),
                 qPrintable(kestrel::ocu::app::UsageText()));
    return kestrel::ocu::app::kExitBadInput;
  }
  return -1;
}

int RunGui(int argc, char** argv) {
  // Before QApplication, which aborts without a display: --help and a helpful message must not.
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::printf("%s", qPrintable(kestrel::ocu::app::UsageText()));
      return 0;
    }
  }
  if (!std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY") &&
      !std::getenv("QT_QPA_PLATFORM")) {
    std::fprintf(stderr,
                 "kestrel-ocu: no display (DISPLAY is not set); fly a mission without a window "
                 "with --headless --mission FILE\n");
    return kestrel::ocu::app::kExitBadInput;
  }
  // VTK's OpenGL widget (the 3D map) needs its surface format before the application exists.
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  QApplication::setApplicationName(QStringLiteral("kestrel-ocu"));
  const CommandLine cl = kestrel::ocu::app::ParseCommandLine(QCoreApplication::arguments());
  if (const int code = CheckArguments(cl); code >= 0) return code;

  kestrel::ocu::model::LinkClient link;
  link.SetAutoTakeControl(!cl.connection.watch_only);
  kestrel::ocu::app::MainWindow window(&link, cl.connection);
  window.show();
  QString error;
  if (!cl.connection.key_path.isEmpty() &&
      !kestrel::ocu::app::ConnectLink(&link, cl.connection, &error)) {
    std::fprintf(stderr, "kestrel-ocu: cannot connect: %s\n", qPrintable(error));
  }
  if (!link.link()) {
    // After the event loop starts, so that the dialog opens over a visible window.
    QTimer::singleShot(0, &window, &kestrel::ocu::app::MainWindow::showConnectDialog);
  }
  return QApplication::exec();
}

int RunHeadless(int argc, char** argv) {
  // No QApplication: nothing here may construct a widget, and no display is needed.
  QCoreApplication app(argc, argv);
  QCoreApplication::setApplicationName(QStringLiteral("kestrel-ocu"));
  const CommandLine cl = kestrel::ocu::app::ParseCommandLine(QCoreApplication::arguments());
  if (const int code = CheckArguments(cl); code >= 0) return code;
  return kestrel::ocu::app::RunHeadlessMission(cl);
}

}  // namespace

int main(int argc, char** argv) {
  return kestrel::ocu::app::WantsHeadless(argc, argv) ? RunHeadless(argc, argv)
                                                      : RunGui(argc, argv);
}
