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

// One sample of every message in the catalog, in catalog order.
inline std::vector<protocol::Message> SampleMessages() {
  return {SampleHeartbeat(),  SampleLinkStats(),          SampleTelemetry(),
          SampleLaserScan(5), SampleLocalizationStatus(), SampleCollisionStatus(),
          SampleCommand(),    SampleCommandAck(),         SampleEvent(),
          SampleParamGet(),   SampleParamList(),          SampleParamSet()};
}

}  // namespace kestrel::testing
