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
  form->addRow(tr("Position (m)"), position_);
  form->addRow(tr("Velocity (m/s)"), velocity_);
  form->addRow(tr("Yaw (deg)"), yaw_);
  form->addRow(tr("Altitude (m)"), altitude_);
  form->addRow(tr("Mode"), mode_);
  form->addRow(tr("Battery"), battery_);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(box);
  connect(model_, &model::VehicleStateModel::stateChanged, this, &VehiclePanel::Refresh);
  Refresh();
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
