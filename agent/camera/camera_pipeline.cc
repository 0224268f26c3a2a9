#include "agent/camera/camera_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/core.hpp>
#include <stdexcept>

#include "agent/camera/frame_processing.h"

namespace kestrel::agent::camera {
namespace {

constexpr size_t kMaxPoses = 400;  // two seconds at the control rate

uint16_t Clamp16(int v) { return static_cast<uint16_t>(std::clamp(v, 0, 0xFFFF)); }

void FillAoi(const geometry::SensorReadout& r, uint16_t out[4]) {
  out[0] = Clamp16(r.offset_x_px);
  out[1] = Clamp16(r.offset_y_px);
  out[2] = Clamp16(r.width_px);
  out[3] = Clamp16(r.height_px);
}

protocol::VideoFrame ToMessage(const EncodedFrame& f) {
  const FrameMetadata& m = f.metadata;
  protocol::VideoFrame v;
  v.frame_id = m.frame_id;
  v.capture_time_us = m.capture_time.count() > 0 ? ToMicros(m.capture_time) : 0;
  v.mode =
      m.mode == FrameMode::kDetail ? protocol::VideoMode::kDetail : protocol::VideoMode::kOverview;
  v.encoding = protocol::VideoEncoding::kJpeg;
  v.width_px = Clamp16(m.width_px);
  v.height_px = Clamp16(m.height_px);
  v.channels = static_cast<uint8_t>(m.channels);
  v.pose_valid = m.pose_valid ? 1 : 0;
  for (int i = 0; i < 3; ++i)
    v.camera_position_m[i] = static_cast<float>(m.camera_position_world_m[i]);
  const Eigen::Quaterniond q = m.world_R_camera.normalized();
  v.camera_orientation_wxyz[0] = static_cast<float>(q.w());
  v.camera_orientation_wxyz[1] = static_cast<float>(q.x());
  v.camera_orientation_wxyz[2] = static_cast<float>(q.y());
  v.camera_orientation_wxyz[3] = static_cast<float>(q.z());
  FillAoi(m.readout, v.aoi_px);
  v.binning[0] = static_cast<uint8_t>(m.readout.binning_h);
  v.binning[1] = static_cast<uint8_t>(m.readout.binning_v);
  v.exposure_us = static_cast<float>(m.exposure_us);
  v.gain_db = static_cast<float>(m.gain_db);
  v.stabilization_shift_px[0] = static_cast<float>(m.stabilization_shift_x_px);
  v.stabilization_shift_px[1] = static_cast<float>(m.stabilization_shift_y_px);
  v.stabilization_score =
      std::isfinite(m.stabilization_score) ? static_cast<float>(m.stabilization_score) : 0.0f;
  v.stabilization_reset = m.stabilization_reset ? 1 : 0;
  v.object_id = m.object_id;
  v.data = f.jpeg;
  return v;
}

void FillTiming(const TimingStats& t, float out[3]) {
  out[0] = static_cast<float>(t.last_s);
  out[1] = static_cast<float>(t.mean_s);
  out[2] = static_cast<float>(t.max_s);
}

const CameraPipelineOptions& Validated(const CameraPipelineOptions& options) {
  const std::string problem = ValidateCameraPipelineOptions(options);
  if (!problem.empty()) throw std::invalid_argument(problem);
  return options;
}

}  // namespace

std::string ValidateCameraPipelineOptions(const CameraPipelineOptions& o) {
  for (const std::string& e :
       {ValidateInterleaveOptions(o.interleave), ValidateAoiSelectorOptions(o.selector),
        ValidateAoiTrackerOptions(o.tracker), ValidateNccStabilizerOptions(o.stabilizer),
        CheckFrameEncoderOptions(o.encoder), CheckFrameStreamerOptions(o.streamer),
        CheckDetailRecorderOptions(o.recorder), CheckIntrinsics(o.sensor),
        CheckOverviewGeometry(o.overview, o.sensor.width_px, o.sensor.height_px)}) {
    if (!e.empty()) return e;
  }
  if (const std::string e = ValidateDetailTargetLockOptions(o.target_lock); !e.empty()) return e;
  if (o.object_lock_margin_px < 0 || o.object_lock_margin_px % o.tracker.aoi_step_px != 0) {
    return "camera.object_lock_margin_px " + std::to_string(o.object_lock_margin_px) +
           " must be a non-negative multiple of the AOI step " +
           std::to_string(o.tracker.aoi_step_px);
  }
  if (!(o.grab_timeout_s > 0)) return "camera.grab_timeout_s must be positive";
  if (!(o.pose_max_age_s > 0)) return "camera.pose_max_age_s must be positive";
  if (o.overview.readout != OverviewReadout()) {
    return "camera: the AOI selection's overview geometry is not the scheduler's overview readout";
  }
  return "";
}

CameraPipelineOptions::CameraPipelineOptions() { overview.readout = OverviewReadout(); }

namespace {

// The tracker reads, and the stabilizer crops, the object lock's margin on top of their own.
AoiTrackerOptions TrackerWithMargin(const CameraPipelineOptions& o) {
  AoiTrackerOptions t = o.tracker;
  t.read_margin_px += o.object_lock_margin_px;
  return t;
}

NccStabilizerOptions StabilizerWithMargin(const CameraPipelineOptions& o) {
  NccStabilizerOptions s = o.stabilizer;
  s.border_px += o.object_lock_margin_px;
  return s;
}

}  // namespace

CameraPipeline::CameraPipeline(const CameraPipelineOptions& options,
                               std::unique_ptr<CameraDevice> device)
    : options_(Validated(options)),
      device_(std::move(device)),
      stabilizer_(StabilizerWithMargin(options_)),
      target_lock_(options.target_lock),
      encoder_(options.encoder),
      interleave_options_(options.interleave),
      scheduler_(std::make_unique<InterleaveScheduler>(options.interleave)),
      selector_(options.selector),
      tracker_options_(TrackerWithMargin(options_)),
      tracker_(std::make_unique<AoiTracker>(tracker_options_, options.sensor)),
      streamer_(options.streamer),
      recorder_(options.recorder) {
  if (!device_) throw std::invalid_argument("camera pipeline: no camera device");
  connected_ = device_->connected();
}

CameraPipeline::~CameraPipeline() { Stop(); }

void CameraPipeline::Start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { Run(); });
}

