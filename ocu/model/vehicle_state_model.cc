#include "ocu/model/vehicle_state_model.h"

#include <cmath>

#include "ocu/model/link_client.h"

namespace kestrel::ocu::model {

VehicleStateModel::VehicleStateModel(LinkClient* link, QObject* parent) : QObject(parent) {
  if (!link) return;
  connect(link, &LinkClient::telemetryChanged, this, [this, link] {
    if (link->telemetry()) setTelemetry(*link->telemetry());
  });
  connect(link, &LinkClient::localizationChanged, this, [this, link] {
    if (link->localization()) setLocalization(*link->localization());
  });
}

QString VehicleStateModel::mode() const {
  return valid_ ? QString::fromUtf8(protocol::ToString(t_.mode)) : QStringLiteral("unknown");
}

QString VehicleStateModel::localizationState() const {
  if (!localization_valid_) return QStringLiteral("unknown");
  switch (l_.state) {
    case protocol::LocalizationState::kOk:
      return QStringLiteral("ok");
    case protocol::LocalizationState::kDegraded:
      return QStringLiteral("degraded");
    case protocol::LocalizationState::kLost:
      return QStringLiteral("lost");
  }
  return QStringLiteral("unknown");
}

void VehicleStateModel::setLocalization(const protocol::LocalizationStatus& status) {
  l_ = status;
  localization_valid_ = true;
  Q_EMIT localizationChanged();
}

std::pair<double, double> VehicleStateModel::BodyVelocityMps() const {
  const double c = std::cos(yawRad()), s = std::sin(yawRad());
  return {c * vxMps() + s * vyMps(), -s * vxMps() + c * vyMps()};
}

void VehicleStateModel::setTelemetry(const protocol::Telemetry& telemetry) {
  t_ = telemetry;
  valid_ = true;
  Q_EMIT stateChanged();
}

}  // namespace kestrel::ocu::model
