#pragma once
// Asks the operator where the agent is and which key file to use; OK only closes the dialog when
// the host parses and the key file loads, otherwise it says what is wrong.

#include <QDialog>
#include <QLabel>
#include <QCheckBox>
#include <QLineEdit>
#include <QSpinBox>

#include "ocu/app/connection.h"

namespace kestrel::ocu::app {

class ConnectDialog : public QDialog {
  Q_OBJECT

 public:
  // Opens with the fields filled from initial.
  explicit ConnectDialog(const ConnectionSettings& initial, QWidget* parent = nullptr);

  // The settings as entered.
  ConnectionSettings settings() const;

  // Shows an error under the fields (for instance when the connection itself failed).
  void ShowError(const QString& error);

 public Q_SLOTS:
  void accept() override;

 private:
  void BrowseKey();

  QLineEdit* host_;
  QSpinBox* port_;
  QLineEdit* key_path_;
  QCheckBox* watch_only_;
  QLabel* error_;
};

}  // namespace kestrel::ocu::app
