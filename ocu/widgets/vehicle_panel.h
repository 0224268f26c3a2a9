#pragma once
// A form of the vehicle's state: position, velocity, attitude, altitude with the ground and
// ceiling levels around it, mode, battery, the localization's health and the link's quality,
// bound to a VehicleStateModel and the LinkClient.

#include <QLabel>
#include <QWidget>

#include "ocu/model/link_client.h"
#include "ocu/model/vehicle_state_model.h"

namespace kestrel::ocu::widgets {

class VehiclePanel : public QWidget {
  Q_OBJECT

 public:
  // Shows model's state and link's quality (link may be null: no link row) and follows their
  // changes; both must outlive the panel.
  explicit VehiclePanel(model::VehicleStateModel* model, model::LinkClient* link = nullptr,
                        QWidget* parent = nullptr);

  // The text of the mode field, for tests.
  QString modeText() const { return mode_->text(); }
  // The text of the localization field, for tests.
  QString localizationText() const { return localization_->text(); }
  // The texts of the attitude, altitude and link fields, for tests.
  QString attitudeText() const { return attitude_->text(); }
  QString altitudeText() const { return altitude_->text(); }
  QString linkText() const { return link_label_ ? link_label_->text() : QString(); }

 private:
  void Refresh();
  void RefreshLocalization();
  void RefreshAltitude();
  void RefreshLink();

  model::VehicleStateModel* const model_;
  model::LinkClient* const link_;
  QLabel* position_;
  QLabel* velocity_;
  QLabel* attitude_;
  QLabel* altitude_;
  QLabel* mode_;
  QLabel* battery_;
  QLabel* localization_;
  QLabel* link_label_ = nullptr;
};

}  // namespace kestrel::ocu::widgets
