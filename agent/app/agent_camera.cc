// The agent's glue to the camera pipeline (agent/camera/): the twin's camera through Aravis, the
// pose and the wall cloud in, frames, status and events out on the link.

#include <chrono>
#include <memory>
#include <thread>

#include "agent/app/agent.h"
#include "agent/camera/aravis_camera.h"
#include "shared/geometry/camera_mount.h"

namespace kestrel::agent::app {

std::string Agent::StartCamera() {
  sim::AravisFakeCamera* bridge = twin_->camera();
  if (!bridge || !bridge->camera()) return "camera: the twin serves no camera";
  const sim::CameraOptions& sensor = twin_->config().camera;
  camera::AravisCameraOptions device_options;
  // The twin stamps frames in sim time: the driver tells frames exposed before a change by it.
  device_options.camera_now = [this] { return Time(camera_clock_ns_.load()); };
  device_options.on_wait_for_frame = [this](uint64_t taken) { camera_frames_taken_ = taken; };
  std::string error;
  std::unique_ptr<camera::AravisCamera> device =
      camera::AravisCamera::Adopt(bridge->camera(), device_options, &error);
  if (!device) return "camera: " + error;

  camera::CameraPipelineOptions o;
  const ParamStore& p = params_;
  o.interleave.overviews_per_detail = p.GetInt("camera.overviews_per_detail");
  o.interleave.required_detail_rate_hz = p.Get("camera.detail_rate_hz");
  o.interleave.link_budget_bit_per_s = p.Get("camera.link_budget_mbps") * 1e6;
  o.streamer.bucket.rate_bps = o.interleave.link_budget_bit_per_s;
  o.interleave.overview_exposure_us = p.Get("camera.overview_exposure_us");
  o.interleave.detail_exposure_us = p.Get("camera.detail_exposure_us");
  o.tracker.detail_width_px = p.GetInt("camera.detail_width_px");
  o.tracker.detail_height_px = p.GetInt("camera.detail_height_px");
  o.encoder.overview_jpeg_quality = p.GetInt("camera.overview_jpeg_quality");
  o.encoder.detail_jpeg_quality = p.GetInt("camera.detail_jpeg_quality");
  o.sensor = geometry::IntrinsicsFromSensor(sensor.sensor_width_px, sensor.sensor_height_px,
                                            sensor.pixel_pitch_m, sensor.focal_length_m);
  o.recorder.archive_dir = setup_.camera_archive_dir;
  try {
    camera_ = std::make_unique<camera::CameraPipeline>(o, std::move(device));
  } catch (const std::exception& e) {
    return std::string("camera: ") + e.what();
  }
  camera_->PublishPose(last_tick_, CameraPoseEstimate(), estimate_.valid);
  camera_->Start();
  return "";
}

Agent::~Agent() {
  // The twin's camera waits for sim time, which no longer advances: released first, it lets the
  // pipeline's grab and the fake's stream thread end.
  if (camera_ && twin_->camera()) twin_->camera()->Close();
  camera_.reset();
}

Eigen::Isometry3d Agent::CameraPoseEstimate() const {
  const sim::CameraOptions& sensor = twin_->config().camera;
  geometry::CameraMount mount;
  mount.offset_body_m = sensor.mount_offset_body_m;
  mount.stabilization_limit_rad = sensor.stabilization_limit_rad;
  // The tilt is the head servo's feedback (the twin's mount).
  const double tilt_rad = twin_->camera() ? twin_->camera()->tilt_rad() : 0.0;
  return geometry::CameraPoseInWorld(mount, estimate_.world_T_body, tilt_rad);
}

void Agent::WaitForCamera(Time now) {
  // Long enough for a detail rendered and processed under the sanitizers; a pipeline that stops
  // taking frames (a lost camera reconnecting) does not stop the twin.
  constexpr auto kGiveUp = std::chrono::seconds(5);
  const auto give_up = std::chrono::steady_clock::now() + kGiveUp;
  if (camera_stalled_at_) {
    if (*camera_stalled_at_ == camera_frames_taken_.load()) return;  // still not taking frames
    camera_stalled_at_.reset();
  }
  const sim::AravisFakeCamera* bridge = twin_->camera();
  uint64_t served = 0;
  // Every buffer the bridge fills is complete; the fake's own incomplete buffers (a payload larger
  // than the buffer) are counted by neither, and after Close the fake's own frames only by the
  // driver: hence at least.
  while (!(bridge->IdleBeyond(now, &served) && camera_frames_taken_.load() >= served)) {
    if (std::chrono::steady_clock::now() >= give_up) {
      if (camera_lockstep_stalls_++ == 0) {
        setup_.log(
            "camera: the pipeline took no frame for 5 s of wall-clock time; the twin goes "
            "on without waiting until it takes frames again");
      }
      camera_stalled_at_ = camera_frames_taken_.load();
      return;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
}

void Agent::ServiceCamera(Time now) {
  if (!camera_) return;
  camera_clock_ns_ = now.count();
  WaitForCamera(now);
  const bool pose_valid =
      estimate_.valid && estimate_.health.state != slam::LocalizationState::kLost;
  camera_->PublishPose(now, CameraPoseEstimate(), pose_valid);
  for (protocol::VideoFrame& f : camera_->TakeFramesToSend(now)) link_->Broadcast(f, now);
  for (const camera::DeviceEvent& e : camera_->TakeEvents()) {
    link_->SendEvent(e.severity, "camera: " + e.text, now);
    setup_.log("camera: " + e.text);
  }
}

std::string Agent::ExecuteCameraCommand(const protocol::CameraCommand& command, Time now) {
  if (!camera_) {
    return std::string(protocol::ToString(command.type)) + " refused: no camera on this agent";
  }
  if (command.type == protocol::CameraCommandType::kSelectAoi) {
    // The selection projects the map as it is now.
    camera_->PublishCloud(
        std::make_shared<const std::vector<Eigen::Vector3f>>(localization_->Cloud()));
  }
  return camera_->Execute(command, now);
}

}  // namespace kestrel::agent::app
