#include "agent/slam/altitude_estimator.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace kestrel::agent::slam {

bool ParseAltitudeEstimatorOptions(const YAML::Node& section, config::YamlChecker* checker,
                                   AltitudeEstimatorOptions* out) {
  AltitudeEstimatorOptions o = *out;
  const std::string w = "altitude_estimator";
  checker->OnlyKeys(
      section, w,
      {"accel_noise_mps2_per_sqrt_hz", "accel_bias_random_walk_mps2_per_sqrt_s",
       "initial_accel_bias_stddev_mps2", "range_noise_m", "level_search_radius_m",
       "level_match_gate_m", "level_match_mahalanobis", "level_verify_spread_m",
       "level_max_slope_deg", "level_unverified_slope_deg", "level_unverified_stddev_m",
       "level_merge_threshold_m", "max_range_delay_s", "initial_altitude_stddev_m",
       "initial_vertical_speed_stddev_mps", "initial_ground_stddev_m"});
  checker->NumberIn(section, "accel_noise_mps2_per_sqrt_hz", w, 1e-6, 10,
                    &o.accel_noise_mps2_per_sqrt_hz);
  checker->NumberIn(section, "accel_bias_random_walk_mps2_per_sqrt_s", w, 0, 1,
                    &o.accel_bias_random_walk_mps2_per_sqrt_s);
  checker->NumberIn(section, "initial_accel_bias_stddev_mps2", w, 0, 10,
                    &o.initial_accel_bias_stddev_mps2);
  checker->NumberIn(section, "range_noise_m", w, 1e-4, 1, &o.range_noise_m);
  checker->NumberIn(section, "level_search_radius_m", w, 0, 100, &o.level_search_radius_m);
  checker->NumberIn(section, "level_match_gate_m", w, 1e-3, 10, &o.level_match_gate_m);
  checker->NumberIn(section, "level_match_mahalanobis", w, 0.5, 100, &o.level_match_mahalanobis);
  checker->NumberIn(section, "level_verify_spread_m", w, 0.001, 100, &o.level_verify_spread_m);
  checker->NumberIn(section, "level_max_slope_deg", w, 0.1, 89, &o.level_max_slope_deg);
  checker->NumberIn(section, "level_unverified_slope_deg", w, 0.1, 89,
                    &o.level_unverified_slope_deg);
  checker->NumberIn(section, "level_unverified_stddev_m", w, 0, 10, &o.level_unverified_stddev_m);
  checker->NumberIn(section, "level_merge_threshold_m", w, 0, 10, &o.level_merge_threshold_m);
  checker->NumberIn(section, "max_range_delay_s", w, 0, 1, &o.max_range_delay_s);
  checker->NumberIn(section, "initial_altitude_stddev_m", w, 1e-6, 100,
                    &o.initial_altitude_stddev_m);
  checker->NumberIn(section, "initial_vertical_speed_stddev_mps", w, 1e-6, 100,
                    &o.initial_vertical_speed_stddev_mps);
  checker->NumberIn(section, "initial_ground_stddev_m", w, 1e-6, 100, &o.initial_ground_stddev_m);
  if (checker->ok()) *out = o;
  return checker->ok();
}

std::optional<ElevationEstimate> MergeLevels(const std::vector<ElevationEstimate>& levels) {
  if (levels.empty()) return std::nullopt;
  double scale = 0;
  for (const auto& l : levels) {
    if (!std::isfinite(l.mean_m) || !std::isfinite(l.variance_m2) || !(l.variance_m2 > 0)) {
      return std::nullopt;
    }
    scale = std::max(scale, l.variance_m2);
  }
  // The formula is homogeneous in the variances: dividing them all by the largest keeps the
  // products of many small variances from underflowing, and the variance is scaled back.
  const size_t n = levels.size();
  double numerator = 0;
  double denominator = 0;
  double product_all = 1;
  for (size_t k = 0; k < n; ++k) {
    double product_others = 1;
    for (size_t j = 0; j < n; ++j) {
      if (j != k) product_others *= levels[j].variance_m2 / scale;
    }
    numerator += levels[k].mean_m * product_others;
    denominator += product_others;
    product_all *= levels[k].variance_m2 / scale;
  }
  if (!(denominator > 0)) return std::nullopt;
  return ElevationEstimate{numerator / denominator, scale * product_all / denominator};
}

