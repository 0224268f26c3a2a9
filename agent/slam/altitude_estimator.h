#pragma once
// Altitude from the vertical accelerometer and up/down range sensors, with a map of the ground and
// ceiling levels seen so far, so that flying over a table or through a floor opening does not
// make the altitude jump.

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <vector>

#include "agent/slam/range_surface.h"
#include "shared/config/yaml_checker.h"
#include "shared/time/time.h"

namespace kestrel::agent::slam {

struct AltitudeEstimatorOptions {
  // Process noise: the world vertical acceleration input is taken as white noise of this density
  // (accelerometer noise, vibration and bias left after calibration), so R = q [dt^3/3 dt^2/2;
  // dt^2/2 dt] with q its square: the paper's R with its three terms tied to one parameter.
  double accel_noise_mps2_per_sqrt_hz = 0.03;
  // Beyond the paper's (z, v_z): the accelerometer's vertical bias b as a third state, a random
  // walk of this density (the LIS344ALH's 0.1 mg/√s, sensors/imu_mikrokopter.yaml), starting at 0
  // with initial_accel_bias_stddev_mps2 (the caller removes the bias measured at rest). The bias
  // wanders after take-off (by 8 mg over 20 minutes in the twin); uncorrected, it gives the
  // filter a standing vertical-speed error that follows every slope it is shown. 0 and 0: the
  // paper's two-state filter.
  double accel_bias_random_walk_mps2_per_sqrt_s = 0.001;
  double initial_accel_bias_stddev_mps2 = 0.02;
  // Standard deviation of one vertical range when the caller gives none (MaxBotix EZ4: ~2.5 cm).
  double range_noise_m = 0.025;
  // A level takes part in matching and merging when the vehicle is within this distance of the
  // box where it has been observed.
  double level_search_radius_m = 3.0;
  // delta_1: a reading matches a level when the level elevation it implies is this close to it;
  // further from every close level, it is a new level.
  double level_match_gate_m = 0.12;
  // A reading within level_match_gate_m whose innovation exceeds this many standard deviations is
  // rejected as an outlier (neither a match nor a new level).
  double level_match_mahalanobis = 4.0;
  // A level is flat where it has been seen; away from there it may slope. Along a direction in
  // which its observed points spread at least level_verify_spread_m (a standard deviation), it
  // is known flat to level_max_slope_deg; along the others (the contour of a slope seen along
  // one line looks flat) it may slope up to level_unverified_slope_deg. Its elevation's variance
  // at a reading grows with that slope times the reading's distance beyond the observed spread.
  // A level seen steeper than level_max_slope_deg is no level and corrects nothing.
  double level_verify_spread_m = 0.15;
  double level_max_slope_deg = 6;
  double level_unverified_slope_deg = 60;
  // And until it is known flat both ways, its elevation is this much less certain.
  double level_unverified_stddev_m = 0.05;
  // delta_2: close levels of one kind whose elevations differ by less than this merge.
  double level_merge_threshold_m = 0.05;
  // A range reading at most this much older than the state is applied with its delay taken into
  // account (z at the reading's time = z - vz * delay); older ones are rejected.
  double max_range_delay_s = 0.1;
  // Uncertainty at Initialize().
  double initial_altitude_stddev_m = 0.01;
  double initial_vertical_speed_stddev_mps = 0.05;
  double initial_ground_stddev_m = 0.01;
};

// Reads the `altitude_estimator:` section: absent keys keep the defaults, unknown keys and values
// out of range are errors with their line. Returns checker->ok().
bool ParseAltitudeEstimatorOptions(const YAML::Node& section, config::YamlChecker* checker,
                                   AltitudeEstimatorOptions* out);

enum class LevelKind : uint8_t { kGround, kCeiling };

// A 1-D Gaussian estimate of an elevation.
struct ElevationEstimate {
  double mean_m = 0;
  double variance_m2 = 0;
};

// Merges N elevation estimates with the paper's mergeLevels product formula: the mean weighs
// mu_k by prod_{j != k} sigma_j^2, the variance is prod sigma_k^2 / sum_k prod_{j != k} sigma_j^2
// (equal to inverse-variance weighting); nothing when levels is empty or a variance is not
// positive and finite or a mean not finite.
std::optional<ElevationEstimate> MergeLevels(const std::vector<ElevationEstimate>& levels);

// One level of the levels map L: the paper's (x_l, y_l, mu_l, sigma_l^2), with (x_l, y_l) the
// centre of the box where the level has been observed.
struct Level {
  int id = -1;  // stable while the level lives; a merge keeps the lower id
  LevelKind kind = LevelKind::kGround;
  double elevation_m = 0;
  double variance_m2 = 0;
  Eigen::Vector2d min_xy_m = Eigen::Vector2d::Zero();  // observed extent, world frame
  Eigen::Vector2d max_xy_m = Eigen::Vector2d::Zero();
  int observations = 0;
  // Surveyed: given, like the ground the vehicle starts on, and flat. Sloped: its observations
  // (whose elevations moments holds) lie on a slope; then it is no level and corrects nothing.
  bool surveyed = false;
  bool sloped = false;
  PlaneMoments moments;

