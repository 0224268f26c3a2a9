#include "ocu/widgets/alarm_banner.h"

#include <QHBoxLayout>
#include <QVBoxLayout>

namespace kestrel::ocu::widgets {
namespace {

QString SeverityName(model::AlarmSeverity severity) {
  switch (severity) {
    case model::AlarmSeverity::kDanger:
      return QStringLiteral("DANGER");
    case model::AlarmSeverity::kWarning:
      return QStringLiteral("WARNING");
    case model::AlarmSeverity::kInfo:
      break;
  }
  return QStringLiteral("INFO");
}

QString StatusName(const model::Alarm& alarm) {
  if (!alarm.active) return QStringLiteral("cleared");
  return alarm.acknowledged ? QStringLiteral("acknowledged") : QStringLiteral("active");
}

// Dark text on the light warning amber, light text on the rest.
QColor TextColorOn(const QColor& background) {
  return background.lightness() > 140 ? QColor(Qt::black) : QColor(Qt::white);
}

}  // namespace

AlarmBanner::AlarmBanner(model::AlarmModel* model, QWidget* parent)
    : QFrame(parent), model_(model) {
  setAutoFillBackground(true);
  setFrameShape(QFrame::StyledPanel);
  text_ = new QLabel(this);
  QFont bold = text_->font();
  bold.setBold(true);
  bold.setPointSizeF(bold.pointSizeF() * 1.3);
  text_->setFont(bold);
  text_->setWordWrap(true);
  others_ = new QLabel(this);
  acknowledge_ = new QPushButton(QStringLiteral("Acknowledge"), this);
  list_button_ = new QPushButton(QStringLiteral("All alarms"), this);
  list_button_->setCheckable(true);

  list_panel_ = new QWidget(this);
  list_ = new QListWidget(list_panel_);
  acknowledge_all_ = new QPushButton(QStringLiteral("Acknowledge all"), list_panel_);
  auto* panel_layout = new QVBoxLayout(list_panel_);
  panel_layout->setContentsMargins(0, 0, 0, 0);
  panel_layout->addWidget(list_);
  panel_layout->addWidget(acknowledge_all_, 0, Qt::AlignRight);
  list_panel_->setVisible(false);

  auto* row = new QHBoxLayout;
  row->addWidget(text_, 1);
  row->addWidget(others_);
  row->addWidget(list_button_);
  row->addWidget(acknowledge_);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(8, 6, 8, 6);
  layout->addLayout(row);
  layout->addWidget(list_panel_);

  connect(acknowledge_, &QPushButton::clicked, this, [this] {
    if (shown_id_ != 0) model_->Acknowledge(shown_id_);
  });
  connect(acknowledge_all_, &QPushButton::clicked, this, [this] { model_->AcknowledgeAll(); });
  connect(list_button_, &QPushButton::toggled, this, &AlarmBanner::setListVisible);
  connect(model_, &model::AlarmModel::alarmsChanged, this, &AlarmBanner::Refresh);
  Refresh();
}

QColor AlarmBanner::ColorFor(const model::Alarm& alarm) {
  if (!alarm.active) return QColor(kClearedColor);
  switch (alarm.severity) {
    case model::AlarmSeverity::kDanger:
      return QColor(kDangerColor);
    case model::AlarmSeverity::kWarning:
      return QColor(kWarningColor);
    case model::AlarmSeverity::kInfo:
      break;
  }
  return QColor(kInfoColor);
}

void AlarmBanner::setListVisible(bool visible) {
  list_panel_->setVisible(visible);
  if (list_button_->isChecked() != visible) list_button_->setChecked(visible);
}

void AlarmBanner::Refresh() {
  const std::vector<model::Alarm> alarms = model_->Alarms();
  QColor background(kNoAlarmColor);
  if (alarms.empty()) {
    shown_id_ = 0;
    text_->setText(QStringLiteral("No alarms"));
    others_->clear();
  } else {
    const model::Alarm& top = alarms.front();
    shown_id_ = top.id;
    background = ColorFor(top);
    QString text = top.text;
    if (!top.active) text = QStringLiteral("Cleared: ") + text;
    if (top.active && top.acknowledged) text += QStringLiteral(" (acknowledged)");
    text_->setText(text);
    others_->setText(alarms.size() > 1 ? QStringLiteral("+%1 more").arg(alarms.size() - 1)
                                       : QString());
  }
  const model::Alarm* top = alarms.empty() ? nullptr : &alarms.front();
  acknowledge_->setEnabled(top && !(top->active && top->acknowledged));

  QPalette pal = palette();
  pal.setColor(QPalette::Window, background);
  pal.setColor(QPalette::WindowText, TextColorOn(background));
  setPalette(pal);

  list_->clear();
  for (const model::Alarm& alarm : alarms) {
    auto* item =
        new QListWidgetItem(QStringLiteral("[%1] %2 - %3")
                                .arg(SeverityName(alarm.severity), alarm.text, StatusName(alarm)),
                            list_);
    item->setBackground(ColorFor(alarm));
    item->setForeground(TextColorOn(ColorFor(alarm)));
  }
  list_button_->setText(QStringLiteral("All alarms (%1)").arg(alarms.size()));
  acknowledge_all_->setEnabled(!alarms.empty());
}

}  // namespace kestrel::ocu::widgets
