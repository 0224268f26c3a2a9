#include "agent/safety/collision_guard.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "agent/safety/half_plane_projection.h"

namespace kestrel::agent::safety {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
// A bearing this close (in sector or bin widths) below a boundary belongs to the upper side: the
// scan's float angles land a hair either side of the exact boundaries.
constexpr double kEdgeTolerance = 1e-6;
constexpr size_t kMaxPendingChanges = 256;
constexpr size_t kMaxBeams = 100000;
constexpr size_t kMaxSegments = 1024;

double Deg(double rad) { return rad * 180.0 / kPi; }

// Returns angle wrapped into [-pi, pi).
double Wrap(double angle_rad) {
  double a = std::fmod(angle_rad + kPi, 2.0 * kPi);
  if (a < 0) a += 2.0 * kPi;
  return a - kPi;
}

std::string Format(const char* format, double a, double b = 0, double c = 0, double d = 0) {
  char buffer[160];
  std::snprintf(buffer, sizeof(buffer), format, a, b, c, d);
  return buffer;
}

// Neighbouring bins on one surface differ by less than this (a wall at 70° of incidence, 1 m off,
// steps 0.12 m per 2.5° bin); more is an edge between objects.
constexpr double kSameSurfaceStepM = 0.15;
// An object's nearest distance is compared with its distance this long ago (the laser's 3 cm
// noise over it: under 0.1 m/s), and its bins' oncoming speed smoothed by this much per scan (a
// third of the noise left; 0.25 s to settle at 40 Hz).
constexpr double kOncomingBaselineS = 0.4;
constexpr double kOncomingSmoothing = 0.2;
// Bins that saw another object then (one that came into view, or left it) are not compared: an
// object is taken for the same when it moved less than this speed (plus the vehicle's) allows.
constexpr double kMaxOncomingMps = 1.5;
constexpr size_t kRecentScans = 24;

const CollisionOptions& Validated(const CollisionOptions& options) {
  const std::string problem = ValidateCollisionOptions(options);
  if (!problem.empty()) throw std::invalid_argument(problem);
  return options;
}

}  // namespace

CollisionGuard::CollisionGuard(const CollisionOptions& options)
    : options_(Validated(options)), vertical_{Guard(options.filter), Guard(options.filter)} {
  const double span_rad = options_.span_deg * kPi / 180.0;
  span_start_rad_ = -0.5 * span_rad;
  sector_width_rad_ = span_rad / options_.sectors;
  guards_.reserve(options_.sectors);
  for (int i = 0; i < options_.sectors; ++i) {
    guards_.emplace_back(options_.filter);
    guards_.back().state.direction_rad = span_start_rad_ + (i + 0.5) * sector_width_rad_;
  }
  sector_states_.resize(options_.sectors);
  for (int i = 0; i < options_.sectors; ++i) sector_states_[i] = guards_[i].state;
  sector_min_range_.resize(options_.sectors);
  sector_min_clearance_.resize(options_.sectors);

  const int bins = static_cast<int>(std::lround(360.0 / options_.limiter_bin_deg));
  bin_width_rad_ = 2.0 * kPi / bins;
  bins_.resize(bins);
  bin_min_clearance_.resize(bins);
  bin_min_normal_.resize(bins, Eigen::Vector2d::UnitX());
  bin_min_point_.resize(bins, Eigen::Vector2d::Zero());
  for (int j = 0; j < bins; ++j) {
    const double c = BinCenterRad(j);
    bins_[j].direction = Eigen::Vector2d(std::cos(c), std::sin(c));
  }
  beams_ = options_.expected_beams;
}

int CollisionGuard::SectorOfAngle(double angle_rad) const {
  const double x = (Wrap(angle_rad) - span_start_rad_) / sector_width_rad_;
  if (x < -kEdgeTolerance) return -1;
  const int sector = static_cast<int>(std::floor(x + kEdgeTolerance));
  if (sector < options_.sectors) return sector;
  // The span's upper edge belongs to the last sector; with a full turn, the wrap did that.
  return x <= options_.sectors + kEdgeTolerance ? options_.sectors - 1 : -1;
}

