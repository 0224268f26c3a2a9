#pragma once
// One message of every catalog type with every field away from its default, for round-trip,
// corruption and benchmark tests. Header-only so that binaries linking only kestrel_protocol use
// it.

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "shared/protocol/catalog.h"

namespace kestrel::testing {

inline protocol::Heartbeat SampleHeartbeat() {
  protocol::Heartbeat m;
  m.sender_time_us = 1234567890123ull;
  m.echo_time_us = 1234567000000ull;
  m.echo_hold_us = 4321;
  m.has_control = 1;
  m.challenge = 0x1122334455667788ull;
  m.challenge_response = 0x8877665544332211ull;
  return m;
}

inline protocol::LinkStats SampleLinkStats() {
  protocol::LinkStats m;
  m.state = protocol::LinkState::kDegraded;
  m.rtt_ms = 12.5f;
  m.loss_percent = 3.25f;
  m.rx_bytes_per_s[0] = 100.5f;
  m.rx_bytes_per_s[1] = 2000.25f;
  m.rx_bytes_per_s[2] = 300000.f;
  m.tx_bytes_per_s[0] = 10.f;
  m.tx_bytes_per_s[1] = 20.f;
  m.tx_bytes_per_s[2] = 30.f;
  m.rejected_datagrams = 77;
  return m;
}

inline protocol::Telemetry SampleTelemetry() {
  protocol::Telemetry m;
  m.time_us = 987654321ull;
  m.position_m[0] = 1.5f;
  m.position_m[1] = -2.25f;
  m.position_m[2] = 3.125f;
  m.velocity_mps[0] = 0.1f;
  m.velocity_mps[1] = -0.2f;
  m.velocity_mps[2] = 0.3f;
  m.attitude_rad[0] = 0.01f;
  m.attitude_rad[1] = -0.02f;
  m.attitude_rad[2] = 3.0f;
  m.altitude_m = 2.75f;
  m.mode = protocol::FlightMode::kVelocity;
  m.battery_v = 11.7f;
  m.battery_percent = 64.5f;
  m.last_command_time_us = 987650000ull;
  m.failsafe = protocol::FailsafeState::kLinkLostReturning;
  return m;
}

// A scan of `beams` beams over 270 degrees with ranges in 0.1 .. 29 m and a few special codes.
inline protocol::LaserScan SampleLaserScan(size_t beams = 1081) {
  protocol::LaserScan m;
  m.time_us = 5555555ull;
  m.scan_id = 42;
  m.angle_min_rad = -2.35619449f;
  m.angle_increment_rad = beams > 1 ? 4.71238898f / static_cast<float>(beams - 1) : 0.0f;
  m.range_min_m = 0.1f;
  m.range_max_m = 30.0f;
  m.ranges_mm.resize(beams);
  for (size_t i = 0; i < beams; ++i) {
    const float r = 0.1f + 14.45f * (1.0f + std::sin(0.37f * static_cast<float>(i)));
    m.ranges_mm[i] = protocol::LaserScan::EncodeRange(r, m.range_max_m);
  }
  if (beams > 10) {
    m.ranges_mm[3] = protocol::LaserScan::kNoReturn;
    m.ranges_mm[7] = protocol::LaserScan::kBeyondRange;
  }
  return m;
}

inline protocol::LocalizationStatus SampleLocalizationStatus() {
  protocol::LocalizationStatus m;
  m.time_us = 7777777ull;
  m.state = protocol::LocalizationState::kDegraded;
  m.effective_sample_size = 12.5f;
  m.association_rate = 0.75f;
  m.scan_match_score = 0.3f;
  m.position_sigma_m = 0.021f;
  m.yaw_sigma_rad = 0.004f;
  m.altitude_sigma_m = 0.012f;
  m.landmarks = 9;
  m.levels = 3;
  m.ground_level_m = 0.75f;
  m.ceiling_level_m = 3.5f;
  m.reason = "scan match score 0.30 below 0.35";
  return m;
}

inline protocol::CollisionStatus SampleCollisionStatus() {
  protocol::CollisionStatus m;
  m.time_us = 8888888ull;
  m.scan_id = 4711;
  m.avoid = 1;
  m.limiting = 1;
  m.level = protocol::AlarmLevel::kWarning;
  m.repulsion_mps[0] = -0.25f;
  m.repulsion_mps[1] = 0.125f;
  for (int i = 0; i < 3; ++i) {
    protocol::GuardState g;
    g.kind = static_cast<protocol::GuardKind>(i);
    g.center_rad = 0.5f * static_cast<float>(i + 1);
    g.width_rad = 0.785f;
    g.clearance_m = 1.25f + static_cast<float>(i);
    g.closing_speed_mps = 0.5f;
    g.ttc_s = 2.5f;
    g.level = protocol::AlarmLevel::kCaution;
    g.stale = 1;
    m.guards.push_back(g);
  }
  return m;
}

inline protocol::Command SampleCommand() {
  protocol::Command m;
  m.command_id = 31337;
  m.type = protocol::CommandType::kSetMode;
  m.velocity_mps[0] = 0.5f;
  m.velocity_mps[1] = -0.25f;
  m.velocity_mps[2] = 0.125f;
  m.yaw_rate_radps = -0.75f;
  m.mode = protocol::FlightMode::kLanding;
  m.position_m[0] = 2.5f;
  m.position_m[1] = -1.0f;
  m.position_m[2] = 6.5f;
  m.yaw_rad = 1.5f;
  return m;
}

inline protocol::CommandAck SampleCommandAck() {
  protocol::CommandAck m;
  m.command_id = 31337;
  m.result = protocol::AckResult::kRefused;
  m.reason = "altitude limit 3 m";
  return m;
}

inline protocol::Event SampleEvent() {
  protocol::Event m;
  m.command_id = 9;
  m.time_us = 123456ull;
  m.severity = protocol::Severity::kCritical;
  m.text = "battery low: 10.2 V";
  return m;
}

inline protocol::ParamGet SampleParamGet() {
  protocol::ParamGet m;
  m.command_id = 10;
  m.name = "safety.min_distance_m";
  return m;
}

inline protocol::ParamInfo SampleParamInfo(int i) {
  protocol::ParamInfo p;
  p.name = "param_" + std::to_string(i);
  p.type = static_cast<protocol::ParamType>(1 + i % 2);
  p.value = 0.5 + i;
  p.min = -1.0 - i;
  p.max = 100.0 + i;
  p.unit = "m";
  p.description = "a parameter used by the tests, number " + std::to_string(i);
  p.settable_in_flight = 0;
  return p;
}

// A parameter list with `count` entries.
inline protocol::ParamList SampleParamList(int count = 3) {
  protocol::ParamList m;
  m.command_id = 11;
  for (int i = 0; i < count; ++i) m.params.push_back(SampleParamInfo(i));
  return m;
}

inline protocol::ParamSet SampleParamSet() {
  protocol::ParamSet m;
  m.command_id = 12;
  m.name = "control.max_speed_mps";
  m.value = 1.75;
  return m;
}

inline protocol::VideoFrame SampleVideoFrame() {
  protocol::VideoFrame m;
  m.frame_id = 90001;
  m.capture_time_us = 77777777ull;
  m.mode = protocol::VideoMode::kDetail;
  m.encoding = protocol::VideoEncoding::kPng;
  m.width_px = 520;
  m.height_px = 400;
  m.channels = 3;
  m.pose_valid = 1;
  for (int i = 0; i < 3; ++i) m.camera_position_m[i] = 1.5f + static_cast<float>(i);
  m.camera_orientation_wxyz[0] = 0.5f;
  m.camera_orientation_wxyz[1] = -0.5f;
  m.camera_orientation_wxyz[2] = 0.5f;
  m.camera_orientation_wxyz[3] = -0.5f;
  m.aoi_px[0] = 1620;
  m.aoi_px[1] = 1134;
  m.aoi_px[2] = 600;
  m.aoi_px[3] = 480;
  m.binning[0] = 2;
  m.binning[1] = 4;
  m.exposure_us = 20000;
  m.gain_db = 3.5f;
  m.stabilization_shift_px[0] = -2.25f;
  m.stabilization_shift_px[1] = 1.5f;
  m.stabilization_score = 0.97f;
  m.stabilization_reset = 1;
  m.object_id = 3;
  m.data = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10, 0xFF, 0xD9};
  return m;
}