  // Returns (x_l, y_l), the centre of the observed extent.
  Eigen::Vector2d centre_xy_m() const { return 0.5 * (min_xy_m + max_xy_m); }
  // Returns the distance from xy_world_m to the observed extent (0 inside it).
  double DistanceTo(const Eigen::Vector2d& xy_world_m) const;
};

enum class RangeUpdateStatus : uint8_t {
  kMatched,             // matched known level(s): altitude and those levels updated
  kMatchedSloped,       // matched only level(s) seen to slope: nothing changes
  kNewLevel,            // no known level at that elevation: a new level, altitude untouched
  kNotInitialized,      // Initialize() has not succeeded
  kNonFinite,           // the range, position or time is not finite (NaN: no return)
  kOutOfRange,          // negative range
  kTooOld,              // older than the state by more than max_range_delay_s
  kOutsideMahalanobis,  // within level_match_gate_m of level(s) but too many sigmas off
};

// Returns a short name of status ("matched", "new level", ...).
const char* RangeUpdateStatusName(RangeUpdateStatus status);

// What one range reading did.
struct RangeUpdateResult {
  RangeUpdateStatus status = RangeUpdateStatus::kNotInitialized;
  // The level elevation the reading implies (h-hat), NaN when rejected before it was computed.
  double predicted_level_elevation_m = NAN;
  // Reading minus prediction against the merged matched levels, and its Mahalanobis distance;
  // NaN when no level matched.
  double innovation_m = NAN;
  double mahalanobis = NAN;
  std::vector<int> matched_level_ids;
  int new_level_id = -1;
  // How many levels the final merge step removed (folded into others).
  int levels_merged = 0;

  // Returns whether the reading changed the estimate or the map.
  bool accepted() const {
    return status == RangeUpdateStatus::kMatched || status == RangeUpdateStatus::kMatchedSloped ||
           status == RangeUpdateStatus::kNewLevel;
  }
};

// The altitude SLAM of the paper's "Altitude estimation" section (after Gronska et al., with an
// upward sensor): a Kalman filter on (z, v_z, accelerometer bias) driven by the world vertical
// acceleration, corrected
// by down and up ranges against a levels map of ground and ceiling elevations that it builds
// (matching, mergeLevels, per-level Kalman filters, merging of levels closer than delta_2).
// z is the elevation of the range sensors' origin in the world frame. Thread-free; time is passed
// in.
class AltitudeEstimator {
 public:
  explicit AltitudeEstimator(const AltitudeEstimatorOptions& options);

  // Starts at altitude z0_m and vertical speed vz0_mps at time now, with a first ground level at
  // ground_elevation_m under xy_world_m (a vehicle starts landed on known ground; none: it starts
  // in flight, over nothing known); false and nothing changes when an input is not finite.
  bool Initialize(double z0_m, double vz0_mps, std::optional<double> ground_elevation_m,
                  const Eigen::Vector2d& xy_world_m, Time now);

  // Integrates the state from its time to now (x = A x + B a_z, Sigma = A Sigma A^T + R) with
  // az_world_mps2 (world vertical, gravity removed, up positive) as the mean acceleration over
  // that interval, held afterwards for range readings newer than the state; false and nothing
  // changes when not initialized, the input is not finite or now is earlier than the state.
  bool Predict(double az_world_mps2, Time now);