int CollisionGuard::BinOfAngle(double angle_rad) const {
  const int bins = static_cast<int>(bins_.size());
  const int bin =
      static_cast<int>(std::floor((Wrap(angle_rad) + kPi) / bin_width_rad_ + kEdgeTolerance));
  return ((bin % bins) + bins) % bins;
}

double CollisionGuard::BinCenterRad(int bin) const { return -kPi + (bin + 0.5) * bin_width_rad_; }

double CollisionGuard::HullExtentM(double angle_rad) const {
  const double c = std::abs(std::cos(angle_rad));
  const double s = std::abs(std::sin(angle_rad));
  const double along_x = c > 1e-12 ? options_.hull_half_size_m.x() / c : kInf;
  const double along_y = s > 1e-12 ? options_.hull_half_size_m.y() / s : kInf;
  return std::min(along_x, along_y);
}

double CollisionGuard::HullDistanceM(const Eigen::Vector2d& point, const Eigen::Vector2d& bearing,
                                     double extent_m, Eigen::Vector2d* normal) const {
  const Eigen::Vector2d half = options_.hull_half_size_m.head<2>();
  const Eigen::Vector2d nearest = point.cwiseMax(-half).cwiseMin(half);
  const Eigen::Vector2d gap = point - nearest;
  const double distance = gap.norm();
  if (distance < 1e-6) {
    // On or inside the hull: how deep along the bearing, backed off along it.
    *normal = bearing;
    return point.norm() - extent_m;
  }
  *normal = gap / distance;
  return distance;
}

double CollisionGuard::HullReachesS(const Eigen::Vector2d& point,
                                    const Eigen::Vector2d& velocity) const {
  // The point moves at -velocity relative to the hull: when does it enter the box (slab test)?
  const Eigen::Vector2d half = options_.hull_half_size_m.head<2>();
  double enter = 0, leave = kInf;
  for (int a = 0; a < 2; ++a) {
    const double rate = -velocity[a];
    if (std::abs(rate) < 1e-12) {
      if (std::abs(point[a]) > half[a]) return kInf;
      continue;
    }
    const double t1 = (-half[a] - point[a]) / rate;
    const double t2 = (half[a] - point[a]) / rate;
    enter = std::max(enter, std::min(t1, t2));
    leave = std::min(leave, std::max(t1, t2));
  }
  return enter <= leave ? enter : kInf;
}

double CollisionGuard::AllowedSpeedMps(double clearance_m, double latency_s) const {
  const double margin = clearance_m - options_.d_min_m;
  if (std::isnan(margin)) return 0.0;
  if (margin < 0) {
    return -std::min(options_.max_retreat_mps, options_.retreat_gain_per_s * -margin);
  }
  if (std::isinf(margin)) return kInf;
  const double at = options_.braking_decel_mps2 * std::max(0.0, latency_s);
  return std::max(0.0, -at + std::sqrt(at * at + 2.0 * options_.braking_decel_mps2 * margin));
}

std::string CollisionGuard::RefuseScan(const drivers::RangeScan& scan, const std::string& why) {
  ++counters_.rejected_scans;
  counters_.last_error = "scan " + std::to_string(scan.scan_id) + " refused: " + why;
  return counters_.last_error;
}

void CollisionGuard::FuseGuard(Guard* guard, double clearance_m, double range_m, Time time) {
  if (guard->filter.Update(clearance_m, time) == RangeTtcFilter::Outcome::kJumped) {
    ++counters_.filter_jumps;
  }
  guard->has_data = true;
  guard->last_valid = time;
  guard->clearance_raw_m = clearance_m;
  guard->state.range_m = range_m;
}

