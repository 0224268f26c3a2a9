#include "agent/slam/altitude_estimator.h"

#include <algorithm>
#include <cmath>

namespace kestrel::agent::slam {

bool ParseAltitudeEstimatorOptions(const YAML::Node& section, config::YamlChecker* checker,
                                   AltitudeEstimatorOptions* out) {
  AltitudeEstimatorOptions o = *out;
  const std::string w = "altitude_estimator";
  checker->OnlyKeys(section, w,
                    {"accel_noise_mps2_per_sqrt_hz", "range_noise_m", "level_search_radius_m",
                     "level_match_gate_m", "level_match_mahalanobis", "level_merge_threshold_m",
                     "max_range_delay_s", "initial_altitude_stddev_m",
                     "initial_vertical_speed_stddev_mps", "initial_ground_stddev_m"});
  checker->NumberIn(section, "accel_noise_mps2_per_sqrt_hz", w, 1e-6, 10,
                    &o.accel_noise_mps2_per_sqrt_hz);
  checker->NumberIn(section, "range_noise_m", w, 1e-4, 1, &o.range_noise_m);
  checker->NumberIn(section, "level_search_radius_m", w, 0, 100, &o.level_search_radius_m);
  checker->NumberIn(section, "level_match_gate_m", w, 1e-3, 10, &o.level_match_gate_m);
  checker->NumberIn(section, "level_match_mahalanobis", w, 0.5, 100, &o.level_match_mahalanobis);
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

std::optional<double> VerticalRange(const drivers::RangeReading& reading, double roll_rad,
                                    double pitch_rad) {
  if (!std::isfinite(roll_rad) || !std::isfinite(pitch_rad)) return std::nullopt;
  const size_t n = reading.ranges_m.size();
  const double width = std::isfinite(reading.segment_width_rad) ? reading.segment_width_rad : 0;
  // A down ray tilted by phi toward +y leans phi + roll from the nadir; an up ray phi - roll from
  // the zenith; pitch tilts both about y.
  const double roll_sign = reading.direction == drivers::RangeDirection::kDown ? 1 : -1;
  std::vector<double> vertical;
  vertical.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const double r = reading.ranges_m[i];
    if (!std::isfinite(r) || r <= 0 || r < reading.range_min_m) continue;
    if (reading.range_max_m > 0 && r > reading.range_max_m) continue;
    const double phi = (static_cast<double>(i) - 0.5 * static_cast<double>(n - 1)) * width;
    const double c = std::cos(phi + roll_sign * roll_rad) * std::cos(pitch_rad);
    if (c <= 0) continue;
    vertical.push_back(r * c);
  }
  if (vertical.empty()) return std::nullopt;
  const size_t m = vertical.size() / 2;
  std::nth_element(vertical.begin(), vertical.begin() + m, vertical.end());
  if (vertical.size() % 2 == 1) return vertical[m];
  const double upper = vertical[m];
  const double lower = *std::max_element(vertical.begin(), vertical.begin() + m);
  return 0.5 * (lower + upper);
}

AltitudeEstimator::AltitudeEstimator(const AltitudeEstimatorOptions& options) : options_(options) {}

bool AltitudeEstimator::Initialize(double z0_m, double vz0_mps, double ground_elevation_m,
                                   const Eigen::Vector2d& xy_world_m, Time now) {
  if (!std::isfinite(z0_m) || !std::isfinite(vz0_mps) || !std::isfinite(ground_elevation_m) ||
      !xy_world_m.allFinite()) {
    return false;
  }
  x_ = Eigen::Vector2d(z0_m, vz0_mps);
  sigma_.setZero();
  sigma_(0, 0) = options_.initial_altitude_stddev_m * options_.initial_altitude_stddev_m;
  sigma_(1, 1) =
      options_.initial_vertical_speed_stddev_mps * options_.initial_vertical_speed_stddev_mps;
  time_ = now;
  az_mps2_ = 0;
  levels_.clear();
  next_level_id_ = 0;
  initialized_ = true;
  AddLevel(LevelKind::kGround, ground_elevation_m,
           options_.initial_ground_stddev_m * options_.initial_ground_stddev_m, xy_world_m);
  return true;
}

void AltitudeEstimator::Propagate(Time now) {
  const double dt = ToSeconds(now - time_);
  time_ = now;
  if (dt <= 0) return;
  Eigen::Matrix2d a;
  a << 1, dt, 0, 1;
  const Eigen::Vector2d b(0.5 * dt * dt, dt);
  const double q = options_.accel_noise_mps2_per_sqrt_hz * options_.accel_noise_mps2_per_sqrt_hz;
  Eigen::Matrix2d r;
  r << dt * dt * dt / 3, dt * dt / 2, dt * dt / 2, dt;
  x_ = a * x_ + b * az_mps2_;
  sigma_ = a * sigma_ * a.transpose() + q * r;
  sigma_ = 0.5 * (sigma_ + sigma_.transpose());
}

bool AltitudeEstimator::Predict(double az_world_mps2, Time now) {
  if (!initialized_ || !std::isfinite(az_world_mps2) || now < time_) return false;
  az_mps2_ = az_world_mps2;
  Propagate(now);
  return true;
}

RangeUpdateResult AltitudeEstimator::UpdateDown(double vertical_range_m,
                                                const Eigen::Vector2d& xy_world_m, Time now) {
  return Update(LevelKind::kGround, vertical_range_m, xy_world_m, now);
}

RangeUpdateResult AltitudeEstimator::UpdateUp(double vertical_range_m,
                                              const Eigen::Vector2d& xy_world_m, Time now) {
  return Update(LevelKind::kCeiling, vertical_range_m, xy_world_m, now);
}

RangeUpdateResult AltitudeEstimator::Update(LevelKind kind, double range_m,
                                            const Eigen::Vector2d& xy, Time now) {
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

  // D = [1 -delay]: the altitude at the reading's time under constant speed (the paper's [1 0]
  // for a reading taken now).
  const Eigen::RowVector2d d(1, -delay_s);
  const double sign = kind == LevelKind::kGround ? -1 : 1;
  const double range_var = options_.range_noise_m * options_.range_noise_m;
  const double z_hat = d * x_;
  const double h_hat = z_hat + sign * range_m;  // ground: z - z_down; ceiling: z + z_up
  result.predicted_level_elevation_m = h_hat;

  std::vector<int> matched;
  std::vector<ElevationEstimate> candidates;
  for (int i = 0; i < static_cast<int>(levels_.size()); ++i) {
    const Level& l = levels_[i];
    if (l.kind != kind || l.DistanceTo(xy) > options_.level_search_radius_m) continue;
    if (std::abs(h_hat - l.elevation_m) > options_.level_match_gate_m) continue;
    matched.push_back(i);
    candidates.push_back({l.elevation_m, l.variance_m2});
  }

  if (matched.empty()) {
    // A new level; the altitude is left alone, which is what keeps it from jumping at a table
    // or a platform edge.
    result.status = RangeUpdateStatus::kNewLevel;
    result.new_level_id = AddLevel(kind, h_hat, d * sigma_ * d.transpose() + range_var, xy);
  } else {
    const std::optional<ElevationEstimate> merged = MergeLevels(candidates);
    // Q = sigma_range^2 + sigma_level^2; z = mu_ground + z_down (ceiling: mu_ceiling - z_up).
    const double s = d * sigma_ * d.transpose() + range_var + merged->variance_m2;
    const double innovation = (merged->mean_m - sign * range_m) - z_hat;
    result.innovation_m = innovation;
    result.mahalanobis = std::abs(innovation) / std::sqrt(s);
    for (const int i : matched) result.matched_level_ids.push_back(levels_[i].id);
    if (result.mahalanobis > options_.level_match_mahalanobis) {
      result.status = RangeUpdateStatus::kOutsideMahalanobis;
      return result;
    }
    result.status = RangeUpdateStatus::kMatched;
    const Eigen::Vector2d k = sigma_ * d.transpose() / s;
    x_ += k * innovation;
    // Joseph form of (I - K D) Sigma, which stays symmetric positive definite under rounding.
    const Eigen::Matrix2d i_kd = Eigen::Matrix2d::Identity() - k * d;
    sigma_ =
        i_kd * sigma_ * i_kd.transpose() + k * (range_var + merged->variance_m2) * k.transpose();
    sigma_ = 0.5 * (sigma_ + sigma_.transpose());

    // Each matched level gets its own 1-D Kalman update from the corrected altitude.
    const double h = d * x_ + sign * range_m;
    const double h_var = d * sigma_ * d.transpose() + range_var;
    for (const int i : matched) {
      Level& l = levels_[i];
      const double gain = l.variance_m2 / (l.variance_m2 + h_var);
      l.elevation_m += gain * (h - l.elevation_m);
      l.variance_m2 *= 1 - gain;
      l.min_xy_m = l.min_xy_m.cwiseMin(xy);
      l.max_xy_m = l.max_xy_m.cwiseMax(xy);
      ++l.observations;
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
    levels_.erase(levels_.begin() + best_j);
    ++merged_count;
  }
}

int AltitudeEstimator::AddLevel(LevelKind kind, double elevation_m, double variance_m2,
                                const Eigen::Vector2d& xy_world_m) {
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
  levels_.push_back(l);
  return l.id;
}

const Level* AltitudeEstimator::FindLevel(int id) const {
  for (const Level& l : levels_) {
    if (l.id == id) return &l;
  }
  return nullptr;
}

}  // namespace kestrel::agent::slam
