#include "agent/slam/planar_slam.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>
#include <utility>

#include "shared/config/yaml_checker.h"

namespace kestrel::agent::slam {
namespace {

using geometry::NormalizeAngle;
using geometry::Pose2D;

constexpr double kLogTwoPi = 1.8378770664093453;

Eigen::Vector3d Difference(const Pose2D& a, const Pose2D& b) {  // a − b
  return Eigen::Vector3d(a.translation.x() - b.translation.x(),
                         a.translation.y() - b.translation.y(),
                         NormalizeAngle(a.yaw_rad - b.yaw_rad));
}

double LogGaussian(const Eigen::Vector3d& d, const Eigen::Matrix3d& cov) {
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(cov);
  const double log_det = ldlt.vectorD().array().abs().max(1e-300).log().sum();
  return -0.5 * (d.dot(ldlt.solve(d)) + log_det + 3 * kLogTwoPi);
}

}  // namespace

Eigen::Matrix3d RotateCovariance(const Eigen::Matrix3d& c, double yaw) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  r.topLeftCorner<2, 2>() << std::cos(yaw), -std::sin(yaw), std::sin(yaw), std::cos(yaw);
  return r * c * r.transpose();
}

const char* LocalizationStateName(LocalizationState state) {
  switch (state) {
    case LocalizationState::kOk:
      return "ok";
    case LocalizationState::kDegraded:
      return "degraded";
    case LocalizationState::kLost:
      return "lost";
  }
  return "?";
}

