#include "agent/sim/range_sensor_sim.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace kestrel::agent::sim {
namespace {

constexpr float kNoReturn = std::numeric_limits<float>::quiet_NaN();
constexpr double kDegPerRad = 180.0 / M_PI;

std::string Num(double v) { return YAML::Node(v).as<std::string>(); }

}  // namespace

RangeSensorOptions MaxSonarEz4Options() { return RangeSensorOptions{}; }

RangeSensorOptions LeddarM16Options() {
  RangeSensorOptions o;
  o.model = RangeSensorModel::kLeddar;
  o.rate_hz = 50;
  o.range_min_m = 0.0;
  o.range_max_m = 50.0;
  o.resolution_m = 0.01;
  o.noise_stddev_m = 0.025;
  o.noise_stddev_per_m = 0.0;
  o.clamp_below_min = true;      // the M16 measures from 0 m: only noise goes below
  o.max_without_return = false;  // a segment without a detection has no value
  o.reference_albedo = 0.9;
  o.max_incidence_rad = 85.0 / kDegPerRad;
  return o;
}

std::string RangeSensorOptionsProblem(const RangeSensorOptions& o) {
  if (!(o.rate_hz > 0) || o.rate_hz > 10000) return "rate_hz must lie in (0, 10000]";
  if (!(o.range_min_m >= 0) || !(o.range_max_m > o.range_min_m) || !std::isfinite(o.range_max_m))
    return "the range limits must satisfy 0 <= range_min_m (" + Num(o.range_min_m) +
           ") < range_max_m (" + Num(o.range_max_m) + ")";
  if (!(o.resolution_m >= 0) || !(o.noise_stddev_m >= 0) || !(o.noise_stddev_per_m >= 0))
    return "resolution and noise must not be negative";
  if (!(o.reference_albedo >= 0) || o.reference_albedo > 1)
    return "reference_albedo must lie in [0, 1]";
  if (!(o.max_incidence_rad > 0) || o.max_incidence_rad > M_PI / 2 + 1e-12)
    return "the maximum incidence must lie in (0°, 90°]";
  if (o.model == RangeSensorModel::kSonar) {
    if (!(o.cone_half_angle_rad > 0) || o.cone_half_angle_rad >= M_PI / 2)
      return "the cone half-angle must lie in (0°, 90°)";
    if (o.cone_rings < 0 || o.cone_rings > 20) return "cone_rings must lie in [0, 20]";
  } else {
    if (o.segments < 1 || o.segments > 256) return "segments must lie in [1, 256]";
    if (!(o.segment_width_rad > 0) || !(o.segment_height_rad > 0) ||
        o.segments * o.segment_width_rad >= M_PI || o.segment_height_rad >= M_PI)
      return "the segments must have a positive size and span less than 180°";
    if (o.rays_across_segment < 1 || o.rays_along_segment < 1 ||
        o.rays_across_segment * o.rays_along_segment > 400)
      return "each segment needs 1 to 400 rays";
  }
  if (!o.up_mount_position_body_m.allFinite() || !o.down_mount_position_body_m.allFinite())
    return "the mounts must be finite";
  return "";
}

