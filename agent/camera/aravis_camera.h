#pragma once
// The GenICam camera through the Aravis 0.8 C API (STACK.md, "Aravis 0.8.26 and its fake
// cameras"): the paper's IDS UI-1490SE on the vehicle, the twin's in-process fake in simulation
// (agent/sim/aravis_fake_camera.h), the GigE Vision fake in tests.
//
// How settings are written: range checks on (the camera's own limits give the error), acquisition
// stopped when the AOI, binning or pixel format change, then offsets 0 → binning → size → offsets
// with Width, Height, OffsetX and OffsetY in binned pixels (SFNC), computed here. Exposure and gain
// are written before the geometry so that a frame showing the new geometry also has the new
// exposure. One persistent stream with a small buffer pool; buffers grow when the payload does.
//
// Which frames are stale: a status other than success, a region or pixel format other than those
// in force, frames queued while the settings were written, or an exposure start before the
// settings took effect. That instant is options.camera_now() read after the writes when given (the
// twin: sim time, the clock of its timestamps), else the newest timestamp seen when the writes
// ended (acquisition is then restarted on every change, so nothing exposed before it can follow).
// The in-process fake ignores AcquisitionStop and a frame it is filling while the registers change
// may carry a later stamp: the first frame after a change is dropped when its id says so.
//
// A camera that vanishes (GigE heartbeat lost, a register access failing) or keeps timing out is
// declared lost: an Event, connected() false, then reconnect attempts from Grab with a doubling
// interval. A camera opened by id is re-opened by that id; an adopted camera keeps its object and
// gets a new stream. On success the last settings are written again and an Event says so.
//
// Threads: Aravis objects are not thread-safe. Create, use and destroy an AravisCamera on one
// thread; only the GigE heartbeat's "control-lost" signal arrives on Aravis's own thread, and it
// only sets a flag.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/camera/camera_device.h"
#include "shared/time/time.h"

typedef struct _ArvCamera ArvCamera;  // Aravis's camera, without its GLib headers

namespace kestrel::agent::camera {

struct AravisCameraOptions {
  int buffer_count = 3;      // buffers queued on the stream
  double frame_rate_hz = 0;  // written at open when > 0; 0 keeps the camera's
  // GigE Vision only: the stream packet size, written before the stream is created (0: let Aravis
  // negotiate it), and the stream socket's receive buffer (frames time out with the default).
  int gv_packet_size_bytes = 1500;
  int gv_socket_buffer_bytes = 4 << 20;
  // Consecutive Grab calls without a frame after which a camera that still answers counts as lost.
  int lost_after_timeouts = 3;
  double retry_interval_s = 1.0;      // first reconnect attempt after a loss
  double max_retry_interval_s = 8.0;  // the interval doubles after each failed attempt up to this
  // The camera's clock now, on the clock of its frame timestamps (the twin: sim time); empty when
  // the device's clock cannot be read. When set, Grab's timeout runs on this clock (a wall-clock
  // backstop of grab_backstop_s more ends a wait whose clock stands still).
  std::function<Time()> camera_now;
  double grab_backstop_s = 10.0;
  // Called on the driver's thread each time Grab is about to wait for a frame, with the number of
  // complete frames (buffer status success) taken off the stream so far: delivered, dropped or
  // flushed. The twin's lockstep waits for it to reach the frames served (docs/camera.md).
  std::function<void(uint64_t frames_taken)> on_wait_for_frame;
};

// Returns "" when options are usable, else what is wrong.
std::string CheckOptions(const AravisCameraOptions& options);

class AravisCamera : public CameraDevice {
 public:
  // Opens the camera device_id ("" = the first Aravis finds) with options; returns null and sets
  // *error when it cannot be opened or the options are invalid.
  static std::unique_ptr<AravisCamera> Open(const std::string& device_id,
                                            const AravisCameraOptions& options, std::string* error);

  // Drives a camera someone else opened (the twin's bridge), taking its own reference; returns null
  // and sets *error when camera is null, the options are invalid or the stream cannot be created.
  static std::unique_ptr<AravisCamera> Adopt(ArvCamera* camera, const AravisCameraOptions& options,
                                             std::string* error);

  ~AravisCamera() override;
  AravisCamera(const AravisCamera&) = delete;
  AravisCamera& operator=(const AravisCamera&) = delete;

  // Validates settings (positive AOI that is a multiple of the binning, offsets ≥ 0 and rounded
  // down to the binning grid, finite exposure > 0 and gain) and writes them; returns "" or why
  // they were refused (the camera's own message for limits it enforces). Fails while disconnected.
  std::string Apply(const CameraSettings& settings) override;
  std::optional<CameraSettings> settings() const override;
  // While disconnected, waits for the next reconnect attempt within timeout_s and makes it (an
  // attempt may take longer: GigE discovery waits about 1 s); a GigE camera that vanished can hold
  // the call for the GVCP timeouts (about 5 s) when it is declared lost.
  std::optional<CameraFrame> Grab(double timeout_s, std::string* error) override;
  CameraDeviceStats stats() const override;
  CameraInfo info() const override;
  bool connected() const override;
  std::vector<DeviceEvent> TakeEvents() override;

 private:
  struct Impl;
  explicit AravisCamera(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::agent::camera