inline protocol::CameraStatus SampleCameraStatus() {
  protocol::CameraStatus m;
  m.time_us = 66666666ull;
  m.connected = 1;
  m.adaptive = 0;
  m.overviews_per_detail = 7;
  m.interleave_limit = "link budget";
  m.overview_fps = 6.5f;
  m.detail_fps = 1.25f;
  for (int i = 0; i < 3; ++i) {
    m.switch_to_detail_s[i] = 0.17f + 0.01f * static_cast<float>(i);
    m.switch_to_overview_s[i] = 0.19f + 0.01f * static_cast<float>(i);
  }
  m.required_detail_hz = 1.0f;
  m.link_budget_bps = 20e6f;
  m.sent_bps = 12.5e6f;
  m.frames_sent = 1234;
  m.frames_dropped = 5;
  m.aoi_state = protocol::AoiState::kOutOfView;
  m.object_id = 2;
  m.aoi_px[0] = 100;
  m.aoi_px[1] = 200;
  m.aoi_px[2] = 600;
  m.aoi_px[3] = 480;
  m.object_distance_m = 1.5f;
  m.object_size_m[0] = 0.25f;
  m.object_size_m[1] = 0.5f;
  m.recording = 1;
  m.frames_recorded = 321;
  m.record_errors = 1;
  m.last_error = "archive: disk full";
  m.sensor_px[0] = 3840;
  m.sensor_px[1] = 2748;
  m.focal_px[0] = 4790.4f;
  m.focal_px[1] = 4790.4f;
  m.principal_px[0] = 1919.5f;
  m.principal_px[1] = 1373.5f;
  return m;
}

