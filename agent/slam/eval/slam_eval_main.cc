// kestrel-slam-eval: runs the planar SLAM on a recorded CARMEN log from its scans and timestamps
// alone, scores the trajectory against reference relations and prints one JSON object.
// docs/slam_eval.md describes the options and the output.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "agent/slam/eval/carmen_log.h"
#include "agent/slam/eval/relation_metric.h"
#include "agent/slam/planar_slam.h"
#include "shared/config/yaml_checker.h"

namespace {

using namespace kestrel;
using namespace kestrel::agent::slam;
using namespace kestrel::agent::slam::eval;

constexpr int kExitOk = 0;
constexpr int kExitFile = 1;
constexpr int kExitUsage = 2;

constexpr double kDegToRad = M_PI / 180;
// A scan whose timestamp does not advance still gets this much time for its motion prior.
constexpr double kMinPriorDt_s = 0.01;
// The --map-out image's largest side in cells (a 50 m log at 5 cm is 1000 cells).
constexpr int kMaxMapSideCells = 16384;

constexpr const char* kUsage = R"(usage: kestrel-slam-eval LOG [options]
Runs the planar SLAM on a CARMEN log (FLASER or ROBOTLASER1 lines) from the scans and their
timestamps alone and prints one JSON object on stdout. The poses logged in the file are never used.
options:
  --relations FILE        score the trajectory against these relations (t1 t2 x y z roll pitch yaw)
  --time-offset S         added to the log's timestamps to match the relations (default 0;
                          intel.gfs.log: 976052857.34)
  --use-odometry          the motion prior from the log's odom_x odom_y odom_theta (in corrected
                          logs such as *.gfs.log those are SLAM output: the score then means nothing)
  --motion-model M        without odometry: the prior's mean, still (no motion; default) or
                          constant-velocity (the SLAM's last increment, scaled to the interval;
                          experimental: on intel.gfs.log it runs away)
  --max-speed-mps V       without odometry: the prior's 3-sigma speed (default 1.0)
  --max-yaw-rate-dps W    without odometry: the prior's 3-sigma yaw rate (default 60)
  --particles N           particle count (default: the config's, else 30)
  --proposal P            imu or scan-match (default: the config's, else scan-match)
  --seed N                the filter's random seed (default 1)
  --config FILE.yaml      PlanarSlamOptions from the file's 'slam:' section
  --fov-deg D             beams span D degrees (default 180)
  --first-angle-deg D     bearing of the first beam (default -90)
  --max-range-m M         ranges at or beyond M are no return (default 50)
  --poses-out FILE        write 't x y theta' per scan (t as logged, without the offset)
  --map-out FILE.png      draw the best particle's grid and the trajectory
  --help                  this text
exit codes: 0 done, 1 unreadable or unusable input, failed output, 2 bad command line or config
)";

int Usage(const std::string& problem) {
  std::cerr << "kestrel-slam-eval: " << problem << "\n" << kUsage;
  return kExitUsage;
}

int Fail(const std::string& problem) {
  std::cerr << "kestrel-slam-eval: " << problem << "\n";
  return kExitFile;
}

bool ParseInteger(const std::string& text, uint64_t* out) {
  if (text.empty() || text.size() > 19) return false;
  uint64_t value = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') return false;
    value = value * 10 + static_cast<uint64_t>(c - '0');
  }
  *out = value;
  return true;
}

struct Args {
  std::string log_path;
  std::string relations_path;
  std::string config_path;
  std::string poses_out;
  std::string map_out;
  double time_offset_s = 0;
  bool use_odometry = false;
  double max_speed_mps = 1.0;
  double max_yaw_rate_dps = 60;
  bool constant_velocity = false;
  std::optional<int> particles;
  std::optional<Proposal> proposal;
  uint64_t seed = 1;
  std::optional<double> fov_deg;
  std::optional<double> first_angle_deg;
  double max_range_m = 50;
};