std::string CollisionGuard::AddScan(const drivers::RangeScan& scan) {
  const size_t n = scan.ranges_m.size();
  if (has_scan_ && scan.time <= last_scan_time_) {
    return RefuseScan(scan, Format("time %.6f s is not after the last accepted scan's %.6f s",
                                   ToSeconds(scan.time), ToSeconds(last_scan_time_)));
  }
  if (n == 0 || n > kMaxBeams) {
    return RefuseScan(scan, "has " + std::to_string(n) + " beams");
  }
  if (beams_ > 0 && static_cast<int>(n) != beams_) {
    return RefuseScan(scan,
                      "has " + std::to_string(n) + " beams, expected " + std::to_string(beams_));
  }
  const double angle_min = scan.angle_min_rad;
  const double increment = scan.angle_increment_rad;
  if (!std::isfinite(angle_min) || !std::isfinite(increment) || increment <= 0 ||
      std::abs(angle_min) > kPi + 1e-3 || (n - 1) * increment > 2.0 * kPi + 1e-3) {
    return RefuseScan(scan, Format("bad geometry: angle_min %g rad, increment %g rad over %g beams",
                                   angle_min, increment, static_cast<double>(n)));
  }
  const double range_min = scan.range_min_m;
  const double range_max = scan.range_max_m;
  if (!std::isfinite(range_min) || !std::isfinite(range_max) || range_min < 0 ||
      range_max <= range_min) {
    return RefuseScan(scan, Format("bad range limits %g..%g m", range_min, range_max));
  }

  if (beam_map_.size() != n || scan.angle_min_rad != angle_min_rad_ ||
      scan.angle_increment_rad != angle_increment_rad_) {
    beams_ = static_cast<int>(n);
    angle_min_rad_ = scan.angle_min_rad;
    angle_increment_rad_ = scan.angle_increment_rad;
    beam_map_.resize(n);
    for (Bin& bin : bins_) bin.seen = false;
    for (size_t k = 0; k < n; ++k) {
      const double angle = angle_min + static_cast<double>(k) * increment;
      Beam& beam = beam_map_[k];
      beam.sector = SectorOfAngle(angle);
      beam.bin = BinOfAngle(angle);
      beam.extent_m = HullExtentM(angle);
      beam.unit = Eigen::Vector2d(std::cos(angle), std::sin(angle));
      bins_[beam.bin].seen = true;
      bins_[beam.bin].sector = beam.sector;
    }
  }

  std::fill(sector_min_range_.begin(), sector_min_range_.end(), kInf);
  std::fill(sector_min_clearance_.begin(), sector_min_clearance_.end(), kInf);
  std::fill(bin_min_clearance_.begin(), bin_min_clearance_.end(), kInf);
  size_t invalid = 0;
  // NaN fails both comparisons; a beam at range_max (no return within range) counts as free.
  auto usable = [&](size_t k) {
    const float r = scan.ranges_m[k];
    return r >= range_min && r <= range_max;
  };
  // An echo that two of its four nearest beams do not confirm is airborne dust (or a mixed
  // pixel), not a wall: anything the hull could hit spans several beams at the distances that
  // matter, while the boiler's dust gives about ten isolated echoes a scan, a pair now and then.
  auto confirmed = [&](size_t k) {
    const double r = scan.ranges_m[k];
    const double tolerance =
        options_.isolated_return_tolerance_m + options_.isolated_return_tolerance_per_m * r;
    int agree = 0;
    for (size_t j = k >= 2 ? k - 2 : 0; j <= std::min(n - 1, k + 2); ++j) {
      if (j != k && usable(j) && std::abs(scan.ranges_m[j] - r) <= tolerance) ++agree;
    }
    return agree >= 2;
  };
  for (size_t k = 0; k < n; ++k) {
    if (!usable(k)) {
      ++invalid;
      continue;
    }
    const float r = scan.ranges_m[k];
    if (!confirmed(k)) {
      ++counters_.isolated_returns;
      continue;
    }
    const Beam& beam = beam_map_[k];
    // The hull's distance, not the range less the hull along the beam: a wall beside the hull
    // keeps its distance while the vehicle flies along it, so its filter reads no closing speed.
    Eigen::Vector2d normal;
    const double clearance = HullDistanceM(r * beam.unit, beam.unit, beam.extent_m, &normal);
    if (clearance < bin_min_clearance_[beam.bin]) {
      bin_min_clearance_[beam.bin] = clearance;
      bin_min_normal_[beam.bin] = normal;
      bin_min_point_[beam.bin] = r * beam.unit;
    }
    if (beam.sector >= 0) {
      sector_min_range_[beam.sector] = std::min<double>(sector_min_range_[beam.sector], r);
      sector_min_clearance_[beam.sector] = std::min(sector_min_clearance_[beam.sector], clearance);
    }
  }

  has_scan_ = true;
  last_scan_time_ = scan.time;
  ++counters_.scans;
  counters_.invalid_beams += invalid;
  for (size_t j = 0; j < bins_.size(); ++j) {
    if (bin_min_clearance_[j] < kInf) {
      bins_[j].has_data = true;
      bins_[j].clearance_m = bin_min_clearance_[j];
      bins_[j].normal = bin_min_normal_[j];
      bins_[j].point = bin_min_point_[j];
      bins_[j].time = scan.time;
    }
  }
  UpdateOncoming(scan.time);
  recent_bins_.push_back({scan.time, bin_min_clearance_});
  while (recent_bins_.size() > kRecentScans) recent_bins_.pop_front();
  for (int i = 0; i < options_.sectors; ++i) {
    if (sector_min_clearance_[i] < kInf) {
      FuseGuard(&guards_[i], sector_min_clearance_[i], sector_min_range_[i], scan.time);
    }
  }
  if (invalid == n) {
    ++counters_.empty_scans;
    counters_.last_error = "scan " + std::to_string(scan.scan_id) + " has no valid beam (" +
                           std::to_string(n) + " invalid)";
    return counters_.last_error;
  }
  has_valid_scan_ = true;
  last_valid_scan_time_ = scan.time;
  return "";
}

