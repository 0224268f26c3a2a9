#include "agent/safety/collision_options.h"

#include <cmath>
#include <cstdio>

namespace kestrel::agent::safety {
namespace {

std::string Number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%g", value);
  return buffer;
}

// Returns "" when lo <= value <= hi (and value is finite), else the message for name.
std::string CheckRange(const char* name, double value, double lo, double hi) {
  if (std::isfinite(value) && value >= lo && value <= hi) return "";
  return std::string("collision.") + name + " must be " + Number(lo) + ".." + Number(hi) +
         ", got " + Number(value);
}

// Returns "" when value > 0 and finite, else the message for name.
std::string CheckPositive(const char* name, double value) {
  if (std::isfinite(value) && value > 0) return "";
  return std::string("collision.") + name + " must be > 0, got " + Number(value);
}

// Returns "" when value >= 0 and finite, else the message for name.
std::string CheckNonNegative(const char* name, double value) {
  if (std::isfinite(value) && value >= 0) return "";
  return std::string("collision.") + name + " must be >= 0, got " + Number(value);
}

}  // namespace

std::string ValidateCollisionOptions(const CollisionOptions& o) {
  if (o.sectors < 1 || o.sectors > 32) {
    return "collision.sectors must be 1..32, got " + std::to_string(o.sectors);
  }
  const RangeTtcFilterOptions& f = o.filter;
  for (const std::string& problem : {
           CheckRange("span_deg", o.span_deg, 1.0, 360.0),
           CheckPositive("ttc_max_s", o.ttc_max_s),
           CheckNonNegative("thrust_od_mps", o.thrust_od_mps),
           CheckNonNegative("filter.rho_noise_m_per_sqrt_s", f.rho_noise_m_per_sqrt_s),
           CheckPositive("filter.v_rho_noise_mps_per_sqrt_s", f.v_rho_noise_mps_per_sqrt_s),
           CheckPositive("filter.measurement_noise_m", f.measurement_noise_m),
           CheckPositive("filter.initial_v_rho_stddev_mps", f.initial_v_rho_stddev_mps),
           CheckPositive("filter.gate_jump_m", f.gate_jump_m),
           CheckPositive("filter.gate_sigmas", f.gate_sigmas),
           CheckPositive("filter.max_abs_v_rho_mps", f.max_abs_v_rho_mps),
           CheckPositive("filter.restart_after_gap_s", f.restart_after_gap_s),
           CheckNonNegative("closing_speed_min_mps", o.closing_speed_min_mps),
           CheckPositive("danger_ttc_s", o.danger_ttc_s),
           CheckRange("warning_ttc_s", o.warning_ttc_s, o.danger_ttc_s, o.ttc_max_s),
           CheckPositive("d_min_m", o.d_min_m),
           CheckRange("warning_clearance_m", o.warning_clearance_m, o.d_min_m, 1e6),
           CheckNonNegative("alarm_hold_s", o.alarm_hold_s),
           CheckRange("commanded_speed_margin", o.commanded_speed_margin, 0.0, 1.0),
           CheckPositive("braking_decel_mps2", o.braking_decel_mps2),
           CheckNonNegative("response_time_s", o.response_time_s),
           CheckNonNegative("retreat_gain_per_s", o.retreat_gain_per_s),
           CheckNonNegative("max_retreat_mps", o.max_retreat_mps),
           CheckNonNegative("obstacle_headway_s", o.obstacle_headway_s),
           CheckRange("limiter_bin_deg", o.limiter_bin_deg, 0.25, 45.0),
           CheckNonNegative("blind_max_speed_mps", o.blind_max_speed_mps),
           CheckNonNegative("isolated_return_tolerance_m", o.isolated_return_tolerance_m),
           CheckNonNegative("isolated_return_tolerance_per_m", o.isolated_return_tolerance_per_m),
           CheckPositive("stale_after_s", o.stale_after_s),
           CheckRange("hold_after_no_scan_s", o.hold_after_no_scan_s, o.stale_after_s, 1e6),
           CheckRange("hull_half_size_m.x", o.hull_half_size_m.x(), 0.0, 10.0),
           CheckRange("hull_half_size_m.y", o.hull_half_size_m.y(), 0.0, 10.0),
           CheckRange("hull_half_size_m.z", o.hull_half_size_m.z(), 0.0, 10.0),
           CheckRange("vertical_sensor_offset_m", o.vertical_sensor_offset_m, -10.0, 10.0),
       }) {
    if (!problem.empty()) return problem;
  }
  const double bins = 360.0 / o.limiter_bin_deg;
  if (std::abs(bins - std::round(bins)) > 1e-6) {
    return "collision.limiter_bin_deg must divide 360, got " + Number(o.limiter_bin_deg);
  }
  if (o.expected_beams < 0 || o.expected_beams > 100000) {
    return "collision.expected_beams must be 0..100000, got " + std::to_string(o.expected_beams);
  }
  return "";
}

}  // namespace kestrel::agent::safety
