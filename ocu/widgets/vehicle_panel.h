#pragma once
// A form of the vehicle's state: position, velocity, yaw, altitude, mode, battery and the
// localization's health, bound to a VehicleStateModel.

#include <QLabel>
#include <QWidget>

#include "ocu/model/vehicle_state_model.h"

namespace kestrel::ocu::widgets {

class VehiclePanel : public QWidget {
  Q_OBJECT

 public:
  // Shows model's state and follows its changes; model must outlive the panel.
  explicit VehiclePanel(model::VehicleStateModel* model, QWidget* parent = nullptr);

  // The text of the mode field, for tests.
  QString modeText() const { return mode_->text(); }
  // The text of the localization field, for tests.
  QString localizationText() const { return localization_->text(); }

 private:
  void Refresh();
  void RefreshLocalization();

  model::VehicleStateModel* const model_;
  QLabel* position_;
  QLabel* velocity_;
  QLabel* yaw_;
  QLabel* altitude_;
  QLabel* mode_;
  QLabel* battery_;
  QLabel* localization_;
};

}  // namespace kestrel::ocu::widgets