// Parses the command line into *args; returns kExitOk, or prints the problem and returns the exit
// code (kExitUsage, or kExitOk with *help for --help).
int ParseArgs(int argc, char** argv, Args* args, bool* help) {
  *help = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    std::string v;
    auto value = [&]() {
      if (i + 1 >= argc) return false;
      v = argv[++i];
      return true;
    };
    // Reads a number flag's value into *out, checking it lies in [min, max].
    auto number = [&](double min, double max, double* out) -> std::string {
      if (!value()) return a + " needs a number";
      double x = 0;
      if (!ParseFiniteDouble(v, &x)) return a + ": '" + v + "' is not a number";
      if (x < min || x > max) {
        return a + " must be in [" + nlohmann::json(min).dump() + ", " +
               nlohmann::json(max).dump() + "], got " + v;
      }
      *out = x;
      return "";
    };
    std::string problem;
    double x = 0;
    if (a == "--help" || a == "-h") {
      *help = true;
      return kExitOk;
    } else if (a == "--relations") {
      if (!value()) problem = "--relations needs a FILE";
      args->relations_path = v;
    } else if (a == "--config") {
      if (!value()) problem = "--config needs a FILE";
      args->config_path = v;
    } else if (a == "--poses-out") {
      if (!value()) problem = "--poses-out needs a FILE";
      args->poses_out = v;
    } else if (a == "--map-out") {
      if (!value()) problem = "--map-out needs a FILE.png";
      args->map_out = v;
    } else if (a == "--time-offset") {
      problem = number(-1e12, 1e12, &args->time_offset_s);
    } else if (a == "--use-odometry") {
      args->use_odometry = true;
    } else if (a == "--motion-model") {
      if (!value()) {
        problem = "--motion-model needs constant-velocity or still";
      } else if (v == "constant-velocity" || v == "still") {
        args->constant_velocity = v == "constant-velocity";
      } else {
        problem = "--motion-model must be constant-velocity or still, got '" + v + "'";
      }
    } else if (a == "--max-speed-mps") {
      problem = number(1e-3, 100, &args->max_speed_mps);
    } else if (a == "--max-yaw-rate-dps") {
      problem = number(1e-3, 3600, &args->max_yaw_rate_dps);
    } else if (a == "--particles") {
      problem = number(1, 100000, &x);
      if (problem.empty() && x != std::floor(x)) problem = "--particles must be a whole number";
      args->particles = static_cast<int>(x);
    } else if (a == "--proposal") {
      if (!value()) {
        problem = "--proposal needs imu or scan-match";
      } else if (v == "imu") {
        args->proposal = Proposal::kImu;
      } else if (v == "scan-match" || v == "scan_match") {  // the config spells it scan_match
        args->proposal = Proposal::kScanMatch;
      } else {
        problem = "--proposal must be imu or scan-match, got '" + v + "'";
      }
    } else if (a == "--seed") {
      if (!value() || !ParseInteger(v, &args->seed)) {
        problem = "--seed needs a non-negative integer, got '" + v + "'";
      }
    } else if (a == "--fov-deg") {
      problem = number(1e-3, 360, &x);
      args->fov_deg = x;
    } else if (a == "--first-angle-deg") {
      problem = number(-360, 360, &x);
      args->first_angle_deg = x;
    } else if (a == "--max-range-m") {
      problem = number(1e-3, 1e4, &args->max_range_m);
    } else if (!a.empty() && a[0] == '-') {
      problem = "unknown option '" + a + "'";
    } else if (args->log_path.empty()) {
      args->log_path = a;
    } else {
      problem = "only one LOG, got '" + args->log_path + "' and '" + a + "'";
    }
    if (!problem.empty()) {
      Usage(problem);
      return kExitUsage;
    }
  }
  if (args->log_path.empty()) {
    Usage("no LOG given");
    return kExitUsage;
  }
  return kExitOk;
}

// Loads the 'slam:' section of path into *options; prints problems and returns an exit code.
int LoadConfig(const std::string& path, PlanarSlamOptions* options) {
  if (!std::ifstream(path)) return Fail("cannot read config " + path);
  config::YamlChecker checker(path);
  const YAML::Node root = checker.Load();
  if (checker.ok()) {
    if (!root.IsMap() || !root["slam"]) {
      checker.Error(root, "needs a 'slam:' section");
    } else {
      ParsePlanarSlamOptions(root["slam"], &checker, options);
    }
  }
  if (!checker.ok()) {
    std::cerr << checker.errors() << "\n";
    return kExitUsage;
  }
  return kExitOk;
}