void CameraPipeline::Stop() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
  std::lock_guard<std::mutex> lock(mu_);
  if (recorder_.recording()) recorder_.Stop();
}

void CameraPipeline::PublishPose(Time time, const Eigen::Isometry3d& world_T_camera, bool valid) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!poses_.empty() && time <= poses_.back().time) return;  // the clock never runs back
  poses_.push_back({time, world_T_camera, valid && world_T_camera.matrix().allFinite()});
  while (poses_.size() > kMaxPoses) poses_.pop_front();
  now_ = time;
}

void CameraPipeline::PublishCloud(std::shared_ptr<const std::vector<Eigen::Vector3f>> cloud_world) {
  std::lock_guard<std::mutex> lock(mu_);
  cloud_ = std::move(cloud_world);
}

std::optional<CameraPipeline::PoseSample> CameraPipeline::PoseAtLocked(Time time) const {
  const PoseSample* best = nullptr;
  for (const PoseSample& p : poses_) {
    if (!best || std::abs(ToSeconds(p.time - time)) < std::abs(ToSeconds(best->time - time)))
      best = &p;
  }
  if (!best || std::abs(ToSeconds(best->time - time)) > options_.pose_max_age_s) return {};
  return *best;
}

void CameraPipeline::AddEventLocked(protocol::Severity severity, const std::string& text) {
  events_.push_back({severity, text});
  while (events_.size() > options_.max_events) events_.pop_front();
}

std::string CameraPipeline::RebuildSchedulerLocked(const InterleaveOptions& options) {
  const std::string problem = ValidateInterleaveOptions(options);
  if (!problem.empty()) return problem;
  const std::optional<geometry::SensorReadout> aoi = scheduler_->detail_aoi();
  interleave_options_ = options;
  scheduler_ = std::make_unique<InterleaveScheduler>(options);
  if (aoi) scheduler_->SetDetailAoi(*aoi);
  return "";
}