double Level::DistanceTo(const Eigen::Vector2d& xy_world_m) const {
  const Eigen::Vector2d outside =
      (min_xy_m - xy_world_m).cwiseMax(xy_world_m - max_xy_m).cwiseMax(0.0);
  return outside.norm();
}

const char* RangeUpdateStatusName(RangeUpdateStatus status) {
  switch (status) {
    case RangeUpdateStatus::kMatched:
      return "matched";
    case RangeUpdateStatus::kMatchedSloped:
      return "matched a level seen to slope";
    case RangeUpdateStatus::kNewLevel:
      return "new level";
    case RangeUpdateStatus::kNotInitialized:
      return "not initialized";
    case RangeUpdateStatus::kNonFinite:
      return "non-finite input";
    case RangeUpdateStatus::kOutOfRange:
      return "negative range";
    case RangeUpdateStatus::kTooOld:
      return "older than max_range_delay_s";
    case RangeUpdateStatus::kOutsideMahalanobis:
      return "innovation outside the Mahalanobis gate";
  }
  return "?";
}

AltitudeEstimator::AltitudeEstimator(const AltitudeEstimatorOptions& options) : options_(options) {}

bool AltitudeEstimator::Initialize(double z0_m, double vz0_mps,
                                   std::optional<double> ground_elevation_m,
                                   const Eigen::Vector2d& xy_world_m, Time now) {
  if (!std::isfinite(z0_m) || !std::isfinite(vz0_mps) ||
      (ground_elevation_m && !std::isfinite(*ground_elevation_m)) || !xy_world_m.allFinite()) {
    return false;
  }
  x_ = Eigen::Vector3d(z0_m, vz0_mps, 0);
  sigma_.setZero();
  sigma_(0, 0) = options_.initial_altitude_stddev_m * options_.initial_altitude_stddev_m;
  sigma_(1, 1) =
      options_.initial_vertical_speed_stddev_mps * options_.initial_vertical_speed_stddev_mps;
  sigma_(2, 2) = options_.initial_accel_bias_stddev_mps2 * options_.initial_accel_bias_stddev_mps2;
  time_ = now;
  az_mps2_ = 0;
  levels_.clear();
  next_level_id_ = 0;
  initialized_ = true;
  if (ground_elevation_m) {
    NewLevel(LevelKind::kGround, *ground_elevation_m,
             options_.initial_ground_stddev_m * options_.initial_ground_stddev_m, xy_world_m,
             /*surveyed=*/true);
  }
  return true;
}

void AltitudeEstimator::Propagate(Time now) {
  const double dt = ToSeconds(now - time_);
  time_ = now;
  if (dt <= 0) return;
  // The measured acceleration less the bias: z'' = a_z - b.
  Eigen::Matrix3d a;
  a << 1, dt, -0.5 * dt * dt, 0, 1, -dt, 0, 0, 1;
  const Eigen::Vector3d b(0.5 * dt * dt, dt, 0);
  const double q = options_.accel_noise_mps2_per_sqrt_hz * options_.accel_noise_mps2_per_sqrt_hz;
  const double qb = options_.accel_bias_random_walk_mps2_per_sqrt_s *
                    options_.accel_bias_random_walk_mps2_per_sqrt_s;
  Eigen::Matrix3d r = Eigen::Matrix3d::Zero();
  r(0, 0) = q * dt * dt * dt / 3;
  r(0, 1) = r(1, 0) = q * dt * dt / 2;
  r(1, 1) = q * dt;
  r(2, 2) = qb * dt;
  x_ = a * x_ + b * az_mps2_;
  sigma_ = a * sigma_ * a.transpose() + r;
  sigma_ = 0.5 * (sigma_ + sigma_.transpose());
}

