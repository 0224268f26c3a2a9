#pragma once
// The collision guard: keeps the vehicle off the walls from the raw laser scan and the up and
// down range sensors, independent of the SLAM. Alarms per sector from the time to collision
// (the paper), the paper's repulsion vector, and a hard minimum distance on the velocity command
// (beyond the paper, like PX4's collision prevention).

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <limits>
#include <string>
#include <vector>

#include "agent/drivers/laser_scanner.h"
#include "agent/drivers/range_sensor.h"
#include "agent/safety/collision_options.h"
#include "agent/safety/range_ttc_filter.h"
#include "shared/protocol/messages.h"
#include "shared/time/time.h"

namespace kestrel::agent::safety {

// Alarm levels, in increasing order of urgency. Per guard (a sector, up, down), with
// "closing" = the guard's filter v_rho < -closing_speed_min_mps, and the TTC the shortest of the
// guard's filter (while closing) and of its limiter bins' clearance over the vehicle's own and
// commanded velocity along each bin (see Update):
//   kDanger:  clearance < d_min_m, or TTC < danger_ttc_s;
//   kWarning: TTC < warning_ttc_s, or clearance < warning_clearance_m while closing, or stale;
//   kCaution: TTC < ttc_max_s;
//   kClear:   otherwise.
// A level rises at once and falls only after alarm_hold_s below it.
// The levels are the protocol's (the OCU shows them as they are; protocol::ToString names them).
using AlarmLevel = protocol::AlarmLevel;

// Guard numbers outside the sectors' 0..sectors-1.
inline constexpr int kNoGuard = -1;
inline constexpr int kUpGuard = -2;
inline constexpr int kDownGuard = -3;

// One guard's view at the last Update: a laser sector, or the up or down sensor.
struct SectorState {
  double direction_rad = 0;  // sector centre, counter-clockwise from forward (up, down: 0)
  double range_m = std::numeric_limits<double>::infinity();      // last measured minimum range
  double clearance_m = std::numeric_limits<double>::infinity();  // hull to obstacle, filtered
  double v_rho_mps = 0;                                          // negative: closing
  double ttc_s = std::numeric_limits<double>::infinity();        // the paper's -rho / v_rho
  double alpha_mps = 0;  // the paper's thrust factor, 0..thrust_od_mps
  AlarmLevel level = AlarmLevel::kClear;
  bool stale = false;                                      // no valid measurement for stale_after_s
  double age_s = std::numeric_limits<double>::infinity();  // since the last valid measurement
};

// A guard whose level rose.
struct LevelChange {
  int guard = kNoGuard;  // sector index, kUpGuard or kDownGuard
  AlarmLevel previous = AlarmLevel::kClear;
  AlarmLevel level = AlarmLevel::kClear;
  Time time{};
};

struct CollisionCounters {
  uint64_t scans = 0;             // accepted
  uint64_t rejected_scans = 0;    // time not after the last, bad geometry or size
  uint64_t empty_scans = 0;       // accepted without a single valid beam
  uint64_t invalid_beams = 0;     // NaN, non-finite, under range_min or over range_max
  uint64_t isolated_returns = 0;  // valid echoes no neighbouring beam confirms (dust): ignored
  uint64_t readings = 0;          // accepted up and down readings
  uint64_t rejected_readings = 0;
  uint64_t empty_readings = 0;
  uint64_t invalid_segments = 0;
  uint64_t filter_jumps = 0;           // a guard's nearest object changed (rho re-initialised)
  uint64_t dropped_level_changes = 0;  // TakeLevelChanges not called for too long
  std::string last_error;
};

struct LimitResult {
  Eigen::Vector3d velocity_body_mps = Eigen::Vector3d::Zero();
  bool limited = false;
  int limiting_bin_or_sector = kNoGuard;  // the bin that cut most, or kUpGuard / kDownGuard
  std::string reason;                     // "" when not limited
};

// Keeps the vehicle off the walls (confined-space-lrf-inspection.md, "Collision avoidance"):
// per sector the minimum hull clearance of the raw scan feeds a RangeTtcFilter, whose TTC gives
// the alarm level and the thrust factor alpha_i; RepulsionBody() is the paper's v_TOT. Limit()
// adds a hard minimum distance d_min_m on the commanded velocity from per-bin clearances.
// Passive and thread-free: time is passed in, never read.
//
// Limiter: bins of limiter_bin_deg around the body, bin j covering [-180 + w j, -180 + w (j+1))
// degrees. A bin with data at clearance c limits the velocity component toward its direction u to
// v_allow(c) = max(0, -a t + sqrt((a t)^2 + 2 a (c - d_min))) (stops before d_min after the
// latency t = data age + response_time_s at deceleration a), and inside d_min to
// -min(max_retreat, retreat_gain (d_min - c)) (backs off). The command is projected onto the
// intersection of these half-planes, the smallest change that removes every excess component
// along a bin's u at once, so corners (two walls) hold. While backing off, the result is no
// faster than max(max_retreat_mps, the approach-only result); inside d_min of opposite walls,
// where no velocity backs off from both, the retreat is dropped and only approach is blocked. A bin
// the laser does not cover (the blind cone) or without data for stale_after_s is blocked: a
// velocity pointing into it is cut to blind_max_speed_mps (blind) or 0 (no data); other directions
// are not affected by it. Vertical: the same v_allow from the up sensor's clearance (ceiling) and,
// unless floor_allowed, the down sensor's (floor); a stale vertical guard blocks its direction.
//
// Staleness and hold: the first Update's time is the reference before any data; a sector never
// measured is stale from stale_after_s after it, HoldRequired() from hold_after_no_scan_s after
// it. Limit() blocks a direction without data at once.
class CollisionGuard {
 public:
  // Throws std::invalid_argument with ValidateCollisionOptions' message when options are bad.
  explicit CollisionGuard(const CollisionOptions& options);