bool ParseRangeSensorOptions(const YAML::Node& section, config::YamlChecker* checker,
                             RangeSensorOptions* out) {
  const std::string w = "range_sensor";
  if (!section.IsDefined()) {  // a missing key of a const map: a node without a mark
    checker->Error("no 'range_sensor' section");
    return false;
  }
  if (!section.IsMap()) {
    checker->Error(section, "range_sensor must be a map");
    return false;
  }
  const size_t errors_before = checker->errors().size();
  std::string model = out->model == RangeSensorModel::kLeddar ? "leddar" : "sonar";
  const std::string model_before = model;
  checker->Choice(section, "model", w, {"sonar", "leddar"}, &model);
  RangeSensorOptions o = model == model_before ? *out
                         : model == "leddar"   ? LeddarM16Options()
                                               : MaxSonarEz4Options();
  const bool sonar = o.model == RangeSensorModel::kSonar;

  std::set<std::string> keys = {"model",
                                "rate_hz",
                                "range_min_m",
                                "range_max_m",
                                "resolution_m",
                                "noise_stddev_m",
                                "noise_stddev_per_m",
                                "clamp_below_min",
                                "max_without_return",
                                "reference_albedo",
                                "max_incidence_deg",
                                "up_mount_position_body_m",
                                "down_mount_position_body_m"};
  if (sonar) {
    keys.insert({"cone_half_angle_deg", "cone_rings"});
  } else {
    keys.insert({"segments", "segment_width_deg", "segment_height_deg", "rays_across_segment",
                 "rays_along_segment"});
  }
  checker->OnlyKeys(section, w + " (model " + model + ")", keys);
  auto degrees = [&](const char* key, double min, double max, double* rad) {
    double deg = *rad * kDegPerRad;
    if (checker->NumberIn(section, key, w, min, max, &deg)) *rad = deg / kDegPerRad;
  };
  checker->NumberIn(section, "rate_hz", w, 1e-3, 10000, &o.rate_hz);
  checker->NumberIn(section, "range_min_m", w, 0, 1000, &o.range_min_m);
  checker->NumberIn(section, "range_max_m", w, 1e-3, 1000, &o.range_max_m);
  checker->NumberIn(section, "resolution_m", w, 0, 1, &o.resolution_m);
  checker->NumberIn(section, "noise_stddev_m", w, 0, 10, &o.noise_stddev_m);
  checker->NumberIn(section, "noise_stddev_per_m", w, 0, 1, &o.noise_stddev_per_m);
  checker->Boolean(section, "clamp_below_min", w, &o.clamp_below_min);
  checker->Boolean(section, "max_without_return", w, &o.max_without_return);
  checker->NumberIn(section, "reference_albedo", w, 0, 1, &o.reference_albedo);
  degrees("max_incidence_deg", 1e-6, 90, &o.max_incidence_rad);
  if (sonar) {
    degrees("cone_half_angle_deg", 1e-3, 89, &o.cone_half_angle_rad);
    checker->IntegerIn(section, "cone_rings", w, 0, 20, &o.cone_rings);
  } else {
    checker->IntegerIn(section, "segments", w, 1, 256, &o.segments);
    degrees("segment_width_deg", 1e-3, 179, &o.segment_width_rad);
    degrees("segment_height_deg", 1e-3, 179, &o.segment_height_rad);
    checker->IntegerIn(section, "rays_across_segment", w, 1, 400, &o.rays_across_segment);
    checker->IntegerIn(section, "rays_along_segment", w, 1, 400, &o.rays_along_segment);
  }
  checker->Vector(section, "up_mount_position_body_m", w, 3, o.up_mount_position_body_m.data(),
                  false);
  checker->Vector(section, "down_mount_position_body_m", w, 3, o.down_mount_position_body_m.data(),
                  false);
  if (checker->errors().size() != errors_before) return false;
  const std::string problem = RangeSensorOptionsProblem(o);
  if (!problem.empty()) {
    checker->Error(section, "range_sensor: " + problem);
    return false;
  }
  *out = o;
  return true;
}

RangeSensorSim::RangeSensorSim(const RangeSensorOptions& options, drivers::RangeDirection direction,
                               const RayCaster* world, uint64_t seed)
    : options_(options), direction_(direction), world_(world), rng_(seed) {
  const std::string problem = RangeSensorOptionsProblem(options_);
  if (!problem.empty()) throw std::invalid_argument("RangeSensorSim: " + problem);
  if (!world_) throw std::invalid_argument("RangeSensorSim: no world to cast rays into");
  const bool up = direction_ == drivers::RangeDirection::kUp;
  const double z = up ? 1.0 : -1.0;
  mount_position_body_m_ =
      up ? options_.up_mount_position_body_m : options_.down_mount_position_body_m;
  cos_max_incidence_ = std::cos(options_.max_incidence_rad);
  period_ = Seconds(1.0 / options_.rate_hz);

  int segments = 1;
  float segment_width = 0;
  float segment_height = 0;
  if (options_.model == RangeSensorModel::kSonar) {
    const double half = options_.cone_half_angle_rad;
    const int rings = options_.cone_rings;
    rays_body_.push_back({0, 0, z});
    for (int k = 1; k <= rings; ++k) {
      const double polar = half * k / rings;
      for (int a = 0; a < 8 * k; ++a) {
        const double azimuth = 2 * M_PI * (a + 0.5 * (k % 2)) / (8 * k);
        rays_body_.push_back({std::sin(polar) * std::cos(azimuth),
                              std::sin(polar) * std::sin(azimuth), z * std::cos(polar)});
      }
    }
    rows_ = 1;
    columns_per_segment_ = static_cast<int>(rays_body_.size());
    column_stride_ = 0;
    segment_width = static_cast<float>(2 * half);
  } else {
    segments = options_.segments;
    const int na = options_.rays_across_segment, nl = options_.rays_along_segment;
    const double w = options_.segment_width_rad, h = options_.segment_height_rad;
    // Columns of rays at equal angles across; with two or more per segment, neighbouring segments
    // share their common edge's column.
    const int columns = na > 1 ? segments * (na - 1) + 1 : segments;
    for (int c = 0; c < columns; ++c) {
      const double across = na > 1 ? (static_cast<double>(c) / (na - 1) - segments / 2.0) * w
                                   : (c + 0.5 - segments / 2.0) * w;
      for (int l = 0; l < nl; ++l) {
        const double along = nl > 1 ? h * (static_cast<double>(l) / (nl - 1) - 0.5) : 0.0;
        rays_body_.push_back(Eigen::Vector3d(std::tan(along), std::tan(across), z).normalized());
      }
    }
    rows_ = nl;
    columns_per_segment_ = na;
    column_stride_ = na > 1 ? na - 1 : 1;
    segment_width = static_cast<float>(w);
    segment_height = static_cast<float>(h);
  }
  column_nearest_m_.assign(rays_body_.size() / rows_, 0.0);
  reading_.direction = direction_;
  reading_.range_min_m = static_cast<float>(options_.range_min_m);
  reading_.range_max_m = static_cast<float>(options_.range_max_m);
  reading_.segment_width_rad = segment_width;
  reading_.segment_height_rad = segment_height;
  reading_.ranges_m.assign(segments, kNoReturn);
  truth_m_.assign(segments, kNoReturn);
}