// Greys for the grid (white free, black occupied, mid grey unknown) and the trajectory in red.
cv::Mat RenderMap(const OccupancyGrid& grid, const std::vector<TimedPose>& poses,
                  std::string* problem) {
  Eigen::Vector2i min_cell(0, 0), max_cell(0, 0);
  const bool has_cells = grid.Bounds(&min_cell, &max_cell);
  for (const TimedPose& p : poses) {
    const Eigen::Vector2i c = grid.CellOf(p.world_T_body.translation);
    if (!has_cells && &p == &poses.front()) {
      min_cell = c;
      max_cell = c + Eigen::Vector2i(1, 1);
    }
    min_cell = min_cell.cwiseMin(c);
    max_cell = max_cell.cwiseMax(c + Eigen::Vector2i(1, 1));
  }
  constexpr int kMargin = 5;
  min_cell -= Eigen::Vector2i(kMargin, kMargin);
  max_cell += Eigen::Vector2i(kMargin, kMargin);
  const Eigen::Vector2i size = max_cell - min_cell;
  if (size.x() > kMaxMapSideCells || size.y() > kMaxMapSideCells) {
    *problem = "the map is " + std::to_string(size.x()) + " x " + std::to_string(size.y()) +
               " cells, more than " + std::to_string(kMaxMapSideCells) + " on a side";
    return cv::Mat();
  }
  cv::Mat image(size.y(), size.x(), CV_8UC3, cv::Scalar(128, 128, 128));
  // Row 0 is the top: +y (the map's left) up.
  auto pixel = [&](const Eigen::Vector2i& cell) {
    return cv::Point(cell.x() - min_cell.x(), max_cell.y() - 1 - cell.y());
  };
  for (int cy = min_cell.y(); cy < max_cell.y(); ++cy) {
    for (int cx = min_cell.x(); cx < max_cell.x(); ++cx) {
      const float l = grid.LogOdds(Eigen::Vector2i(cx, cy));
      if (l == 0) continue;
      const double p_occupied = 1.0 / (1.0 + std::exp(-static_cast<double>(l)));
      const auto grey = static_cast<uint8_t>(std::lround(255 * (1 - p_occupied)));
      const cv::Point px = pixel(Eigen::Vector2i(cx, cy));
      image.at<cv::Vec3b>(px.y, px.x) = cv::Vec3b(grey, grey, grey);
    }
  }
  std::vector<cv::Point> path;
  path.reserve(poses.size());
  for (const TimedPose& p : poses) path.push_back(pixel(grid.CellOf(p.world_T_body.translation)));
  if (!path.empty()) {
    cv::polylines(image, path, /*isClosed=*/false, cv::Scalar(0, 0, 255), 1, cv::LINE_8);
    cv::circle(image, path.front(), 3, cv::Scalar(0, 160, 0), cv::FILLED);  // start: green
    cv::circle(image, path.back(), 3, cv::Scalar(255, 0, 0), cv::FILLED);   // end: blue
  }
  return image;
}

nlohmann::ordered_json NumberOrNull(double x) {
  return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(nullptr);
}

const char* ProposalName(Proposal p) { return p == Proposal::kImu ? "imu" : "scan-match"; }

