#pragma once
// The camera device stage of the pipeline (single-camera-interleaved-inspection.md, section 3.2):
// the one industrial camera whose hardware settings are switched between overview and detail
// frames. The pipeline sees only this interface, so its stages can be tested with a fake device;
// the vehicle and the twin use AravisCamera (aravis_camera.h).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "agent/camera/camera_frame.h"
#include "shared/protocol/messages.h"

namespace kestrel::agent::camera {

// What the device is.
struct CameraInfo {
  std::string vendor;
  std::string model;
  std::string serial;
  std::string device_id;  // the id the device is (re-)opened by
  std::string transport;  // "GigE Vision", "USB3 Vision", "in-process fake", ...
  int sensor_width_px = 0;
  int sensor_height_px = 0;
};

// Counters since the device was created: every frame the camera produced is either delivered or
// dropped for exactly one reason.
struct CameraDeviceStats {
  uint64_t frames_delivered = 0;
  uint64_t dropped_bad_status = 0;       // incomplete, missing packets, too large, not an image
  uint64_t dropped_wrong_settings = 0;   // region or pixel format not those in force
  uint64_t dropped_before_settings = 0;  // exposure began before the settings took effect
  uint64_t dropped_flushed = 0;          // queued when new settings were written
  uint64_t timeouts = 0;                 // Grab calls that ended without a frame
  uint64_t settings_applied = 0;
  uint64_t settings_refused = 0;
  uint64_t disconnects = 0;         // times the camera was declared lost
  uint64_t reconnects = 0;          // times it came back
  uint64_t reconnect_failures = 0;  // attempts that did not bring it back
  std::string last_error;           // the last problem met, "" if none
};

// Something the operator should hear about ("camera lost: ...", "camera back: ...").
struct DeviceEvent {
  protocol::Severity severity = protocol::Severity::kInfo;
  std::string text;
};

// One camera, driven from one thread: implementations need not be thread-safe.
class CameraDevice {
 public:
  virtual ~CameraDevice() = default;

  // Writes settings to the camera (AOI in sensor pixels and binning, pixel format, exposure, gain);
  // returns "" or why they were refused, in which case the previous settings stay in force. Frames
  // returned by Grab afterwards were all exposed with the new settings.
  virtual std::string Apply(const CameraSettings& settings) = 0;

  // Returns the settings in force as the camera reads out (AOI offsets on the binning grid), or
  // nothing before the first successful Apply.
  virtual std::optional<CameraSettings> settings() const = 0;

  // Returns the next frame exposed with the settings in force, waiting at most about timeout_s;
  // stale frames are dropped and counted. Returns nothing on timeout, when the camera is lost or
  // before the first Apply, with *error (may be null) saying which.
  virtual std::optional<CameraFrame> Grab(double timeout_s, std::string* error) = 0;

  // Returns the counters since creation.
  virtual CameraDeviceStats stats() const = 0;
  // Returns what the device is (as of the last successful open).
  virtual CameraInfo info() const = 0;
  // Returns whether the camera is connected now (false between a loss and the recovery).
  virtual bool connected() const = 0;
  // Returns and clears the events produced since the last call, oldest first.
  virtual std::vector<DeviceEvent> TakeEvents() = 0;
};

}  // namespace kestrel::agent::camera
