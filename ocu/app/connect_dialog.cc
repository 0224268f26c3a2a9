#include "ocu/app/connect_dialog.h"

#include <QDialogButtonBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QPushButton>
#include <QVBoxLayout>

namespace kestrel::ocu::app {

ConnectDialog::ConnectDialog(const ConnectionSettings& initial, QWidget* parent) : QDialog(parent) {
  setWindowTitle(tr("Connect to a Kestrel agent"));
  host_ = new QLineEdit(initial.host, this);
  port_ = new QSpinBox(this);
  port_->setRange(1, 65535);
  port_->setValue(initial.port == 0 ? kDefaultPort : initial.port);
  key_path_ = new QLineEdit(initial.key_path, this);
  key_path_->setPlaceholderText(tr("64 hex digits, mode 0600 (kestrel-agent keygen FILE)"));
  auto* browse = new QPushButton(tr("Browse..."), this);
  connect(browse, &QPushButton::clicked, this, &ConnectDialog::BrowseKey);
  auto* key_row = new QHBoxLayout;
  key_row->addWidget(key_path_, 1);
  key_row->addWidget(browse);

  auto* form = new QFormLayout;
  form->addRow(tr("Host"), host_);
  form->addRow(tr("Port"), port_);
  form->addRow(tr("Key file"), key_row);
  watch_only_ = new QCheckBox(tr("Watch only (do not take control)"), this);
  watch_only_->setChecked(initial.watch_only);
  form->addRow(QString(), watch_only_);

  error_ = new QLabel(this);
  error_->setObjectName(QStringLiteral("connectError"));
  error_->setStyleSheet(QStringLiteral("color: #c62828;"));
  error_->setWordWrap(true);
  error_->hide();

  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, this);
  buttons->button(QDialogButtonBox::Ok)->setText(tr("Connect"));
  connect(buttons, &QDialogButtonBox::accepted, this, &ConnectDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, this, &ConnectDialog::reject);

  auto* layout = new QVBoxLayout(this);
  layout->addLayout(form);
  layout->addWidget(error_);
  layout->addWidget(buttons);
  setMinimumWidth(460);
}

ConnectionSettings ConnectDialog::settings() const {
  ConnectionSettings s;
  s.host = host_->text().trimmed();
  s.port = static_cast<uint16_t>(port_->value());
  s.key_path = key_path_->text().trimmed();
  s.watch_only = watch_only_->isChecked();
  return s;
}

void ConnectDialog::ShowError(const QString& error) {
  error_->setText(error);
  error_->setVisible(!error.isEmpty());
}

void ConnectDialog::accept() {
  const QString why = ValidateConnection(settings());
  if (!why.isEmpty()) return ShowError(why);
  QDialog::accept();
}

void ConnectDialog::BrowseKey() {
  const QString path = QFileDialog::getOpenFileName(this, tr("Key file"), key_path_->text());
  if (!path.isEmpty()) key_path_->setText(path);
}

}  // namespace kestrel::ocu::app