int Run(const Args& args) {
  PlanarSlamOptions options;
  if (!args.config_path.empty()) {
    if (const int rc = LoadConfig(args.config_path, &options); rc != kExitOk) return rc;
  }
  if (args.particles) options.particles = *args.particles;
  if (args.proposal) options.proposal = *args.proposal;

  std::ifstream log_file(args.log_path);
  if (!log_file) return Fail("cannot read log " + args.log_path);
  std::vector<CarmenScan> scans;
  std::vector<CarmenProblem> log_problems;
  ReadCarmenLog(log_file, &scans, &log_problems);
  for (const CarmenProblem& p : log_problems) {
    std::cerr << args.log_path << ":" << p.line << ": " << p.what << "\n";
  }
  if (scans.empty()) return Fail(args.log_path + " has no FLASER or ROBOTLASER1 scan");

  std::vector<Relation> relations;
  std::vector<RelationProblem> relation_problems;
  if (!args.relations_path.empty()) {
    std::ifstream in(args.relations_path);
    if (!in) return Fail("cannot read relations " + args.relations_path);
    ReadRelations(in, &relations, &relation_problems);
    for (const RelationProblem& p : relation_problems) {
      std::cerr << args.relations_path << ":" << p.line << ": " << p.what << "\n";
    }
  }
  if (args.use_odometry) {
    std::cerr << "kestrel-slam-eval: note: --use-odometry feeds the log's odometry triplet to the "
                 "SLAM; in corrected logs (*.gfs.log) it is another SLAM's output\n";
  }

  const bool geometry_override = args.fov_deg || args.first_angle_deg;
  const double fov_rad = args.fov_deg.value_or(kDefaultFovRad / kDegToRad) * kDegToRad;
  const double first_angle_rad =
      args.first_angle_deg.value_or(kDefaultFirstAngleRad / kDegToRad) * kDegToRad;
  const double max_yaw_rate_radps = args.max_yaw_rate_dps * kDegToRad;

  PlanarSlam slam(options, args.seed);
  std::vector<TimedPose> poses;
  poses.reserve(scans.size());
  int used = 0, degraded = 0, lost = 0, non_monotonic = 0;
  double ess_sum = 0, match_score_sum = 0;
  geometry::Pose2D last_increment;
  double last_dt_s = 1;
  bool have_increment = false;
  const auto start = std::chrono::steady_clock::now();
  for (size_t i = 0; i < scans.size(); ++i) {
    const CarmenScan& scan = scans[i];
    agent::drivers::RangeScan range_scan =
        ToRangeScan(scan, fov_rad, first_angle_rad, static_cast<float>(args.max_range_m));
    if (!geometry_override && scan.first_angle_rad && scan.angle_increment_rad) {
      range_scan.angle_min_rad = static_cast<float>(*scan.first_angle_rad);
      range_scan.angle_increment_rad = static_cast<float>(*scan.angle_increment_rad);
    }
    MotionPrior prior;  // the first scan's prior is ignored
    if (i > 0) {
      const CarmenScan& previous = scans[i - 1];
      if (scan.timestamp_s <= previous.timestamp_s) ++non_monotonic;
      if (args.use_odometry) {
        prior.delta = previous.odometry.Inverse() * scan.odometry;
        const double sd_xy = 0.1 * prior.delta.translation.norm() + 0.02;
        const double sd_yaw = 0.1 * std::abs(prior.delta.yaw_rad) + 0.02;
        prior.covariance =
            Eigen::Vector3d(sd_xy * sd_xy, sd_xy * sd_xy, sd_yaw * sd_yaw).asDiagonal();
      } else {
        // Out-of-order timestamps (intel.gfs.log has a few) still mean time has passed.
        const double dt_s =
            std::max(std::abs(scan.timestamp_s - previous.timestamp_s), kMinPriorDt_s);
        prior = UnknownMotion(dt_s, args.max_speed_mps, max_yaw_rate_radps);
        if (args.constant_velocity && i >= 2 && have_increment) {
          // The SLAM's own last increment, scaled to this interval (by at most 2× either way, so
          // that a jittery clock cannot stretch it), as Cartographer extrapolates without
          // odometry; the spread stays the unknown motion's.
          const double ratio = std::clamp(dt_s / last_dt_s, 0.5, 2.0);
          prior.delta.translation = last_increment.translation * ratio;
          prior.delta.yaw_rad = last_increment.yaw_rad * ratio;
        }
      }
    }
    const geometry::Pose2D before = slam.last().world_T_body;
    const SlamUpdate& update = slam.Update(range_scan, prior);
    if (i > 0) {
      last_increment = before.Inverse() * update.world_T_body;
      last_dt_s = std::max(std::abs(scan.timestamp_s - scans[i - 1].timestamp_s), kMinPriorDt_s);
      have_increment = update.used;
    }
    if (update.used) {
      ++used;
      ess_sum += update.health.effective_sample_size;
      match_score_sum += update.health.scan_match_score;
    }
    if (update.health.state == LocalizationState::kDegraded) ++degraded;
    if (update.health.state == LocalizationState::kLost) ++lost;
    poses.push_back({scan.timestamp_s, update.world_T_body});
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (non_monotonic > 0) {
    std::cerr << "kestrel-slam-eval: " << non_monotonic
              << " scans have a timestamp not after the previous scan's\n";
  }

  if (!args.poses_out.empty()) {
    std::ofstream out(args.poses_out);
    char line[160];
    for (const TimedPose& p : poses) {
      std::snprintf(line, sizeof(line), "%.6f %.6f %.6f %.6f\n", p.time_s,
                    p.world_T_body.translation.x(), p.world_T_body.translation.y(),
                    p.world_T_body.yaw_rad);
      out << line;
    }
    if (!out) return Fail("cannot write poses to " + args.poses_out);
  }
  if (!args.map_out.empty()) {
    std::string problem;
    const cv::Mat image = RenderMap(slam.grid(), poses, &problem);
    if (image.empty()) return Fail("cannot draw the map: " + problem);
    bool written = false;
    try {
      written = cv::imwrite(args.map_out, image);
    } catch (const cv::Exception& e) {
      problem = e.what();
    }
    if (!written)
      return Fail("cannot write the map to " + args.map_out +
                  (problem.empty() ? "" : ": " + problem));
  }

  nlohmann::ordered_json j;
  j["log"] = args.log_path;
  j["scans"] = scans.size();
  j["scans_used"] = used;
  j["log_problems"] = log_problems.size();
  j["non_monotonic_timestamps"] = non_monotonic;
  j["relations"] = args.relations_path.empty() ? nlohmann::ordered_json(nullptr)
                                               : nlohmann::ordered_json(args.relations_path);
  j["relation_problems"] = relation_problems.size();
  j["time_offset_s"] = args.time_offset_s;
  const char* const kMetricFields[] = {
      "relations_used",       "relations_skipped", "trans_mean_m",        "trans_std_m",
      "rot_mean_deg",         "rot_std_deg",       "trans2_mean_m2",      "trans2_std_m2",
      "rot2_mean_deg2",       "rot2_std_deg2",     "relations_same_pose", "distinct_trans_mean_m",
      "distinct_rot_mean_deg"};
  if (args.relations_path.empty()) {
    for (const char* field : kMetricFields) j[field] = nullptr;
  } else {
    RelationMetricOptions metric_options;
    metric_options.time_offset_s = args.time_offset_s;
    const RelationMetric m = EvaluateRelations(poses, relations, metric_options);
    j["relations_used"] = m.relations_used;
    j["relations_skipped"] = m.relations_skipped;
    j["trans_mean_m"] = NumberOrNull(m.trans_mean_m);
    j["trans_std_m"] = NumberOrNull(m.trans_std_m);
    j["rot_mean_deg"] = NumberOrNull(m.rot_mean_deg);
    j["rot_std_deg"] = NumberOrNull(m.rot_std_deg);
    j["trans2_mean_m2"] = NumberOrNull(m.trans2_mean_m2);
    j["trans2_std_m2"] = NumberOrNull(m.trans2_std_m2);
    j["rot2_mean_deg2"] = NumberOrNull(m.rot2_mean_deg2);
    j["rot2_std_deg2"] = NumberOrNull(m.rot2_std_deg2);
    j["relations_same_pose"] = m.relations_same_pose;
    j["distinct_trans_mean_m"] = NumberOrNull(m.distinct_trans_mean_m);
    j["distinct_rot_mean_deg"] = NumberOrNull(m.distinct_rot_mean_deg);
  }
  j["wall_s"] = wall_s;
  j["ms_per_scan"] = 1000 * wall_s / static_cast<double>(scans.size());
  j["particles"] = options.particles;
  j["proposal"] = ProposalName(options.proposal);
  j["seed"] = args.seed;
  j["use_odometry"] = args.use_odometry;
  j["mean_effective_sample_size"] = used > 0 ? NumberOrNull(ess_sum / used) : nullptr;
  j["mean_scan_match_score"] = used > 0 ? NumberOrNull(match_score_sum / used) : nullptr;
  j["scans_degraded"] = degraded;
  j["scans_lost"] = lost;
  std::cout << j.dump(2) << std::endl;
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  bool help = false;
  if (const int rc = ParseArgs(argc, argv, &args, &help); rc != kExitOk) return rc;
  if (help) {
    std::cout << kUsage;
    return kExitOk;
  }
  try {
    return Run(args);
  } catch (const std::exception& e) {
    return Fail(e.what());
  }
}