void RangeSensorSim::Update(const BodyState& truth) {
  if (!truth.position_world.allFinite() || !truth.world_R_body.coeffs().allFinite() ||
      truth.world_R_body.norm() < 1e-6)
    throw std::invalid_argument("RangeSensorSim::Update: non-finite position or attitude at t = " +
                                std::to_string(ToSeconds(truth.time)) + " s");
  if (!started_) {
    started_ = true;
    next_time_ = truth.time;
  } else if (truth.time < last_time_) {
    throw std::invalid_argument("RangeSensorSim::Update: time went back from " +
                                std::to_string(ToSeconds(last_time_)) + " s to " +
                                std::to_string(ToSeconds(truth.time)) + " s");
  }
  last_time_ = truth.time;
  while (next_time_ <= truth.time) {
    Measure(truth, next_time_);
    next_time_ += period_;
  }
}

std::optional<drivers::RangeReading> RangeSensorSim::TakeReading() {
  if (!pending_) return std::nullopt;
  pending_ = false;
  return reading_;
}

void RangeSensorSim::Measure(const BodyState& truth, Time at) {
  const Eigen::Matrix3d world_R_body = truth.world_R_body.normalized().toRotationMatrix();
  const Eigen::Vector3d origin = truth.position_world + world_R_body * mount_position_body_m_;
  const double r_max = options_.range_max_m;
  // The nearest usable hit of each column of rays, then of each segment's columns.
  const int columns = static_cast<int>(column_nearest_m_.size());
  for (int c = 0; c < columns; ++c) {
    double nearest = std::numeric_limits<double>::infinity();
    for (int l = 0; l < rows_; ++l) {
      const Eigen::Vector3d d = world_R_body * rays_body_[c * rows_ + l];
      ++rays_cast_;
      const std::optional<SurfaceHit> hit = world_->CastRay(origin, d, r_max);
      if (!hit || hit->distance_m >= nearest) continue;
      const double cos_incidence = std::max(0.0, -d.dot(hit->normal_world));
      if (cos_incidence < cos_max_incidence_) continue;
      if (options_.reference_albedo > 0 &&
          hit->distance_m * hit->distance_m * options_.reference_albedo >
              r_max * r_max * hit->albedo_rgb.cast<double>().mean() * cos_incidence)
        continue;
      nearest = hit->distance_m;
    }
    column_nearest_m_[c] = nearest;
  }
  const int segments = static_cast<int>(reading_.ranges_m.size());
  for (int k = 0; k < segments; ++k) {
    double nearest = std::numeric_limits<double>::infinity();
    for (int c = k * column_stride_; c < k * column_stride_ + columns_per_segment_; ++c)
      nearest = std::min(nearest, column_nearest_m_[c]);
    float out = options_.max_without_return ? static_cast<float>(r_max) : kNoReturn;
    truth_m_[k] = kNoReturn;
    if (std::isfinite(nearest)) {
      truth_m_[k] = static_cast<float>(nearest);
      const double sigma = options_.noise_stddev_m + options_.noise_stddev_per_m * nearest;
      double r = sigma > 0 ? nearest + sigma * normal_(rng_) : nearest;
      if (options_.resolution_m > 0)
        r = std::round(r / options_.resolution_m) * options_.resolution_m;
      if (r < options_.range_min_m) {
        out = options_.clamp_below_min ? static_cast<float>(options_.range_min_m) : kNoReturn;
      } else if (r <= r_max) {
        out = static_cast<float>(r);
      }
    }
    reading_.ranges_m[k] = out;
  }
  reading_.time = at;
  pending_ = true;
  ++readings_taken_;
}

}  // namespace kestrel::agent::sim