bool ParsePlanarSlamOptions(const YAML::Node& section, config::YamlChecker* checker,
                            PlanarSlamOptions* out) {
  PlanarSlamOptions o = *out;
  const std::string w = "slam";
  checker->OnlyKeys(
      section, w,
      {"particles", "proposal", "resample_ess_fraction", "insert_distance_m", "insert_angle_deg",
       "point_spacing_m", "refine_max_points", "refresh_after_scans", "degraded_match_score",
       "degraded_ess_fraction", "lost_after_scans", "layer_height_m", "layer_hysteresis_m", "lines",
       "walls", "grid", "matcher", "recent_scans", "recent_min_score"});
  checker->IntegerIn(section, "particles", w, 1, 1000, &o.particles);
  std::string proposal = o.proposal == Proposal::kImu ? "imu" : "scan_match";
  if (checker->Choice(section, "proposal", w, {"imu", "scan_match"}, &proposal))
    o.proposal = proposal == "imu" ? Proposal::kImu : Proposal::kScanMatch;
  checker->NumberIn(section, "resample_ess_fraction", w, 0, 1, &o.resample_ess_fraction);
  checker->NumberIn(section, "insert_distance_m", w, 0, 10, &o.insert_distance_m);
  double deg = o.insert_angle_rad * 180 / M_PI;
  if (checker->NumberIn(section, "insert_angle_deg", w, 0, 180, &deg))
    o.insert_angle_rad = deg * M_PI / 180;
  checker->NumberIn(section, "point_spacing_m", w, 0, 1, &o.point_spacing_m);
  checker->IntegerIn(section, "refine_max_points", w, 0, 100000, &o.refine_max_points);
  checker->IntegerIn(section, "refresh_after_scans", w, 0, 100000, &o.refresh_after_scans);
  checker->NumberIn(section, "degraded_match_score", w, 0, 1, &o.degraded_match_score);
  checker->NumberIn(section, "degraded_ess_fraction", w, 0, 1, &o.degraded_ess_fraction);
  checker->IntegerIn(section, "lost_after_scans", w, 1, 100000, &o.lost_after_scans);
  checker->NumberIn(section, "layer_height_m", w, 0, 1000, &o.layer_height_m);
  checker->NumberIn(section, "layer_hysteresis_m", w, 0, 100, &o.layer_hysteresis_m);
  checker->IntegerIn(section, "recent_scans", w, 0, 100, &o.recent_scans);
  checker->NumberIn(section, "recent_min_score", w, 0, 1, &o.recent_min_score);
  if (const YAML::Node l = section["lines"]) ParseLineExtractionOptions(l, checker, &o.lines);
  if (const YAML::Node s = section["walls"]) {
    const std::string ws = w + ".walls";
    checker->OnlyKeys(
        s, ws,
        {"new_landmark_gate", "initial_visibility", "associated_bonus", "remove_below",
         "max_visibility", "max_visible_range_m", "min_line_sigma_m", "min_line_sigma_deg"});
    checker->NumberIn(s, "new_landmark_gate", ws, 0.1, 100, &o.walls.new_landmark_gate);
    checker->IntegerIn(s, "initial_visibility", ws, 0, 1000, &o.walls.initial_visibility);
    checker->IntegerIn(s, "associated_bonus", ws, 0, 1000, &o.walls.associated_bonus);
    checker->IntegerIn(s, "remove_below", ws, -1000, 1000, &o.walls.remove_below);
    checker->IntegerIn(s, "max_visibility", ws, 1, 100000, &o.walls.max_visibility);
    checker->NumberIn(s, "max_visible_range_m", ws, 0.1, 1000, &o.walls.max_visible_range_m);
    checker->NumberIn(s, "min_line_sigma_m", ws, 0, 10, &o.walls.min_line_sigma_m);
    double sd = o.walls.min_line_sigma_rad * 180 / M_PI;
    if (checker->NumberIn(s, "min_line_sigma_deg", ws, 0, 90, &sd))
      o.walls.min_line_sigma_rad = sd * M_PI / 180;
  }
  if (const YAML::Node g = section["grid"]) {
    const std::string wg = w + ".grid";
    checker->OnlyKeys(
        g, wg,
        {"resolution_m", "hit_log_odds", "miss_log_odds", "max_log_odds", "max_grazing_gap_m"});
    checker->NumberIn(g, "resolution_m", wg, 0.005, 1, &o.grid.resolution_m);
    checker->NumberIn(g, "hit_log_odds", wg, 0.01, 10, &o.grid.hit_log_odds);
    checker->NumberIn(g, "miss_log_odds", wg, -10, 0, &o.grid.miss_log_odds);
    checker->NumberIn(g, "max_log_odds", wg, 0.1, 50, &o.grid.max_log_odds);
    checker->NumberIn(g, "max_grazing_gap_m", wg, 0, 10, &o.grid.max_grazing_gap_m);
  }
  if (const YAML::Node m = section["matcher"]) {
    const std::string wm = w + ".matcher";
    checker->OnlyKeys(
        m, wm,
        {"max_search_m", "max_search_deg", "search_step_deg", "refine_only_below_m",
         "refine_only_below_deg", "iterations", "converged_step_m", "converged_step_deg",
         "search_sigma_m", "search_free_penalty", "search_normal_bins", "search_prior_weight",
         "field_sigma_m", "residual_sigma", "independent_samples", "min_score"});
    ScanMatcherOptions& s = o.matcher;
    checker->NumberIn(m, "max_search_m", wm, 0, 10, &s.max_search_m);
    double d = s.max_search_rad * 180 / M_PI;
    if (checker->NumberIn(m, "max_search_deg", wm, 0, 180, &d)) s.max_search_rad = d * M_PI / 180;
    d = s.search_step_rad * 180 / M_PI;
    if (checker->NumberIn(m, "search_step_deg", wm, 0.01, 10, &d))
      s.search_step_rad = d * M_PI / 180;
    checker->NumberIn(m, "refine_only_below_m", wm, 0, 10, &s.refine_only_below_m);
    d = s.refine_only_below_rad * 180 / M_PI;
    if (checker->NumberIn(m, "refine_only_below_deg", wm, 0, 180, &d))
      s.refine_only_below_rad = d * M_PI / 180;
    checker->IntegerIn(m, "iterations", wm, 1, 100, &s.iterations);
    checker->NumberIn(m, "converged_step_m", wm, 0, 1, &s.converged_step_m);
    d = s.converged_step_rad * 180 / M_PI;
    if (checker->NumberIn(m, "converged_step_deg", wm, 0, 10, &d))
      s.converged_step_rad = d * M_PI / 180;
    checker->NumberIn(m, "search_sigma_m", wm, 0, 1, &s.search_sigma_m);
    checker->NumberIn(m, "search_free_penalty", wm, 0, 10, &s.search_free_penalty);
    checker->IntegerIn(m, "search_normal_bins", wm, 0, 180, &s.search_normal_bins);
    checker->NumberIn(m, "search_prior_weight", wm, 0, 10, &s.search_prior_weight);
    checker->NumberIn(m, "field_sigma_m", wm, 0.005, 1, &s.field_sigma_m);
    checker->NumberIn(m, "residual_sigma", wm, 0.01, 10, &s.residual_sigma);
    checker->NumberIn(m, "independent_samples", wm, 1, 100000, &s.independent_samples);
    checker->NumberIn(m, "min_score", wm, 0, 1, &s.min_score);
  }
  if (checker->ok()) *out = o;
  return checker->ok();
}