void CameraPipeline::TrackLocked(bool place_anyway) {
  if (!tracker_->target() || poses_.empty() || !poses_.back().valid) return;
  const AoiTrackStatus& s =
      tracker_->Update(poses_.back().world_T_camera, poses_.back().time, place_anyway);
  if (s.state != last_track_state_) {
    if (s.state == AoiTrackState::kOutOfView) {
      AddEventLocked(protocol::Severity::kWarning, "AOI out of view: " + s.out_of_view_reason);
      scheduler_->ClearDetailAoi();
      reset_target_lock_ = true;
    } else if (s.state == AoiTrackState::kTracking &&
               last_track_state_ == AoiTrackState::kOutOfView) {
      AddEventLocked(protocol::Severity::kInfo, "AOI back in view");
    }
    last_track_state_ = s.state;
  }
  if (s.state == AoiTrackState::kTracking && (s.aoi_placed || !scheduler_->detail_aoi())) {
    // No restart for the stabilizer: ProcessFrame tells it how far the AOI moved.
    const std::string e = scheduler_->SetDetailAoi(s.aoi);
    if (!e.empty()) counters_.last_error = "detail AOI: " + e;
  }
}

std::string CameraPipeline::Execute(const protocol::CameraCommand& c, Time now) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = protocol::ToString(c.type);
  switch (c.type) {
    case protocol::CameraCommandType::kSelectAoi: {
      if (poses_.empty() || !poses_.back().valid)
        return what + " refused: no camera pose (localization)";
      if (!cloud_ || cloud_->empty()) return what + " refused: no map points yet";
      OverviewRect rect;
      rect.top_left_px = Eigen::Vector2d(std::min(c.rect_px[0], c.rect_px[2]),
                                         std::min(c.rect_px[1], c.rect_px[3]));
      rect.bottom_right_px = Eigen::Vector2d(std::max(c.rect_px[0], c.rect_px[2]),
                                             std::max(c.rect_px[1], c.rect_px[3]));
      const AoiSelection selection = selector_.Select(
          rect, options_.overview, *cloud_, poses_.back().world_T_camera, options_.sensor);
      if (!selection.ok()) return what + " refused: " + selection.error;
      const std::string e = tracker_->SetTarget(selection.target);
      if (!e.empty()) return what + " refused: " + e;
      object_id_ = ++counters_.objects_selected;
      last_track_state_ = AoiTrackState::kNone;
      reset_stabilizer_ = reset_target_lock_ = true;
      scheduler_->ClearDetailAoi();
      TrackLocked();
      return "";
    }
    case protocol::CameraCommandType::kClearAoi:
      tracker_->ClearTarget();
      reset_stabilizer_ = reset_target_lock_ = true;
      scheduler_->ClearDetailAoi();
      object_id_ = 0;
      last_track_state_ = AoiTrackState::kNone;
      return "";
    case protocol::CameraCommandType::kSetAoiSize: {
      AoiTrackerOptions o = tracker_options_;
      o.detail_width_px = c.size_px[0];
      o.detail_height_px = c.size_px[1];
      const std::string e = ValidateAoiTrackerOptions(o);
      if (!e.empty()) return what + " refused: " + e;
      std::optional<AoiTarget> target = tracker_->target();
      tracker_options_ = o;
      const std::optional<Eigen::Vector2d> correction = tracker_->image_correction_px();
      tracker_ = std::make_unique<AoiTracker>(o, options_.sensor);
      if (target) {
        tracker_->SetTarget(*target);
        tracker_->SetImageCorrection(correction);
        last_track_state_ = AoiTrackState::kNone;
        scheduler_->ClearDetailAoi();
        TrackLocked();
      }
      return "";
    }
    case protocol::CameraCommandType::kSetExposure: {
      InterleaveOptions o = interleave_options_;
      const bool detail = c.mode == protocol::VideoMode::kDetail;
      (detail ? o.detail_exposure_us : o.overview_exposure_us) = c.exposure_us;
      (detail ? o.detail_gain_db : o.overview_gain_db) = c.gain_db;
      const std::string e = RebuildSchedulerLocked(o);
      return e.empty() ? "" : what + " refused: " + e;
    }
    case protocol::CameraCommandType::kSetInterleave: {
      InterleaveOptions o = interleave_options_;
      o.overviews_per_detail = c.overviews_per_detail;
      if (c.detail_hz > 0) o.required_detail_rate_hz = c.detail_hz;
      if (c.link_budget_bps > 0) o.link_budget_bit_per_s = c.link_budget_bps;
      std::string e = RebuildSchedulerLocked(o);
      if (e.empty() && c.link_budget_bps > 0) e = streamer_.SetBudget(c.link_budget_bps, now);
      return e.empty() ? "" : what + " refused: " + e;
    }
    case protocol::CameraCommandType::kStartRecording: {
      const std::string e = recorder_.Start("session_" + std::to_string(ToMicros(now)));
      if (!e.empty()) return what + " refused: " + e;
      AddEventLocked(protocol::Severity::kInfo, "recording details to " + recorder_.session_dir());
      return "";
    }
    case protocol::CameraCommandType::kStopRecording: {
      const std::string e = recorder_.Stop();
      if (!e.empty()) return what + " refused: " + e;
      AddEventLocked(protocol::Severity::kInfo,
                     "recording stopped: " + std::to_string(recorder_.stats().frames_written) +
                         " detail frames");
      return "";
    }
    case protocol::CameraCommandType::kCaptureStill: {
      if (!tracker_->target()) return what + " refused: no AOI selected";
      const std::string e = recorder_.RequestStill();
      return e.empty() ? "" : what + " refused: " + e;
    }
  }
  return what + " refused: unknown camera request";
}

