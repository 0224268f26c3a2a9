#pragma once
// The twin's inspection camera behind the real Aravis API: the in-process Aravis fake camera
// ("Fake_1") whose frames are rendered by CameraSim from the twin's published body states, so the
// agent's camera driver runs the same Aravis calls as on the vehicle (STACK.md, "Aravis 0.8.26 and
// its fake cameras").
//
// What the bridge changes in the fake so it behaves like the UI-1490SE:
// - Sensor 3840 × 2748: the fake's SensorWidth/SensorHeight registers are read-only through GenICam
//   but plain memory in the simulator; the bridge writes them before the agent reads anything.
// - GenICam description (the fake's own XML, patched and loaded with
// arv_set_fake_camera_genicam_filename):
//   BinningHorizontal/Vertical become enumerations of 1, 2, 4 (writing 3 fails with "Value 3 not
//   found"; their bounds query fails, list the entries instead); WidthMax/HeightMax = sensor /
//   binning; Width, Height, OffsetX, OffsetY get maxima that keep the AOI on the binned sensor
//   (enforced when the driver enables ARV_RANGE_CHECK_POLICY_ENABLE, as it should); PixelFormat
//   offers Mono8, BayerRG8 and RGB8; exposure and gain ranges are the camera's (GainRaw = gain in
//   dB).
// - Units as GenICam's SFNC: Width, Height, OffsetX, OffsetY count read-out (binned) pixels. The
//   fake does not shrink anything with binning itself: the driver sets the binned size.
// - Frame timing in sim time (the twin is lockstep): the fake free-runs from
//   arv_camera_create_stream on (start/stop are ignored) and calls the fill at once; the fill
//   waits until the twin's sim time reaches the frame's exposure end, one frame period
//   (CameraOptions::frame_rate_hz) after the last. When a frame's settings (AOI, binning, pixel
//   format, exposure) differ from the last frame served, the frame is held until the profile's
//   switch time (0.17 s to detail, 0.19 s to overview) after the change plus one exposure. A
//   frame whose settings are already stale while it waits (the driver is still writing
//   registers) is served black and stamped at time zero: drop frames whose region or format
//   is not what was set, or whose timestamp precedes the change (STACK.md).
//   IdleBeyond tells the twin when every frame due has been served, so that it can wait for the
//   driver to take them before advancing (the agent's camera lockstep, docs/camera.md).
// - Timestamps: every buffer's timestamp is the sim time of its exposure start, in nanoseconds.
// - Settings the camera would reject that still reach the registers (range checks off): the frame
//   is served black and last_error() says why.
//
// Threads: the fill runs on the fake's stream thread with the fake's fill mutex held; Update and
// CommandTilt run on the twin's thread; they share only a mutex-protected ring of recent states.
// The ArvCamera itself belongs to the agent's driver thread once opened.

#include <cstdint>
#include <memory>
#include <string>

#include "agent/sim/camera_sim.h"

typedef struct _ArvCamera ArvCamera;  // Aravis's camera, without its GLib headers

namespace kestrel::agent::sim {

struct AravisFakeCameraStats {
  uint64_t frames_rendered = 0;  // served with the twin's image
  uint64_t frames_blank = 0;     // served black: settings stale, invalid, or no state yet
  uint64_t switches = 0;         // settings changes that cost a profile's switch time
  uint64_t stalled = 0;          // fills that gave up: the twin stood still for 10 s (wall clock)
  double last_render_ms = 0;     // wall-clock time of the last render
};

class AravisFakeCamera {
 public:
  // world must outlive the bridge; seed fixes the camera's noise sequence.
  AravisFakeCamera(const CameraOptions& options, const RayCaster* world, uint64_t seed);
  ~AravisFakeCamera();
  AravisFakeCamera(const AravisFakeCamera&) = delete;
  AravisFakeCamera& operator=(const AravisFakeCamera&) = delete;

  // Opens the in-process fake camera device_id ("Fake_1") with the UI-1490SE's geometry and the
  // twin's fill; returns an empty string or the problem. Call once, before the agent uses camera().
  std::string Open(const std::string& device_id = "Fake_1");

  // Returns the opened camera (owned by the bridge; null before Open). The agent's camera driver
  // takes its own reference (g_object_ref) and drives it with the Aravis API from one thread.
  ArvCamera* camera() const;

  // Advances the tilt servo to truth.time and publishes the body state for the frames to come; the
  // twin calls it at every physics step.
  void Update(const BodyState& truth);

  // Sets the tilt the mount turns to (clamped to its limits); false when not finite. Any thread.
  bool CommandTilt(double tilt_rad);
  // Returns the mount's tilt at the last Update.
  double tilt_rad() const;

  // Returns the last problem met while serving a frame, or an empty string.
  std::string last_error() const;
  AravisFakeCameraStats stats() const;
  const CameraOptions& options() const;

  // Stops serving the twin's frames: a fill waiting for sim time returns at once, later frames come
  // from the fake's own pattern. The destructor calls it.
  void Close();

  // Returns whether the camera has served every frame due by now and waits, with settings still
  // those in its registers, for sim time to pass a later frame's exposure end (or is closed);
  // *frames_served: the buffers filled so far, rendered or black. Any thread.
  bool IdleBeyond(Time now, uint64_t* frames_served) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::agent::sim
