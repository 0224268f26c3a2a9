#pragma once
// The alarm banner, part of the window's layout (never a dialog, so no dialog can hide it): the
// most urgent alarm in its severity's colour with an Acknowledge button and the number of others,
// and on demand the list of every alarm.

#include <QColor>
#include <QFrame>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>

#include "ocu/model/alarm_model.h"

namespace kestrel::ocu::widgets {

class AlarmBanner : public QFrame {
  Q_OBJECT

 public:
  static constexpr QRgb kDangerColor = qRgb(0xc6, 0x28, 0x28);
  static constexpr QRgb kWarningColor = qRgb(0xff, 0x8f, 0x00);
  static constexpr QRgb kInfoColor = qRgb(0x15, 0x65, 0xc0);
  static constexpr QRgb kClearedColor = qRgb(0x54, 0x6e, 0x7a);  // the condition ended
  static constexpr QRgb kNoAlarmColor = qRgb(0x26, 0x32, 0x38);

  // Shows model's alarms and follows its changes; model must outlive this widget.
  explicit AlarmBanner(model::AlarmModel* model, QWidget* parent = nullptr);

  // Returns the banner colour for an alarm: its severity's, or kClearedColor once cleared.
  static QColor ColorFor(const model::Alarm& alarm);

  // The shown alarm's text ("No alarms" without one), for tests.
  QString text() const { return text_->text(); }
  // The "+N more" label's text, empty when the shown alarm is the only one.
  QString othersText() const { return others_->text(); }
  // The banner's current background colour.
  QColor backgroundColor() const { return palette().color(QPalette::Window); }
  // The id of the shown alarm, 0 without one.
  int shownAlarmId() const { return shown_id_; }
  QPushButton* acknowledgeButton() const { return acknowledge_; }
  QPushButton* listButton() const { return list_button_; }
  QListWidget* list() const { return list_; }

 public Q_SLOTS:
  // Shows or hides the list of every alarm under the banner.
  void setListVisible(bool visible);

 private:
  void Refresh();

  model::AlarmModel* const model_;
  QLabel* text_;
  QLabel* others_;
  QPushButton* acknowledge_;
  QPushButton* list_button_;
  QWidget* list_panel_;
  QListWidget* list_;
  QPushButton* acknowledge_all_;
  int shown_id_ = 0;
};

}  // namespace kestrel::ocu::widgets