void CameraPipeline::Run() {
  // One thread for the pixel work: on the board's two cores the other belongs to the laser SLAM
  // and control, and OpenCV's pool only adds wake-ups for frames this small.
  cv::setNumThreads(1);
  while (running_) {
    CameraSettings next;
    bool switch_due = false;
    Time now{};
    {
      std::lock_guard<std::mutex> lock(mu_);
      switch_due = scheduler_->SwitchDue();
      // Switching to the detail reconfigures the camera anyway: the AOI from the latest pose then
      // costs nothing, where d_thresh would keep one placed up to a detail period ago.
      if (switch_due && scheduler_->NextMode() == FrameMode::kDetail) TrackLocked(true);
      next = scheduler_->NextSettings();
      switch_due = scheduler_->SwitchDue();
      now = now_;
    }
    if (switch_due) {
      const std::string e = device_->Apply(next);
      std::lock_guard<std::mutex> lock(mu_);
      if (!e.empty()) {
        ++counters_.settings_refused;
        counters_.last_error = "camera settings refused: " + e;
        if (next.readout.binning_h == 1) scheduler_->ClearDetailAoi();  // the detail's AOI
        device_stats_ = device_->stats();
        for (DeviceEvent& ev : device_->TakeEvents()) AddEventLocked(ev.severity, ev.text);
        continue;
      }
      scheduler_->OnSettingsApplied(next, now_);
    }
    std::string error;
    std::optional<CameraFrame> frame = device_->Grab(options_.grab_timeout_s, &error);
    {
      std::lock_guard<std::mutex> lock(mu_);
      device_stats_ = device_->stats();
      connected_ = device_->connected();
      for (DeviceEvent& ev : device_->TakeEvents()) AddEventLocked(ev.severity, ev.text);
    }
    if (!frame) {
      // The device retries and recovers by itself; don't spin on a camera that is gone.
      if (!connected_) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    ProcessFrame(std::move(*frame));
  }
}

void CameraPipeline::ProcessFrame(CameraFrame frame) {
  FrameVerdict verdict;
  FrameMetadata metadata;
  bool reset_stabilizer = false;
  bool reset_target_lock = false;
  std::optional<Eigen::Vector2d> object_px;  // o_c at the frame's capture pose
  {
    std::lock_guard<std::mutex> lock(mu_);
    verdict = scheduler_->OnFrameArrived(frame.settings, now_);
    if (!verdict.counted) return;
    ++counters_.frames;
    metadata.frame_id = frame.frame_id;
    metadata.capture_time = frame.capture_time;
    metadata.mode = verdict.mode;
    metadata.readout = frame.settings.readout;
    metadata.exposure_us = frame.settings.exposure_us;
    metadata.gain_db = frame.settings.gain_db;
    if (const std::optional<PoseSample> pose = PoseAtLocked(frame.capture_time);
        pose && pose->valid) {
      metadata.SetWorldTCamera(pose->world_T_camera);
      if (verdict.mode == FrameMode::kDetail) object_px = tracker_->Project(pose->world_T_camera);
    } else {
      ++counters_.frames_without_pose;
    }
    metadata.object_id = verdict.mode == FrameMode::kDetail ? object_id_ : 0;
    if (verdict.mode == FrameMode::kDetail) {
      reset_stabilizer = reset_stabilizer_;
      reset_target_lock = reset_target_lock_;
      reset_stabilizer_ = reset_target_lock_ = false;
    }
  }

  Image image;
  std::string error = verdict.mode == FrameMode::kDetail ? MakeDetailImage(frame, &image)
                                                         : MakeOverviewImage(frame, &image);
  Image archive;  // the detail as the camera took it, for the lossless record
  if (error.empty() && verdict.mode == FrameMode::kDetail) {
    if (reset_target_lock) target_lock_.Reset();
    if (reset_stabilizer) stabilizer_.Reset();
    const geometry::SensorReadout& aoi = frame.settings.readout;
    const TargetLocation where = target_lock_.Locate(image, aoi, object_px);
    StabilizationHint hint;
    if (previous_detail_aoi_ && previous_detail_aoi_->width_px == aoi.width_px &&
        previous_detail_aoi_->height_px == aoi.height_px) {
      // cur(y) ≈ prev(y + r): a sensor point at image y now was at y + (offset now - then).
      hint.expected_motion_x_px = aoi.offset_x_px - previous_detail_aoi_->offset_x_px;
      hint.expected_motion_y_px = aoi.offset_y_px - previous_detail_aoi_->offset_y_px;
    }
    previous_detail_aoi_ = aoi;
    if (where.object_px) {
      // output(u) = input(u + border - shift): the object on the output's centre. Found in the
      // image, the frame is placed there; predicted only, that is where a restart puts it.
      hint.restart_shift_x_px = (aoi.width_px - 1) / 2.0 - where.object_px->x();
      hint.restart_shift_y_px = (aoi.height_px - 1) / 2.0 - where.object_px->y();
      hint.located = where.matched;
    }
    StabilizedFrame stabilized;
    stabilizer_.Stabilize(image, hint, &stabilized);
    if (stabilized.ok() && stabilized.located) stabilized.score = where.score;
    if (!stabilized.ok()) {
      error = "stabilization: " + stabilized.error;
    } else {
      metadata.stabilization_shift_x_px = stabilized.shift_x_px;
      metadata.stabilization_shift_y_px = stabilized.shift_y_px;
      metadata.stabilization_score = std::isfinite(stabilized.score) ? stabilized.score : 0.0;
      metadata.stabilization_reset = stabilized.reset;
      archive = std::move(image);
      image = std::move(stabilized.image);
    }
  }
  std::optional<EncodedFrame> encoded;
  if (error.empty()) {
    metadata.width_px = image.width;
    metadata.height_px = image.height;
    metadata.channels = image.channels;
    encoded = encoder_.Encode(image, metadata, &error);
  }

  std::lock_guard<std::mutex> lock(mu_);
  if (!encoded) {
    ++counters_.processing_errors;
    counters_.last_error = std::string(FrameModeName(verdict.mode)) + " frame: " + error;
    return;
  }
  // The image's word on where the object is, unless another object was selected meanwhile.
  if (verdict.mode == FrameMode::kDetail && metadata.object_id == object_id_ && !reset_target_lock_)
    tracker_->SetImageCorrection(target_lock_.correction_px());
  scheduler_->OnFrameEncoded(frame.settings, encoded->jpeg.size(), now_);
  ++(verdict.mode == FrameMode::kDetail ? counters_.details : counters_.overviews);
  streamer_.Offer(std::move(*encoded), now_);
  if (verdict.mode == FrameMode::kDetail && recorder_.recording()) {
    FrameMetadata record = metadata;
    record.width_px = archive.width;
    record.height_px = archive.height;
    record.channels = archive.channels;
    const DetailWriteResult w = recorder_.Write(archive, record);
    if (!w.ok) AddEventLocked(protocol::Severity::kError, "detail not recorded: " + w.error);
  }
  TrackLocked();
}

std::vector<protocol::VideoFrame> CameraPipeline::TakeFramesToSend(Time now) {
  std::vector<EncodedFrame> due;
  {
    std::lock_guard<std::mutex> lock(mu_);
    due = streamer_.TakeDue(now);
  }
  std::vector<protocol::VideoFrame> out;
  out.reserve(due.size());
  for (const EncodedFrame& f : due) out.push_back(ToMessage(f));
  return out;
}

protocol::CameraStatus CameraPipeline::Status(Time now) const {
  std::lock_guard<std::mutex> lock(mu_);
  protocol::CameraStatus s;
  s.time_us = now.count() > 0 ? ToMicros(now) : 0;
  s.connected = connected_ ? 1 : 0;
  const InterleaveStats st = scheduler_->Stats(now_);
  s.adaptive = interleave_options_.overviews_per_detail == 0 ? 1 : 0;
  s.overviews_per_detail = static_cast<uint8_t>(st.choice.overviews_per_detail);
  s.interleave_limit = InterleaveBoundName(st.choice.bound);
  s.sensor_px[0] = static_cast<uint16_t>(options_.sensor.width_px);
  s.sensor_px[1] = static_cast<uint16_t>(options_.sensor.height_px);
  s.focal_px[0] = static_cast<float>(options_.sensor.fx_px);
  s.focal_px[1] = static_cast<float>(options_.sensor.fy_px);
  s.principal_px[0] = static_cast<float>(options_.sensor.cx_px);
  s.principal_px[1] = static_cast<float>(options_.sensor.cy_px);
  s.overview_fps = static_cast<float>(st.overview_rate_hz);
  s.detail_fps = static_cast<float>(st.detail_rate_hz);
  FillTiming(st.switch_to_detail, s.switch_to_detail_s);
  FillTiming(st.switch_to_overview, s.switch_to_overview_s);
  s.required_detail_hz = static_cast<float>(interleave_options_.required_detail_rate_hz);
  const FrameStreamerStats ss = streamer_.Stats(now);
  s.link_budget_bps = static_cast<float>(ss.budget_bit_rate_bps);
  s.sent_bps = static_cast<float>(ss.achieved_bit_rate_bps);
  for (const ModeStreamStats& m : ss.modes) {
    s.frames_sent += static_cast<uint32_t>(m.sent);
    s.frames_dropped += static_cast<uint32_t>(m.DroppedTotal());
  }
  const AoiTrackStatus& t = tracker_->status();
  s.aoi_state = !tracker_->target()                   ? protocol::AoiState::kNone
                : t.state == AoiTrackState::kTracking ? protocol::AoiState::kTracking
                                                      : protocol::AoiState::kOutOfView;
  s.object_id = object_id_;
  if (scheduler_->detail_aoi()) FillAoi(*scheduler_->detail_aoi(), s.aoi_px);
  s.object_distance_m = static_cast<float>(t.distance_m);
  if (tracker_->target()) {
    s.object_size_m[0] = static_cast<float>(tracker_->target()->width_m);
    s.object_size_m[1] = static_cast<float>(tracker_->target()->height_m);
  }
  s.recording = recorder_.recording() ? 1 : 0;
  s.frames_recorded = static_cast<uint32_t>(recorder_.stats().frames_written);
  s.record_errors = static_cast<uint32_t>(recorder_.stats().write_failures);
  s.last_error = !device_stats_.last_error.empty() && !connected_ ? device_stats_.last_error
                 : !recorder_.stats().last_error.empty()          ? recorder_.stats().last_error
                                                                  : counters_.last_error;
  return s;
}

std::vector<DeviceEvent> CameraPipeline::TakeEvents() {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<DeviceEvent> out(events_.begin(), events_.end());
  events_.clear();
  return out;
}

CameraPipelineCounters CameraPipeline::counters() const {
  std::lock_guard<std::mutex> lock(mu_);
  return counters_;
}

InterleaveStats CameraPipeline::interleave_stats(Time now) const {
  std::lock_guard<std::mutex> lock(mu_);
  return scheduler_->Stats(now);
}

FrameStreamerStats CameraPipeline::streamer_stats(Time now) const {
  std::lock_guard<std::mutex> lock(mu_);
  return streamer_.Stats(now);
}

AoiTrackStatus CameraPipeline::aoi_status() const {
  std::lock_guard<std::mutex> lock(mu_);
  return tracker_->status();
}

std::optional<AoiTarget> CameraPipeline::aoi_target() const {
  std::lock_guard<std::mutex> lock(mu_);
  return tracker_->target();
}

DetailRecorderStats CameraPipeline::recorder_stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return recorder_.stats();
}

CameraDeviceStats CameraPipeline::device_stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return device_stats_;
}

}  // namespace kestrel::agent::camera