  // Takes one laser scan: per sector the minimum valid range and hull clearance (beams NaN,
  // non-finite, under range_min or over range_max are ignored and counted), the sector filters at
  // scan.time, and the limiter bins' minimum clearance. Returns "" when accepted; else what was
  // wrong: refused (counted, nothing changes) when scan.time is not after the last accepted scan,
  // the geometry is not finite or wraps more than a turn, or its size differs from
  // expected_beams (or the first accepted scan's); accepted but reported when no beam is valid.
  std::string AddScan(const drivers::RangeScan& scan);

  // Takes one up or down reading: the minimum valid segment's vertical clearance (range minus
  // hull_half_z plus vertical_sensor_offset_m) into that guard's filter. Returns "" when accepted,
  // else what was wrong (refused when its time is not after that direction's last reading or the
  // reading is malformed; accepted but reported when no segment is valid).
  std::string AddRange(const drivers::RangeReading& reading);

  // Brings every guard to now: clearance predicted to now, v_rho, TTC, alpha, staleness, age and
  // level; queues the rises for TakeLevelChanges().
  // own_velocity_body_mps (the vehicle's horizontal velocity) and commanded_velocity_body_mps
  // (what it is being made to fly, which the vehicle reaches a few tenths of a second later), in
  // the levelled body frame, give each bin a closing speed at once, while the range filters still
  // lag an acceleration: the TTC is the shortest of the sector's filter and these over its bins.
  // Zero leaves the filters alone (the paper's).
  void Update(Time now, const Eigen::Vector2d& own_velocity_body_mps = Eigen::Vector2d::Zero(),
              const Eigen::Vector2d& commanded_velocity_body_mps = Eigen::Vector2d::Zero());

  // Returns the paper's v_TOT = sum_i v_i alpha_i at the last Update, v_i the unit vector away
  // from sector i's centre, in the levelled body frame (x forward, y left), m/s.
  Eigen::Vector2d RepulsionBody() const;

  // Returns velocity_body_mps (levelled body frame, z up) limited by the hard minimum distance at
  // now, with floor_allowed lifting the floor limit (take-off and landing). A non-finite command
  // gives zero.
  // An object coming toward the vehicle (its nearest distance closing faster than the vehicle's
  // own velocity, given to Update, explains) is kept obstacle_headway_s of its speed farther off,
  // and the vehicle makes way for it (into the blind cone too, if that is the way back).
  LimitResult Limit(const Eigen::Vector3d& velocity_body_mps, Time now, bool floor_allowed) const;

  // Returns true when no valid scan (one with a valid beam) has come for hold_after_no_scan_s
  // before now; before any, counted from the first Update (false before it).
  bool HoldRequired(Time now) const;

  // Returns the guards whose level rose since the last call, oldest first, and forgets them.
  std::vector<LevelChange> TakeLevelChanges();

  // Returns the highest level over the sectors and both vertical guards at the last Update.
  AlarmLevel MaxLevel() const;

  // Returns v_allow(clearance_m) for a latency of latency_s, m/s (negative: back off).
  double AllowedSpeedMps(double clearance_m, double latency_s) const;
  // Returns the sector of a bearing (counter-clockwise from forward), -1 outside the span.
  int SectorOfAngle(double angle_rad) const;
  // Returns the limiter bin of a bearing.
  int BinOfAngle(double angle_rad) const;
  // Returns the centre direction of limiter bin bin.
  double BinCenterRad(int bin) const;
  // Returns the hull's extent from the body centre along bearing angle_rad (box), m.
  double HullExtentM(double angle_rad) const;
  // Segments the scan's bins into objects (runs on one surface) and updates each bin's
  // oncoming_mps from its object's nearest distance now and kOncomingBaselineS ago.
  void UpdateOncoming(Time scan_time);
  // How long until the hull, flying at velocity (body frame), touches a static point; infinite
  // when it passes beside it, 0 when the point is inside.
  double HullReachesS(const Eigen::Vector2d& point, const Eigen::Vector2d& velocity) const;
  // The hull's (a box, body frame) distance to a point seen along bearing, and the unit normal
  // from the hull's nearest point to it; inside the hull, minus the depth along the bearing
  // (extent_m the hull's extent along it) and the bearing as the normal.
  double HullDistanceM(const Eigen::Vector2d& point, const Eigen::Vector2d& bearing,
                       double extent_m, Eigen::Vector2d* normal) const;

