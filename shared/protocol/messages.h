#pragma once
// The structs of every message on the link. Each lists its fields once in Fields(); the catalog
// (catalog.h) gives each its id and channel. Units are in the field names; times are microseconds
// on the sender's clock.

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace kestrel::protocol {

// Flight modes as the agent reports and accepts them.
enum class FlightMode : uint8_t {
  kLanded = 0,
  kHold = 1,
  kVelocity = 2,  // following the operator's body-frame velocity (joystick directions)
  kTakingOff = 3,
  kLanding = 4,
  kGoTo = 5,          // flying to a position and heading
  kVirtualPoint = 6,  // following the point the operator moves
  kReturning = 7,     // flying back to the takeoff point along the flown path, then landing
};
inline bool IsValid(FlightMode m) { return static_cast<uint8_t>(m) <= 7; }
const char* ToString(FlightMode m);

// Link states, CONNECTING until the first valid datagram.
enum class LinkState : uint8_t { kConnecting = 0, kUp = 1, kDegraded = 2, kLost = 3 };
inline bool IsValid(LinkState s) { return static_cast<uint8_t>(s) <= 3; }
const char* ToString(LinkState s);

// What the agent's failsafes are doing; kNominal when the operator (or a mission) is in charge.
enum class FailsafeState : uint8_t {
  kNominal = 0,
  kLinkLostHold = 1,  // the controlling OCU went silent: holding until it returns or time runs out
  kLinkLostLanding = 2,    // still no link: landing where it is
  kLinkLostReturning = 3,  // still no link: flying back to the takeoff point
  kBatteryCritical = 4,    // returning or landing on a critical battery
  kLocalizationLost = 5,   // holding on the velocity estimate and the range sensors
  kNoScan = 6,             // no valid laser scan for too long: holding
};
inline bool IsValid(FailsafeState s) { return static_cast<uint8_t>(s) <= 6; }
const char* ToString(FailsafeState s);

// Sent by each side at 10 Hz; the echo fields let the peer measure the round trip, and the
// challenge fields prove that a new session is live rather than a recording played back.
struct Heartbeat {
  uint64_t sender_time_us = 0;      // sender's clock when sent
  uint64_t echo_time_us = 0;        // sender_time_us of the last heartbeat received from the peer
  uint32_t echo_hold_us = 0;        // how long that heartbeat was held before this echo
  uint8_t has_control = 0;          // agent to OCU: 1 when this OCU holds the control lease
  uint64_t challenge = 0;           // random, per peer: the peer's sessions must echo it
  uint64_t challenge_response = 0;  // the peer's challenge, echoed

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.sender_time_us);
    f(s.echo_time_us);
    f(s.echo_hold_us);
    f(s.has_control);
    f(s.challenge);
    f(s.challenge_response);
  }
};

// One side's view of the link to its peer, sent at 1 Hz.
struct LinkStats {
  LinkState state = LinkState::kConnecting;
  float rtt_ms = 0;                     // smoothed round-trip time
  float loss_percent = 0;               // datagrams lost over the last second, from sequence gaps
  float rx_bytes_per_s[3] = {0, 0, 0};  // per channel: control, telemetry, bulk
  float tx_bytes_per_s[3] = {0, 0, 0};
  uint32_t rejected_datagrams = 0;  // total rejected since the session began, all reasons

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.state);
    f(s.rtt_ms);
    f(s.loss_percent);
    f(s.rx_bytes_per_s);
    f(s.tx_bytes_per_s);
    f(s.rejected_datagrams);
  }
};

// The vehicle's state, sent by the agent at the telemetry rate (20 Hz by default).
struct Telemetry {
  uint64_t time_us = 0;               // vehicle time of the estimate
  float position_m[3] = {0, 0, 0};    // world frame x, y, z
  float velocity_mps[3] = {0, 0, 0};  // world frame
  float attitude_rad[3] = {0, 0, 0};  // roll, pitch, yaw
  float altitude_m = 0;               // above the ground below the vehicle
  FlightMode mode = FlightMode::kLanded;
  float battery_v = 0;
  float battery_percent = 0;
  uint64_t last_command_time_us = 0;  // vehicle time of the last accepted operator command
  FailsafeState failsafe = FailsafeState::kNominal;

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.time_us);
    f(s.position_m);
    f(s.velocity_mps);
    f(s.attitude_rad);
    f(s.altitude_m);
    f(s.mode);
    f(s.battery_v);
    f(s.battery_percent);
    f(s.last_command_time_us);
    f(s.failsafe);
  }
};