MotionPrior UnknownMotion(double dt_s, double max_speed_mps, double max_yaw_rate_radps) {
  MotionPrior prior;
  const double dt = std::max(0.0, dt_s);
  const double st = std::max(1e-3, max_speed_mps * dt / 3),
               sr = std::max(1e-3, max_yaw_rate_radps * dt / 3);
  prior.covariance = Eigen::Vector3d(st * st, st * st, sr * sr).asDiagonal();
  return prior;
}

struct PlanarSlam::Particle {
  explicit Particle(const OccupancyGridOptions& grid_options) : grid(grid_options) {}
  Pose2D pose;
  double log_weight = 0;
  std::vector<WallLandmark> walls;
  OccupancyGrid grid;     // of the current layer
  bool inserted = false;  // the grid holds a scan
  // The other layers' grids (layer_height_m), parked while the vehicle flies elsewhere.
  struct ParkedLayer {
    OccupancyGrid grid;
    bool inserted = false;
  };
  std::map<int, ParkedLayer> parked;
};

namespace {
ScanMatcherOptions WithoutFreePenalty(ScanMatcherOptions o) {
  o.search_free_penalty = 0;
  return o;
}
}  // namespace

PlanarSlam::PlanarSlam(const PlanarSlamOptions& options, uint64_t seed)
    : options_(options),
      matcher_(options.matcher),
      rng_(seed),
      recent_matcher_(WithoutFreePenalty(options.matcher)) {
  particles_.assign(static_cast<size_t>(std::max(1, options_.particles)), Particle(options_.grid));
}

PlanarSlam::~PlanarSlam() = default;

const std::vector<WallLandmark>& PlanarSlam::walls() const { return particles_[best_].walls; }
const OccupancyGrid& PlanarSlam::grid() const { return particles_[best_].grid; }

size_t PlanarSlam::grid_unshared_bytes() const {
  size_t bytes = 0;
  for (const Particle& p : particles_) {
    bytes += p.grid.unshared_bytes();
    for (const auto& [layer, parked] : p.parked) bytes += parked.grid.unshared_bytes();
  }
  return bytes;
}

int PlanarSlam::layers() const { return 1 + static_cast<int>(particles_[best_].parked.size()); }

void PlanarSlam::SelectLayer(double altitude_m) {
  const double h = options_.layer_height_m;
  if (h <= 0 || !std::isfinite(altitude_m)) return;
  const int band = static_cast<int>(std::floor(altitude_m / h));
  if (!have_layer_) {
    have_layer_ = true;
    layer_ = band;
    return;
  }
  const double hysteresis = options_.layer_hysteresis_m;
  if (altitude_m >= layer_ * h - hysteresis && altitude_m < (layer_ + 1) * h + hysteresis) return;
  for (Particle& k : particles_) {
    // A copy shares the tiles: parking the current grid costs nothing until one of them writes.
    Particle::ParkedLayer current{k.grid, k.inserted};
    if (const auto it = k.parked.find(band); it != k.parked.end()) {
      k.grid = std::move(it->second.grid);
      k.inserted = it->second.inserted;
      k.parked.erase(it);
    }  // else the new layer starts as the current one's copy
    k.parked.insert_or_assign(layer_, std::move(current));
  }
  layer_ = band;
}

namespace {

// The beams with a return as points in the body frame, at most one per spacing along the scan.
std::vector<Eigen::Vector2d> ScanPoints(const drivers::RangeScan& scan, double spacing_m) {
  std::vector<Eigen::Vector2d> points;
  points.reserve(scan.ranges_m.size());
  for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const float r = scan.ranges_m[i];
    if (!std::isfinite(r) || r < scan.range_min_m || r > scan.range_max_m || r <= 0) continue;
    const double a = scan.angle_min_rad + static_cast<double>(i) * scan.angle_increment_rad;
    const Eigen::Vector2d p(r * std::cos(a), r * std::sin(a));
    if (!points.empty() && (p - points.back()).squaredNorm() < spacing_m * spacing_m) continue;
    points.push_back(p);
  }
  return points;
}

}  // namespace

