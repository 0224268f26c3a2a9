#include "agent/sim/world.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>
#include <set>

namespace kestrel::agent::sim {
namespace {

void AddBox(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, const std::string& owner, World* w) {
  const Eigen::Vector2d c[4] = {lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
  for (int i = 0; i < 4; ++i) {
    w->segments.push_back({c[i], c[(i + 1) % 4]});
    w->segment_owner.push_back(owner);
  }
}

// Collects errors with the file and line of the node they are about.
struct Checker {
  std::string path;
  std::string errors;
  void Error(const YAML::Node& node, const std::string& what) {
    errors += path + ":" + std::to_string(node.Mark().line + 1) + ": " + what + "\n";
  }
  void OnlyKeys(const YAML::Node& map, const std::string& where, const std::set<std::string>& allowed) {
    for (const auto& kv : map) {
      const std::string key = kv.first.as<std::string>();
      if (!allowed.count(key)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Error(kv.first, "unknown key '" + key + "' in " + where + "; allowed: " + list);
      }
    }
  }
  bool Number(const YAML::Node& map, const std::string& key, const std::string& where, double* out) {
    const YAML::Node n = map[key];
    if (!n) {
      Error(map, where + " needs '" + key + "'");
      return false;
    }
    try {
      *out = n.as<double>();
      if (!std::isfinite(*out)) throw YAML::Exception(n.Mark(), "");
      return true;
    } catch (const YAML::Exception&) {
      Error(n, where + "." + key + " must be a number");
      return false;
    }
  }
  bool Vector(const YAML::Node& map, const std::string& key, const std::string& where, int n, double* out) {
    const YAML::Node v = map[key];
    if (!v || !v.IsSequence() || static_cast<int>(v.size()) != n) {
      Error(v ? v : map, where + "." + key + " must be a list of " + std::to_string(n) + " numbers");
      return false;
    }
    try {
      for (int i = 0; i < n; ++i) {
        out[i] = v[i].as<double>();
        if (!std::isfinite(out[i])) throw YAML::Exception(v.Mark(), "");
      }
      return true;
    } catch (const YAML::Exception&) {
      Error(v, where + "." + key + " must be a list of " + std::to_string(n) + " numbers");
      return false;
    }
  }
};

}  // namespace

double World::Clearance(const Eigen::Vector2d& p, std::string* nearest) const {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < segments.size(); ++i) {
    const double d = geometry::PointSegmentDistance(p, segments[i]);
    if (d < best) {
      best = d;
      if (nearest) *nearest = segment_owner[i];
    }
  }
  return best;
}

std::optional<double> World::CastRay(const Eigen::Vector2d& origin, double bearing_rad) const {
  const Eigen::Vector2d dir(std::cos(bearing_rad), std::sin(bearing_rad));
  std::optional<double> best;
  for (const auto& s : segments) {
    if (auto d = geometry::RaySegmentDistance(origin, dir, s)) {
      if (!best || *d < *best) best = d;
    }
  }
  return best;
}

bool World::InsideSolid(const Eigen::Vector2d& p) const {
  if (p.x() <= 0 || p.y() <= 0 || p.x() >= room_size_m.x() || p.y() >= room_size_m.y()) return true;
  for (const Obstacle& o : obstacles) {
    if (std::abs(p.x() - o.center_m.x()) < o.size_m.x() / 2 &&
        std::abs(p.y() - o.center_m.y()) < o.size_m.y() / 2) {
      return true;
    }
  }
  return false;
}

namespace {

std::string CheckWorld(const YAML::Node& root, const std::string& path, double vehicle_radius_m,
                       World* world) {
  Checker c{path, ""};
  *world = World{};
  if (!root.IsMap() || !root["world"] || !root["world"].IsMap()) {
    return path + ": the file must have a top-level 'world' map";
  }
  c.OnlyKeys(root, "the top level", {"world"});
  const YAML::Node w = root["world"];
  c.OnlyKeys(w, "world", {"name", "room", "obstacles", "start"});
  world->name = w["name"] ? w["name"].as<std::string>() : "unnamed";

  const YAML::Node room = w["room"];
  if (!room || !room.IsMap()) {
    c.Error(w, "world needs a 'room' map with size_x_m, size_y_m, height_m");
  } else {
    c.OnlyKeys(room, "world.room", {"size_x_m", "size_y_m", "height_m"});
    double sx = 0, sy = 0, h = 0;
    if (c.Number(room, "size_x_m", "world.room", &sx) && sx <= 0) c.Error(room["size_x_m"], "world.room.size_x_m must be positive");
    if (c.Number(room, "size_y_m", "world.room", &sy) && sy <= 0) c.Error(room["size_y_m"], "world.room.size_y_m must be positive");
    if (c.Number(room, "height_m", "world.room", &h) && h <= 0) c.Error(room["height_m"], "world.room.height_m must be positive");
    world->room_size_m = {sx, sy};
    world->room_height_m = h;
    if (sx > 0 && sy > 0) AddBox({0, 0}, {sx, sy}, "wall", world);
  }

  if (const YAML::Node obstacles = w["obstacles"]) {
    if (!obstacles.IsSequence()) {
      c.Error(obstacles, "world.obstacles must be a list");
    } else {
      for (size_t i = 0; i < obstacles.size(); ++i) {
        const YAML::Node o = obstacles[i];
        const std::string where = "world.obstacles[" + std::to_string(i) + "]";
        if (!o.IsMap()) {
          c.Error(o, where + " must be a map");
          continue;
        }
        c.OnlyKeys(o, where, {"name", "type", "center_m", "size_m"});
        if (o["type"] && o["type"].as<std::string>() != "box") {
          c.Error(o["type"], where + ".type must be 'box'");
        }
        Obstacle ob;
        ob.name = o["name"] ? o["name"].as<std::string>() : "obstacle " + std::to_string(i);
        double center[2], size[2];
        if (!c.Vector(o, "center_m", where, 2, center) || !c.Vector(o, "size_m", where, 2, size)) continue;
        if (size[0] <= 0 || size[1] <= 0) {
          c.Error(o["size_m"], where + ".size_m must be positive");
          continue;
        }
        ob.center_m = {center[0], center[1]};
        ob.size_m = {size[0], size[1]};
        AddBox(ob.center_m - ob.size_m / 2, ob.center_m + ob.size_m / 2, ob.name, world);
        world->obstacles.push_back(ob);
      }
    }
  }

  const YAML::Node start = w["start"];
  if (!start || !start.IsMap()) {
    c.Error(w, "world needs a 'start' map with position_m and yaw_deg");
  } else {
    c.OnlyKeys(start, "world.start", {"position_m", "yaw_deg"});
    double pos[3] = {0, 0, 0}, yaw_deg = 0;
    if (c.Vector(start, "position_m", "world.start", 3, pos) && c.Number(start, "yaw_deg", "world.start", &yaw_deg)) {
      world->start_position_m = {pos[0], pos[1], pos[2]};
      world->start_yaw_rad = yaw_deg * M_PI / 180.0;
      const Eigen::Vector2d p(pos[0], pos[1]);
      if (c.errors.empty()) {
        std::string nearest;
        if (world->InsideSolid(p)) {
          c.Error(start["position_m"], "world.start.position_m is inside a solid");
        } else if (world->Clearance(p, &nearest) < vehicle_radius_m) {
          c.Error(start["position_m"], "world.start.position_m leaves the vehicle (radius " +
                                           std::to_string(vehicle_radius_m) + " m) overlapping " + nearest);
        }
        if (pos[2] < 0 || pos[2] > world->room_height_m) {
          c.Error(start["position_m"], "world.start.position_m altitude is outside the room");
        }
      }
    }
  }
  if (!c.errors.empty()) c.errors.pop_back();
  return c.errors;
}

}  // namespace

std::string LoadWorld(const std::string& path, double vehicle_radius_m, World* world) {
  try {
    return CheckWorld(YAML::LoadFile(path), path, vehicle_radius_m, world);
  } catch (const YAML::Exception& e) {
    // Also what a well-formed file of the wrong shape raises (a list where a name belongs).
    return path + (e.mark.is_null() ? "" : ":" + std::to_string(e.mark.line + 1)) + ": " + e.msg;
  }
}

}  // namespace kestrel::agent::sim