enum class LocalizationState : uint8_t { kOk = 0, kDegraded = 1, kLost = 2 };
inline bool IsValid(LocalizationState s) { return static_cast<uint8_t>(s) <= 2; }
const char* ToString(LocalizationState s);

// How well the vehicle knows where it is (the agent's SLAM health), with the estimate it reports.
struct LocalizationStatus {
  uint64_t time_us = 0;
  LocalizationState state = LocalizationState::kOk;
  float effective_sample_size = 0;  // of the SLAM particles, 1..particles
  float association_rate = 0;       // extracted wall lines matched to the map, 0..1
  float scan_match_score = 0;       // laser points explained by the map, 0..1
  float position_sigma_m = 0;       // planar, one sigma
  float yaw_sigma_rad = 0;
  float altitude_sigma_m = 0;
  uint16_t landmarks = 0;  // walls in the map
  uint16_t levels = 0;     // ground and ceiling levels in the altitude map
  // World elevations of the ground level below the vehicle and the ceiling level above it in
  // the altitude map; NaN while none is known there.
  float ground_level_m = NAN;
  float ceiling_level_m = NAN;
  std::string reason;  // why degraded or lost; empty when ok

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.time_us);
    f(s.state);
    f(s.effective_sample_size);
    f(s.association_rate);
    f(s.scan_match_score);
    f(s.position_sigma_m);
    f(s.yaw_sigma_rad);
    f(s.altitude_sigma_m);
    f(s.landmarks);
    f(s.levels);
    f(s.ground_level_m);
    f(s.ceiling_level_m);
    f(s.reason);
  }
};

// One planar laser scan. Ranges are millimetres; two codes mark beams without a usable range.
struct LaserScan {
  static constexpr uint16_t kNoReturn = 0;          // no echo, NaN, or rejected reading
  static constexpr uint16_t kBeyondRange = 0xFFFF;  // farther than range_max_m
  static constexpr uint16_t kMaxValidMm = 0xFFFE;

  uint64_t time_us = 0;  // vehicle time of the first beam
  uint32_t scan_id = 0;
  float angle_min_rad = 0;  // bearing of beam 0, counter-clockwise from the vehicle's x axis
  float angle_increment_rad = 0;
  float range_min_m = 0;
  float range_max_m = 0;
  std::vector<uint16_t> ranges_mm;

  // Encodes a range in metres, mapping NaN and non-positive to kNoReturn and far ranges to
  // kBeyondRange.
  static uint16_t EncodeRange(float range_m, float range_max_m);
  // Returns beam i's range in metres, or nothing when the beam has no usable range.
  std::optional<float> RangeMeters(size_t i) const;

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.time_us);
    f(s.scan_id);
    f(s.angle_min_rad);
    f(s.angle_increment_rad);
    f(s.range_min_m);
    f(s.range_max_m);
    f(s.ranges_mm);
  }
};

// Collision alarm levels, lowest first. kCaution: time to collision under TTC_max; kWarning: half
// of it, or close; kDanger: about to touch, or closer than the minimum distance (agent/safety/).
enum class AlarmLevel : uint8_t { kClear = 0, kCaution = 1, kWarning = 2, kDanger = 3 };
inline bool IsValid(AlarmLevel l) { return static_cast<uint8_t>(l) <= 3; }
const char* ToString(AlarmLevel l);

enum class GuardKind : uint8_t { kLaserSector = 0, kUp = 1, kDown = 2 };
inline bool IsValid(GuardKind k) { return static_cast<uint8_t>(k) <= 2; }

// One guarded direction: a sector of the laser, or the up or down range sensor.
struct GuardState {
  GuardKind kind = GuardKind::kLaserSector;
  float center_rad = 0;  // laser sectors: bearing of the centre, counter-clockwise from forward
  float width_rad = 0;
  float clearance_m = -1;       // hull to the nearest obstacle; negative: no data
  float closing_speed_mps = 0;  // positive when approaching
  float ttc_s = -1;             // time to collision; negative: not closing
  AlarmLevel level = AlarmLevel::kClear;
  uint8_t stale = 0;  // 1: no fresh data (counted as blocked)

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.kind);
    f(s.center_rad);
    f(s.width_rad);
    f(s.clearance_m);
    f(s.closing_speed_mps);
    f(s.ttc_s);
    f(s.level);
    f(s.stale);
  }
};