int PlanarSlam::UpdateParticle(Particle* k, const std::vector<LineFeature>& lines_seen,
                               const std::vector<Eigen::Vector2d>& refine_points,
                               const MotionPrior& prior, const Pose2D* correction,
                               const ScanMatch* refined, double* match_score) {
  // Prediction: the particle's pose moved by the prior's increment (the paper's ĝ).
  const Pose2D predicted = k->pose * prior.delta;
  const Eigen::Matrix3d predicted_cov = RotateCovariance(prior.covariance, k->pose.yaw_rad);
  Pose2D mean = predicted;
  Eigen::Matrix3d cov = predicted_cov;
  double log_weight = 0;
  *match_score = 0;
  bool scan_matched = false;

  // GMapping's improved proposal: the scan matched against this particle's own grid.
  if (options_.proposal == Proposal::kScanMatch && k->inserted && !refine_points.empty()) {
    const Pose2D start = correction ? predicted * *correction : predicted;
    const ScanMatch m = refined ? *refined
                                : matcher_.Refine(k->grid, refine_points, start, predicted,
                                                  predicted_cov.inverse());
    *match_score = m.score;
    // A young map explains little; the match still beats the bare prediction when it scores higher.
    if (m.converged || m.score > matcher_.Score(k->grid, refine_points, predicted, nullptr)) {
      scan_matched = m.converged;
      mean = m.world_T_body;
      cov = m.covariance;
      // The proposal's normalizer, as GMapping's weight: likelihood at the mode times the prior
      // there, times the proposal's spread.
      log_weight += m.log_likelihood + LogGaussian(Difference(mean, predicted), predicted_cov) +
                    0.5 * std::log(std::max(1e-300, cov.determinant()));
    } else {
      log_weight += m.log_likelihood;
    }
  }

  const WallLandmarkOptions& wo = options_.walls;
  std::vector<LineFeature> lines = lines_seen;
  for (LineFeature& line : lines) line.covariance = InflatedCovariance(line, wo);
  // The walls: maximum-likelihood association, then each associated line refines the pose
  // (FastSLAM 2.0's proposal with the paper's H_x) before the pose is sampled.
  const double gate2 = wo.new_landmark_gate * wo.new_landmark_gate;
  std::vector<int> association(lines.size(), -1);
  for (size_t i = 0; i < lines.size(); ++i) {
    const Eigen::Vector2d z(lines[i].r_m, lines[i].alpha_rad);
    double best = gate2;
    for (size_t j = 0; j < k->walls.size(); ++j) {
      const WallLandmark& wall = k->walls[j];
      const Eigen::Vector2d z_hat = PredictMeasurement(wall, mean);
      if (z_hat.x() <= 0) continue;
      const Eigen::Vector2d nu = Innovation(z, z_hat);
      const Eigen::Matrix2d hf = MeasurementJacobianWall(wall, mean);
      const Eigen::Matrix<double, 2, 3> hx = MeasurementJacobianPose(wall, mean);
      const Eigen::Matrix2d s =
          hf * wall.covariance * hf.transpose() + lines[i].covariance + hx * cov * hx.transpose();
      const double d2 = nu.dot(s.ldlt().solve(nu));
      if (d2 < best) {
        best = d2;
        association[i] = static_cast<int>(j);
      }
    }
  }
  // A wall seen by two lines keeps the nearer one only.
  for (size_t i = 0; i < lines.size(); ++i) {
    for (size_t i2 = i + 1; i2 < lines.size(); ++i2) {
      if (association[i] >= 0 && association[i] == association[i2]) association[i2] = -1;
    }
  }
  int associated = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    // After a trusted scan match the lines only map walls: the scan already holds their evidence
    // (counting it twice collapses the weights), and a wrong association would drag a good pose.
    if (scan_matched) {
      associated += association[i] >= 0;
      continue;
    }
    if (association[i] < 0) {
      log_weight += -0.5 * gate2;  // the paper's p0 for a line that starts a landmark
      continue;
    }
    ++associated;
    const WallLandmark& wall = k->walls[static_cast<size_t>(association[i])];
    const Eigen::Vector2d z(lines[i].r_m, lines[i].alpha_rad);
    const Eigen::Vector2d nu = Innovation(z, PredictMeasurement(wall, mean));
    const Eigen::Matrix2d hf = MeasurementJacobianWall(wall, mean);
    const Eigen::Matrix<double, 2, 3> hx = MeasurementJacobianPose(wall, mean);
    const Eigen::Matrix2d q = hf * wall.covariance * hf.transpose() + lines[i].covariance;
    const Eigen::Matrix2d s = hx * cov * hx.transpose() + q;
    const Eigen::LDLT<Eigen::Matrix2d> s_ldlt(s);
    log_weight += -0.5 * (nu.dot(s_ldlt.solve(nu)) + std::log(std::max(1e-300, s.determinant())) +
                          2 * kLogTwoPi);
    const Eigen::Matrix<double, 3, 2> gain = cov * hx.transpose() * s.inverse();
    const Eigen::Vector3d step = gain * nu;
    mean.translation += step.head<2>();
    mean.yaw_rad = NormalizeAngle(mean.yaw_rad + step.z());
    cov = (Eigen::Matrix3d::Identity() - gain * hx) * cov;
    cov = 0.5 * (cov + cov.transpose());
  }

  // Sample the pose from the proposal.
  Eigen::Matrix3d sample_cov = cov;
  sample_cov.diagonal() += Eigen::Vector3d(1e-6, 1e-6, 1e-7);  // keep the particles apart a little
  const Eigen::LLT<Eigen::Matrix3d> llt(sample_cov);
  std::normal_distribution<double> n01(0.0, 1.0);
  const Eigen::Vector3d e(n01(rng_), n01(rng_), n01(rng_));
  const Eigen::Vector3d d =
      llt.info() == Eigen::Success ? Eigen::Vector3d(llt.matrixL() * e) : Eigen::Vector3d::Zero();
  k->pose.translation = mean.translation + d.head<2>();
  k->pose.yaw_rad = NormalizeAngle(mean.yaw_rad + d.z());
  k->log_weight += log_weight;

  // The walls' EKFs from the sampled pose; new walls; the paper's visibility counters.
  std::vector<uint8_t> seen(k->walls.size(), 0);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (association[i] < 0) {
      k->walls.push_back(WallFromLine(lines_seen[i], k->pose, wo));
      seen.push_back(1);
      continue;
    }
    WallLandmark& wall = k->walls[static_cast<size_t>(association[i])];
    const Eigen::Vector2d z(lines[i].r_m, lines[i].alpha_rad);
    const Eigen::Vector2d nu = Innovation(z, PredictMeasurement(wall, k->pose));
    const Eigen::Matrix2d hf = MeasurementJacobianWall(wall, k->pose);
    const Eigen::Matrix2d s = hf * wall.covariance * hf.transpose() + lines[i].covariance;
    const Eigen::Matrix2d gain = wall.covariance * hf.transpose() * s.inverse();
    wall.mean += gain * nu;
    wall.covariance = (Eigen::Matrix2d::Identity() - gain * hf) * wall.covariance;
    wall.covariance = 0.5 * (wall.covariance + wall.covariance.transpose());
    Normalize(&wall);
    const Eigen::Vector2d tangent(-std::sin(wall.mean.y()), std::cos(wall.mean.y()));
    const double a = tangent.dot(k->pose * lines[i].start_m);
    const double b = tangent.dot(k->pose * lines[i].end_m);
    wall.extent_min_m = std::min({wall.extent_min_m, a, b});
    wall.extent_max_m = std::max({wall.extent_max_m, a, b});
    wall.visibility = std::min(wo.max_visibility, wall.visibility + wo.associated_bonus);
    seen[static_cast<size_t>(association[i])] = 1;
  }
  // Every wall in view is decremented each cycle, so that one not seen again fades out.
  size_t kept = 0;
  for (size_t j = 0; j < k->walls.size(); ++j) {
    WallLandmark& wall = k->walls[j];
    const double r_hat = PredictMeasurement(wall, k->pose).x();
    if (r_hat > 0 && r_hat < wo.max_visible_range_m) --wall.visibility;
    (void)seen;
    if (wall.visibility < wo.remove_below) continue;
    k->walls[kept++] = wall;
  }
  k->walls.resize(kept);

  return associated;
}