bool AltitudeEstimator::Predict(double az_world_mps2, Time now) {
  if (!initialized_ || !std::isfinite(az_world_mps2) || now < time_) return false;
  az_mps2_ = az_world_mps2;
  Propagate(now);
  return true;
}

RangeUpdateResult AltitudeEstimator::UpdateDown(double vertical_range_m,
                                                const Eigen::Vector2d& xy_world_m, Time now,
                                                double range_stddev_m,
                                                const std::vector<SurfacePoint>& footprint) {
  return Update(LevelKind::kGround, vertical_range_m, xy_world_m, now, range_stddev_m, footprint);
}

RangeUpdateResult AltitudeEstimator::UpdateUp(double vertical_range_m,
                                              const Eigen::Vector2d& xy_world_m, Time now,
                                              double range_stddev_m,
                                              const std::vector<SurfacePoint>& footprint) {
  return Update(LevelKind::kCeiling, vertical_range_m, xy_world_m, now, range_stddev_m, footprint);
}

void AltitudeEstimator::Observe(Level* l, double z, double sign, const Eigen::Vector2d& xy,
                                double range_m, const std::vector<SurfacePoint>& footprint) const {
  if (footprint.empty()) {
    l->moments.Add(xy, z + sign * range_m);
  } else {
    for (const SurfacePoint& p : footprint)
      l->moments.Add(xy + p.offset_xy_m, z + sign * p.vertical_m);
  }
  JudgeFlatness(l);
}

void AltitudeEstimator::JudgeFlatness(Level* l) const {
  if (l->surveyed) return;
  const PlaneGradient fit = l->moments.Fit(options_.level_verify_spread_m);
  l->sloped = fit.gradient.norm() > std::tan(options_.level_max_slope_deg * M_PI / 180);
}

