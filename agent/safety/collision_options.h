#pragma once
// The collision guard's parameters, one struct with units in the names, validated once.

#include <Eigen/Core>
#include <string>

namespace kestrel::agent::safety {

// The per-sector EKF on (rho, v_rho). Process noise is a random walk: a prediction over dt adds
// sigma^2 * dt, so the filter does not depend on the scan rate.
struct RangeTtcFilterOptions {
  double rho_noise_m_per_sqrt_s = 0.01;
  // 0.15: with 2 cm range noise at 40 Hz a hovering vehicle reads |v_rho| < 0.14 m/s over 60 s
  // (50 seeds), and a change of closing speed settles within about 0.3 s.
  double v_rho_noise_mps_per_sqrt_s = 0.15;
  double measurement_noise_m = 0.03;  // the UTM-30LX's ±30 mm as 1 sigma, plus the sector's min
  double initial_v_rho_stddev_mps = 0.15;  // near the steady state: no start-up transient
  // An innovation larger than max(gate_jump_m, gate_sigmas * sqrt(S)) means another object became
  // the nearest: rho is re-initialised at the measurement and v_rho kept, not fitted to the jump.
  double gate_jump_m = 0.25;
  double gate_sigmas = 5.0;
  double max_abs_v_rho_mps = 5.0;    // beyond anything the vehicle flies
  double restart_after_gap_s = 0.5;  // a longer gap between measurements restarts with v_rho = 0
};

struct CollisionOptions {
  // The paper's sectors: span_deg centred on forward, sector i covers
  // [-span/2 + i * span/sectors, -span/2 + (i + 1) * span/sectors) degrees; the last one also
  // takes the beam at exactly +span/2.
  int sectors = 6;
  double span_deg = 270.0;
  double ttc_max_s = 3.0;      // the paper's TTC_Max: beyond it a sector is safe
  double thrust_od_mps = 0.5;  // the paper's Thrust_OD, here a velocity correction
  RangeTtcFilterOptions filter;

  // Alarm levels (collision_guard.h documents the rules). "Closing" means v_rho below
  // -closing_speed_min_mps: the filter's noise while hovering stays under it.
  double closing_speed_min_mps = 0.2;
  double warning_ttc_s = 1.5;  // ttc_max_s / 2
  double danger_ttc_s = 1.0;
  double warning_clearance_m = 1.0;  // 2 * d_min_m
  // The TTC from the commanded velocity counts it this much faster: flying on the estimate, the
  // loop overshoots a ramp by up to 13 % (measured in the twin).
  double commanded_speed_margin = 0.2;
  double alarm_hold_s = 0.5;  // a level falls only after this long below it (no chatter)

  // The hard minimum distance (the limiter).
  double d_min_m = 0.5;  // hull-to-obstacle distance the vehicle must never get under
  double braking_decel_mps2 = 1.5;
  double response_time_s = 0.3;     // control and vehicle response, added to the measurement's age
  double retreat_gain_per_s = 1.0;  // inside d_min: back off at gain * (d_min - clearance) ...
  double max_retreat_mps = 0.3;     // ... up to this
  double limiter_bin_deg = 2.5;     // must divide 360
  // An obstacle coming at the vehicle at w is kept d_min + w * obstacle_headway_s off (a time gap,
  // as adaptive cruise control keeps): the vehicle needs that long to match its speed.
  double obstacle_headway_s = 1.0;
  // Speed allowed into the laser's blind cone behind; 0 = blocked, which also stops a retreat from
  // the front wall (it would be backward): set it to max_retreat_mps to let the vehicle back off.
  double blind_max_speed_mps = 0.0;

  // A beam's echo counts only when a neighbouring beam's is within this (plus this per metre of
  // range) of it: the boiler's airborne dust gives isolated short echoes.
  double isolated_return_tolerance_m = 0.05;
  double isolated_return_tolerance_per_m = 0.03;

  double stale_after_s = 0.5;         // a sector, bin or vertical guard without data is blocked
  double hold_after_no_scan_s = 5.0;  // no valid scan for this long: the vehicle must hold

  Eigen::Vector3d hull_half_size_m{0.345, 0.28, 0.10};
  // Distance of the up and down sensors from the body centre along their axis (the twin mounts
  // them at z = +-0.10 m); vertical clearance = range - (hull_half_z - offset).
  double vertical_sensor_offset_m = 0.10;
  // Beams per scan; 0 takes the first accepted scan's count. A scan of another size is refused.
  int expected_beams = 0;
};

// Returns "" when options are usable, else what is wrong, e.g.
// "collision.sectors must be 1..32, got 0".
std::string ValidateCollisionOptions(const CollisionOptions& options);

}  // namespace kestrel::agent::safety