namespace {
// The correlative search's half-window: the prior's 3σ (world frame covariance c), capped.
std::pair<double, double> SearchWindow(const Eigen::Matrix3d& c, const ScanMatcherOptions& mo) {
  return {std::min(mo.max_search_m, 3 * std::sqrt(std::max(c(0, 0), c(1, 1)))),
          std::min(mo.max_search_rad, 3 * std::sqrt(c(2, 2)))};
}
}  // namespace

void PlanarSlam::RememberScan(const Pose2D& world_T_body, std::vector<Eigen::Vector2d> points) {
  if (options_.recent_scans <= 0) return;
  recent_.push_back({world_T_body, std::move(points)});
  while (static_cast<int>(recent_.size()) > options_.recent_scans) recent_.pop_front();
}

std::optional<MotionPrior> PlanarSlam::MotionFromRecentScans(
    const std::vector<Eigen::Vector2d>& points, const MotionPrior& prior) const {
  if (recent_.empty()) return std::nullopt;
  OccupancyGrid recent(options_.grid);
  for (const RecentScan& r : recent_) {
    std::vector<Eigen::Vector2d> ends(r.points.size());
    for (size_t i = 0; i < r.points.size(); ++i) ends[i] = r.world_T_body * r.points[i];
    recent.InsertRays(r.world_T_body.translation, ends, std::vector<uint8_t>(ends.size(), 1));
  }
  const ScanMatcherOptions& mo = options_.matcher;
  const Pose2D& from = recent_.back().world_T_body;
  const Eigen::Matrix3d c = RotateCovariance(prior.covariance, from.yaw_rad);
  const auto [window_m, window_rad] = SearchWindow(c, mo);
  const ScanMatch m =
      recent_matcher_.Search(recent, points, from * prior.delta, window_m, window_rad, &c);
  if (m.score < options_.recent_min_score) return std::nullopt;
  MotionPrior motion;
  motion.delta = from.Inverse() * m.world_T_body;
  // The match's spread in the frame of the pose it moved from (as a prior's is), with a floor:
  // it is one scan against a few.
  motion.covariance = RotateCovariance(m.covariance, -from.yaw_rad);
  motion.covariance.diagonal() += Eigen::Vector3d(0.05 * 0.05, 0.05 * 0.05, 0.035 * 0.035);
  return motion;
}

