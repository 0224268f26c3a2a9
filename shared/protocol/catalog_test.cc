#include "shared/protocol/catalog.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "shared/protocol/fragmenter.h"
#include "shared/testing/sample_messages.h"

namespace kestrel::protocol {
namespace {

using Bytes = std::vector<uint8_t>;

// Collects the names of the fields in which two messages differ, and counts the fields compared.
class FieldDiff {
 public:
  template <class T>
  void operator()(const std::string& name, const T& a, const T& b) {
    ++fields_;
    if constexpr (std::is_floating_point_v<T>) {
      if (std::memcmp(&a, &b, sizeof(T)) != 0) differing_.push_back(name);  // NaN-safe, bit exact
    } else {
      if (!(a == b)) differing_.push_back(name);
    }
  }
  template <class T, size_t N>
  void operator()(const std::string& name, const T (&a)[N], const T (&b)[N]) {
    for (size_t i = 0; i < N; ++i) (*this)(name + "[" + std::to_string(i) + "]", a[i], b[i]);
  }
  const std::vector<std::string>& differing() const { return differing_; }
  int fields() const { return fields_; }

 private:
  std::vector<std::string> differing_;
  int fields_ = 0;
};

void Compare(const Heartbeat& a, const Heartbeat& b, FieldDiff& d) {
  d("sender_time_us", a.sender_time_us, b.sender_time_us);
  d("echo_time_us", a.echo_time_us, b.echo_time_us);
  d("echo_hold_us", a.echo_hold_us, b.echo_hold_us);
  d("has_control", a.has_control, b.has_control);
  d("challenge", a.challenge, b.challenge);
  d("challenge_response", a.challenge_response, b.challenge_response);
}
void Compare(const LinkStats& a, const LinkStats& b, FieldDiff& d) {
  d("state", a.state, b.state);
  d("rtt_ms", a.rtt_ms, b.rtt_ms);
  d("loss_percent", a.loss_percent, b.loss_percent);
  d("rx_bytes_per_s", a.rx_bytes_per_s, b.rx_bytes_per_s);
  d("tx_bytes_per_s", a.tx_bytes_per_s, b.tx_bytes_per_s);
  d("rejected_datagrams", a.rejected_datagrams, b.rejected_datagrams);
}
void Compare(const Telemetry& a, const Telemetry& b, FieldDiff& d) {
  d("time_us", a.time_us, b.time_us);
  d("position_m", a.position_m, b.position_m);
  d("velocity_mps", a.velocity_mps, b.velocity_mps);
  d("attitude_rad", a.attitude_rad, b.attitude_rad);
  d("altitude_m", a.altitude_m, b.altitude_m);
  d("mode", a.mode, b.mode);
  d("battery_v", a.battery_v, b.battery_v);
  d("battery_percent", a.battery_percent, b.battery_percent);
  d("last_command_time_us", a.last_command_time_us, b.last_command_time_us);
}
void Compare(const LaserScan& a, const LaserScan& b, FieldDiff& d) {
  d("time_us", a.time_us, b.time_us);
  d("scan_id", a.scan_id, b.scan_id);
  d("angle_min_rad", a.angle_min_rad, b.angle_min_rad);
  d("angle_increment_rad", a.angle_increment_rad, b.angle_increment_rad);
  d("range_min_m", a.range_min_m, b.range_min_m);
  d("range_max_m", a.range_max_m, b.range_max_m);
  d("ranges_mm", a.ranges_mm, b.ranges_mm);
}
void Compare(const LocalizationStatus& a, const LocalizationStatus& b, FieldDiff& d) {
  d("time_us", a.time_us, b.time_us);
  d("state", a.state, b.state);
  d("effective_sample_size", a.effective_sample_size, b.effective_sample_size);
  d("association_rate", a.association_rate, b.association_rate);
  d("scan_match_score", a.scan_match_score, b.scan_match_score);
  d("position_sigma_m", a.position_sigma_m, b.position_sigma_m);
  d("yaw_sigma_rad", a.yaw_sigma_rad, b.yaw_sigma_rad);
  d("altitude_sigma_m", a.altitude_sigma_m, b.altitude_sigma_m);
  d("landmarks", a.landmarks, b.landmarks);
  d("levels", a.levels, b.levels);
  d("ground_level_m", a.ground_level_m, b.ground_level_m);
  d("ceiling_level_m", a.ceiling_level_m, b.ceiling_level_m);
  d("reason", a.reason, b.reason);
}
void Compare(const GuardState& a, const GuardState& b, FieldDiff& d, const std::string& prefix) {
  d(prefix + "kind", a.kind, b.kind);
  d(prefix + "center_rad", a.center_rad, b.center_rad);
  d(prefix + "width_rad", a.width_rad, b.width_rad);
  d(prefix + "clearance_m", a.clearance_m, b.clearance_m);
  d(prefix + "closing_speed_mps", a.closing_speed_mps, b.closing_speed_mps);
  d(prefix + "ttc_s", a.ttc_s, b.ttc_s);
  d(prefix + "level", a.level, b.level);
  d(prefix + "stale", a.stale, b.stale);
}
void Compare(const CollisionStatus& a, const CollisionStatus& b, FieldDiff& d) {
  d("time_us", a.time_us, b.time_us);
  d("scan_id", a.scan_id, b.scan_id);
  d("avoid", a.avoid, b.avoid);
  d("limiting", a.limiting, b.limiting);
  d("level", a.level, b.level);
  d("repulsion_mps", a.repulsion_mps, b.repulsion_mps);
  d("guards.size", a.guards.size(), b.guards.size());
  for (size_t i = 0; i < std::min(a.guards.size(), b.guards.size()); ++i) {
    Compare(a.guards[i], b.guards[i], d, "guards[" + std::to_string(i) + "].");
  }
}
void Compare(const Command& a, const Command& b, FieldDiff& d) {
  d("command_id", a.command_id, b.command_id);
  d("type", a.type, b.type);
  d("velocity_mps", a.velocity_mps, b.velocity_mps);
  d("yaw_rate_radps", a.yaw_rate_radps, b.yaw_rate_radps);
  d("mode", a.mode, b.mode);
  d("position_m", a.position_m, b.position_m);
  d("yaw_rad", a.yaw_rad, b.yaw_rad);
}
void Compare(const CommandAck& a, const CommandAck& b, FieldDiff& d) {
  d("command_id", a.command_id, b.command_id);
  d("result", a.result, b.result);
  d("reason", a.reason, b.reason);
}
void Compare(const Event& a, const Event& b, FieldDiff& d) {
  d("command_id", a.command_id, b.command_id);
  d("time_us", a.time_us, b.time_us);
  d("severity", a.severity, b.severity);
  d("text", a.text, b.text);
}
void Compare(const ParamGet& a, const ParamGet& b, FieldDiff& d) {
  d("command_id", a.command_id, b.command_id);
  d("name", a.name, b.name);
}
void Compare(const ParamInfo& a, const ParamInfo& b, FieldDiff& d, const std::string& prefix) {
  d(prefix + "name", a.name, b.name);
  d(prefix + "type", a.type, b.type);
  d(prefix + "value", a.value, b.value);
  d(prefix + "min", a.min, b.min);
  d(prefix + "max", a.max, b.max);
  d(prefix + "unit", a.unit, b.unit);
  d(prefix + "description", a.description, b.description);
  d(prefix + "settable_in_flight", a.settable_in_flight, b.settable_in_flight);
}
void Compare(const ParamList& a, const ParamList& b, FieldDiff& d) {
  d("command_id", a.command_id, b.command_id);
  d("params.size", a.params.size(), b.params.size());
  for (size_t i = 0; i < std::min(a.params.size(), b.params.size()); ++i) {
    Compare(a.params[i], b.params[i], d, "params[" + std::to_string(i) + "].");
  }
}
void Compare(const ParamSet& a, const ParamSet& b, FieldDiff& d) {
  d("command_id", a.command_id, b.command_id);
  d("name", a.name, b.name);
  d("value", a.value, b.value);
}

void Compare(const VideoFrame& a, const VideoFrame& b, FieldDiff& d) {
  d("frame_id", a.frame_id, b.frame_id);
  d("capture_time_us", a.capture_time_us, b.capture_time_us);
  d("mode", a.mode, b.mode);
  d("encoding", a.encoding, b.encoding);
  d("width_px", a.width_px, b.width_px);
  d("height_px", a.height_px, b.height_px);
  d("channels", a.channels, b.channels);
  d("pose_valid", a.pose_valid, b.pose_valid);
  d("camera_position_m", a.camera_position_m, b.camera_position_m);
  d("camera_orientation_wxyz", a.camera_orientation_wxyz, b.camera_orientation_wxyz);
  d("aoi_px", a.aoi_px, b.aoi_px);
  d("binning", a.binning, b.binning);
  d("exposure_us", a.exposure_us, b.exposure_us);
  d("gain_db", a.gain_db, b.gain_db);
  d("stabilization_shift_px", a.stabilization_shift_px, b.stabilization_shift_px);
  d("stabilization_score", a.stabilization_score, b.stabilization_score);
  d("stabilization_reset", a.stabilization_reset, b.stabilization_reset);
  d("object_id", a.object_id, b.object_id);
  d("data", a.data, b.data);
}
void Compare(const CameraStatus& a, const CameraStatus& b, FieldDiff& d) {
  d("time_us", a.time_us, b.time_us);
  d("connected", a.connected, b.connected);
  d("adaptive", a.adaptive, b.adaptive);
  d("overviews_per_detail", a.overviews_per_detail, b.overviews_per_detail);
  d("interleave_limit", a.interleave_limit, b.interleave_limit);
  d("overview_fps", a.overview_fps, b.overview_fps);
  d("detail_fps", a.detail_fps, b.detail_fps);
  d("switch_to_detail_s", a.switch_to_detail_s, b.switch_to_detail_s);
  d("switch_to_overview_s", a.switch_to_overview_s, b.switch_to_overview_s);
  d("required_detail_hz", a.required_detail_hz, b.required_detail_hz);
  d("link_budget_bps", a.link_budget_bps, b.link_budget_bps);
  d("sent_bps", a.sent_bps, b.sent_bps);
  d("frames_sent", a.frames_sent, b.frames_sent);
  d("frames_dropped", a.frames_dropped, b.frames_dropped);
  d("aoi_state", a.aoi_state, b.aoi_state);
  d("object_id", a.object_id, b.object_id);
  d("aoi_px", a.aoi_px, b.aoi_px);
  d("object_distance_m", a.object_distance_m, b.object_distance_m);
  d("object_size_m", a.object_size_m, b.object_size_m);
  d("recording", a.recording, b.recording);
  d("frames_recorded", a.frames_recorded, b.frames_recorded);
  d("record_errors", a.record_errors, b.record_errors);
  d("last_error", a.last_error, b.last_error);
  d("sensor_px", a.sensor_px, b.sensor_px);
  d("focal_px", a.focal_px, b.focal_px);
  d("principal_px", a.principal_px, b.principal_px);
}
void Compare(const MapUpdate& a, const MapUpdate& b, FieldDiff& d) {
  d("time_us", a.time_us, b.time_us);
  d("epoch", a.epoch, b.epoch);
  d("update_id", a.update_id, b.update_id);
  d("cloud_points", a.cloud_points, b.cloud_points);
  d("first_index", a.first_index, b.first_index);
  d("points.size", a.points.size(), b.points.size());
  for (size_t i = 0; i < std::min(a.points.size(), b.points.size()); ++i) {
    d("points[" + std::to_string(i) + "]", a.points[i].position_cm, b.points[i].position_cm);
  }
  d("walls.size", a.walls.size(), b.walls.size());
  for (size_t i = 0; i < std::min(a.walls.size(), b.walls.size()); ++i) {
    d("walls[" + std::to_string(i) + "].start_m", a.walls[i].start_m, b.walls[i].start_m);
    d("walls[" + std::to_string(i) + "].end_m", a.walls[i].end_m, b.walls[i].end_m);
  }
}
void Compare(const CameraCommand& a, const CameraCommand& b, FieldDiff& d) {
  d("command_id", a.command_id, b.command_id);
  d("type", a.type, b.type);
  d("rect_px", a.rect_px, b.rect_px);
  d("size_px", a.size_px, b.size_px);
  d("mode", a.mode, b.mode);
  d("exposure_us", a.exposure_us, b.exposure_us);
  d("gain_db", a.gain_db, b.gain_db);
  d("overviews_per_detail", a.overviews_per_detail, b.overviews_per_detail);
  d("detail_hz", a.detail_hz, b.detail_hz);
  d("link_budget_bps", a.link_budget_bps, b.link_budget_bps);
}

// Compares two messages of the same type field by field; a type mismatch is one difference.
FieldDiff Diff(const Message& a, const Message& b) {
  FieldDiff d;
  if (a.index() != b.index()) {
    d("type", a.index(), b.index());
    return d;
  }
  std::visit(
      [&](const auto& ma) {
        using T = std::decay_t<decltype(ma)>;
        if constexpr (!std::is_same_v<T, std::monostate>) Compare(ma, std::get<T>(b), d);
      },
      a);
  return d;
}

// The default-constructed message of the same type as m.
Message DefaultLike(const Message& m) {
  return std::visit([](const auto& x) -> Message { return std::decay_t<decltype(x)>{}; }, m);
}

Bytes Encode(const Message& m) {
  Bytes out;
  EncodeMessage(m, &out);
  return out;
}

DecodeResult Decode(const Bytes& b) { return DecodeMessage(b.data(), b.size()); }

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + " ";
  return s;
}

TEST(CatalogTest, SamplesCoverEveryCatalogEntry) {
  std::set<uint16_t> catalog_ids;
  for (uint32_t id = 0; id <= 0xFFFF; ++id) {
    if (FindMessageInfo(static_cast<uint16_t>(id))) catalog_ids.insert(static_cast<uint16_t>(id));
  }
  std::set<uint16_t> sample_ids;
  for (const Message& m : testing::SampleMessages()) {
    sample_ids.insert(static_cast<uint16_t>(InfoOf(m).id));
  }
  EXPECT_EQ(sample_ids, catalog_ids) << "a message was added to the catalog without a sample";
  EXPECT_EQ(catalog_ids.size(), std::variant_size_v<Message> - 1);  // minus monostate
  EXPECT_EQ(catalog_ids.count(kFragmentId), 0u) << "the fragment id is reserved";
}

TEST(CatalogTest, SamplesSetEveryField) {
  for (const Message& m : testing::SampleMessages()) {
    const FieldDiff d = Diff(m, DefaultLike(m));
    EXPECT_GT(d.fields(), 0) << InfoOf(m).name;
    EXPECT_EQ(static_cast<int>(d.differing().size()), d.fields())
        << InfoOf(m).name << ": some field keeps its default value";
  }
}

TEST(CatalogTest, RoundTripsEveryMessage) {
  for (const Message& m : testing::SampleMessages()) {
    SCOPED_TRACE(InfoOf(m).name);
    const Bytes encoded = Encode(m);
    ASSERT_GE(encoded.size(), 2u);
    const uint16_t id = static_cast<uint16_t>(encoded[0] | encoded[1] << 8);
    EXPECT_EQ(id, static_cast<uint16_t>(InfoOf(m).id));
    const DecodeResult decoded = Decode(encoded);
    ASSERT_EQ(decoded.error, DecodeError::kNone) << ToString(decoded.error);
    EXPECT_FALSE(decoded.unknown_id);
    const FieldDiff d = Diff(m, decoded.message);
    EXPECT_TRUE(d.differing().empty()) << "differs in " << Join(d.differing());
    EXPECT_EQ(Encode(decoded.message), encoded);
  }
}

TEST(CatalogTest, RoundTripsEdgeValues) {
  CommandAck ack;
  ack.command_id = std::numeric_limits<uint32_t>::max();
  ack.reason = std::string("a\0b", 3);  // embedded NUL survives
  Telemetry t;
  t.time_us = std::numeric_limits<uint64_t>::max();
  t.altitude_m = std::numeric_limits<float>::quiet_NaN();
  t.battery_v = -std::numeric_limits<float>::infinity();
  t.position_m[1] = -0.0f;
  ParamList empty_list;
  LaserScan empty_scan;
  ParamSet long_name;
  long_name.name = std::string(0xFFFF, 'x');  // the longest string the u16 length carries
  for (const Message& m : std::vector<Message>{ack, t, empty_list, empty_scan, long_name}) {
    SCOPED_TRACE(InfoOf(m).name);
    const DecodeResult decoded = Decode(Encode(m));
    ASSERT_EQ(decoded.error, DecodeError::kNone);
    EXPECT_TRUE(Diff(m, decoded.message).differing().empty());
  }
}

TEST(CatalogTest, CutsStringsLongerThan65535BytesAtEncode) {
  ParamSet m;
  m.name = std::string(70000, 'y');
  const DecodeResult decoded = Decode(Encode(m));
  ASSERT_EQ(decoded.error, DecodeError::kNone);
  EXPECT_EQ(std::get<ParamSet>(decoded.message).name, std::string(0xFFFF, 'y'));
}

// Golden vectors written by hand from the layout: little-endian, u16 message id first, fields in
// declaration order, floats as IEEE 754 binary32. If one of these fails, the wire format changed.
TEST(CatalogGoldenTest, Heartbeat) {
  Heartbeat m;
  m.sender_time_us = 0x0102030405060708ull;
  m.echo_time_us = 0x1112131415161718ull;
  m.echo_hold_us = 0x21222324;
  m.has_control = 1;
  m.challenge = 0x3132333435363738ull;
  m.challenge_response = 0x4142434445464748ull;
  const Bytes expected = {
      0x01, 0x00,                                      // id 1
      0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01,  // sender_time_us
      0x18, 0x17, 0x16, 0x15, 0x14, 0x13, 0x12, 0x11,  // echo_time_us
      0x24, 0x23, 0x22, 0x21,                          // echo_hold_us
      0x01,                                            // has_control
      0x38, 0x37, 0x36, 0x35, 0x34, 0x33, 0x32, 0x31,  // challenge
      0x48, 0x47, 0x46, 0x45, 0x44, 0x43, 0x42, 0x41,  // challenge_response
  };
  EXPECT_EQ(Encode(m), expected);
  EXPECT_TRUE(Diff(m, Decode(expected).message).differing().empty());
}

TEST(CatalogGoldenTest, Command) {
  Command m;
  m.command_id = 0x0A0B0C0D;
  m.type = CommandType::kSetMode;
  m.velocity_mps[0] = 1.0f;
  m.velocity_mps[1] = -2.0f;
  m.velocity_mps[2] = 0.5f;
  m.yaw_rate_radps = 0.25f;
  m.mode = FlightMode::kLanding;
  m.position_m[0] = 2.0f;
  m.position_m[2] = -1.0f;
  m.yaw_rad = 1.0f;
  const Bytes expected = {
      0x10, 0x00,              // id 16
      0x0D, 0x0C, 0x0B, 0x0A,  // command_id
      0x04,                    // type: set mode
      0x00, 0x00, 0x80, 0x3F,  // 1.0f
      0x00, 0x00, 0x00, 0xC0,  // -2.0f
      0x00, 0x00, 0x00, 0x3F,  // 0.5f
      0x00, 0x00, 0x80, 0x3E,  // yaw rate 0.25f
      0x04,                    // mode: landing
      0x00, 0x00, 0x00, 0x40,  // position 2.0f
      0x00, 0x00, 0x00, 0x00,  //          0.0f
      0x00, 0x00, 0x80, 0xBF,  //         -1.0f
      0x00, 0x00, 0x80, 0x3F,  // yaw 1.0f
  };
  EXPECT_EQ(Encode(m), expected);
  EXPECT_TRUE(Diff(m, Decode(expected).message).differing().empty());
}

TEST(CatalogGoldenTest, CommandAck) {
  CommandAck m;
  m.command_id = 0x01020304;
  m.result = AckResult::kRefused;
  m.reason = "no";
  const Bytes expected = {
      0x11, 0x00,              // id 17
      0x04, 0x03, 0x02, 0x01,  // command_id
      0x01,                    // refused
      0x02, 0x00, 'n',  'o',   // u16 length, bytes
  };
  EXPECT_EQ(Encode(m), expected);
  EXPECT_TRUE(Diff(m, Decode(expected).message).differing().empty());
}

TEST(CatalogGoldenTest, LaserScanWithThreeRanges) {
  LaserScan m;
  m.time_us = 1000000;
  m.scan_id = 7;
  m.angle_min_rad = -2.0f;
  m.angle_increment_rad = 0.25f;
  m.range_min_m = 0.5f;
  m.range_max_m = 4.0f;
  m.ranges_mm = {1000, LaserScan::kNoReturn, LaserScan::kBeyondRange};
  const Bytes expected = {
      0x04, 0x00,                                      // id 4
      0x40, 0x42, 0x0F, 0x00, 0x00, 0x00, 0x00, 0x00,  // time_us 1000000
      0x07, 0x00, 0x00, 0x00,                          // scan_id
      0x00, 0x00, 0x00, 0xC0,                          // angle_min -2.0f
      0x00, 0x00, 0x80, 0x3E,                          // increment 0.25f
      0x00, 0x00, 0x00, 0x3F,                          // range_min 0.5f
      0x00, 0x00, 0x80, 0x40,                          // range_max 4.0f
      0x03, 0x00, 0x00, 0x00,                          // u32 count
      0xE8, 0x03, 0x00, 0x00, 0xFF, 0xFF,              // 1000 mm, no return, beyond range
  };
  EXPECT_EQ(Encode(m), expected);
  EXPECT_TRUE(Diff(m, Decode(expected).message).differing().empty());
}

TEST(CatalogDecodeTest, FailsOnEveryTruncation) {
  for (const Message& m : testing::SampleMessages()) {
    SCOPED_TRACE(InfoOf(m).name);
    const Bytes encoded = Encode(m);
    for (size_t len = 0; len < encoded.size(); ++len) {
      const DecodeResult r = DecodeMessage(encoded.data(), len);
      ASSERT_NE(r.error, DecodeError::kNone) << "length " << len;
      EXPECT_TRUE(r.error == DecodeError::kTruncated || r.error == DecodeError::kBadLength)
          << "length " << len << ": " << ToString(r.error);
      EXPECT_TRUE(std::holds_alternative<std::monostate>(r.message));
      EXPECT_FALSE(r.unknown_id);
      if (len < 2) {
        EXPECT_EQ(r.error, DecodeError::kTruncated);
      }
    }
  }
}

TEST(CatalogDecodeTest, FailsOnTrailingByte) {
  for (const Message& m : testing::SampleMessages()) {
    Bytes encoded = Encode(m);
    encoded.push_back(0);
    const DecodeResult r = Decode(encoded);
    EXPECT_EQ(r.error, DecodeError::kBadLength) << InfoOf(m).name;
    EXPECT_TRUE(std::holds_alternative<std::monostate>(r.message));
  }
}

TEST(CatalogDecodeTest, FailsOnVectorCountLargerThanRemaining) {
  LaserScan scan;
  scan.ranges_mm = {1, 2, 3};
  const Bytes good = Encode(scan);
  const size_t count_offset = good.size() - 3 * 2 - 4;
  for (uint32_t count : {4u, 0x10000u, 0xFFFFFFFFu}) {
    Bytes bad = good;
    std::memcpy(bad.data() + count_offset, &count, 4);
    EXPECT_EQ(Decode(bad).error, DecodeError::kBadLength) << count;
  }
  // Fewer elements than bytes leaves trailing bytes: also a length error.
  Bytes short_count = good;
  short_count[count_offset] = 2;
  EXPECT_EQ(Decode(short_count).error, DecodeError::kBadLength);

  // Struct elements: a count above the bytes left is refused before anything is allocated.
  const Bytes list = Encode(testing::SampleParamList(1));
  for (uint32_t count : {static_cast<uint32_t>(list.size()), 0xFFFFFFFFu}) {
    Bytes bad = list;
    std::memcpy(bad.data() + 6, &count, 4);
    EXPECT_EQ(Decode(bad).error, DecodeError::kBadLength) << count;
  }
  Bytes two = list;
  two[6] = 2;  // claims a second entry that is not there
  EXPECT_EQ(Decode(two).error, DecodeError::kTruncated);
}

TEST(CatalogDecodeTest, FailsOnStringLengthLargerThanRemaining) {
  CommandAck ack;
  ack.reason = "no";
  const Bytes good = Encode(ack);
  for (uint16_t len : {uint16_t{3}, uint16_t{0xFFFF}}) {
    Bytes bad = good;
    std::memcpy(bad.data() + 7, &len, 2);
    EXPECT_EQ(Decode(bad).error, DecodeError::kBadLength) << len;
  }
  Bytes shorter = good;
  shorter[7] = 1;  // leaves one trailing byte
  EXPECT_EQ(Decode(shorter).error, DecodeError::kBadLength);
}

struct EnumCase {
  Message message;
  size_t offset;  // of the enum byte in the encoding
  uint8_t max_valid;
};

TEST(CatalogDecodeTest, FailsOnEnumOutOfRange) {
  Command command = testing::SampleCommand();
  const std::vector<EnumCase> cases = {
      {testing::SampleLinkStats(), 2, 3},            // state
      {testing::SampleTelemetry(), 50, 7},           // mode
      {testing::SampleTelemetry(), 67, 6},           // failsafe
      {command, 6, 9},                               // type
      {command, 23, 7},                              // mode
      {testing::SampleCollisionStatus(), 16, 3},     // level
      {testing::SampleCollisionStatus(), 29, 2},     // guards[0].kind, after the u32 count
      {testing::SampleCollisionStatus(), 50, 3},     // guards[0].level
      {testing::SampleCommandAck(), 6, 2},           // result
      {testing::SampleEvent(), 14, 4},               // severity
      {testing::SampleLocalizationStatus(), 10, 2},  // state
      {testing::SampleParamList(1), 19, 2},          // params[0].type, after the 7-byte name
  };
  for (const EnumCase& c : cases) {
    SCOPED_TRACE(std::string(InfoOf(c.message).name) + " offset " + std::to_string(c.offset));
    Bytes bytes = Encode(c.message);
    ASSERT_LT(c.offset, bytes.size());
    bytes[c.offset] = c.max_valid;
    EXPECT_EQ(Decode(bytes).error, DecodeError::kNone);
    for (int bad : {c.max_valid + 1, 99, 255}) {
      bytes[c.offset] = static_cast<uint8_t>(bad);
      const DecodeResult r = Decode(bytes);
      EXPECT_EQ(r.error, DecodeError::kBadValue) << bad;
      EXPECT_FALSE(r.unknown_id);
    }
  }
}

TEST(CatalogDecodeTest, CommandType99IsBadValue) {
  Bytes bytes = Encode(testing::SampleCommand());
  bytes[6] = 99;
  const DecodeResult r = Decode(bytes);
  EXPECT_EQ(r.error, DecodeError::kBadValue);
  EXPECT_TRUE(std::holds_alternative<std::monostate>(r.message));
}

TEST(CatalogDecodeTest, UnknownIdIsReported) {
  for (uint16_t id :
       {uint16_t{0}, uint16_t{10}, uint16_t{15}, uint16_t{23}, kFragmentId, uint16_t{0xFFFF}}) {
    Bytes bytes = {static_cast<uint8_t>(id & 0xFF), static_cast<uint8_t>(id >> 8), 1, 2, 3};
    const DecodeResult r = Decode(bytes);
    EXPECT_TRUE(r.unknown_id) << id;
    EXPECT_EQ(r.error, DecodeError::kBadValue) << id;
    EXPECT_TRUE(std::holds_alternative<std::monostate>(r.message));
    bytes.resize(2);
    EXPECT_TRUE(Decode(bytes).unknown_id) << id;
  }
}

TEST(CatalogTest, TableMatchesTheDocumentedCatalog) {
  struct Row {
    uint16_t id;
    Channel channel;
    Delivery delivery;
    const char* name;
  };
  const Row rows[] = {
      {1, Channel::kTelemetry, Delivery::kPlain, "Heartbeat"},
      {2, Channel::kTelemetry, Delivery::kPlain, "LinkStats"},
      {3, Channel::kTelemetry, Delivery::kPlain, "Telemetry"},
      {4, Channel::kBulk, Delivery::kPlain, "LaserScan"},
      {5, Channel::kTelemetry, Delivery::kPlain, "LocalizationStatus"},
      {6, Channel::kTelemetry, Delivery::kPlain, "CollisionStatus"},
      {7, Channel::kBulk, Delivery::kPlain, "VideoFrame"},
      {8, Channel::kTelemetry, Delivery::kPlain, "CameraStatus"},
      {9, Channel::kBulk, Delivery::kPlain, "MapUpdate"},
      {16, Channel::kControl, Delivery::kRequest, "Command"},
      {17, Channel::kControl, Delivery::kResponse, "CommandAck"},
      {18, Channel::kControl, Delivery::kRequest, "Event"},
      {19, Channel::kControl, Delivery::kRequest, "ParamGet"},
      {20, Channel::kControl, Delivery::kResponse, "ParamList"},
      {21, Channel::kControl, Delivery::kRequest, "ParamSet"},
      {22, Channel::kControl, Delivery::kRequest, "CameraCommand"},
  };
  for (const Row& row : rows) {
    const MessageInfo* info = FindMessageInfo(row.id);
    ASSERT_NE(info, nullptr) << row.name;
    EXPECT_EQ(info->channel, row.channel) << row.name;
    EXPECT_EQ(info->delivery, row.delivery) << row.name;
    EXPECT_STREQ(info->name, row.name);
  }
  EXPECT_EQ(FindMessageInfo(0), nullptr);
  EXPECT_STREQ(InfoOf(Message{std::monostate{}}).name, "none");
}

TEST(CatalogTest, RequestIdsOnlyOnRequestsAndResponses) {
  for (Message m : testing::SampleMessages()) {
    const MessageInfo& info = InfoOf(m);
    SetRequestId(m, 4242);
    if (info.delivery == Delivery::kPlain) {
      EXPECT_EQ(RequestIdOf(m), 0u) << info.name;
    } else {
      EXPECT_EQ(RequestIdOf(m), 4242u) << info.name;
    }
  }
  Message none = std::monostate{};
  SetRequestId(none, 1);
  EXPECT_EQ(RequestIdOf(none), 0u);
}

TEST(CatalogTest, EncodesNothingForMonostate) {
  EXPECT_TRUE(Encode(Message{std::monostate{}}).empty());
}

TEST(CatalogTest, NamesEveryEnumValue) {
  EXPECT_STREQ(ToString(Channel::kControl), "control");
  EXPECT_STREQ(ToString(Channel::kBulk), "bulk");
  EXPECT_STREQ(ToString(LinkState::kDegraded), "DEGRADED");
  EXPECT_STREQ(ToString(DecodeError::kBadLength), "bad length");
  for (int i = 0; i <= 9; ++i) EXPECT_STRNE(ToString(static_cast<CommandType>(i)), "unknown");
  for (int i = 0; i <= 7; ++i) EXPECT_STRNE(ToString(static_cast<FlightMode>(i)), "unknown");
  for (int i = 0; i <= 6; ++i) EXPECT_STRNE(ToString(static_cast<FailsafeState>(i)), "unknown");
  for (int i = 0; i <= 3; ++i) EXPECT_STRNE(ToString(static_cast<AlarmLevel>(i)), "unknown");
  for (int i = 0; i <= 4; ++i) EXPECT_STRNE(ToString(static_cast<Severity>(i)), "unknown");
  for (int i = 0; i <= 2; ++i) EXPECT_STRNE(ToString(static_cast<AckResult>(i)), "unknown");
}

TEST(LaserScanTest, EncodeRangeMapsSpecialValues) {
  const float max = 30.0f;
  EXPECT_EQ(LaserScan::EncodeRange(std::numeric_limits<float>::quiet_NaN(), max),
            LaserScan::kNoReturn);
  EXPECT_EQ(LaserScan::EncodeRange(-1.0f, max), LaserScan::kNoReturn);
  EXPECT_EQ(LaserScan::EncodeRange(0.0f, max), LaserScan::kNoReturn);
  EXPECT_EQ(LaserScan::EncodeRange(-0.0f, max), LaserScan::kNoReturn);
  EXPECT_EQ(LaserScan::EncodeRange(0.0004f, max), LaserScan::kNoReturn);  // rounds to 0 mm
  EXPECT_EQ(LaserScan::EncodeRange(-std::numeric_limits<float>::infinity(), max),
            LaserScan::kNoReturn);
  EXPECT_EQ(LaserScan::EncodeRange(std::numeric_limits<float>::infinity(), max),
            LaserScan::kBeyondRange);
  EXPECT_EQ(LaserScan::EncodeRange(std::numeric_limits<float>::infinity(),
                                   std::numeric_limits<float>::infinity()),
            LaserScan::kBeyondRange);
  EXPECT_EQ(LaserScan::EncodeRange(30.001f, max), LaserScan::kBeyondRange);
  EXPECT_EQ(LaserScan::EncodeRange(100.0f, 200.0f), LaserScan::kBeyondRange);  // over 65.534 m
}

TEST(LaserScanTest, EncodeRangeRoundsToMillimetres) {
  EXPECT_EQ(LaserScan::EncodeRange(0.001f, 30.0f), 1);
  EXPECT_EQ(LaserScan::EncodeRange(1.234f, 30.0f), 1234);
  EXPECT_EQ(LaserScan::EncodeRange(1.2346f, 30.0f), 1235);
  EXPECT_EQ(LaserScan::EncodeRange(30.0f, 30.0f), 30000);  // range_max itself is a range
  EXPECT_EQ(LaserScan::EncodeRange(65.534f, 100.0f), LaserScan::kMaxValidMm);
  EXPECT_EQ(LaserScan::EncodeRange(65.535f, 100.0f), LaserScan::kBeyondRange);
}

TEST(LaserScanTest, RangeMetersDecodesAndFlagsUnusableBeams) {
  LaserScan scan;
  scan.ranges_mm = {LaserScan::kNoReturn, 1, 1234, LaserScan::kMaxValidMm, LaserScan::kBeyondRange};
  EXPECT_FALSE(scan.RangeMeters(0).has_value());
  EXPECT_FLOAT_EQ(*scan.RangeMeters(1), 0.001f);
  EXPECT_FLOAT_EQ(*scan.RangeMeters(2), 1.234f);
  EXPECT_FLOAT_EQ(*scan.RangeMeters(3), 65.534f);
  EXPECT_FALSE(scan.RangeMeters(4).has_value());
  EXPECT_FALSE(scan.RangeMeters(5).has_value());  // past the end
  for (float r : {0.1f, 1.0f, 12.345f, 29.999f}) {
    scan.ranges_mm = {LaserScan::EncodeRange(r, 30.0f)};
    EXPECT_NEAR(*scan.RangeMeters(0), r, 0.0005f);
  }
}

TEST(CatalogGoldenTest, MapUpdateWithOnePointAndOneWall) {
  MapUpdate m;
  m.time_us = 1000000;
  m.epoch = 0x01020304;
  m.update_id = 5;
  m.cloud_points = 9;
  m.first_index = 8;
  MapPoint p;
  p.position_cm[0] = -1;
  p.position_cm[1] = 256;
  p.position_cm[2] = 3;
  m.points = {p};
  WallLine w;
  w.start_m[0] = 1.0f;
  w.start_m[1] = -2.0f;
  w.end_m[0] = 0.5f;
  w.end_m[1] = 4.0f;
  m.walls = {w};
  const Bytes expected = {
      0x09, 0x00,                                      // id 9
      0x40, 0x42, 0x0F, 0x00, 0x00, 0x00, 0x00, 0x00,  // time_us 1000000
      0x04, 0x03, 0x02, 0x01,                          // epoch
      0x05, 0x00, 0x00, 0x00,                          // update_id
      0x09, 0x00, 0x00, 0x00,                          // cloud_points
      0x08, 0x00, 0x00, 0x00,                          // first_index
      0x01, 0x00, 0x00, 0x00,                          // u32 point count
      0xFF, 0xFF, 0x00, 0x01, 0x03, 0x00,              // -1, 256, 3 cm
      0x01, 0x00, 0x00, 0x00,                          // u32 wall count
      0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0x00, 0xC0,  // start 1.0f, -2.0f
      0x00, 0x00, 0x00, 0x3F, 0x00, 0x00, 0x80, 0x40,  // end 0.5f, 4.0f
  };
  EXPECT_EQ(Encode(m), expected);
  EXPECT_TRUE(Diff(m, Decode(expected).message).differing().empty());
}

TEST(MapUpdateTest, RoundTripsAFullUpdateInTwentyTwoFragments) {
  const MapUpdate m = testing::SampleMapUpdate(4096);  // the agent's most points per update
  const Bytes encoded = Encode(m);
  EXPECT_EQ(encoded.size(), 2u + 8 + 4 * 4 + 4 + 4096 * 6 + 4 + 2 * 16);
  EXPECT_EQ((encoded.size() + 1153) / 1154, 22u);  // fragments of a 1200-byte datagram
  const DecodeResult decoded = Decode(encoded);
  ASSERT_EQ(decoded.error, DecodeError::kNone);
  EXPECT_TRUE(Diff(m, decoded.message).differing().empty());
  EXPECT_EQ(MapUpdateProblem(std::get<MapUpdate>(decoded.message)), "");
}

TEST(MapUpdateTest, DecodeRefusesPointCountsThePayloadCannotHold) {
  const MapUpdate m = testing::SampleMapUpdate(2);
  const Bytes good = Encode(m);
  const size_t count_offset = 2 + 8 + 4 * 4;
  for (uint32_t count : {3u, 1000u, 0xFFFFFFFFu}) {
    Bytes bad = good;
    std::memcpy(bad.data() + count_offset, &count, 4);
    const DecodeResult r = Decode(bad);
    EXPECT_EQ(r.error, DecodeError::kBadLength) << count;
    EXPECT_TRUE(std::holds_alternative<std::monostate>(r.message));
  }
}

TEST(MapUpdateTest, ProblemNamesWhatIsInconsistent) {
  EXPECT_EQ(MapUpdateProblem(testing::SampleMapUpdate()), "");
  MapUpdate m = testing::SampleMapUpdate(3);
  m.epoch = 0;
  EXPECT_EQ(MapUpdateProblem(m), "epoch 0");
  m = testing::SampleMapUpdate(3);
  m.update_id = 0;
  EXPECT_EQ(MapUpdateProblem(m), "update id 0");
  m = testing::SampleMapUpdate(3);
  m.cloud_points = m.first_index + 2;
  EXPECT_EQ(MapUpdateProblem(m), "points [1000, 1003) beyond the 1002 of the cloud");
  m.first_index = 0xFFFFFFFF;  // first_index + size would wrap in 32 bits
  m.cloud_points = 0xFFFFFFFF;
  EXPECT_EQ(MapUpdateProblem(m),
            "points [4294967295, 4294967298) beyond the 4294967295 of the cloud");
  m = testing::SampleMapUpdate(0);
  m.first_index = m.cloud_points;  // an empty range at the end: the lines alone
  EXPECT_EQ(MapUpdateProblem(m), "");
  m.walls[1].end_m[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(MapUpdateProblem(m), "wall line 1 not finite");
}

TEST(MapUpdateTest, PointsFromMetersRoundToCentimetresWithinRange) {
  const std::optional<MapPoint> p = MapPoint::FromMeters(1.234f, -0.005f, 327.67f);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->position_cm[0], 123);
  EXPECT_EQ(p->position_cm[1], -1);  // rounded half away from zero
  EXPECT_EQ(p->position_cm[2], 32767);
  EXPECT_FLOAT_EQ(p->x_m(), 1.23f);
  EXPECT_FALSE(MapPoint::FromMeters(327.68f, 0, 0));
  EXPECT_FALSE(MapPoint::FromMeters(0, -327.7f, 0));
  EXPECT_FALSE(MapPoint::FromMeters(0, 0, std::numeric_limits<float>::quiet_NaN()));
  EXPECT_FALSE(MapPoint::FromMeters(std::numeric_limits<float>::infinity(), 0, 0));
}

}  // namespace
}  // namespace kestrel::protocol