std::string CollisionGuard::AddRange(const drivers::RangeReading& reading) {
  const bool up = reading.direction == drivers::RangeDirection::kUp;
  if (!up && reading.direction != drivers::RangeDirection::kDown) {
    ++counters_.rejected_readings;
    return counters_.last_error = "range reading refused: unknown direction";
  }
  Guard& guard = vertical_[up ? 0 : 1];
  const char* name = up ? "up" : "down";
  auto refuse = [&](const std::string& why) {
    ++counters_.rejected_readings;
    counters_.last_error = std::string(name) + " range reading refused: " + why;
    return counters_.last_error;
  };
  if (guard.has_input && reading.time <= guard.last_input) {
    return refuse(Format("time %.6f s is not after the last reading's %.6f s",
                         ToSeconds(reading.time), ToSeconds(guard.last_input)));
  }
  const size_t n = reading.ranges_m.size();
  if (n == 0 || n > kMaxSegments) return refuse("has " + std::to_string(n) + " segments");
  const double range_min = reading.range_min_m;
  const double range_max = reading.range_max_m;
  if (!std::isfinite(range_min) || !std::isfinite(range_max) || range_min < 0 ||
      range_max <= range_min) {
    return refuse(Format("bad range limits %g..%g m", range_min, range_max));
  }
  guard.has_input = true;
  guard.last_input = reading.time;
  ++counters_.readings;
  double nearest = kInf;
  size_t invalid = 0;
  for (const float r : reading.ranges_m) {
    if (!(r >= range_min && r <= range_max)) {
      ++invalid;
      continue;
    }
    nearest = std::min<double>(nearest, r);
  }
  counters_.invalid_segments += invalid;
  if (invalid == n) {
    ++counters_.empty_readings;
    counters_.last_error = std::string(name) + " range reading has no valid segment";
    return counters_.last_error;
  }
  const double clearance =
      nearest - (options_.hull_half_size_m.z() - options_.vertical_sensor_offset_m);
  FuseGuard(&guard, clearance, nearest, reading.time);
  return "";
}

