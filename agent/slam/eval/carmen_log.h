#pragma once
// CARMEN laser logs (the Radish data sets' format) read line by line into scans, for running the
// SLAM offline. docs/slam_eval.md describes the lines we read and the beam geometry.

#include <cmath>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "agent/drivers/laser_scanner.h"
#include "shared/geometry/pose2d.h"

namespace kestrel::agent::slam::eval {

// The largest beam count we accept; a longer FLASER line is treated as corrupt.
constexpr int kMaxCarmenBeams = 10000;

// The default beam geometry of FLASER lines: 180° from -90° (right) to +90° (left).
constexpr double kDefaultFovRad = M_PI;
constexpr double kDefaultFirstAngleRad = -M_PI / 2;

// One laser message of the log.
struct CarmenScan {
  int line = 0;            // 1-based line number in the log
  double timestamp_s = 0;  // ipc_timestamp (relative or Unix time, as logged)
  std::vector<float> ranges_m;
  // The x y theta fields. In corrected logs (intel.gfs.log) this is the output of someone else's
  // SLAM run, near ground truth: it may score a metric but must NEVER be an input to our SLAM.
  geometry::Pose2D laser_pose;
  // odom_x odom_y odom_theta: raw wheel odometry in raw logs, but corrected (SLAM output, like
  // laser_pose) in corrected logs.
  geometry::Pose2D odometry;
  // Beam geometry stated by the message itself (ROBOTLASER1); FLASER lines leave these empty.
  std::optional<double> first_angle_rad;
  std::optional<double> angle_increment_rad;
};

// A line that was not a well-formed laser message; the line is skipped.
struct CarmenProblem {
  int line = 0;  // 1-based
  std::string what;
};

// What a read saw, besides the scans and problems.
struct CarmenReadStats {
  int lines = 0;           // lines read
  int other_messages = 0;  // ODOM, PARAM, NEFF, ... (skipped)
  int comments = 0;        // '#' lines and blank lines
};

// Reads every FLASER and ROBOTLASER1 line of log into *scans (in file order) and records each
// malformed laser line in *problems with its line number, skipping it: a wrong field count, a
// non-numeric or non-finite value, a beam count that is negative, above kMaxCarmenBeams or not
// matching the fields present. Other messages and '#' comments are skipped. Never throws on bad
// data; the beam count is checked against the line before anything is allocated from it.
CarmenReadStats ReadCarmenLog(std::istream& log, std::vector<CarmenScan>* scans,
                              std::vector<CarmenProblem>* problems);

// Splits a log line into its whitespace-separated fields (views into line).
std::vector<std::string_view> SplitFields(std::string_view line);

// Parses a whole field as a finite number (C locale); false for "1.2x", "", "nan", "inf".
bool ParseFiniteDouble(std::string_view field, double* out);

// Returns the angle between beams for n beams over fov_rad: fov/(n-1) for odd n (181, 361: both
// ends of the field of view are beams) and fov/n for even n (180, 360: the Intel log's 180 beams
// at 1° from -90°); 0 for fewer than two beams.
double DefaultAngleIncrement(int beams, double fov_rad);

// Converts a logged scan to the driver's scan: beam 0 at first_angle_rad, the increment from
// DefaultAngleIncrement(n, fov_rad), time from timestamp_s, scan_id the log line. Ranges at or
// beyond max_range_m, at or below 0, or non-finite become NaN (no return); CARMEN logs the
// sensor's maximum (80 m, 81.83 m, 81.91 m) for "no return".
drivers::RangeScan ToRangeScan(const CarmenScan& scan, double fov_rad, double first_angle_rad,
                               float max_range_m);

}  // namespace kestrel::agent::slam::eval