double AltitudeEstimator::VarianceAt(const Level& l, const Eigen::Vector2d& xy) const {
  // How far xy lies beyond where the level has been seen, along each principal direction of its
  // observed points: flat as measured along a direction they spread in, unknown along others.
  const Eigen::Vector2d beyond = xy - xy.cwiseMax(l.min_xy_m).cwiseMin(l.max_xy_m);
  const double known = std::tan(options_.level_max_slope_deg * M_PI / 180);
  const double unknown = std::tan(options_.level_unverified_slope_deg * M_PI / 180);
  Eigen::Vector2d mean;
  Eigen::Matrix2d cov;
  if (l.surveyed || !l.moments.Spread(&mean, &cov)) {
    const double slope = l.surveyed ? known : unknown;
    return l.variance_m2 + slope * slope * beyond.squaredNorm();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  double extra = 0;
  bool flat_both_ways = true;
  for (int i = 0; i < 2; ++i) {
    const double spread = std::sqrt(std::max(0.0, eig.eigenvalues()(i)));
    const bool verified = spread >= options_.level_verify_spread_m;
    flat_both_ways = flat_both_ways && verified;
    const double slope = verified ? known : unknown;
    const double d = eig.eigenvectors().col(i).dot(beyond);
    extra += slope * slope * d * d;
  }
  // Seen along one line only, it may be a slope's contour that a few centimetres aside lies
  // elsewhere: it must not outweigh a level known flat both ways.
  if (!flat_both_ways)
    extra += options_.level_unverified_stddev_m * options_.level_unverified_stddev_m;
  return l.variance_m2 + extra;
}

RangeUpdateResult AltitudeEstimator::Update(LevelKind kind, double range_m,
                                            const Eigen::Vector2d& xy, Time now,
                                            double range_stddev_m,
                                            const std::vector<SurfacePoint>& footprint) {
  RangeUpdateResult result;
  if (!initialized_) return result;
  if (!std::isfinite(range_m) || !xy.allFinite()) {
    result.status = RangeUpdateStatus::kNonFinite;
    return result;
  }
  if (range_m < 0) {
    result.status = RangeUpdateStatus::kOutOfRange;
    return result;
  }
  const double delay_s = now < time_ ? ToSeconds(time_ - now) : 0;
  if (delay_s > options_.max_range_delay_s) {
    result.status = RangeUpdateStatus::kTooOld;
    return result;
  }
  if (now > time_) Propagate(now);

  // D = [1 -delay 0]: the altitude at the reading's time under constant speed (the paper's [1 0]
  // for a reading taken now).
  const Eigen::RowVector3d d(1, -delay_s, 0);
  const double sign = kind == LevelKind::kGround ? -1 : 1;
  const double range_sd =
      std::isfinite(range_stddev_m) && range_stddev_m > 0 ? range_stddev_m : options_.range_noise_m;
  const double range_var = range_sd * range_sd;
  const double z_hat = d * x_;
  const double h_hat = z_hat + sign * range_m;  // ground: z - z_down; ceiling: z + z_up
  result.predicted_level_elevation_m = h_hat;

  // C: the close levels at that elevation, each with its variance here; sloped ones correct
  // nothing.
  std::vector<int> matched;
  std::vector<ElevationEstimate> levels;
  for (int i = 0; i < static_cast<int>(levels_.size()); ++i) {
    const Level& l = levels_[i];
    if (l.kind != kind || l.DistanceTo(xy) > options_.level_search_radius_m) continue;
    if (std::abs(h_hat - l.elevation_m) > options_.level_match_gate_m) continue;
    matched.push_back(i);
    if (!l.sloped) levels.push_back({l.elevation_m, VarianceAt(l, xy)});
  }

  if (matched.empty()) {
    // A new level; the altitude is left alone, which is what keeps it from jumping at a table
    // or a platform edge.
    result.status = RangeUpdateStatus::kNewLevel;
    result.new_level_id =
        NewLevel(kind, h_hat, d * sigma_ * d.transpose() + range_var, xy, /*surveyed=*/false);
    if (Level* l = levels_.empty() ? nullptr : &levels_.back(); l && l->id == result.new_level_id)
      Observe(l, z_hat, sign, xy, range_m, footprint);
  } else {
    for (const int i : matched) result.matched_level_ids.push_back(levels_[i].id);
    if (levels.empty()) {
      result.status = RangeUpdateStatus::kMatchedSloped;
      return result;
    }
    const std::optional<ElevationEstimate> merged = MergeLevels(levels);
    // Q = sigma_range^2 + sigma_level^2; z = mu_ground + z_down (ceiling: mu_ceiling - z_up).
    const double s = d * sigma_ * d.transpose() + range_var + merged->variance_m2;
    const double innovation = (merged->mean_m - sign * range_m) - z_hat;
    result.innovation_m = innovation;
    result.mahalanobis = std::abs(innovation) / std::sqrt(s);
    if (result.mahalanobis > options_.level_match_mahalanobis) {
      result.status = RangeUpdateStatus::kOutsideMahalanobis;
      return result;
    }
    result.status = RangeUpdateStatus::kMatched;
    const Eigen::Vector3d k = sigma_ * d.transpose() / s;
    x_ += k * innovation;
    // Joseph form of (I - K D) Sigma, which stays symmetric positive definite under rounding.
    const Eigen::Matrix3d i_kd = Eigen::Matrix3d::Identity() - k * d;
    sigma_ =
        i_kd * sigma_ * i_kd.transpose() + k * (range_var + merged->variance_m2) * k.transpose();
    sigma_ = 0.5 * (sigma_ + sigma_.transpose());

    // Each matched level gets its own 1-D Kalman update from the corrected altitude.
    const double z = d * x_;
    const double h = z + sign * range_m;
    const double h_var = d * sigma_ * d.transpose() + range_var;
    for (const int i : matched) {
      Level& l = levels_[i];
      const double gain = l.variance_m2 / (l.variance_m2 + h_var);
      l.elevation_m += gain * (h - l.elevation_m);
      l.variance_m2 *= 1 - gain;
      l.min_xy_m = l.min_xy_m.cwiseMin(xy);
      l.max_xy_m = l.max_xy_m.cwiseMax(xy);
      ++l.observations;
      Observe(&l, z, sign, xy, range_m, footprint);
    }
  }
  result.levels_merged = MergeCloseLevels(kind, xy);
  return result;
}

int AltitudeEstimator::MergeCloseLevels(LevelKind kind, const Eigen::Vector2d& xy) {
  int merged_count = 0;
  for (;;) {
    int best_i = -1;
    int best_j = -1;
    double best_gap = options_.level_merge_threshold_m;
    for (int i = 0; i < static_cast<int>(levels_.size()); ++i) {
      const Level& a = levels_[i];
      if (a.kind != kind || a.DistanceTo(xy) > options_.level_search_radius_m) continue;
      for (int j = i + 1; j < static_cast<int>(levels_.size()); ++j) {
        const Level& b = levels_[j];
        if (b.kind != kind || b.DistanceTo(xy) > options_.level_search_radius_m) continue;
        const double gap = std::abs(a.elevation_m - b.elevation_m);
        if (gap < best_gap) {
          best_gap = gap;
          best_i = i;
          best_j = j;
        }
      }
    }
    if (best_i < 0) return merged_count;
    // Pairwise merging of the closest pair first equals mergeLevels over the group, since
    // inverse-variance fusion is associative.
    Level& a = levels_[best_i];
    const Level& b = levels_[best_j];
    const ElevationEstimate m =
        *MergeLevels({{a.elevation_m, a.variance_m2}, {b.elevation_m, b.variance_m2}});
    a.id = std::min(a.id, b.id);
    a.elevation_m = m.mean_m;
    a.variance_m2 = m.variance_m2;
    a.min_xy_m = a.min_xy_m.cwiseMin(b.min_xy_m);
    a.max_xy_m = a.max_xy_m.cwiseMax(b.max_xy_m);
    a.observations += b.observations;
    a.surveyed = a.surveyed || b.surveyed;
    a.moments.Merge(b.moments);
    JudgeFlatness(&a);
    levels_.erase(levels_.begin() + best_j);
    ++merged_count;
  }
}

int AltitudeEstimator::AddLevel(LevelKind kind, double elevation_m, double variance_m2,
                                const Eigen::Vector2d& xy_world_m) {
  return NewLevel(kind, elevation_m, variance_m2, xy_world_m, /*surveyed=*/true);
}

int AltitudeEstimator::NewLevel(LevelKind kind, double elevation_m, double variance_m2,
                                const Eigen::Vector2d& xy_world_m, bool surveyed) {
  if (!std::isfinite(elevation_m) || !std::isfinite(variance_m2) || !(variance_m2 > 0) ||
      !xy_world_m.allFinite()) {
    return -1;
  }
  Level l;
  l.id = next_level_id_++;
  l.kind = kind;
  l.elevation_m = elevation_m;
  l.variance_m2 = variance_m2;
  l.min_xy_m = xy_world_m;
  l.max_xy_m = xy_world_m;
  l.observations = 1;
  l.surveyed = surveyed;
  levels_.push_back(l);
  return l.id;
}

const Level* AltitudeEstimator::FindLevel(int id) const {
  for (const Level& l : levels_) {
    if (l.id == id) return &l;
  }
  return nullptr;
}

const Level* AltitudeEstimator::LevelAround(LevelKind kind, const Eigen::Vector2d& xy_world_m,
                                            double z_m, double reach_m) const {
  const Level* best = nullptr;
  for (const Level& l : levels_) {
    if (l.kind != kind || l.sloped || l.DistanceTo(xy_world_m) > reach_m) continue;
    const bool on_side = kind == LevelKind::kGround ? l.elevation_m < z_m : l.elevation_m > z_m;
    if (!on_side) continue;
    if (best == nullptr || std::abs(l.elevation_m - z_m) < std::abs(best->elevation_m - z_m))
      best = &l;
  }
  return best;
}

}  // namespace kestrel::agent::slam
