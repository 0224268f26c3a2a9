#include "agent/slam/eval/carmen_log.h"

#include <charconv>
#include <cmath>
#include <limits>

#include "shared/time/time.h"

namespace kestrel::agent::slam::eval {
namespace {

// Fields after the ranges of a FLASER line: x y theta odom_x odom_y odom_theta ipc_timestamp
// hostname logger_timestamp.
constexpr int kFlaserTrailingFields = 9;
// ROBOTLASER1: laser_type start_angle field_of_view angular_resolution maximum_range accuracy
// remission_mode before num_readings; after the remissions, laser_pose (3) robot_pose (3) laser_tv
// laser_rv forward_safety_dist side_safety_dist turn_axis timestamp hostname logger_timestamp.
constexpr int kRobotLaserLeadingFields = 7;
constexpr int kRobotLaserTrailingFields = 14;

std::string Quoted(std::string_view field) {
  constexpr size_t kMaxShown = 24;
  std::string s(field.substr(0, kMaxShown));
  if (field.size() > kMaxShown) s += "...";
  return "'" + s + "'";
}

// Parses a count field; on failure sets *what and returns false.
bool ParseCount(std::string_view field, const char* name, int* out, std::string* what) {
  int value = 0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (ec != std::errc() || end != field.data() + field.size()) {
    *what = std::string(name) + " " + Quoted(field) + " is not an integer";
    return false;
  }
  if (value < 0) {
    *what = std::string(name) + " " + std::to_string(value) + " is negative";
    return false;
  }
  if (value > kMaxCarmenBeams) {
    *what = std::string(name) + " " + std::to_string(value) + " is above the limit of " +
            std::to_string(kMaxCarmenBeams);
    return false;
  }
  *out = value;
  return true;
}

// Parses fields[index] as a finite number named name; on failure sets *what.
bool ParseField(const std::vector<std::string_view>& fields, size_t index, const std::string& name,
                double* out, std::string* what) {
  if (ParseFiniteDouble(fields[index], out)) return true;
  *what = name + " " + Quoted(fields[index]) + " (field " + std::to_string(index + 1) +
          ") is not a finite number";
  return false;
}

bool ParseRanges(const std::vector<std::string_view>& fields, size_t first, int n,
                 std::vector<float>* ranges, std::string* what) {
  ranges->resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    double r = 0;
    if (!ParseField(fields, first + static_cast<size_t>(i), "range " + std::to_string(i), &r,
                    what)) {
      return false;
    }
    (*ranges)[static_cast<size_t>(i)] = static_cast<float>(r);
  }
  return true;
}

bool ParsePose(const std::vector<std::string_view>& fields, size_t first, const char* name,
               geometry::Pose2D* pose, std::string* what) {
  const std::string prefix(name);
  double x = 0, y = 0, theta = 0;
  if (!ParseField(fields, first, prefix + "x", &x, what) ||
      !ParseField(fields, first + 1, prefix + "y", &y, what) ||
      !ParseField(fields, first + 2, prefix + "theta", &theta, what)) {
    return false;
  }
  pose->translation = Eigen::Vector2d(x, y);
  pose->yaw_rad = theta;
  return true;
}

std::string WrongCount(const char* message, int beams, size_t needed, size_t found) {
  return std::string(message) + " with " + std::to_string(beams) + " beams needs " +
         std::to_string(needed) + " fields, the line has " + std::to_string(found) +
         (found < needed ? " (truncated?)" : "");
}

// FLASER n r1 ... rn x y theta odom_x odom_y odom_theta ipc_timestamp hostname logger_timestamp
bool ParseFlaser(const std::vector<std::string_view>& fields, CarmenScan* scan, std::string* what) {
  if (fields.size() < 2) {
    *what = "FLASER without a beam count";
    return false;
  }
  int n = 0;
  if (!ParseCount(fields[1], "FLASER beam count", &n, what)) return false;
  const size_t needed = 2 + static_cast<size_t>(n) + kFlaserTrailingFields;
  if (fields.size() != needed) {
    *what = WrongCount("FLASER", n, needed, fields.size());
    return false;
  }
  const size_t after = 2 + static_cast<size_t>(n);
  double logger_timestamp_s = 0;
  if (!ParseRanges(fields, 2, n, &scan->ranges_m, what) ||
      !ParsePose(fields, after, "", &scan->laser_pose, what) ||
      !ParsePose(fields, after + 3, "odom_", &scan->odometry, what) ||
      !ParseField(fields, after + 6, "ipc_timestamp", &scan->timestamp_s, what) ||
      !ParseField(fields, after + 8, "logger_timestamp", &logger_timestamp_s, what)) {
    return false;
  }
  return true;
}

// ROBOTLASER1 (see kRobotLaserLeadingFields); laser_pose into laser_pose, robot_pose into
// odometry, the message's start_angle and angular_resolution into the beam geometry.
bool ParseRobotLaser(const std::vector<std::string_view>& fields, CarmenScan* scan,
                     std::string* what) {
  const size_t count_index = 1 + kRobotLaserLeadingFields;
  if (fields.size() <= count_index) {
    *what = "ROBOTLASER1 with " + std::to_string(fields.size()) +
            " fields ends before its beam count (truncated?)";
    return false;
  }
  int n = 0;
  if (!ParseCount(fields[count_index], "ROBOTLASER1 beam count", &n, what)) return false;
  const size_t remission_index = count_index + 1 + static_cast<size_t>(n);
  if (fields.size() <= remission_index) {
    *what = WrongCount("ROBOTLASER1", n, remission_index + 1 + kRobotLaserTrailingFields,
                       fields.size());
    return false;
  }
  int m = 0;
  if (!ParseCount(fields[remission_index], "ROBOTLASER1 remission count", &m, what)) return false;
  const size_t after = remission_index + 1 + static_cast<size_t>(m);
  const size_t needed = after + kRobotLaserTrailingFields;
  if (fields.size() != needed) {
    *what = WrongCount("ROBOTLASER1", n, needed, fields.size()) + " (" + std::to_string(m) +
            " remissions)";
    return false;
  }
  double start_angle = 0, fov = 0, resolution = 0, value = 0;
  if (!ParseField(fields, 2, "start_angle", &start_angle, what) ||
      !ParseField(fields, 3, "field_of_view", &fov, what) ||
      !ParseField(fields, 4, "angular_resolution", &resolution, what) ||
      !ParseRanges(fields, count_index + 1, n, &scan->ranges_m, what)) {
    return false;
  }
  for (size_t i = remission_index + 1; i < after; ++i) {
    if (!ParseField(fields, i, "remission", &value, what)) return false;
  }
  if (!ParsePose(fields, after, "laser_pose_", &scan->laser_pose, what) ||
      !ParsePose(fields, after + 3, "robot_pose_", &scan->odometry, what) ||
      !ParseField(fields, after + 11, "timestamp", &scan->timestamp_s, what) ||
      !ParseField(fields, after + 13, "logger_timestamp", &value, what)) {
    return false;
  }
  scan->first_angle_rad = start_angle;
  scan->angle_increment_rad = resolution;
  return true;
}

}  // namespace

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  auto is_space = [](char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
  };
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

