#pragma once
// The vehicle's state as the widgets show it, from the latest telemetry. Links Qt Core only.

#include <QObject>
#include <QString>
#include <utility>

#include "shared/protocol/messages.h"

namespace kestrel::ocu::model {

class LinkClient;

class VehicleStateModel : public QObject {
  Q_OBJECT
  Q_PROPERTY(bool valid READ valid NOTIFY stateChanged)
  Q_PROPERTY(double xM READ xM NOTIFY stateChanged)
  Q_PROPERTY(double yM READ yM NOTIFY stateChanged)
  Q_PROPERTY(double zM READ zM NOTIFY stateChanged)
  Q_PROPERTY(double vxMps READ vxMps NOTIFY stateChanged)
  Q_PROPERTY(double vyMps READ vyMps NOTIFY stateChanged)
  Q_PROPERTY(double vzMps READ vzMps NOTIFY stateChanged)
  Q_PROPERTY(double yawRad READ yawRad NOTIFY stateChanged)
  Q_PROPERTY(double altitudeM READ altitudeM NOTIFY stateChanged)
  Q_PROPERTY(QString mode READ mode NOTIFY stateChanged)
  Q_PROPERTY(double batteryVolts READ batteryVolts NOTIFY stateChanged)
  Q_PROPERTY(double batteryPercent READ batteryPercent NOTIFY stateChanged)
  Q_PROPERTY(QString localizationState READ localizationState NOTIFY localizationChanged)
  Q_PROPERTY(QString localizationReason READ localizationReason NOTIFY localizationChanged)

 public:
  // Creates a model that follows link's telemetry (or, with nullptr, only setTelemetry()).
  explicit VehicleStateModel(LinkClient* link = nullptr, QObject* parent = nullptr);

  // False until the first telemetry arrived.
  bool valid() const { return valid_; }
  // World-frame position (m), velocity (m/s) and yaw (rad, counter-clockwise from +x).
  double xM() const { return t_.position_m[0]; }
  double yM() const { return t_.position_m[1]; }
  double zM() const { return t_.position_m[2]; }
  double vxMps() const { return t_.velocity_mps[0]; }
  double vyMps() const { return t_.velocity_mps[1]; }
  double vzMps() const { return t_.velocity_mps[2]; }
  double yawRad() const { return t_.attitude_rad[2]; }
  double rollRad() const { return t_.attitude_rad[0]; }
  double pitchRad() const { return t_.attitude_rad[1]; }
  // Height above the ground below the vehicle, in metres.
  double altitudeM() const { return t_.altitude_m; }
  // The flight mode's name ("hold", "velocity", ...), "unknown" before telemetry.
  QString mode() const;
  // Battery voltage and charge.
  double batteryVolts() const { return t_.battery_v; }
  double batteryPercent() const { return t_.battery_percent; }

  // The localization's state ("ok", "degraded", "lost"; "unknown" before its first status), why
  // when not ok, and its one-sigma uncertainties.
  QString localizationState() const;
  QString localizationReason() const { return QString::fromStdString(l_.reason); }
  bool localizationValid() const { return localization_valid_; }
  double positionSigmaM() const { return l_.position_sigma_m; }
  double yawSigmaRad() const { return l_.yaw_sigma_rad; }
  double altitudeSigmaM() const { return l_.altitude_sigma_m; }
  // World elevations of the ground level below and the ceiling level above the vehicle in the
  // altitude map; NaN while none is known there (or no status came).
  double groundLevelM() const { return localization_valid_ ? l_.ground_level_m : NAN; }
  double ceilingLevelM() const { return localization_valid_ ? l_.ceiling_level_m : NAN; }

  // Returns the world-frame velocity rotated into the vehicle's frame: {forward, left} in m/s.
  std::pair<double, double> BodyVelocityMps() const;

 public Q_SLOTS:
  // Replaces the state with telemetry.
  void setTelemetry(const kestrel::protocol::Telemetry& telemetry);
  // Replaces the localization status.
  void setLocalization(const kestrel::protocol::LocalizationStatus& status);

 Q_SIGNALS:
  void stateChanged();
  void localizationChanged();

 private:
  bool valid_ = false;
  protocol::Telemetry t_;
  bool localization_valid_ = false;
  protocol::LocalizationStatus l_;
};

}  // namespace kestrel::ocu::model