void CollisionGuard::UpdateGuard(int id, Guard* guard, Time now) {
  SectorState& s = guard->state;
  double filter_ttc_s = kInf;  // the paper's, from the range filter alone
  const double stale_after = options_.stale_after_s;
  if (guard->has_data) {
    s.age_s = std::max(0.0, ToSeconds(now - guard->last_valid));
    s.stale = s.age_s >= stale_after;
    // Beyond the stale time the constant-velocity prediction means nothing: hold it there.
    const Time until = std::min(now, guard->last_valid + Seconds(stale_after));
    s.clearance_m = guard->filter.RhoAt(until);
    s.v_rho_mps = guard->filter.v_rho_mps();
    s.ttc_s = RangeTtcFilter::TimeToCollision(s.clearance_m, s.v_rho_mps);
    filter_ttc_s = s.ttc_s;
    // A bin of the sector the hull would reach sooner than the sector's nearest object speaks
    // for its TTC, at the vehicle's own or commanded velocity: the sector's nearest object (a side
    // wall at 45°) can hide the wall ahead, and the filter lags while the vehicle speeds up. The
    // hull is swept along the velocity, so that a wall's echoes it would pass beside do not count.
    // (Not by a filter per bin: body-fixed bins see every wall slide past while the vehicle yaws.)
    // The velocity loop overshoots what it is commanded by a few per cent.
    const Eigen::Vector2d commanded =
        (1.0 + options_.commanded_speed_margin) * commanded_velocity_body_mps_;
    for (const Bin& bin : bins_) {
      if (bin.sector != id || !bin.has_data) continue;
      if (ToSeconds(now - bin.time) >= stale_after) continue;
      for (const Eigen::Vector2d& v : {own_velocity_body_mps_, commanded}) {
        if (!v.allFinite() || v.norm() <= options_.closing_speed_min_mps) continue;
        s.ttc_s = std::min(s.ttc_s, HullReachesS(bin.point, v));
      }
      // An object coming at the vehicle, which the sector's minimum can hide (a corridor's walls
      // at the sector's edge are nearer than a cart coming down it).
      if (bin.oncoming_mps > options_.closing_speed_min_mps) {
        const double own_mps = own_velocity_body_mps_.allFinite()
                                   ? std::max(0.0, own_velocity_body_mps_.dot(bin.normal))
                                   : 0.0;
        s.ttc_s = std::min(s.ttc_s, std::max(0.0, bin.clearance_m) / (bin.oncoming_mps + own_mps));
      }
    }
  } else {
    s.age_s = kInf;
    s.stale = ToSeconds(now - first_update_) >= stale_after;
  }

  const bool closing = guard->has_data && s.v_rho_mps < -options_.closing_speed_min_mps;
  // The TTC counts while the sector's filter, one of its bins or the vehicle's motion closes.
  const bool ttc_valid = guard->has_data && std::isfinite(s.ttc_s) && s.ttc_s >= 0;
  const double ttc = ttc_valid ? s.ttc_s : kInf;
  // The push away (AVOID) follows the paper's TTC: relative to the obstacle, so that one moving
  // off is not pushed against as if it stood still.
  const double push_ttc = closing ? filter_ttc_s : kInf;
  s.alpha_mps = (!s.stale && push_ttc < options_.ttc_max_s)
                    ? options_.thrust_od_mps * (1.0 - push_ttc / options_.ttc_max_s)
                    : 0.0;
  AlarmLevel level = AlarmLevel::kClear;
  if (guard->has_data) {
    if (s.clearance_m < options_.d_min_m || ttc < options_.danger_ttc_s) {
      level = AlarmLevel::kDanger;
    } else if (ttc < options_.warning_ttc_s ||
               (closing && s.clearance_m < options_.warning_clearance_m)) {
      level = AlarmLevel::kWarning;
    } else if (ttc < options_.ttc_max_s) {
      level = AlarmLevel::kCaution;
    }
  }
  if (s.stale) level = std::max(level, AlarmLevel::kWarning);

  const AlarmLevel previous = s.level;
  if (level >= previous) {
    s.level = level;
    guard->last_high = now;
  } else if (ToSeconds(now - guard->last_high) >= options_.alarm_hold_s) {
    s.level = level;
    guard->last_high = now;
  }
  if (s.level > previous) {
    if (pending_changes_.size() >= kMaxPendingChanges) {
      pending_changes_.erase(pending_changes_.begin());
      ++counters_.dropped_level_changes;
    }
    pending_changes_.push_back(LevelChange{id, previous, s.level, now});
  }
}

