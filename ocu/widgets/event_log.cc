#include "ocu/widgets/event_log.h"

#include <QDateTime>
#include <QVBoxLayout>

#include "shared/protocol/messages.h"

namespace kestrel::ocu::widgets {
namespace {

constexpr int kTextRole = Qt::UserRole + 1;

QColor SeverityColor(int severity) {
  switch (static_cast<protocol::Severity>(severity)) {
    case protocol::Severity::kDebug:
      return QColor(0x75, 0x75, 0x75);
    case protocol::Severity::kInfo:
      return QColor();
    case protocol::Severity::kWarning:
      return QColor(0xe6, 0x51, 0x00);
    case protocol::Severity::kError:
      return QColor(0xc6, 0x28, 0x28);
    case protocol::Severity::kCritical:
      return QColor(0xd5, 0x00, 0x00);
  }
  return QColor();
}

}  // namespace

EventLog::EventLog(QWidget* parent) : QWidget(parent), list_(new QListWidget(this)) {
  // No focus: the teleop keys (arrows, Space) must reach the window, not scroll the list.
  list_->setFocusPolicy(Qt::NoFocus);
  list_->setWordWrap(true);
  list_->setResizeMode(QListView::Adjust);  // re-wrap the lines when the panel is resized
  list_->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  list_->setTextElideMode(Qt::ElideNone);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(list_);
}

QString EventLog::text(int i) const {
  const QListWidgetItem* item = list_->item(i);
  return item ? item->data(kTextRole).toString() : QString();
}

void EventLog::addEntry(int severity, const QString& text) {
  const QString stamp = QDateTime::currentDateTime().toString(QStringLiteral("HH:mm:ss"));
  const QString level =
      QString::fromUtf8(protocol::IsValid(static_cast<protocol::Severity>(severity))
                            ? protocol::ToString(static_cast<protocol::Severity>(severity))
                            : "?");
  if (list_->count() > 0 && text == last_text_ && severity == last_severity_) {
    ++repeats_;
    QListWidgetItem* item = list_->item(list_->count() - 1);
    item->setText(QStringLiteral("%1 [%2] %3 (x%4)").arg(stamp, level, text).arg(repeats_ + 1));
    item->setToolTip(item->text());
    return;
  }
  last_text_ = text;
  last_severity_ = severity;
  repeats_ = 0;
  auto* item = new QListWidgetItem(QStringLiteral("%1 [%2] %3").arg(stamp, level, text));
  item->setData(kTextRole, text);
  item->setToolTip(item->text());
  const QColor color = SeverityColor(severity);
  if (color.isValid()) item->setForeground(color);
  if (severity >= static_cast<int>(protocol::Severity::kError)) {
    QFont bold = item->font();
    bold.setBold(true);
    item->setFont(bold);
  }
  list_->addItem(item);
  while (list_->count() > kMaxEntries) delete list_->takeItem(0);
  list_->scrollToBottom();
}

}  // namespace kestrel::ocu::widgets