// The collision guard's view, sent with the scan that changed an alarm and at the telemetry rate.
struct CollisionStatus {
  uint64_t time_us = 0;  // vehicle time of the scan it was computed from
  uint32_t scan_id = 0;
  uint8_t avoid = 0;                      // 1: AVOID (the agent corrects the motion); 0: ALARM only
  uint8_t limiting = 0;                   // 1: the commanded velocity is being limited
  AlarmLevel level = AlarmLevel::kClear;  // the highest of the guards
  float repulsion_mps[2] = {0, 0};        // the paper's v_TOT, body frame (forward, left)
  std::vector<GuardState> guards;         // laser sectors in bearing order, then up and down

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.time_us);
    f(s.scan_id);
    f(s.avoid);
    f(s.limiting);
    f(s.level);
    f(s.repulsion_mps);
    f(s.guards);
  }
};

// The camera's two modes (single-camera-interleaved-inspection.md): the binned gray overview and
// the full-resolution colour detail of the area of interest.
enum class VideoMode : uint8_t { kOverview = 0, kDetail = 1 };
inline bool IsValid(VideoMode m) { return static_cast<uint8_t>(m) <= 1; }
const char* ToString(VideoMode m);

// JPEG for the live streams; PNG (lossless) for a still the operator asks to see as recorded.
enum class VideoEncoding : uint8_t { kJpeg = 0, kPng = 1 };
inline bool IsValid(VideoEncoding e) { return static_cast<uint8_t>(e) <= 1; }

// One camera frame, encoded, with what it shows and where it was taken from. BULK: fragmented,
// dropped when late (a newer frame of the same mode overtakes it).
struct VideoFrame {
  uint64_t frame_id = 0;
  uint64_t capture_time_us = 0;  // exposure start, vehicle time
  VideoMode mode = VideoMode::kOverview;
  VideoEncoding encoding = VideoEncoding::kJpeg;
  uint16_t width_px = 0;  // of the encoded image
  uint16_t height_px = 0;
  uint8_t channels = 1;  // 1 gray, 3 RGB
  uint8_t pose_valid = 0;
  float camera_position_m[3] = {0, 0, 0};  // world_T_camera: camera centre, world
  float camera_orientation_wxyz[4] = {1, 0, 0,
                                      0};  // and rotation (camera x right, y down, z ahead)
  uint16_t aoi_px[4] = {0, 0, 0, 0};       // readout on the sensor: offset x, y, width, height
  uint8_t binning[2] = {1, 1};             // horizontal, vertical
  float exposure_us = 0;
  float gain_db = 0;
  float stabilization_shift_px[2] = {0, 0};  // detail: the shift applied (x right, y down)
  float stabilization_score = 0;    // NCC of the match (the object's, when located by it), 0 none
  uint8_t stabilization_reset = 0;  // 1: restarted on this frame (the object's predicted place)
  uint32_t object_id = 0;           // the selected object it shows, 0 none
  std::vector<uint8_t> data;        // the encoded image

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.frame_id);
    f(s.capture_time_us);
    f(s.mode);
    f(s.encoding);
    f(s.width_px);
    f(s.height_px);
    f(s.channels);
    f(s.pose_valid);
    f(s.camera_position_m);
    f(s.camera_orientation_wxyz);
    f(s.aoi_px);
    f(s.binning);
    f(s.exposure_us);
    f(s.gain_db);
    f(s.stabilization_shift_px);
    f(s.stabilization_score);
    f(s.stabilization_reset);
    f(s.object_id);
    f(s.data);
  }
};

enum class AoiState : uint8_t { kNone = 0, kTracking = 1, kOutOfView = 2 };
inline bool IsValid(AoiState a) { return static_cast<uint8_t>(a) <= 2; }
const char* ToString(AoiState a);