void PlanarSlam::Resample() {
  // Low-variance sampling (Thrun et al., Probabilistic Robotics, table 4.4).
  const size_t n = particles_.size();
  std::vector<double> w(n);
  const double max_log = std::max_element(particles_.begin(), particles_.end(),
                                          [](const Particle& a, const Particle& b) {
                                            return a.log_weight < b.log_weight;
                                          })
                             ->log_weight;
  for (size_t i = 0; i < n; ++i) w[i] = std::exp(particles_[i].log_weight - max_log);
  const double total = std::accumulate(w.begin(), w.end(), 0.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double step = total / static_cast<double>(n);
  double r = u01(rng_) * step, c = w[0];
  size_t i = 0;
  std::vector<Particle> next;
  next.reserve(n);
  for (size_t m = 0; m < n; ++m) {
    const double target = r + static_cast<double>(m) * step;
    while (target > c && i + 1 < n) c += w[++i];
    next.push_back(particles_[i]);  // grids share their tiles until one writes
    next.back().log_weight = 0;
  }
  particles_ = std::move(next);
}

void PlanarSlam::Estimate(SlamUpdate* out) const {
  const size_t n = particles_.size();
  double max_log = -1e300;
  for (const Particle& p : particles_) max_log = std::max(max_log, p.log_weight);
  std::vector<double> w(n);
  double total = 0;
  for (size_t i = 0; i < n; ++i) total += w[i] = std::exp(particles_[i].log_weight - max_log);
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  double sx = 0, sy = 0;
  for (size_t i = 0; i < n; ++i) {
    const double wi = w[i] / total;
    t += wi * particles_[i].pose.translation;
    sx += wi * std::cos(particles_[i].pose.yaw_rad);
    sy += wi * std::sin(particles_[i].pose.yaw_rad);
  }
  out->world_T_body.translation = t;
  out->world_T_body.yaw_rad = std::atan2(sy, sx);
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = Difference(particles_[i].pose, out->world_T_body);
    c += (w[i] / total) * d * d.transpose();
  }
  out->covariance = c;
}

SlamUpdate PlanarSlam::Update(const drivers::RangeScan& scan, const MotionPrior& prior) {
  return Update(scan, prior, NAN);
}

