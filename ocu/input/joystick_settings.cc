#include "ocu/input/joystick_settings.h"

#include <QRegularExpression>

namespace kestrel::ocu::input {
namespace {

// Checks one stored mapping; returns the first problem, or an empty string.
QString Validate(const JoystickMapping& mapping) {
  for (size_t i = 0; i < mapping.axes.size(); ++i) {
    const AxisCalibration& a = mapping.axes[i];
    const QString axis = QStringLiteral("axis %1: ").arg(i);
    if (a.min_raw < kAxisRawMin || a.max_raw > kAxisRawMax || a.min_raw > a.centre_raw ||
        a.centre_raw > a.max_raw) {
      return axis + QStringLiteral("min %1, centre %2, max %3 are not in order within %4..%5")
                        .arg(a.min_raw)
                        .arg(a.centre_raw)
                        .arg(a.max_raw)
                        .arg(kAxisRawMin)
                        .arg(kAxisRawMax);
    }
    if (!(a.deadband >= 0 && a.deadband <= 0.9)) {
      return axis + QStringLiteral("deadband %1 is not in 0..0.9").arg(a.deadband);
    }
    if (!(a.expo >= 0 && a.expo <= 1)) {
      return axis + QStringLiteral("expo %1 is not in 0..1").arg(a.expo);
    }
  }
  for (int c = 0; c < kJoystickChannelCount; ++c) {
    const int axis = mapping.channel_axis[c];
    if (axis < -1 || axis >= static_cast<int>(mapping.axes.size())) {
      return QStringLiteral("channel %1: axis %2 does not exist")
          .arg(QLatin1String(SettingsKey(static_cast<JoystickChannel>(c))))
          .arg(axis);
    }
  }
  for (int a = 0; a < kJoystickActionCount; ++a) {
    if (mapping.action_button[a] < -1) {
      return QStringLiteral("action %1: button %2 does not exist")
          .arg(QLatin1String(SettingsKey(static_cast<JoystickAction>(a))))
          .arg(mapping.action_button[a]);
    }
  }
  return QString();
}

}  // namespace

QString JoystickSettingsGroup(const QString& guid, const QString& name) {
  // '/' would nest groups and QSettings treats some other characters specially.
  QString safe_name = name;
  safe_name.replace(QRegularExpression(QStringLiteral("[^A-Za-z0-9]+")), QStringLiteral("_"));
  return QStringLiteral("joysticks/%1_%2").arg(guid, safe_name);
}

void SaveJoystickMapping(QSettings& settings, const QString& guid, const QString& name,
                         const JoystickMapping& mapping) {
  const QString group = JoystickSettingsGroup(guid, name);
  settings.remove(group);
  settings.beginGroup(group);
  settings.setValue(QStringLiteral("name"), name);
  settings.beginWriteArray(QStringLiteral("axes"), static_cast<int>(mapping.axes.size()));
  for (size_t i = 0; i < mapping.axes.size(); ++i) {
    const AxisCalibration& a = mapping.axes[i];
    settings.setArrayIndex(static_cast<int>(i));
    settings.setValue(QStringLiteral("centre_raw"), a.centre_raw);
    settings.setValue(QStringLiteral("min_raw"), a.min_raw);
    settings.setValue(QStringLiteral("max_raw"), a.max_raw);
    settings.setValue(QStringLiteral("deadband"), a.deadband);
    settings.setValue(QStringLiteral("reversed"), a.reversed);
    settings.setValue(QStringLiteral("expo"), a.expo);
  }
  settings.endArray();
  settings.beginGroup(QStringLiteral("channels"));
  for (int c = 0; c < kJoystickChannelCount; ++c) {
    settings.setValue(QLatin1String(SettingsKey(static_cast<JoystickChannel>(c))),
                      mapping.channel_axis[c]);
  }
  settings.endGroup();
  settings.beginGroup(QStringLiteral("buttons"));
  for (int a = 0; a < kJoystickActionCount; ++a) {
    settings.setValue(QLatin1String(SettingsKey(static_cast<JoystickAction>(a))),
                      mapping.action_button[a]);
  }
  settings.endGroup();
  settings.endGroup();
}

std::optional<JoystickMapping> LoadJoystickMapping(QSettings& settings, const QString& guid,
                                                   const QString& name, QString* error) {
  if (error) error->clear();
  const QString group = JoystickSettingsGroup(guid, name);
  settings.beginGroup(group);
  if (!settings.contains(QStringLiteral("name"))) {
    settings.endGroup();
    return std::nullopt;
  }
  JoystickMapping mapping;
  bool ok = true;
  // A value that is not a number is an error, not a silent zero.
  auto number = [&](const QString& key, auto fallback) {
    if (!settings.contains(key)) return fallback;
    bool converted = false;
    const QVariant value = settings.value(key);
    decltype(fallback) result;
    if constexpr (std::is_same_v<decltype(fallback), int>) {
      result = value.toInt(&converted);
    } else {
      result = value.toDouble(&converted);
    }
    if (!converted && ok) {
      ok = false;
      if (error) {
        *error = QStringLiteral("%1: %2 = \"%3\" is not a number")
                     .arg(settings.group(), key, value.toString());
      }
    }
    return result;
  };
  const int axis_count = settings.beginReadArray(QStringLiteral("axes"));
  mapping.axes.resize(std::max(axis_count, 0));
  for (int i = 0; i < axis_count; ++i) {
    settings.setArrayIndex(i);
    AxisCalibration& a = mapping.axes[i];
    a.centre_raw = number(QStringLiteral("centre_raw"), a.centre_raw);
    a.min_raw = number(QStringLiteral("min_raw"), a.min_raw);
    a.max_raw = number(QStringLiteral("max_raw"), a.max_raw);
    a.deadband = number(QStringLiteral("deadband"), a.deadband);
    a.reversed = settings.value(QStringLiteral("reversed"), a.reversed).toBool();
    a.expo = number(QStringLiteral("expo"), a.expo);
  }
  settings.endArray();
  settings.beginGroup(QStringLiteral("channels"));
  for (int c = 0; c < kJoystickChannelCount; ++c) {
    mapping.channel_axis[c] =
        number(QLatin1String(SettingsKey(static_cast<JoystickChannel>(c))), -1);
  }
  settings.endGroup();
  settings.beginGroup(QStringLiteral("buttons"));
  for (int a = 0; a < kJoystickActionCount; ++a) {
    mapping.action_button[a] =
        number(QLatin1String(SettingsKey(static_cast<JoystickAction>(a))), -1);
  }
  settings.endGroup();
  settings.endGroup();
  if (!ok) return std::nullopt;
  const QString problem = Validate(mapping);
  if (!problem.isEmpty()) {
    if (error) *error = group + QStringLiteral(": ") + problem;
    return std::nullopt;
  }
  return mapping;
}

}  // namespace kestrel::ocu::input