  // Returns the sectors at the last Update, sector 0 the rightmost (clockwise) one.
  const std::vector<SectorState>& sectors() const { return sector_states_; }
  // Returns the up (ceiling) guard at the last Update.
  const SectorState& up() const { return vertical_[0].state; }
  // Returns the down (floor) guard at the last Update.
  const SectorState& down() const { return vertical_[1].state; }
  // Returns the counters since construction.
  const CollisionCounters& counters() const { return counters_; }
  // Returns the options.
  const CollisionOptions& options() const { return options_; }
  // Returns the number of limiter bins.
  int limiter_bins() const { return static_cast<int>(bins_.size()); }

 private:
  // One filtered direction: a sector, up or down.
  struct Guard {
    explicit Guard(const RangeTtcFilterOptions& o) : filter(o) {}
    RangeTtcFilter filter;
    SectorState state;
    bool has_data = false;
    Time last_valid{};
    Time last_input{};  // last accepted reading (vertical), for ordering
    bool has_input = false;
    double clearance_raw_m = std::numeric_limits<double>::infinity();
    Time last_high{};  // last Update at which the instantaneous level reached state.level
  };
  struct Bin {
    Eigen::Vector2d direction = Eigen::Vector2d::UnitX();  // of its centre, from the laser
    bool seen = false;  // some beam of the current geometry falls in it
    int sector = -1;    // the laser sector it lies in, -1 outside the span
    bool has_data = false;
    // The hull's distance to the bin's nearest echo, and the direction in which moving the hull
    // closes it (from the hull's nearest point to the echo): beside the hull, a wall's echoes
    // far along it have the wall's normal, not their bearing, so flying along a corridor does
    // not count as approaching its walls.
    double clearance_m = std::numeric_limits<double>::infinity();
    Eigen::Vector2d normal = Eigen::Vector2d::UnitX();
    Eigen::Vector2d point = Eigen::Vector2d::Zero();  // that echo, body frame
    // How fast the object seen in it comes at the vehicle beyond the vehicle's own motion,
    // smoothed over scans (0 for a static one, up to noise).
    double oncoming_mps = 0;
    Time time{};
  };
  struct Beam {
    int sector = -1;
    int bin = 0;
    double extent_m = 0;  // the hull's, along the beam
    Eigen::Vector2d unit = Eigen::Vector2d::UnitX();
  };

  std::string RefuseScan(const drivers::RangeScan& scan, const std::string& why);
  void UpdateGuard(int id, Guard* guard, Time now);
  void FuseGuard(Guard* guard, double clearance_m, double range_m, Time time);
  bool BinUsable(const Bin& bin, Time now) const;
  double VerticalCap(const Guard& guard, Time now) const;

  const CollisionOptions options_;
  double span_start_rad_ = 0;
  double sector_width_rad_ = 0;
  double bin_width_rad_ = 0;
  std::vector<Guard> guards_;  // the sectors
  Guard vertical_[2];          // up, down
  std::vector<SectorState> sector_states_;
  std::vector<Bin> bins_;

  // The scan geometry of the last accepted scan and what each beam maps to.
  int beams_ = 0;
  float angle_min_rad_ = 0;
  float angle_increment_rad_ = 0;
  std::vector<Beam> beam_map_;
  std::vector<double> sector_min_range_;
  std::vector<double> sector_min_clearance_;
  std::vector<double> bin_min_clearance_;
  std::vector<Eigen::Vector2d> bin_min_normal_;
  std::vector<Eigen::Vector2d> bin_min_point_;
  // The bins' clearances of the last scans (newest last), for the oncoming check.
  struct BinSnapshot {
    Time time{};
    std::vector<double> clearance_m;
  };
  std::deque<BinSnapshot> recent_bins_;

  bool has_scan_ = false;
  Time last_scan_time_{};
  bool has_valid_scan_ = false;
  Time last_valid_scan_time_{};
  bool has_update_ = false;
  Time first_update_{};

  std::vector<LevelChange> pending_changes_;
  Eigen::Vector2d own_velocity_body_mps_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d commanded_velocity_body_mps_ = Eigen::Vector2d::Zero();
  CollisionCounters counters_;
};

}  // namespace kestrel::agent::safety
