#pragma once
// The operator's log: events from the agent and the OCU's own notices (link lost, command
// refused), newest at the bottom, coloured by severity; identical consecutive lines are folded.

#include <QListWidget>
#include <QWidget>

namespace kestrel::ocu::widgets {

class EventLog : public QWidget {
  Q_OBJECT

 public:
  static constexpr int kMaxEntries = 1000;

  // Creates an empty log.
  explicit EventLog(QWidget* parent = nullptr);

  // Number of lines shown.
  int count() const { return list_->count(); }
  // The text of line i (0 = oldest), without the time stamp.
  QString text(int i) const;

 public Q_SLOTS:
  // Appends an entry; severity is a protocol::Severity value.
  void addEntry(int severity, const QString& text);

 private:
  QListWidget* list_;
  QString last_text_;
  int last_severity_ = -1;
  int repeats_ = 0;
};

}  // namespace kestrel::ocu::widgets
