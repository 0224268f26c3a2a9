#include "agent/app/run_report.h"

#include <nlohmann/json.hpp>

namespace kestrel::agent::app {

std::string RunReportJson(const Agent& agent, const std::string& world_path, uint64_t seed) {
  const RunFigures f = agent.figures();
  nlohmann::json j;
  j["world"] = world_path;
  j["seed"] = seed;
  j["duration_s"] = f.duration_s;
  j["collisions"] = f.contacts;
  j["min_obstacle_distance_m"] = f.min_obstacle_distance_m;
  j["distance_flown_m"] = f.distance_flown_m;
  j["scans"] = f.scans;
  j["telemetry_messages"] = f.telemetry_messages;
  const drivers::VehicleState s = agent.vehicle_state();
  j["final_position_m"] = {s.position_m.x(), s.position_m.y(), s.position_m.z()};
  j["final_mode"] = protocol::ToString(agent.mode());
  nlohmann::json contacts = nlohmann::json::array();
  for (const sim::Contact& c : agent.vehicle().contacts()) {
    contacts.push_back({{"time_s", ToSeconds(c.time)},
                        {"position_m", {c.position_m.x(), c.position_m.y(), c.position_m.z()}},
                        {"speed_mps", c.speed_mps},
                        {"what", c.what}});
  }
  j["contacts"] = contacts;
  nlohmann::json events = nlohmann::json::array();
  for (const link::LinkEventRecord& e : agent.operator_link().records()) {
    events.push_back({{"time_s", ToSeconds(e.time)}, {"text", e.text}});
  }
  j["link_events"] = events;
  uint64_t rejected = 0;
  for (uint64_t r : agent.operator_link().endpoint().rejected()) rejected += r;
  j["rejected_datagrams"] = rejected;
  return j.dump(2) + "\n";
}

}  // namespace kestrel::agent::app
