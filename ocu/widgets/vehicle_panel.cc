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

// A level's elevation, or "?" while none is known there.
QString Level(double elevation_m) {
  return std::isfinite(elevation_m) ? QString::number(elevation_m, 'f', 2) : QStringLiteral("?");
}

}  // namespace

VehiclePanel::VehiclePanel(model::VehicleStateModel* model, model::LinkClient* link,
                           QWidget* parent)
    : QWidget(parent), model_(model), link_(link) {
  auto* box = new QGroupBox(tr("Vehicle"), this);
  auto* form = new QFormLayout(box);
  position_ = ValueLabel(box);
  velocity_ = ValueLabel(box);
  attitude_ = ValueLabel(box);
  altitude_ = ValueLabel(box);
  mode_ = ValueLabel(box);
  battery_ = ValueLabel(box);
  localization_ = ValueLabel(box);
  localization_->setWordWrap(true);
  form->addRow(tr("Position (m)"), position_);
  form->addRow(tr("Velocity (m/s)"), velocity_);
  form->addRow(tr("Roll, pitch, yaw (deg)"), attitude_);
  form->addRow(tr("Altitude (m)"), altitude_);
  form->addRow(tr("Mode"), mode_);
  form->addRow(tr("Battery"), battery_);
  form->addRow(tr("Localization"), localization_);
  if (link_ != nullptr) {
    link_label_ = ValueLabel(box);
    form->addRow(tr("Link"), link_label_);
    for (auto signal : {&model::LinkClient::rttMsChanged, &model::LinkClient::lossPercentChanged,
                        &model::LinkClient::rxBytesPerSecondChanged})
      connect(link_, signal, this, &VehiclePanel::RefreshLink);
    connect(link_, &model::LinkClient::linkStateChanged, this, &VehiclePanel::RefreshLink);
    RefreshLink();
  }
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(box);
  connect(model_, &model::VehicleStateModel::stateChanged, this, &VehiclePanel::Refresh);
  connect(model_, &model::VehicleStateModel::localizationChanged, this,
          &VehiclePanel::RefreshLocalization);
  Refresh();
  RefreshLocalization();
}

void VehiclePanel::RefreshAltitude() {
  if (!model_->valid()) {
    altitude_->setText(QStringLiteral("-"));
    return;
  }
  // Above the ground below; the levels are world elevations from the altitude map.
  altitude_->setText(QStringLiteral("%1  (z %2; ground %3, ceiling %4)")
                         .arg(model_->altitudeM(), 0, 'f', 2)
                         .arg(model_->zM(), 0, 'f', 2)
                         .arg(Level(model_->groundLevelM()))
                         .arg(Level(model_->ceilingLevelM())));
}

void VehiclePanel::RefreshLink() {
  if (link_label_ == nullptr) return;
  const double loss = link_->lossPercent();
  link_label_->setText(QStringLiteral("%1  %2 ms  %3 % lost  %4 kB/s")
                           .arg(link_->linkStateText())
                           .arg(link_->rttMs(), 0, 'f', 0)
                           .arg(loss, 0, 'f', 0)
                           .arg(link_->rxBytesPerSecond() / 1000.0, 0, 'f', 0));
  // The walls drop the WiFi: a lossy or lost link stands out here too.
  const bool lost = link_->linkState() == model::LinkClient::State::Lost;
  link_label_->setStyleSheet(lost           ? QStringLiteral("color: white; background: #c62828;")
                             : loss >= 10.0 ? QStringLiteral("background: #f9a825;")
                                            : QString());
}

void VehiclePanel::RefreshLocalization() {
  RefreshAltitude();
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
    for (QLabel* l : {position_, velocity_, attitude_, altitude_, mode_, battery_})
      l->setText(QStringLiteral("-"));
    return;
  }
  position_->setText(Vector(model_->xM(), model_->yM(), model_->zM(), 2));
  velocity_->setText(Vector(model_->vxMps(), model_->vyMps(), model_->vzMps(), 2));
  // Degrees only here, at the operator's edge.
  constexpr double kDeg = 180.0 / M_PI;
  attitude_->setText(
      Vector(model_->rollRad() * kDeg, model_->pitchRad() * kDeg, model_->yawRad() * kDeg, 1));
  RefreshAltitude();
  mode_->setText(model_->mode());
  battery_->setText(QStringLiteral("%1 V  %2 %")
                        .arg(model_->batteryVolts(), 0, 'f', 1)
                        .arg(model_->batteryPercent(), 0, 'f', 0));
  battery_->setStyleSheet(model_->batteryPercent() < kLowBatteryPercent
                              ? QStringLiteral("color: white; background: #c62828;")
                              : QString());
}

}  // namespace kestrel::ocu::widgets
