// The app layer without a display: the command line and the connect dialog's validation.

#include <gtest/gtest.h>

#include <QApplication>
#include <QLabel>
#include <QLineEdit>
#include <QSpinBox>
#include <QTemporaryDir>

#include "ocu/app/command_line.h"
#include "ocu/app/connect_dialog.h"
#include "shared/protocol/key_file.h"

namespace kestrel::ocu::app {
namespace {

CommandLine Parse(const QStringList& args) {
  return ParseCommandLine(QStringList{QStringLiteral("kestrel-ocu")} + args);
}

TEST(CommandLineTest, DefaultsAndDirectConnection) {
  const CommandLine d = Parse({});
  EXPECT_TRUE(d.error.isEmpty());
  EXPECT_EQ(d.connection.host, "127.0.0.1");
  EXPECT_EQ(d.connection.port, 47800);
  EXPECT_TRUE(d.connection.key_path.isEmpty());
  EXPECT_FALSE(d.headless);

  const CommandLine c = Parse({"--host", "10.0.0.7", "--port", "5000", "--key", "/k"});
  EXPECT_TRUE(c.error.isEmpty()) << c.error.toStdString();
  EXPECT_EQ(c.connection.host, "10.0.0.7");
  EXPECT_EQ(c.connection.port, 5000);
  EXPECT_EQ(c.connection.key_path, "/k");
  EXPECT_FALSE(c.connection.watch_only);
  EXPECT_TRUE(Parse({"--key", "/k", "--watch"}).connection.watch_only);

  const CommandLine h = Parse({"--headless", "--mission", "m.yaml", "--key", "/k"});
  EXPECT_TRUE(h.error.isEmpty()) << h.error.toStdString();
  EXPECT_TRUE(h.headless);
  EXPECT_EQ(h.mission_path, "m.yaml");
}

TEST(CommandLineTest, Errors) {
  EXPECT_EQ(Parse({"--port", "0"}).error, "--port must be a number from 1 to 65535, got '0'");
  EXPECT_EQ(Parse({"--port", "99999"}).error,
            "--port must be a number from 1 to 65535, got '99999'");
  EXPECT_EQ(Parse({"--port"}).error, "--port needs a value");
  EXPECT_EQ(Parse({"--frobnicate"}).error, "unknown argument '--frobnicate'");
  EXPECT_EQ(Parse({"--headless", "--key", "/k"}).error, "--headless needs --mission FILE");
  EXPECT_TRUE(
      Parse({"--headless", "--mission", "m"}).error.startsWith("--headless needs --key FILE"));
  EXPECT_EQ(Parse({"--mission", "m"}).error, "--mission only runs with --headless");
  EXPECT_TRUE(Parse({"--help"}).help);
}

TEST(ConnectDialogTest, AcceptsOnlyUsableSettings) {
  QTemporaryDir dir;
  const QString key = dir.filePath(QStringLiteral("link.key"));
  ASSERT_EQ(protocol::CreateKeyFile(key.toStdString()), "");

  ConnectionSettings initial;
  initial.key_path = dir.filePath(QStringLiteral("missing.key"));
  ConnectDialog dialog(initial);
  auto* error = dialog.findChild<QLabel*>(QStringLiteral("connectError"));
  QList<QLineEdit*> edits = dialog.findChildren<QLineEdit*>();
  QLineEdit* host = nullptr;
  QLineEdit* key_path = nullptr;
  for (QLineEdit* e : edits) {
    if (e->text() == "127.0.0.1") host = e;
    if (e->text() == initial.key_path) key_path = e;
  }
  ASSERT_TRUE(host && key_path && error);

  dialog.show();
  dialog.accept();  // the key file does not exist
  EXPECT_TRUE(dialog.isVisible());
  EXPECT_EQ(dialog.result(), QDialog::Rejected);
  EXPECT_TRUE(error->text().startsWith("cannot read key file")) << error->text().toStdString();

  key_path->setText(key);
  host->setText(QStringLiteral("not-an-ip"));
  dialog.accept();
  EXPECT_TRUE(dialog.isVisible());
  EXPECT_EQ(error->text(), "host 'not-an-ip' is not an IPv4 address");

  host->setText(QStringLiteral(" localhost "));
  dialog.accept();
  EXPECT_FALSE(dialog.isVisible());
  EXPECT_EQ(dialog.result(), QDialog::Accepted);
  EXPECT_EQ(dialog.settings().host, "localhost");
  EXPECT_EQ(dialog.settings().key_path, key);
  EXPECT_EQ(dialog.settings().port, 47800);
}

}  // namespace
}  // namespace kestrel::ocu::app

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
