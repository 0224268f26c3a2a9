#pragma once
// The pose on the plane: FastSLAM with the Montemerlo factorization (confined-space-lrf-inspection,
// "Embedded SLAM algorithm"). Each particle carries a pose, its own wall landmarks (EKFs on the
// Hessian (r, α), visibility counters) and, for the scan-matching proposal, its own occupancy grid
// (tiles shared between particles until written).

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "agent/drivers/laser_scanner.h"
#include "agent/slam/line_extraction.h"
#include "agent/slam/occupancy_grid.h"
#include "agent/slam/scan_matcher.h"
#include "agent/slam/wall_landmark.h"
#include "shared/geometry/pose2d.h"

namespace YAML {
class Node;
}

namespace kestrel::config {
class YamlChecker;
}

namespace kestrel::agent::slam {

// The motion since the previous scan: the prediction step's input (from the IMU and the velocity
// estimate on the vehicle, from wheel odometry in some logs, or unknown).
struct MotionPrior {
  geometry::Pose2D delta;  // previous_T_current: the current body pose in the previous body frame
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity() * 1e-4;  // of (dx_m, dy_m, dyaw_rad)
};

enum class Proposal : uint8_t {
  kImu,        // the paper's: the predicted pose, refined by the wall lines (FastSLAM 2.0 style)
  kScanMatch,  // GMapping's improved proposal: each particle's scan matched against its own grid
};

// A covariance of (x, y, yaw) expressed in a frame rotated by yaw (a body-frame increment's in the
// world frame of a pose with that heading).
Eigen::Matrix3d RotateCovariance(const Eigen::Matrix3d& covariance, double yaw_rad);

enum class LocalizationState : uint8_t { kOk, kDegraded, kLost };
const char* LocalizationStateName(LocalizationState state);

struct PlanarSlamOptions {
  int particles = 30;
  Proposal proposal = Proposal::kScanMatch;
  LineExtractionOptions lines;
  WallLandmarkOptions walls;
  OccupancyGridOptions grid;
  ScanMatcherOptions matcher;
  // Resample when the effective sample size falls below this fraction of the particle count.
  double resample_ess_fraction = 0.5;
  // Motion between map insertions (the grid is written only after the vehicle moved this much).
  double insert_distance_m = 0.10;
  double insert_angle_rad = 0.087;
  // Beams used for matching and the grid: at most one point per this distance along the scan.
  double point_spacing_m = 0.05;
  // Each particle's refinement uses at most this many of them, evenly spread over the scan; 0: all.
  // The cost is per point (30 particles in kestrel-slam-bench, before the refinement stopped at 1
  // mm steps: 14 ms a scan with all, 11 with 250, 5.6 with 120; about 5 ms with all since) but
  // fewer points cost accuracy in the boiler mission, so all by default.
  int refine_max_points = 0;
  // While the match score stays below degraded_match_score (the map no longer explains what the
  // laser sees, as after another floor's walls were seen through an opening), the grids are
  // written every this many scans even without motion, so that the map follows; 0: never.
  int refresh_after_scans = 10;
  // Health: below these the state is degraded, and lost after lost_after_scans degraded scans.
  double degraded_match_score = 0.35;
  // Maps by altitude. The plane the laser sweeps changes with height (another floor, a row of
  // burner throats, the hopper below the boiler's walls), and one 2-D map for all of them is
  // rewritten at every change and wrong when the vehicle comes back. With layer_height_m > 0 each
  // particle keeps a grid per band of that height (world altitude, band k = [k h, (k + 1) h)): a
  // band entered for the first time starts as a copy of the one it was entered from (walls mostly
  // continue up and down), and the band changes once the altitude is layer_hysteresis_m beyond
  // the current one. 0: one map (the eval tool's 2-D logs).
  double layer_height_m = 0;
  double layer_hysteresis_m = 0.25;
  double degraded_ess_fraction = 0.15;
  int lost_after_scans = 20;
  // Where the map explains nothing (a room entered for the first time: most of the scan falls
  // where the map is unknown, or where beams through the doorway saw free space), the scan is
  // matched against the last this many scans alone, and that motion is the particles' prior: a
  // scan-matching odometry until the map catches up. 0: the prior alone.
  int recent_scans = 3;
  // A scan against a few scans scores lower than against a map: that match is taken from this
  // score (mean surface likelihood; the search's own floor is matcher.min_score / 2).
  double recent_min_score = 0.1;
};

// Reads the `slam:` section of a config into *out, validated; false and errors in the checker.
bool ParsePlanarSlamOptions(const YAML::Node& section, config::YamlChecker* checker,
                            PlanarSlamOptions* out);

// A scan with an unknown motion: a zero-motion prior whose spread grows with the time since the
// previous scan, for logs without odometry (up to max_speed_mps and max_yaw_rate_radps, as 3σ).
MotionPrior UnknownMotion(double dt_s, double max_speed_mps, double max_yaw_rate_radps);

struct SlamHealth {
  double effective_sample_size = 0;  // of the particle weights before resampling, 1..particles
  double association_rate = 0;       // extracted lines associated with a landmark, 0..1
  double scan_match_score = 0;       // scan points explained by the map at the estimate, 0..1
  LocalizationState state = LocalizationState::kOk;
  std::string reason;  // why degraded or lost; empty when ok
};

struct SlamUpdate {
  bool used = false;              // false: the scan was unusable (reason in health.reason)
  geometry::Pose2D world_T_body;  // the estimate after this scan (weighted particle mean)
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // of (x, y, yaw) over the particles
  int lines_extracted = 0;
  int landmarks = 0;  // in the best particle's map
  bool resampled = false;
  SlamHealth health;
};

class PlanarSlam {
 public:
  PlanarSlam(const PlanarSlamOptions& options, uint64_t seed);
  ~PlanarSlam();