  // Fuses a vertical distance to the ground below, taken at xy_world_m at time now, with the
  // standard deviation range_stddev_m (NaN: range_noise_m). footprint: the points the reading
  // saw on that surface (offsets from xy_world_m, vertical distances on the scale of
  // vertical_range_m), which tell whether a level is flat; empty: the one point below.
  RangeUpdateResult UpdateDown(double vertical_range_m, const Eigen::Vector2d& xy_world_m, Time now,
                               double range_stddev_m = NAN,
                               const std::vector<SurfacePoint>& footprint = {});
  // Fuses a vertical distance to the ceiling above, the same way.
  RangeUpdateResult UpdateUp(double vertical_range_m, const Eigen::Vector2d& xy_world_m, Time now,
                             double range_stddev_m = NAN,
                             const std::vector<SurfacePoint>& footprint = {});

  // Adds a known level (a surveyed floor, say) of kind at elevation_m with variance_m2 observed at
  // xy_world_m, flat, and returns its id; -1 when an input is not finite or the
  // variance not positive.
  int AddLevel(LevelKind kind, double elevation_m, double variance_m2,
               const Eigen::Vector2d& xy_world_m);

  // Returns whether Initialize() has succeeded.
  bool initialized() const { return initialized_; }
  // Returns the time of the state.
  Time time() const { return time_; }
  // Returns the estimated altitude, m.
  double z_m() const { return x_[0]; }
  // Returns the estimated vertical speed, m/s, up positive.
  double vz_mps() const { return x_[1]; }
  // Returns the estimated accelerometer bias left after the caller's (world vertical), m/s².
  double accel_bias_mps2() const { return x_[2]; }
  // Returns the covariance of (z, v_z).
  Eigen::Matrix2d covariance() const { return sigma_.topLeftCorner<2, 2>(); }
  // Returns the covariance of (z, v_z, bias).
  const Eigen::Matrix3d& full_covariance() const { return sigma_; }
  // Returns the levels map.
  const std::vector<Level>& levels() const { return levels_; }
  // Returns the level with id, or nullptr.
  const Level* FindLevel(int id) const;
  // Returns the level of kind nearest the vehicle's altitude z_m on its side (ground: the highest
  // below, ceiling: the lowest above) among the flat levels observed within reach_m of
  // xy_world_m, or nullptr: what the operator sees as "the ground below, the ceiling above".
  const Level* LevelAround(LevelKind kind, const Eigen::Vector2d& xy_world_m, double z_m,
                           double reach_m = 0.5) const;

 private:
  RangeUpdateResult Update(LevelKind kind, double vertical_range_m,
                           const Eigen::Vector2d& xy_world_m, Time now, double range_stddev_m,
                           const std::vector<SurfacePoint>& footprint);
  int NewLevel(LevelKind kind, double elevation_m, double variance_m2,
               const Eigen::Vector2d& xy_world_m, bool surveyed);
  // The variance of level's elevation at xy (see level_verify_spread_m).
  double VarianceAt(const Level& level, const Eigen::Vector2d& xy) const;
  // Adds the reading's points at altitude z to the level's moments and judges it again.
  void Observe(Level* level, double z, double sign, const Eigen::Vector2d& xy, double range_m,
               const std::vector<SurfacePoint>& footprint) const;
  // Marks the level sloped when its observations lie on a plane steeper than level_max_slope_deg.
  void JudgeFlatness(Level* level) const;
  void Propagate(Time now);
  int MergeCloseLevels(LevelKind kind, const Eigen::Vector2d& xy_world_m);

  const AltitudeEstimatorOptions options_;
  bool initialized_ = false;
  Time time_{};
  double az_mps2_ = 0;                           // input held until the next Predict()
  Eigen::Vector3d x_ = Eigen::Vector3d::Zero();  // z, v_z, accelerometer bias
  Eigen::Matrix3d sigma_ = Eigen::Matrix3d::Zero();
  std::vector<Level> levels_;
  int next_level_id_ = 0;
};

}  // namespace kestrel::agent::slam