SlamUpdate PlanarSlam::Update(const drivers::RangeScan& scan, const MotionPrior& prior,
                              double altitude_m) {
  SelectLayer(altitude_m);
  SlamUpdate out = last_;
  out.resampled = false;
  std::vector<Eigen::Vector2d> points = ScanPoints(scan, options_.point_spacing_m);
  std::vector<Eigen::Vector2d> refine_points;
  const size_t max_refine = static_cast<size_t>(std::max(0, options_.refine_max_points));
  if (max_refine == 0 || points.size() <= max_refine) {
    refine_points = points;
  } else {
    refine_points.reserve(max_refine);
    for (size_t i = 0; i < max_refine; ++i)
      refine_points.push_back(points[i * points.size() / max_refine]);
  }
  LineExtractionStats stats;
  last_lines_ = ExtractLines(scan, options_.lines, &stats);
  const std::vector<LineFeature>& lines = last_lines_;
  out.lines_extracted = static_cast<int>(lines.size());
  const bool prior_ok = prior.covariance.allFinite() && std::isfinite(prior.delta.yaw_rad) &&
                        prior.delta.translation.allFinite();
  if (points.size() < 10 || !prior_ok) {
    // Nothing to localize against: the particles follow the prior, and health says why.
    if (prior_ok) {
      for (Particle& k : particles_) k.pose = k.pose * prior.delta;
    }
    out.used = false;
    out.health.reason =
        !prior_ok ? "motion prior is not finite" : "scan has fewer than 10 valid beams";
    ++degraded_scans_;
    out.health.state = degraded_scans_ >= options_.lost_after_scans ? LocalizationState::kLost
                                                                    : LocalizationState::kDegraded;
    Estimate(&out);
    last_ = out;
    return out;
  }
  ++scans_;
  if (scans_ == 1) {
    // The first scan starts every particle's map at the origin.
    for (Particle& k : particles_) {
      for (const LineFeature& line : lines)
        k.walls.push_back(WallFromLine(line, k.pose, options_.walls));
      std::vector<Eigen::Vector2d> ends(points.size());
      for (size_t i = 0; i < points.size(); ++i) ends[i] = k.pose * points[i];
      k.grid.InsertRays(k.pose.translation, ends, std::vector<uint8_t>(ends.size(), 1));
      k.inserted = true;
    }
    last_insert_ = Pose2D();
    out.used = true;
    out.landmarks = static_cast<int>(lines.size());
    out.health = SlamHealth();
    out.health.effective_sample_size = static_cast<double>(particles_.size());
    Estimate(&out);
    RememberScan(out.world_T_body, std::move(points));  // not used after this
    last_ = out;
    return out;
  }

  // The correlative search, when the prior leaves a wide window, once on the best particle: the
  // others start from their prediction moved by the same correction, then refine on their own map.
  // A tight prior is checked on the best particle instead: a match it cannot refine says the prior
  // is wrong (a clock that lies: the Intel log has a 30° turn stamped 10 ms after the previous
  // scan; a push), and the widest search decides.
  Pose2D correction;
  bool use_correction = false;
  MotionPrior used_prior = prior;
  // The best particle's refinement from its prediction, when the tight-prior check made it and
  // nothing changed the start or the prior since: its own update reuses it.
  std::optional<ScanMatch> best_refined;
  bool from_recent_scans = false;
  if (options_.proposal == Proposal::kScanMatch && particles_[best_].inserted) {
    const Particle& b = particles_[best_];
    const ScanMatcherOptions& mo = options_.matcher;
    const Eigen::Matrix3d c = RotateCovariance(prior.covariance, b.pose.yaw_rad);
    const auto [window_m, window_rad] = SearchWindow(c, mo);
    const Pose2D predicted = b.pose * prior.delta;
    ScanMatch m;
    bool widen = false;
    const bool searched =
        window_m > mo.refine_only_below_m || window_rad > mo.refine_only_below_rad;
    if (searched) {
      m = matcher_.Search(b.grid, points, predicted, window_m, window_rad, &c);
      // A match on the window's edge, or none, says the motion left the prior's window.
      const Eigen::Vector3d d = Difference(m.world_T_body, predicted);
      const bool on_edge = std::max(std::abs(d.x()), std::abs(d.y())) > 0.9 * window_m ||
                           std::abs(d.z()) > 0.9 * window_rad;
      if (m.converged) {
        correction = predicted.Inverse() * m.world_T_body;
        use_correction = true;
      }
      widen = (!m.converged || on_edge) &&
              (window_m < mo.max_search_m || window_rad < mo.max_search_rad);
    } else {
      m = matcher_.Refine(b.grid, refine_points, predicted, predicted, c.inverse());
      widen = !m.converged;
      best_refined = m;
    }
    if (widen) {
      const double st = mo.max_search_m / 3, sr = mo.max_search_rad / 3;
      const Eigen::Matrix3d wide_c = Eigen::Vector3d(st * st, st * st, sr * sr).asDiagonal();
      const ScanMatch wide =
          matcher_.Search(b.grid, points, predicted, mo.max_search_m, mo.max_search_rad, &wide_c);
      if (wide.converged && (!m.converged || wide.score > m.score)) {
        // The prior is disproved: this scan's motion counts as unknown within the widest window.
        correction = predicted.Inverse() * wide.world_T_body;
        use_correction = true;
        used_prior.covariance = wide_c;
        best_refined.reset();
      }
    }
    // Nothing in the map fits a wide prior (no inertial prediction): the motion matched against
    // the last scans is the prior. A tight prior is better than that match; it is kept.
    if (searched && !use_correction) {
      if (const std::optional<MotionPrior> motion = MotionFromRecentScans(points, used_prior)) {
        used_prior = *motion;
        from_recent_scans = true;
        best_refined.reset();
      }
    }
  }

  double associated = 0, score_sum = 0;
  std::vector<double> scores(particles_.size());
  for (size_t i = 0; i < particles_.size(); ++i) {
    const bool reuse = best_refined && static_cast<int>(i) == best_;
    associated += UpdateParticle(&particles_[i], lines, refine_points, used_prior,
                                 use_correction ? &correction : nullptr,
                                 reuse ? &*best_refined : nullptr, &scores[i]);
    score_sum += scores[i];
  }

  // Effective sample size of the normalized weights; resample when it is low.
  double max_log = -1e300;
  for (const Particle& p : particles_) max_log = std::max(max_log, p.log_weight);
  double sum = 0, sum2 = 0;
  size_t best = 0;
  for (size_t i = 0; i < particles_.size(); ++i) {
    const double w = std::exp(particles_[i].log_weight - max_log);
    sum += w;
    sum2 += w * w;
    if (particles_[i].log_weight > particles_[best].log_weight) best = i;
  }
  best_ = static_cast<int>(best);
  const double ess = sum * sum / sum2;
  out.health.effective_sample_size = ess;
  out.health.association_rate =
      lines.empty() ? 0 : associated / (static_cast<double>(lines.size()) * particles_.size());
  out.health.scan_match_score = scores[best];
  Estimate(&out);
  // The grids, once the estimate moved enough since they were last written: all particles write
  // the same scans, each from its own pose. Were each to decide on its own motion, those that
  // overestimate it would write more often, see more of what lies ahead in their maps, score
  // higher and win the resampling: the estimate would run ahead along a corridor.
  // A scan the best match does not explain rests on the prior alone: written, it would corrupt the
  // map (unless the recent scans measured the motion: then it maps the new room). One explained
  // only in part, scan after scan, means the map is stale here (another floor's walls seen through
  // an opening): writing it every refresh_after_scans lets the map follow.
  const bool matching = options_.proposal == Proposal::kScanMatch;
  const bool explained =
      !matching || scores[best] >= options_.matcher.min_score || from_recent_scans;
  const bool stale = matching && scores[best] < options_.degraded_match_score;
  ++scans_since_insert_;
  const Eigen::Vector3d moved = Difference(out.world_T_body, last_insert_);
  const bool refresh = stale && options_.refresh_after_scans > 0 &&
                       scans_since_insert_ >= options_.refresh_after_scans;
  if (explained && (refresh || moved.head<2>().norm() >= options_.insert_distance_m ||
                    std::abs(moved.z()) >= options_.insert_angle_rad)) {
    std::vector<Eigen::Vector2d> ends(points.size());
    const std::vector<uint8_t> hits(points.size(), 1);
    for (Particle& k : particles_) {
      for (size_t i = 0; i < points.size(); ++i) ends[i] = k.pose * points[i];
      k.grid.InsertRays(k.pose.translation, ends, hits);
      k.inserted = true;
    }
    last_insert_ = out.world_T_body;
    scans_since_insert_ = 0;
  }
  if (ess < options_.resample_ess_fraction * static_cast<double>(particles_.size())) {
    Resample();
    best_ = 0;
    out.resampled = true;
  } else {
    // Keep the weights bounded.
    for (Particle& p : particles_) p.log_weight -= max_log;
  }
  out.used = true;
  out.landmarks = static_cast<int>(particles_[best_].walls.size());
  RememberScan(out.world_T_body, std::move(points));  // not used after this

  // Health: a poor match (where matching applies) or a collapsed particle set.
  std::string reason;
  const bool matched = options_.proposal == Proposal::kScanMatch && scans_ > 1;
  if (matched && out.health.scan_match_score < options_.degraded_match_score) {
    reason = "scan match score " + std::to_string(out.health.scan_match_score) + " below " +
             std::to_string(options_.degraded_match_score);
  } else if (!matched && !lines.empty() && out.health.association_rate == 0 && scans_ > 1) {
    reason = "no wall associated";
  } else if (particles_.size() > 1 &&
             ess < options_.degraded_ess_fraction * static_cast<double>(particles_.size())) {
    reason =
        "effective sample size " + std::to_string(ess) + " of " + std::to_string(particles_.size());
  }
  degraded_scans_ = reason.empty() ? 0 : degraded_scans_ + 1;
  out.health.reason = reason;
  out.health.state = reason.empty()                                 ? LocalizationState::kOk
                     : degraded_scans_ >= options_.lost_after_scans ? LocalizationState::kLost
                                                                    : LocalizationState::kDegraded;
  last_ = out;
  return out;
}

}  // namespace kestrel::agent::slam
