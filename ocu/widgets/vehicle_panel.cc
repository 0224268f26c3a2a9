#include "ocu/widgets/vehicle_panel.h"

#include <QFont>
#include <QFontDatabase>
#include <QFormLayout>
#include <QGroupBox>
#include <QVBoxLayout>
#include <cmath>

namespace kestrel::ocu::widgets {
namespace {

constexpr double kLowBatteryPercent = 20.0;

QLabel* ValueLabel(QWidget* parent) {
  auto* label = new QLabel(QStringLiteral("-"), parent);
  // Fixed-width digits, so the numbers do not jitter sideways at 20 Hz.
  label->setFont(QFontDatabase::systemFont(QFontDatabase::FixedFont));
  label->setTextInteractionFlags(Qt::TextSelectableByMouse);
  return label;
}

QString Vector(double x, double y, double z, int decimals) {
  return QStringLiteral("%1  %2  %3")
      .arg(x, 6, 'f', decimals)
      .arg(y, 6, 'f', decimals)
      .arg(z, 6, 'f', decimals);
}

}  // namespace

VehiclePanel::VehiclePanel(model::VehicleStateModel* model, QWidget* parent)
    : QWidget(parent), model_(model) {
  auto* box = new QGroupBox(tr("Vehicle"), this);
  auto* form = new QFormLayout(box);
  position_ = ValueLabel(box);
  velocity_ = ValueLabel(box);
  yaw_ = ValueLabel(box);
  altitude_ = ValueLabel(box);
  mode_ = ValueLabel(box);
  battery_ = ValueLabel(box);
  localization_ = ValueLabel(box);
  localization_->setWordWrap(true);
  form->addRow(tr("Position (m)"), position_);
  form->addRow(tr("Velocity (m/s)"), velocity_);
  form->addRow(tr("Yaw (deg)"), yaw_);
  form->addRow(tr("Altitude (m)"), altitude_);
  form->addRow(tr("Mode"), mode_);
  form->addRow(tr("Battery"), battery_);
  form->addRow(tr("Localization"), localization_);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(box);
  connect(model_, &model::VehicleStateModel::stateChanged, this, &VehiclePanel::Refresh);
  connect(model_, &model::VehicleStateModel::localizationChanged, this,
          &VehiclePanel::RefreshLocalization);
  Refresh();
  RefreshLocalization();
}

void VehiclePanel::RefreshLocalization() {
  if (!model_->localizationValid()) {
    localization_->setText(QStringLiteral("-"));
    localization_->setStyleSheet(QString());
    return;
  }
  const QString state = model_->localizationState();
  QString text = QStringLiteral("%1  ±%2 m  ±%3°  z ±%4 m")
                     .arg(state)
                     .arg(model_->positionSigmaM(), 0, 'f', 2)
                     .arg(model_->yawSigmaRad() * 180.0 / M_PI, 0, 'f', 1)
                     .arg(model_->altitudeSigmaM(), 0, 'f', 2);
  if (!model_->localizationReason().isEmpty())
    text += QStringLiteral("\n") + model_->localizationReason();
  localization_->setText(text);
  // Never a silent jump: a degraded or lost estimate stands out.
  localization_->setStyleSheet(
      state == QLatin1String("lost")       ? QStringLiteral("color: white; background: #c62828;")
      : state == QLatin1String("degraded") ? QStringLiteral("background: #f9a825;")
                                           : QString());
}

void VehiclePanel::Refresh() {
  if (!model_->valid()) {
    for (QLabel* l : {position_, velocity_, yaw_, altitude_, mode_, battery_})
      l->setText(QStringLiteral("-"));
    return;
  }
  position_->setText(Vector(model_->xM(), model_->yM(), model_->zM(), 2));
  velocity_->setText(Vector(model_->vxMps(), model_->vyMps(), model_->vzMps(), 2));
  // Degrees only here, at the operator's edge.
  yaw_->setText(QString::number(model_->yawRad() * 180.0 / M_PI, 'f', 1));
  altitude_->setText(QString::number(model_->altitudeM(), 'f', 2));
  mode_->setText(model_->mode());
  battery_->setText(QStringLiteral("%1 V  %2 %")
                        .arg(model_->batteryVolts(), 0, 'f', 1)
                        .arg(model_->batteryPercent(), 0, 'f', 0));
  battery_->setStyleSheet(model_->batteryPercent() < kLowBatteryPercent
                              ? QStringLiteral("color: white; background: #c62828;")
                              : QString());
}

}  // namespace kestrel::ocu::widgets
