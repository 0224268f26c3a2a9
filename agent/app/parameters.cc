#include "agent/app/parameters.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <set>
#include <sstream>

namespace kestrel::agent::app {
namespace {

using protocol::ParamType;

ParamSpec D(std::string name, double def, double min, double max, std::string unit,
            std::string desc, bool in_flight = true) {
  return ParamSpec{std::move(name), ParamType::kDouble, def,      min, max,
                   std::move(unit), std::move(desc),    in_flight};
}
ParamSpec I(std::string name, double def, double min, double max, std::string unit,
            std::string desc, bool in_flight = true) {
  return ParamSpec{std::move(name), ParamType::kInt, def,      min, max,
                   std::move(unit), std::move(desc), in_flight};
}

std::string FormatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void Flatten(const YAML::Node& node, const std::string& prefix,
             std::vector<std::pair<std::string, YAML::Node>>* leaves) {
  for (const auto& kv : node) {
    const std::string key =
        prefix.empty() ? kv.first.as<std::string>() : prefix + "." + kv.first.as<std::string>();
    if (kv.second.IsMap()) {
      Flatten(kv.second, key, leaves);
    } else {
      leaves->emplace_back(key, kv.second);
    }
  }
}

}  // namespace

const std::vector<ParamSpec>& AgentParamSpecs() {
  static const std::vector<ParamSpec> kSpecs = {
      I("link.port", 47800, 0, 65535, "", "UDP port the agent listens on (0: any free port)",
        false),
      I("link.max_datagram_bytes", 1200, 256, 65000, "B",
        "largest datagram sent; bigger messages are fragmented", false),
      D("link.heartbeat_period_s", 0.1, 0.01, 1.0, "s", "period of heartbeats to every OCU", false),
      D("link.degraded_after_s", 0.3, 0.05, 10.0, "s", "silence after which the link is DEGRADED",
        false),
      D("link.lost_after_s", 1.0, 0.1, 30.0, "s",
        "silence after which the link is LOST and the vehicle holds", false),
      D("link.degraded_loss_percent", 20, 1, 100, "%",
        "datagram loss over one second that makes the link DEGRADED", false),
      D("telemetry.rate_hz", 20, 1, 100, "Hz", "rate of Telemetry messages to every OCU", false),
      I("telemetry.scan_decimation", 1, 1, 40, "", "send every Nth laser scan to the OCUs", true),
      D("control.deadman_s", 0.5, 0.1, 5.0, "s",
        "a velocity command older than this expires and the vehicle holds"),
      D("control.max_speed_mps", 1.0, 0.05, 3.0, "m/s",
        "largest horizontal speed the operator may command"),
      D("control.max_climb_mps", 0.5, 0.05, 2.0, "m/s",
        "largest vertical speed the operator may command"),
      D("control.max_yaw_rate_radps", 1.0, 0.05, 3.0, "rad/s",
        "largest yaw rate the operator may command"),
      D("control.takeoff_altitude_m", 1.0, 0.3, 5.0, "m",
        "height above the takeoff surface reached by the takeoff command"),
      D("control.rate_hz", 200, 50, 1000, "Hz",
        "rate of the agent's control loop (the twin's physics runs at its own rate)", false),
      D("control.position_p_per_s", 1.2, 0.1, 5.0, "1/s",
        "position loop: speed toward the target per metre of distance, near it", false),
      D("control.brake_mps2", 1.0, 0.2, 5.0, "m/s²",
        "position loop: the deceleration the approach to a target is shaped for", false),
      D("control.yaw_p_per_s", 1.5, 0.1, 10.0, "1/s",
        "heading loop: yaw rate per radian of heading error", false),
      D("control.velocity_p_rad_per_mps", 0.3, 0.01, 2.0, "rad/(m/s)",
        "velocity loop: tilt per m/s of velocity error", false),
      D("control.velocity_i_rad_per_m", 0.06, 0.0, 2.0, "rad/m",
        "velocity loop: integral gain (absorbs drag and what is left of the pitch bias)", false),
      D("control.max_accel_mps2", 1.5, 0.2, 5.0, "m/s²",
        "the velocity reference changes at most this fast: a stick's step becomes a ramp the "
        "vehicle follows without overshoot",
        false),
      D("control.max_tilt_rad", 0.3, 0.05, 0.6, "rad",
        "largest roll or pitch the velocity loop commands", false),
      D("control.bias_learning_s", 4.0, 0.0, 20.0, "s",
        "hovering time after each takeoff over which the pitch bias is learned (0: not learned)",
        false),
      D("control.goto_tolerance_m", 0.10, 0.02, 2.0, "m",
        "a go-to ends within this distance of its target"),
      D("control.return_speed_mps", 0.5, 0.1, 2.0, "m/s",
        "speed back along the flown path when returning to the takeoff point"),
      I("collision.mode", 1, 0, 1, "",
        "collision avoidance: 0 ALARM (the operator is warned), 1 AVOID (the agent also pushes "
        "away from obstacles)"),
      I("collision.sectors", 6, 1, 32, "",
        "sectors the laser's span is split into (the paper: six of 45°)", false),
      D("collision.ttc_max_s", 3.0, 0.5, 20.0, "s",
        "time to collision under which a sector alarms (the paper's TTC_max)"),
      D("collision.thrust_od_mps", 0.5, 0.0, 2.0, "m/s",
        "largest push away from one sector in AVOID mode (the paper's Thrust_OD)"),
      D("collision.d_min_m", 0.5, 0.1, 3.0, "m",
        "the hull never gets closer than this to an obstacle: the speed toward it is limited to "
        "stop in time"),
      D("collision.hull_margin_m", 0.08, 0.0, 0.5, "m",
        "added around the hull by the distance limit: the hull's corners rise and fall as it tilts "
        "to brake, beside the laser's plane"),
      D("collision.braking_decel_mps2", 1.5, 0.3, 5.0, "m/s²",
        "the deceleration the distance limit counts on"),
      D("collision.response_time_s", 0.3, 0.0, 2.0, "s",
        "control and vehicle response added to the scan's age by the distance limit"),
      D("collision.obstacle_headway_s", 1.0, 0.0, 5.0, "s",
        "an obstacle coming at the vehicle is kept this many seconds of its speed beyond d_min"),
      D("collision.blind_max_speed_mps", 0.3, 0.0, 1.0, "m/s",
        "largest speed toward the laser's blind cone behind (0: blocked; backing off from an "
        "obstacle in front may always go faster)"),
      D("failsafe.link_hold_after_s", 0.75, 0.1, 10.0, "s",
        "silence of the controlling OCU after which the vehicle holds"),
      D("failsafe.link_action_after_s", 30, 0, 600, "s",
        "holding that long without control taken: land or return (failsafe.link_lost_return)"),
      I("failsafe.link_lost_return", 1, 0, 1, "",
        "after a link loss: 1 return to the takeoff point along the flown path, 0 land where it "
        "is"),
      D("failsafe.battery_low_percent", 30, 1, 100, "%",
        "battery charge under which the operator is warned"),
      D("failsafe.battery_critical_percent", 15, 0, 99, "%",
        "battery charge under which the vehicle returns or lands"),
      I("failsafe.battery_critical_return", 1, 0, 1, "",
        "on a critical battery: 1 return to the takeoff point, 0 land where it is"),
      D("failsafe.localization_lost_after_s", 0.5, 0.0, 10.0, "s",
        "localization lost this long: hold on the velocity estimate and the range sensors"),
      // The camera pipeline's start values; the operator changes them in flight with camera
      // requests (docs/camera.md).
      I("camera.overviews_per_detail", 0, 0, 16, "",
        "overview frames between two details (0: the largest that meets the detail rate and the "
        "link budget)",
        false),
      D("camera.detail_rate_hz", 1.0, 0.05, 10.0, "Hz", "detail frames the inspector needs", false),
      D("camera.link_budget_mbps", 20.0, 0.5, 200.0, "Mbit/s",
        "share of the link the camera's frames may use", false),
      D("camera.overview_exposure_us", 2000, 50, 500000, "µs", "exposure of the overview frames",
        false),
      D("camera.detail_exposure_us", 10000, 50, 500000, "µs", "exposure of the detail frames",
        false),
      I("camera.detail_width_px", 600, 160, 1920, "px", "the detail AOI's width on the sensor",
        false),
      I("camera.detail_height_px", 480, 128, 1536, "px", "the detail AOI's height on the sensor",
        false),
      I("camera.overview_jpeg_quality", 80, 1, 100, "", "JPEG quality of the overview stream",
        false),
      I("camera.detail_jpeg_quality", 90, 1, 100, "", "JPEG quality of the detail stream", false),
  };
  return kSpecs;
}

ParamStore::ParamStore(const std::vector<ParamSpec>& specs) : specs_(specs) {
  for (const ParamSpec& s : specs_) values_[s.name] = s.default_value;
}

const ParamSpec* ParamStore::Find(const std::string& name) const {
  for (const ParamSpec& s : specs_) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

std::string ParamStore::Set(const std::string& name, double value, bool at_start) {
  const ParamSpec* spec = Find(name);
  if (!spec) return "unknown parameter '" + name + "'";
  if (!at_start && !spec->settable_in_flight)
    return name + " is read at start only; change it in the config file";
  if (!std::isfinite(value)) return name + ": value must be a finite number";
  if (spec->type == ParamType::kInt && value != std::floor(value)) {
    return name + ": " + FormatNumber(value) + " is not an integer";
  }
  if (spec->type == ParamType::kBool && value != 0 && value != 1) return name + ": must be 0 or 1";
  if (value < spec->min || value > spec->max) {
    return name + ": " + FormatNumber(value) + " is outside [" + FormatNumber(spec->min) + ", " +
           FormatNumber(spec->max) + "]" + (spec->unit.empty() ? "" : " " + spec->unit);
  }
  values_[name] = value;
  return "";
}

double ParamStore::Get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) {
    std::cerr << "internal error: unknown parameter " << name << "\n";
    std::abort();
  }
  return it->second;
}