// A map update of `points` points (a ramp through the log's range) and two wall lines.
inline protocol::MapUpdate SampleMapUpdate(size_t points = 3) {
  protocol::MapUpdate m;
  m.time_us = 44444444ull;
  m.epoch = 0xC0FFEE01u;
  m.update_id = 17;
  m.first_index = 1000;
  m.cloud_points = static_cast<uint32_t>(m.first_index + points + 50);
  for (size_t i = 0; i < points; ++i) {
    protocol::MapPoint p;
    p.position_cm[0] = static_cast<int16_t>(-300 + static_cast<int>(i));
    p.position_cm[1] = static_cast<int16_t>(150 - 2 * static_cast<int>(i));
    p.position_cm[2] = static_cast<int16_t>(25 + static_cast<int>(i % 400));
    m.points.push_back(p);
  }
  for (int i = 0; i < 2; ++i) {
    protocol::WallLine w;
    w.start_m[0] = 1.5f + static_cast<float>(i);
    w.start_m[1] = -2.0f;
    w.end_m[0] = 1.5f + static_cast<float>(i);
    w.end_m[1] = 2.25f;
    m.walls.push_back(w);
  }
  return m;
}

inline protocol::CameraCommand SampleCameraCommand() {
  protocol::CameraCommand m;
  m.command_id = 4242;
  m.type = protocol::CameraCommandType::kSetInterleave;
  m.rect_px[0] = 10.5f;
  m.rect_px[1] = 20.25f;
  m.rect_px[2] = 110.5f;
  m.rect_px[3] = 90.75f;
  m.size_px[0] = 800;
  m.size_px[1] = 600;
  m.mode = protocol::VideoMode::kOverview;
  m.exposure_us = 15000;
  m.gain_db = 2.5f;
  m.overviews_per_detail = 6;
  m.detail_hz = 1.5f;
  m.link_budget_bps = 10e6f;
  return m;
}

// One sample of every message in the catalog, in catalog order.
inline std::vector<protocol::Message> SampleMessages() {
  return {SampleHeartbeat(),    SampleLinkStats(),          SampleTelemetry(),
          SampleLaserScan(5),   SampleLocalizationStatus(), SampleCollisionStatus(),
          SampleVideoFrame(),   SampleCameraStatus(),       SampleMapUpdate(),
          SampleCommand(),      SampleCommandAck(),         SampleEvent(),
          SampleParamGet(),     SampleParamList(),          SampleParamSet(),
          SampleCameraCommand()};
}

}  // namespace kestrel::testing
