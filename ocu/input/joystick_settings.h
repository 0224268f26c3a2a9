#pragma once
// A device's joystick mapping in QSettings, one group per device: "joysticks/<GUID>_<name>", so
// that two models sharing an SDL GUID, or a renamed device, do not share a calibration.

#include <QSettings>
#include <QString>
#include <optional>

#include "ocu/input/joystick_pipeline.h"

namespace kestrel::ocu::input {

// Returns the settings group of the device with SDL GUID guid and name.
QString JoystickSettingsGroup(const QString& guid, const QString& name);

// Writes mapping as the stored mapping of the device guid/name, replacing any earlier one.
void SaveJoystickMapping(QSettings& settings, const QString& guid, const QString& name,
                         const JoystickMapping& mapping);

// Returns the stored mapping of the device guid/name; nullopt when none is stored, or when the
// stored one is invalid, with *error saying which value (error may be nullptr).
std::optional<JoystickMapping> LoadJoystickMapping(QSettings& settings, const QString& guid,
                                                   const QString& name, QString* error);

}  // namespace kestrel::ocu::input