std::string ParamStore::LoadYaml(const std::string& path) {
  YAML::Node root;
  std::vector<std::pair<std::string, YAML::Node>> leaves;
  try {
    root = YAML::LoadFile(path);
    if (root.IsNull()) return "";
    if (!root.IsMap()) return path + ": the top level must be a map of sections";
    Flatten(root, "", &leaves);
  } catch (const YAML::Exception& e) {
    return path + (e.mark.is_null() ? "" : ":" + std::to_string(e.mark.line + 1)) + ": " + e.msg;
  }
  std::string errors;
  for (const auto& [key, node] : leaves) {
    const std::string where = path + ":" + std::to_string(node.Mark().line + 1) + ": ";
    const ParamSpec* spec = Find(key);
    if (!spec) {
      std::string allowed;
      const std::string section = key.substr(0, key.find('.') + 1);
      for (const ParamSpec& s : specs_) {
        if (s.name.rfind(section, 0) == 0) allowed += (allowed.empty() ? "" : ", ") + s.name;
      }
      if (allowed.empty()) {  // the section itself is unknown: name the sections there are
        std::set<std::string> known;
        for (const ParamSpec& s : specs_) known.insert(s.name.substr(0, s.name.find('.')));
        std::string sections;
        for (const std::string& k : known) sections += (sections.empty() ? "" : ", ") + k;
        errors += where + "unknown key '" + key + "'; known sections: " + sections + "\n";
        continue;
      }
      errors += where + "unknown key '" + key + "'; known keys in this section: " + allowed + "\n";
      continue;
    }
    double value = 0;
    try {
      if (!node.IsScalar()) throw YAML::Exception(node.Mark(), "not a scalar");
      if (spec->type == ParamType::kBool) {
        value = node.as<bool>() ? 1 : 0;
      } else {
        value = node.as<double>();
      }
    } catch (const YAML::Exception&) {
      errors += where + key + " must be " +
                (spec->type == ParamType::kBool  ? "a boolean"
                 : spec->type == ParamType::kInt ? "an integer"
                                                 : "a number") +
                " in [" + FormatNumber(spec->min) + ", " + FormatNumber(spec->max) + "]\n";
      continue;
    }
    const std::string problem = Set(key, value, /*at_start=*/true);
    if (!problem.empty()) errors += where + problem + "\n";
  }
  if (!errors.empty()) errors.pop_back();
  return errors;
}

std::vector<protocol::ParamInfo> ParamStore::Describe(const std::string& name) const {
  std::vector<protocol::ParamInfo> out;
  for (const ParamSpec& s : specs_) {
    if (!name.empty() && s.name != name) continue;
    protocol::ParamInfo p;
    p.name = s.name;
    p.type = s.type;
    p.value = values_.at(s.name);
    p.min = s.min;
    p.max = s.max;
    p.unit = s.unit;
    p.description = s.description;
    p.settable_in_flight = s.settable_in_flight ? 1 : 0;
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace kestrel::agent::app