void CollisionGuard::Update(Time now, const Eigen::Vector2d& own_velocity_body_mps,
                            const Eigen::Vector2d& commanded_velocity_body_mps) {
  own_velocity_body_mps_ = own_velocity_body_mps;
  commanded_velocity_body_mps_ = commanded_velocity_body_mps;
  if (!has_update_) {
    has_update_ = true;
    first_update_ = now;
  }
  for (int i = 0; i < options_.sectors; ++i) {
    UpdateGuard(i, &guards_[i], now);
    sector_states_[i] = guards_[i].state;
  }
  UpdateGuard(kUpGuard, &vertical_[0], now);
  UpdateGuard(kDownGuard, &vertical_[1], now);
}

Eigen::Vector2d CollisionGuard::RepulsionBody() const {
  Eigen::Vector2d v_tot = Eigen::Vector2d::Zero();
  for (const SectorState& s : sector_states_) {
    // v_i points away from the sector; each sector its own alpha_i (the paper's alpha_1 for
    // sector 4 is a typo).
    v_tot -= s.alpha_mps * Eigen::Vector2d(std::cos(s.direction_rad), std::sin(s.direction_rad));
  }
  return v_tot;
}

bool CollisionGuard::BinUsable(const Bin& bin, Time now) const {
  return bin.seen && bin.has_data && ToSeconds(now - bin.time) < options_.stale_after_s;
}

double CollisionGuard::VerticalCap(const Guard& guard, Time now) const {
  if (!guard.has_data) return 0.0;
  const double age_s = std::max(0.0, ToSeconds(now - guard.last_valid));
  if (age_s >= options_.stale_after_s) return 0.0;
  return AllowedSpeedMps(guard.clearance_raw_m, age_s + options_.response_time_s);
}

void CollisionGuard::UpdateOncoming(Time scan_time) {
  const int n = static_cast<int>(bins_.size());
  const BinSnapshot* baseline = nullptr;  // the newest at least kOncomingBaselineS old
  for (const BinSnapshot& snapshot : recent_bins_) {
    if (ToSeconds(scan_time - snapshot.time) >= kOncomingBaselineS) baseline = &snapshot;
  }
  auto fresh = [&](int j) { return bins_[j].has_data && bins_[j].time == scan_time; };
  const double own_mps = own_velocity_body_mps_.allFinite() ? own_velocity_body_mps_.norm() : 0.0;
  const double gate_m =
      baseline ? (kMaxOncomingMps + own_mps) * ToSeconds(scan_time - baseline->time) : 0.0;
  // Objects are runs of neighbouring bins on one surface; start after an edge so that none
  // wraps around (a full turn of one surface has no edge: then from bin 0).
  int start = 0;
  for (int j = 0; j < n; ++j) {
    const int prev = (j + n - 1) % n;
    if (!fresh(j)) continue;
    if (!fresh(prev) ||
        std::abs(bins_[j].clearance_m - bins_[prev].clearance_m) > kSameSurfaceStepM) {
      start = j;
      break;
    }
  }
  std::vector<int> object;
  auto close_object = [&]() {
    if (object.empty()) return;
    int nearest = object.front();
    double then_m = kInf;
    for (const int j : object) {
      if (bins_[j].clearance_m < bins_[nearest].clearance_m) nearest = j;
      if (baseline && std::abs(baseline->clearance_m[j] - bins_[j].clearance_m) <= gate_m) {
        then_m = std::min(then_m, baseline->clearance_m[j]);
      }
    }
    // A run whose nearest bin has a nearer neighbour beyond its edge is a slice of a surface seen
    // at grazing incidence (the next slice nearer): its nearest point is not the surface's and
    // slides along it as the vehicle moves.
    bool slice = false;
    for (const int beyond : {(object.front() + n - 1) % n, (object.back() + 1) % n}) {
      const bool next_to_nearest = beyond == (nearest + n - 1) % n || beyond == (nearest + 1) % n;
      if (next_to_nearest && fresh(beyond) &&
          bins_[beyond].clearance_m < bins_[nearest].clearance_m)
        slice = true;
    }
    // A static object's nearest distance changes by the vehicle's own motion along its nearest
    // point's normal alone; what it closes beyond that, it moves.
    double speed = 0;
    if (!slice && std::isfinite(then_m) && own_velocity_body_mps_.allFinite()) {
      speed = (then_m - bins_[nearest].clearance_m) / ToSeconds(scan_time - baseline->time) -
              own_velocity_body_mps_.dot(bins_[nearest].normal);
      speed =
          std::clamp(speed, -options_.filter.max_abs_v_rho_mps, options_.filter.max_abs_v_rho_mps);
    }
    for (const int j : object) {
      bins_[j].oncoming_mps += kOncomingSmoothing * (speed - bins_[j].oncoming_mps);
    }
    object.clear();
  };
  for (int k = 0; k < n; ++k) {
    const int j = (start + k) % n;
    if (!fresh(j)) {
      close_object();
      bins_[j].oncoming_mps = 0;
      continue;
    }
    if (!object.empty() &&
        std::abs(bins_[j].clearance_m - bins_[object.back()].clearance_m) > kSameSurfaceStepM) {
      close_object();
    }
    object.push_back(j);
  }
  close_object();
}