// The camera pipeline's state, at the telemetry rate: interleaving, switch times, streaming,
// the area of interest, recording.
struct CameraStatus {
  uint64_t time_us = 0;
  uint8_t connected = 0;             // the camera answers
  uint8_t adaptive = 1;              // 1: the agent chooses the overviews per detail
  uint8_t overviews_per_detail = 0;  // N in use
  std::string interleave_limit;      // what bounds N: "detail rate", "link budget", "fixed", ...
  float overview_fps = 0;            // achieved, over the last seconds
  float detail_fps = 0;
  float switch_to_detail_s[3] = {0, 0, 0};  // settings change to first valid frame: last, mean, max
  float switch_to_overview_s[3] = {0, 0, 0};
  float required_detail_hz = 0;
  float link_budget_bps = 0;
  float sent_bps = 0;  // frames sent, over the last seconds
  uint32_t frames_sent = 0;
  uint32_t frames_dropped = 0;  // late, overtaken or over the budget
  AoiState aoi_state = AoiState::kNone;
  uint32_t object_id = 0;
  uint16_t aoi_px[4] = {0, 0, 0, 0};  // the detail readout: offset x, y, width, height
  float object_distance_m = 0;
  float object_size_m[2] = {0, 0};  // width, height
  uint8_t recording = 0;
  uint32_t frames_recorded = 0;
  uint32_t record_errors = 0;
  std::string last_error;  // the camera's or the recorder's, "" when none
  // The full sensor's pinhole intrinsics (frames' aoi_px and binning are in its pixels): size,
  // focal length and principal point in pixels; zero size while unknown.
  uint16_t sensor_px[2] = {0, 0};
  float focal_px[2] = {0, 0};
  float principal_px[2] = {0, 0};

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.time_us);
    f(s.connected);
    f(s.adaptive);
    f(s.overviews_per_detail);
    f(s.interleave_limit);
    f(s.overview_fps);
    f(s.detail_fps);
    f(s.switch_to_detail_s);
    f(s.switch_to_overview_s);
    f(s.required_detail_hz);
    f(s.link_budget_bps);
    f(s.sent_bps);
    f(s.frames_sent);
    f(s.frames_dropped);
    f(s.aoi_state);
    f(s.object_id);
    f(s.aoi_px);
    f(s.object_distance_m);
    f(s.object_size_m);
    f(s.recording);
    f(s.frames_recorded);
    f(s.record_errors);
    f(s.last_error);
    f(s.sensor_px);
    f(s.focal_px);
    f(s.principal_px);
  }
};

// One point of the wall cloud: a voxel's mean, world frame, in centimetres (±327 m around the
// world origin, well beyond any confined space).
struct MapPoint {
  int16_t position_cm[3] = {0, 0, 0};

  // Returns the point for a position in metres, or nothing when it is not finite or out of range.
  static std::optional<MapPoint> FromMeters(float x_m, float y_m, float z_m);
  float x_m() const { return position_cm[0] * 0.01f; }
  float y_m() const { return position_cm[1] * 0.01f; }
  float z_m() const { return position_cm[2] * 0.01f; }

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.position_cm);
  }
};

// A wall extracted from the latest scan: its end points in the vehicle frame (x forward, y left,
// levelled: the horizontal plane of the laser), metres, in beam order.
struct WallLine {
  float start_m[2] = {0, 0};
  float end_m[2] = {0, 0};

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.start_m);
    f(s.end_m);
  }
};

// The map, sent by the agent at a low rate (2 Hz). The agent keeps its wall cloud as a log that
// only grows, each voxel logged once when first seen; an update carries one contiguous range of the
// log (the new points, or a slice of the old ones that the agent resends in turn so that an OCU
// that joined late or lost an update fills its gaps) and the latest scan's wall lines. BULK.
struct MapUpdate {
  uint64_t time_us = 0;       // vehicle time of the scan the wall lines come from
  uint32_t epoch = 0;         // the log's identity, random and non-zero: a new one starts over
  uint32_t update_id = 0;     // per epoch, from 1, increasing: a lower or repeated one is stale
  uint32_t cloud_points = 0;  // points in the log when sent: what a complete copy holds
  uint32_t first_index = 0;   // log index of points[0]
  std::vector<MapPoint> points;
  std::vector<WallLine> walls;

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.time_us);
    f(s.epoch);
    f(s.update_id);
    f(s.cloud_points);
    f(s.first_index);
    f(s.points);
    f(s.walls);
  }
};

// Returns what is inconsistent in a decoded MapUpdate (a zero epoch or update id, a range beyond
// cloud_points, a wall end point that is not finite), or "" when nothing is.
std::string MapUpdateProblem(const MapUpdate& m);

enum class CameraCommandType : uint8_t {
  kSelectAoi = 0,       // the object inside rect_px (overview pixels) becomes the detail's target
  kClearAoi = 1,        // overview only
  kSetAoiSize = 2,      // the detail's size on the sensor, size_px ("zoom")
  kSetExposure = 3,     // exposure_us and gain_db of mode
  kSetInterleave = 4,   // overviews_per_detail (0: adaptive), detail_hz, link_budget_bps
  kStartRecording = 5,  // record every detail frame onboard, losslessly
  kStopRecording = 6,
  kCaptureStill = 7,  // the next detail frame, recorded and marked as a still
};
inline bool IsValid(CameraCommandType t) { return static_cast<uint8_t>(t) <= 7; }
const char* ToString(CameraCommandType t);