  // The wall lines extracted from the latest scan Update saw (vehicle frame, levelled).
  const std::vector<LineFeature>& last_lines() const { return last_lines_; }

  // Incorporates one scan taken after the motion prior (ignored for the first scan, which starts
  // the map at the origin with yaw 0). NaN and out-of-range beams are ignored.
  SlamUpdate Update(const drivers::RangeScan& scan, const MotionPrior& prior);
  // As above at the laser's altitude altitude_m (world frame), which selects the map layer (see
  // layer_height_m; NaN keeps the current one).
  SlamUpdate Update(const drivers::RangeScan& scan, const MotionPrior& prior, double altitude_m);

  // The last estimate (identity before the first scan).
  const SlamUpdate& last() const { return last_; }
  // The best particle's walls and grid (of the current layer), for display and --map-out.
  const std::vector<WallLandmark>& walls() const;
  const OccupancyGrid& grid() const;
  const PlanarSlamOptions& options() const { return options_; }
  int scans() const { return scans_; }
  // The bytes of grid tiles each particle holds alone, summed over the particles (memory
  // accounting: tiles shared after resampling are not counted).
  size_t grid_unshared_bytes() const;
  // The current map layer and how many the particles hold (1 without layers).
  int layer() const { return layer_; }
  int layers() const;

 private:
  struct Particle;
  // One particle's proposal, sampling, landmark update and weight (the grids are written for all
  // particles at once, in Update); returns lines associated. refined: the particle's scan match
  // from its prediction, already made (null: made here).
  int UpdateParticle(Particle* particle, const std::vector<LineFeature>& lines,
                     const std::vector<Eigen::Vector2d>& refine_points, const MotionPrior& prior,
                     const geometry::Pose2D* correction, const ScanMatch* refined,
                     double* match_score);
  // The motion since the last estimate by matching points against the recent scans alone, within
  // the window of prior; nullopt when they do not fit.
  std::optional<MotionPrior> MotionFromRecentScans(const std::vector<Eigen::Vector2d>& points,
                                                   const MotionPrior& prior) const;
  // Keeps the scan's points at the estimate among the recent scans (moved in: no copy per scan).
  void RememberScan(const geometry::Pose2D& world_T_body, std::vector<Eigen::Vector2d> points);
  void Resample();
  // Switches the particles' grids to the layer of altitude_m (layer_height_m).
  void SelectLayer(double altitude_m);
  void Estimate(SlamUpdate* out) const;

  const PlanarSlamOptions options_;
  const ScanMatcher matcher_;
  std::mt19937_64 rng_;
  std::vector<Particle> particles_;
  // The last recent_scans used scans (points in the body frame) at their estimates.
  struct RecentScan {
    geometry::Pose2D world_T_body;
    std::vector<Eigen::Vector2d> points;
  };
  std::deque<RecentScan> recent_;
  // Matches against the recent scans: without the free-space penalty, since they cleared it.
  const ScanMatcher recent_matcher_;
  int best_ = 0;
  bool have_layer_ = false;
  int layer_ = 0;
  int scans_ = 0;
  int degraded_scans_ = 0;
  std::vector<LineFeature> last_lines_;  // the latest scan's, for the OCUs' polar map
  geometry::Pose2D last_insert_;         // the estimate when the grids were last written
  int scans_since_insert_ = 0;
  SlamUpdate last_;
};

}  // namespace kestrel::agent::slam