LimitResult CollisionGuard::Limit(const Eigen::Vector3d& velocity_body_mps, Time now,
                                  bool floor_allowed) const {
  LimitResult result;
  result.velocity_body_mps = velocity_body_mps;
  if (!velocity_body_mps.allFinite()) {
    result.velocity_body_mps.setZero();
    result.limited = true;
    result.reason = "commanded velocity is not finite";
    return result;
  }

  const Eigen::Vector2d command = velocity_body_mps.head<2>();
  double largest_cut = 0;
  int limiting = kNoGuard;
  auto note = [&](double cut, int who) {
    if (cut > largest_cut + 1e-9) {
      largest_cut = cut;
      limiting = who;
    }
  };

  // The usable bins' half-planes u . h <= v_allow; the command is projected onto their
  // intersection (the smallest change that respects every wall, corners included).
  const double bound =
      command.norm() + options_.max_retreat_mps + options_.filter.max_abs_v_rho_mps + 1.0;
  std::vector<HalfPlane> planes;
  planes.reserve(bins_.size());
  for (size_t j = 0; j < bins_.size(); ++j) {
    const Bin& bin = bins_[j];
    if (!BinUsable(bin, now)) continue;
    const double latency = ToSeconds(now - bin.time) + options_.response_time_s;
    double allowed = AllowedSpeedMps(bin.clearance_m, latency);
    // An obstacle coming toward the vehicle: the vehicle may approach that much slower, or must
    // back off, and keeps the headway's distance more.
    if (bin.oncoming_mps > options_.closing_speed_min_mps) {
      const double headway_m = bin.oncoming_mps * options_.obstacle_headway_s;
      allowed = AllowedSpeedMps(bin.clearance_m - headway_m, latency) - bin.oncoming_mps;
    }
    if (allowed >= 2.0 * bound) continue;  // cannot cut the bounding square
    planes.push_back({bin.normal, allowed});
    note(command.dot(bin.normal) - allowed, static_cast<int>(j));
  }
  Eigen::Vector2d h = command;
  bool boxed_in = false;
  double eased_mps = 0;    // boxed in: how much slower every back-off is than asked
  double retreat_mps = 0;  // the fastest back-off a bin asks for
  for (const HalfPlane& plane : planes) retreat_mps = std::max(retreat_mps, -plane.cap);
  if (limiting != kNoGuard) {
    h = ProjectOntoHalfPlanes(command, planes, bound);
    const bool retreating = retreat_mps > 0;
    if (retreating) {
      // Every bin inside d_min asks for its own retreat: together they could exceed
      // max_retreat_mps, so the result is no faster than the approach-only limit or the retreat.
      std::vector<HalfPlane> approach = planes;
      for (HalfPlane& plane : approach) plane.cap = std::max(plane.cap, 0.0);
      const Eigen::Vector2d stop = ProjectOntoHalfPlanes(command, approach, bound);
      if (!h.allFinite()) {
        // Inside d_min on opposite sides: no velocity backs off from all as fast as each asks.
        // Every back-off is eased by the same least amount that leaves a way out (at most all of
        // it: then only approaching is stopped), so the deepest still backs off the fastest.
        const EasedProjection eased = ProjectEasingBackOffs(command, planes, bound, retreat_mps);
        h = eased.point;
        if (!h.allFinite()) h = stop;
        boxed_in = true;
        eased_mps = eased.eased_by;
      } else {
        const double longest =
            std::max(stop.norm(), std::max(options_.max_retreat_mps, retreat_mps));
        if (h.norm() > longest) h *= longest / h.norm();
      }
    }
  }

  // Blocked bins: a velocity pointing into one is cut to its allowed speed, direction kept.
  const double speed = h.norm();
  if (speed > 1e-9) {
    const int j = BinOfAngle(std::atan2(h.y(), h.x()));
    const Bin& bin = bins_[j];
    // Backing off from what is in front may go blind: standing still would be hit for sure.
    const double allowed =
        bin.seen ? 0.0 : std::max(options_.blind_max_speed_mps, std::min(retreat_mps, speed));
    if (!BinUsable(bin, now) && speed > allowed + 1e-9) {
      note(speed - allowed, j);
      h *= allowed / speed;
    }
  }

  double z = velocity_body_mps.z();
  const double up_cap = VerticalCap(vertical_[0], now);
  if (z > up_cap + 1e-9) {
    note(z - up_cap, kUpGuard);
    z = up_cap;
  }
  if (!floor_allowed) {
    const double down_cap = VerticalCap(vertical_[1], now);
    if (-z > down_cap + 1e-9) {
      note(-z - down_cap, kDownGuard);
      // Both inside d_min: the middle of what each asks.
      z = up_cap < -down_cap ? 0.5 * (up_cap - down_cap) : -down_cap;
    }
  }

  result.velocity_body_mps << h, z;
  result.limited = limiting != kNoGuard;
  result.limiting_bin_or_sector = limiting;
  if (limiting == kUpGuard || limiting == kDownGuard) {
    const Guard& g = vertical_[limiting == kUpGuard ? 0 : 1];
    const char* what = limiting == kUpGuard ? "ceiling" : "floor";
    if (!g.has_data || ToSeconds(now - g.last_valid) >= options_.stale_after_s) {
      result.reason = std::string(what) + " sensor stale: vertical speed blocked";
    } else {
      result.reason = std::string(what) +
                      Format(" clearance %.2f m (d_min %.2f m): vertical speed cut by %.2f m/s",
                             g.clearance_raw_m, options_.d_min_m, largest_cut);
    }
  } else if (limiting >= 0) {
    const Bin& bin = bins_[limiting];
    const std::string where =
        "bin " + std::to_string(limiting) + Format(" at %.1f deg", Deg(BinCenterRad(limiting)));
    if (!bin.seen) {
      result.reason = where + ": laser blind cone";
    } else if (!BinUsable(bin, now)) {
      result.reason = where + ": no laser data for stale_after_s";
    } else {
      result.reason = where + Format(": clearance %.2f m (d_min %.2f m) cut %.2f m/s",
                                     bin.clearance_m, options_.d_min_m, largest_cut);
      if (boxed_in) {
        result.reason +=
            Format("; inside d_min on opposite sides, backing off %.2f m/s slower", eased_mps);
      }
    }
  }
  return result;
}

bool CollisionGuard::HoldRequired(Time now) const {
  if (has_valid_scan_)
    return ToSeconds(now - last_valid_scan_time_) >= options_.hold_after_no_scan_s;
  if (has_update_) return ToSeconds(now - first_update_) >= options_.hold_after_no_scan_s;
  return false;
}

std::vector<LevelChange> CollisionGuard::TakeLevelChanges() {
  std::vector<LevelChange> changes;
  changes.swap(pending_changes_);
  return changes;
}

AlarmLevel CollisionGuard::MaxLevel() const {
  AlarmLevel level = std::max(up().level, down().level);
  for (const SectorState& s : sector_states_) level = std::max(level, s.level);
  return level;
}

}  // namespace kestrel::agent::safety