// An operator's camera request; answered by a CommandAck (refused with the reason, e.g. "no map
// points inside the rectangle").
struct CameraCommand {
  uint32_t command_id = 0;
  CameraCommandType type = CameraCommandType::kClearAoi;
  float rect_px[4] = {0, 0, 0, 0};      // kSelectAoi: x0, y0, x1, y1 in overview pixels
  uint16_t size_px[2] = {0, 0};         // kSetAoiSize: width, height in sensor pixels
  VideoMode mode = VideoMode::kDetail;  // kSetExposure
  float exposure_us = 0;
  float gain_db = 0;
  uint8_t overviews_per_detail = 0;  // kSetInterleave: 1..16, 0 adaptive
  float detail_hz = 0;
  float link_budget_bps = 0;

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.command_id);
    f(s.type);
    f(s.rect_px);
    f(s.size_px);
    f(s.mode);
    f(s.exposure_us);
    f(s.gain_db);
    f(s.overviews_per_detail);
    f(s.detail_hz);
    f(s.link_budget_bps);
  }
};

enum class CommandType : uint8_t {
  kVelocity = 0,  // body-frame velocity setpoint; expires after the deadman time
  kHold = 1,
  kTakeoff = 2,
  kLand = 3,
  kSetMode = 4,
  kTakeControl = 5,  // ask for the control lease
  kReleaseControl = 6,
  kGoTo = 7,          // fly to position_m with heading yaw_rad
  kVirtualPoint = 8,  // follow the point position_m, yaw_rad (resent as the operator moves it)
  kReturnHome = 9,    // fly back to the takeoff point along the flown path and land
};
inline bool IsValid(CommandType t) { return static_cast<uint8_t>(t) <= 9; }
const char* ToString(CommandType t);

// An operator command; acknowledged by a CommandAck with the same command_id.
struct Command {
  uint32_t command_id = 0;  // set by the link, unique per sender session
  CommandType type = CommandType::kHold;
  float velocity_mps[3] = {0, 0, 0};    // body frame: forward, left, up
  float yaw_rate_radps = 0;             // counter-clockwise
  FlightMode mode = FlightMode::kHold;  // for kSetMode
  float position_m[3] = {0, 0, 0};      // world frame, for kGoTo and kVirtualPoint
  float yaw_rad = 0;                    // heading to hold there, counter-clockwise from world x

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.command_id);
    f(s.type);
    f(s.velocity_mps);
    f(s.yaw_rate_radps);
    f(s.mode);
    f(s.position_m);
    f(s.yaw_rad);
  }
};

enum class AckResult : uint8_t { kAccepted = 0, kRefused = 1, kFailed = 2 };
inline bool IsValid(AckResult r) { return static_cast<uint8_t>(r) <= 2; }
const char* ToString(AckResult r);

// The answer to a request (Command, Event, ParamSet), with the reason when not accepted.
struct CommandAck {
  uint32_t command_id = 0;
  AckResult result = AckResult::kAccepted;
  std::string reason;

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.command_id);
    f(s.result);
    f(s.reason);
  }
};

enum class Severity : uint8_t { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3, kCritical = 4 };
inline bool IsValid(Severity s) { return static_cast<uint8_t>(s) <= 4; }
const char* ToString(Severity s);

// Something the operator should know about; delivered reliably (acknowledged by the OCU).
struct Event {
  uint32_t command_id = 0;  // request id, set by the link
  uint64_t time_us = 0;
  Severity severity = Severity::kInfo;
  std::string text;

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.command_id);
    f(s.time_us);
    f(s.severity);
    f(s.text);
  }
};

// Asks for one parameter by name, or all when name is empty; answered by a ParamList.
struct ParamGet {
  uint32_t command_id = 0;
  std::string name;

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.command_id);
    f(s.name);
  }
};

enum class ParamType : uint8_t { kDouble = 0, kInt = 1, kBool = 2 };
inline bool IsValid(ParamType t) { return static_cast<uint8_t>(t) <= 2; }

// A parameter as the agent describes it: its value, its range, its unit and what it does.
struct ParamInfo {
  std::string name;
  ParamType type = ParamType::kDouble;
  double value = 0;
  double min = 0;
  double max = 0;
  std::string unit;
  std::string description;
  uint8_t settable_in_flight = 1;

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.name);
    f(s.type);
    f(s.value);
    f(s.min);
    f(s.max);
    f(s.unit);
    f(s.description);
    f(s.settable_in_flight);
  }
};

// The answer to ParamGet.
struct ParamList {
  uint32_t command_id = 0;  // the ParamGet's id
  std::vector<ParamInfo> params;

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.command_id);
    f(s.params);
  }
};

// Sets one parameter; answered by a CommandAck (refused with the allowed range when out of it).
struct ParamSet {
  uint32_t command_id = 0;
  std::string name;
  double value = 0;

  template <class S, class F>
  static void Fields(S& s, F& f) {
    f(s.command_id);
    f(s.name);
    f(s.value);
  }
};

}  // namespace kestrel::protocol
