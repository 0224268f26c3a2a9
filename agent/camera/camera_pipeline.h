#pragma once
// The camera pipeline as one runnable module (single-camera-interleaved-inspection.md, Figure 3):
// on its own thread it applies the interleave scheduler's settings to the camera, grabs, makes the
// overview (binned, pyramid-reduced, gray) or the detail (AOI, colour) image, stabilizes the
// detail, tracks the AOI's 3D object with the latest pose, encodes and hands the frames to the
// streamer, and records every detail losslessly while recording is on. The agent's thread
// publishes poses and the wall cloud, forwards the operator's camera requests and takes the frames
// due on the link.
//
// Threads: the camera device is used by the pipeline's thread only (Aravis objects are not
// thread-safe); everything the agent's thread calls takes one mutex. Time: the camera thread's
// "now" is the latest time the agent published (sim time in the twin), frames carry the camera's
// capture time on the same clock.

#include <Eigen/Geometry>
#include <atomic>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "agent/camera/aoi_selector.h"
#include "agent/camera/aoi_tracker.h"
#include "agent/camera/camera_device.h"
#include "agent/camera/detail_recorder.h"
#include "agent/camera/detail_target_lock.h"
#include "agent/camera/frame_encoder.h"
#include "agent/camera/frame_streamer.h"
#include "agent/camera/interleave_scheduler.h"
#include "agent/camera/ncc_stabilizer.h"
#include "shared/geometry/pinhole_camera.h"
#include "shared/protocol/messages.h"
#include "shared/time/time.h"

namespace kestrel::agent::camera {

struct CameraPipelineOptions {
  CameraPipelineOptions();  // the overview geometry is the scheduler's overview readout

  InterleaveOptions interleave;
  OverviewGeometry overview;
  AoiSelectorOptions selector;
  AoiTrackerOptions tracker;
  NccStabilizerOptions stabilizer;
  DetailTargetLockOptions target_lock;
  // The detail AOI is read this much larger on every side than tracker's detail size, and the
  // stabilized image cropped by this much more than the stabilizer's border b: the output stays
  // the paper's (600 - 2b) × (480 - 2b), and the crop can centre the object when the pose's error
  // changed by up to b + margin since the AOI was placed (in the twin, up to about 85 px between
  // details a second apart).
  int object_lock_margin_px = 64;
  FrameEncoderOptions encoder;
  FrameStreamerOptions streamer;
  DetailRecorderOptions recorder;      // archive_dir: where recording sessions go
  geometry::PinholeIntrinsics sensor;  // the full sensor's intrinsics
  double grab_timeout_s = 1.0;         // a Grab waits this long for a frame
  double pose_max_age_s = 0.2;         // a frame without a pose this near its capture: no pose
  size_t max_events = 100;             // events kept until taken
};

// Returns an empty string when the options are usable, else the first problem.
std::string ValidateCameraPipelineOptions(const CameraPipelineOptions& options);

// Counters of the pipeline's own work, for the run report.
struct CameraPipelineCounters {
  uint64_t frames = 0;     // valid frames off the camera
  uint64_t overviews = 0;  // made and offered to the streamer
  uint64_t details = 0;
  uint64_t processing_errors = 0;
  uint64_t settings_refused = 0;
  uint64_t frames_without_pose = 0;
  uint32_t objects_selected = 0;
  std::string last_error;
};

class CameraPipeline {
 public:
  // Throws std::invalid_argument when options are bad; the device is opened already.
  CameraPipeline(const CameraPipelineOptions& options, std::unique_ptr<CameraDevice> device);
  ~CameraPipeline();
  CameraPipeline(const CameraPipeline&) = delete;
  CameraPipeline& operator=(const CameraPipeline&) = delete;

  // Starts the camera thread; Stop (and the destructor) ends it.
  void Start();
  void Stop();

  // Publishes the camera's pose at time (world_T_camera; valid false while localization has
  // none), and advances the pipeline's clock to time.
  void PublishPose(Time time, const Eigen::Isometry3d& world_T_camera, bool valid);
  // Publishes the wall cloud (world frame) the AOI selection projects.
  void PublishCloud(std::shared_ptr<const std::vector<Eigen::Vector3f>> cloud_world);

  // Executes an operator's camera request; returns an empty string or why it was refused.
  std::string Execute(const protocol::CameraCommand& command, Time now);

  // Returns the frames due on the link at now, as protocol messages.
  std::vector<protocol::VideoFrame> TakeFramesToSend(Time now);
  // Returns the pipeline's state for telemetry.
  protocol::CameraStatus Status(Time now) const;
  // Returns the events (camera lost and back, AOI out of view and back, recording) since the
  // last call.
  std::vector<DeviceEvent> TakeEvents();

  CameraPipelineCounters counters() const;
  InterleaveStats interleave_stats(Time now) const;
  FrameStreamerStats streamer_stats(Time now) const;
  AoiTrackStatus aoi_status() const;
  // The selected object (O_w, its size), when one is.
  std::optional<AoiTarget> aoi_target() const;
  DetailRecorderStats recorder_stats() const;
  CameraDeviceStats device_stats() const;

 private:
  struct PoseSample {
    Time time{};
    Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
    bool valid = false;
  };

  void Run();
  void ProcessFrame(CameraFrame frame);
  // The published pose nearest to time within pose_max_age_s; nothing when none (mu_ held).
  std::optional<PoseSample> PoseAtLocked(Time time) const;
  // Moves the AOI with the latest pose (beyond d_thresh, or anyway) and feeds it to the
  // scheduler (mu_ held).
  void TrackLocked(bool place_anyway = false);
  void AddEventLocked(protocol::Severity severity, const std::string& text);
  // Makes a scheduler with the options, keeping the AOI and N (mu_ held).
  std::string RebuildSchedulerLocked(const InterleaveOptions& options);

  const CameraPipelineOptions options_;
  std::unique_ptr<CameraDevice> device_;                        // the camera thread's
  NccStabilizer stabilizer_;                                    // the camera thread's
  DetailTargetLock target_lock_;                                // the camera thread's
  std::optional<geometry::SensorReadout> previous_detail_aoi_;  // the camera thread's
  FrameEncoder encoder_;                                        // stateless

  mutable std::mutex mu_;
  InterleaveOptions interleave_options_;
  std::unique_ptr<InterleaveScheduler> scheduler_;
  AoiSelector selector_;
  AoiTrackerOptions tracker_options_;
  std::unique_ptr<AoiTracker> tracker_;
  FrameStreamer streamer_;
  DetailRecorder recorder_;
  std::deque<PoseSample> poses_;
  std::shared_ptr<const std::vector<Eigen::Vector3f>> cloud_;
  Time now_{};
  uint32_t object_id_ = 0;  // of the selected object, 0 none
  AoiTrackState last_track_state_ = AoiTrackState::kNone;
  bool reset_stabilizer_ = false;   // a new object: the next detail restarts
  bool reset_target_lock_ = false;  // a new object, or it left the view: the lock is void
  std::deque<DeviceEvent> events_;
  CameraPipelineCounters counters_;
  CameraDeviceStats device_stats_;  // copied by the camera thread after each grab
  bool connected_ = false;

  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace kestrel::agent::camera
