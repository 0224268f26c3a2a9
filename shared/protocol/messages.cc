#include "shared/protocol/messages.h"

#include <cmath>

namespace kestrel::protocol {

const char* ToString(FlightMode m) {
  switch (m) {
    case FlightMode::kLanded:
      return "landed";
    case FlightMode::kHold:
      return "hold";
    case FlightMode::kVelocity:
      return "velocity";
    case FlightMode::kTakingOff:
      return "taking off";
    case FlightMode::kLanding:
      return "landing";
    case FlightMode::kGoTo:
      return "go-to";
    case FlightMode::kVirtualPoint:
      return "virtual point";
    case FlightMode::kReturning:
      return "returning";
  }
  return "unknown";
}

const char* ToString(LinkState s) {
  switch (s) {
    case LinkState::kConnecting:
      return "CONNECTING";
    case LinkState::kUp:
      return "UP";
    case LinkState::kDegraded:
      return "DEGRADED";
    case LinkState::kLost:
      return "LOST";
  }
  return "unknown";
}

const char* ToString(CommandType t) {
  switch (t) {
    case CommandType::kVelocity:
      return "velocity";
    case CommandType::kHold:
      return "hold";
    case CommandType::kTakeoff:
      return "takeoff";
    case CommandType::kLand:
      return "land";
    case CommandType::kSetMode:
      return "set mode";
    case CommandType::kTakeControl:
      return "take control";
    case CommandType::kReleaseControl:
      return "release control";
    case CommandType::kGoTo:
      return "go-to";
    case CommandType::kVirtualPoint:
      return "virtual point";
    case CommandType::kReturnHome:
      return "return home";
  }
  return "unknown";
}

const char* ToString(FailsafeState s) {
  switch (s) {
    case FailsafeState::kNominal:
      return "nominal";
    case FailsafeState::kLinkLostHold:
      return "link lost: holding";
    case FailsafeState::kLinkLostLanding:
      return "link lost: landing";
    case FailsafeState::kLinkLostReturning:
      return "link lost: returning";
    case FailsafeState::kBatteryCritical:
      return "battery critical";
    case FailsafeState::kLocalizationLost:
      return "localization lost: holding";
    case FailsafeState::kNoScan:
      return "no laser scan: holding";
  }
  return "unknown";
}

const char* ToString(AlarmLevel l) {
  switch (l) {
    case AlarmLevel::kClear:
      return "clear";
    case AlarmLevel::kCaution:
      return "caution";
    case AlarmLevel::kWarning:
      return "warning";
    case AlarmLevel::kDanger:
      return "danger";
  }
  return "unknown";
}

const char* ToString(VideoMode m) {
  switch (m) {
    case VideoMode::kOverview:
      return "overview";
    case VideoMode::kDetail:
      return "detail";
  }
  return "unknown";
}

const char* ToString(AoiState a) {
  switch (a) {
    case AoiState::kNone:
      return "none";
    case AoiState::kTracking:
      return "tracking";
    case AoiState::kOutOfView:
      return "out of view";
  }
  return "unknown";
}

const char* ToString(CameraCommandType t) {
  switch (t) {
    case CameraCommandType::kSelectAoi:
      return "select AOI";
    case CameraCommandType::kClearAoi:
      return "clear AOI";
    case CameraCommandType::kSetAoiSize:
      return "set AOI size";
    case CameraCommandType::kSetExposure:
      return "set exposure";
    case CameraCommandType::kSetInterleave:
      return "set interleave";
    case CameraCommandType::kStartRecording:
      return "start recording";
    case CameraCommandType::kStopRecording:
      return "stop recording";
    case CameraCommandType::kCaptureStill:
      return "capture still";
  }
  return "unknown";
}

const char* ToString(AckResult r) {
  switch (r) {
    case AckResult::kAccepted:
      return "accepted";
    case AckResult::kRefused:
      return "refused";
    case AckResult::kFailed:
      return "failed";
  }
  return "unknown";
}

const char* ToString(Severity s) {
  switch (s) {
    case Severity::kDebug:
      return "debug";
    case Severity::kInfo:
      return "info";
    case Severity::kWarning:
      return "warning";
    case Severity::kError:
      return "error";
    case Severity::kCritical:
      return "critical";
  }
  return "unknown";
}

const char* ToString(LocalizationState s) {
  switch (s) {
    case LocalizationState::kOk:
      return "ok";
    case LocalizationState::kDegraded:
      return "degraded";
    case LocalizationState::kLost:
      return "lost";
  }
  return "unknown";
}

uint16_t LaserScan::EncodeRange(float range_m, float range_max_m) {
  if (!(range_m > 0)) return kNoReturn;  // NaN, zero, negative
  if (range_m > range_max_m || std::isinf(range_m)) return kBeyondRange;
  const float mm = std::round(range_m * 1000.0f);
  if (mm > kMaxValidMm) return kBeyondRange;
  if (mm < 1) return kNoReturn;
  return static_cast<uint16_t>(mm);
}

std::optional<float> LaserScan::RangeMeters(size_t i) const {
  if (i >= ranges_mm.size()) return std::nullopt;
  const uint16_t v = ranges_mm[i];
  if (v == kNoReturn || v == kBeyondRange) return std::nullopt;
  return static_cast<float>(v) * 0.001f;
}

std::optional<MapPoint> MapPoint::FromMeters(float x_m, float y_m, float z_m) {
  MapPoint p;
  const float meters[3] = {x_m, y_m, z_m};
  for (int i = 0; i < 3; ++i) {
    const float cm = std::round(meters[i] * 100.0f);
    // NaN fails both comparisons.
    if (!(cm >= std::numeric_limits<int16_t>::min() && cm <= std::numeric_limits<int16_t>::max())) {
      return std::nullopt;
    }
    p.position_cm[i] = static_cast<int16_t>(cm);
  }
  return p;
}

std::string MapUpdateProblem(const MapUpdate& m) {
  if (m.epoch == 0) return "epoch 0";
  if (m.update_id == 0) return "update id 0";
  if (m.first_index > m.cloud_points || m.points.size() > m.cloud_points - m.first_index) {
    return "points [" + std::to_string(m.first_index) + ", " +
           std::to_string(uint64_t{m.first_index} + m.points.size()) + ") beyond the " +
           std::to_string(m.cloud_points) + " of the cloud";
  }
  for (size_t i = 0; i < m.walls.size(); ++i) {
    const WallLine& w = m.walls[i];
    for (float v : {w.start_m[0], w.start_m[1], w.end_m[0], w.end_m[1]}) {
      if (!std::isfinite(v)) return "wall line " + std::to_string(i) + " not finite";
    }
  }
  return "";
}

}  // namespace kestrel::protocol