bool ParseFiniteDouble(std::string_view field, double* out) {
  double value = 0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (ec != std::errc() || end != field.data() + field.size() || !std::isfinite(value)) {
    return false;
  }
  *out = value;
  return true;
}

CarmenReadStats ReadCarmenLog(std::istream& log, std::vector<CarmenScan>* scans,
                              std::vector<CarmenProblem>* problems) {
  CarmenReadStats stats;
  std::string line;
  std::vector<std::string_view> fields;
  while (std::getline(log, line)) {
    ++stats.lines;
    fields = SplitFields(line);
    if (fields.empty() || fields[0].front() == '#') {
      ++stats.comments;
      continue;
    }
    const bool flaser = fields[0] == "FLASER";
    if (!flaser && fields[0] != "ROBOTLASER1") {
      ++stats.other_messages;
      continue;
    }
    CarmenScan scan;
    scan.line = stats.lines;
    std::string what;
    const bool ok =
        flaser ? ParseFlaser(fields, &scan, &what) : ParseRobotLaser(fields, &scan, &what);
    if (ok) {
      scans->push_back(std::move(scan));
    } else {
      problems->push_back({stats.lines, std::move(what)});
    }
  }
  return stats;
}

double DefaultAngleIncrement(int beams, double fov_rad) {
  if (beams < 2) return 0;
  return beams % 2 == 1 ? fov_rad / (beams - 1) : fov_rad / beams;
}

drivers::RangeScan ToRangeScan(const CarmenScan& scan, double fov_rad, double first_angle_rad,
                               float max_range_m) {
  drivers::RangeScan out;
  out.time = Seconds(scan.timestamp_s);
  out.scan_id = static_cast<uint32_t>(scan.line);
  const int n = static_cast<int>(scan.ranges_m.size());
  out.angle_min_rad = static_cast<float>(first_angle_rad);
  out.angle_increment_rad = static_cast<float>(DefaultAngleIncrement(n, fov_rad));
  out.range_min_m = 0;
  out.range_max_m = max_range_m;
  out.ranges_m.reserve(scan.ranges_m.size());
  for (const float r : scan.ranges_m) {
    const bool no_return = !std::isfinite(r) || r <= 0 || r >= max_range_m;
    out.ranges_m.push_back(no_return ? std::numeric_limits<float>::quiet_NaN() : r);
  }
  return out;
}

}  // namespace kestrel::agent::slam::eval
