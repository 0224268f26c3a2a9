// The camera pipeline end to end: the agent flies in the twin with its camera served through
// Aravis, an OCU client on loopback selects the area of interest in the overview, and the detail
// frames come back tracking it; recording writes the archive; a rectangle without map points is
// refused with the reason. The twin is lockstep with the camera pipeline's thread (it waits for
// the driver to take each frame), so the sim runs as fast as the machine renders and processes.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <tuple>
#include <vector>

#include "agent/app/agent.h"
#include "agent/camera/detail_recorder.h"
#include "ocu/model/vehicle_link.h"
#include "shared/testing/test_files.h"

namespace kestrel {
namespace {

using ocu::model::VehicleLink;
using protocol::AckResult;
using protocol::CommandAck;

class CameraTwinTest : public ::testing::Test {
 protected:
  // The world and where the vehicle starts; the orbit test flies in the room.
  virtual std::string World() const { return "multifloor"; }
  virtual agent::sim::StartPose Start() const {
    // The multifloor corridor's west end wall, 1.5 m ahead of the vehicle on its platform.
    agent::sim::StartPose start;
    start.position_m = Eigen::Vector3d(1.5, 6.0, 0.1);
    start.yaw_rad = M_PI;
    start.landed = true;
    return start;
  }

  void SetUp() override {
    archive_ = std::filesystem::temp_directory_path() /
               ("kestrel_camera_twin_" + std::to_string(::getpid()));
    std::filesystem::remove_all(archive_);
    key_.fill(9);
    agent::app::ParamStore params(agent::app::AgentParamSpecs());
    params.Set("link.port", 0, /*at_start=*/true);
    agent::app::AgentSetup setup;
    setup.world_path = testing::SourcePath("resources/worlds/" + World() + ".yaml");
    setup.start = Start();
    setup.seed = 5;
    setup.camera = true;
    setup.camera_archive_dir = archive_.string();
    setup.bind_address = "127.0.0.1";
    setup.key = key_;
    setup.log = [](const std::string&) {};
    std::string error;
    agent_ = agent::app::Agent::Create(setup, std::move(params), &error);
    ASSERT_TRUE(agent_) << error;
    ocu::model::VehicleLinkOptions o;
    o.agent = protocol::PeerAddress{0x7F000001, agent_->socket()->port()};
    o.bind_address = "127.0.0.1";
    ocu_ = std::make_unique<VehicleLink>(o, key_, [](const std::string&) {});
    ASSERT_TRUE(ocu_->ok()) << ocu_->error();
  }
  void TearDown() override {
    agent_.reset();
    std::filesystem::remove_all(archive_);
  }

  // Steps sim time in 5 ms ticks until done() or the time is up; every_tick runs after each.
  bool RunUntil(double seconds, const std::function<bool()>& done = nullptr) {
    const int steps = static_cast<int>(seconds * 200 + 0.5);
    for (int i = 0; i < steps; ++i) {
      now_ += Seconds(0.005);
      agent_->RunUntil(now_);
      ocu_->Poll(now_);
      if (every_tick_) every_tick_();
      if (done && done()) return true;
    }
    return done ? done() : true;
  }
  // Sends a camera request and waits for its answer.
  CommandAck Camera(protocol::CameraCommand c) {
    std::optional<CommandAck> ack;
    ocu_->SendCameraCommand(c, now_, [&](protocol::RequestOutcome, const CommandAck* a) {
      if (a) ack = *a;
    });
    RunUntil(2.0, [&] { return ack.has_value(); });
    return ack.value_or(CommandAck{0, AckResult::kFailed, "no answer"});
  }
  CommandAck Command(protocol::CommandType type) {
    protocol::Command c;
    c.type = type;
    std::optional<CommandAck> ack;
    ocu_->SendCommand(c, now_, [&](protocol::RequestOutcome, const CommandAck* a) {
      if (a) ack = *a;
    });
    RunUntil(1.0, [&] { return ack.has_value(); });
    return ack.value_or(CommandAck{0, AckResult::kFailed, "no answer"});
  }
  protocol::CameraCommand Select(float x0, float y0, float x1, float y1) {
    protocol::CameraCommand c;
    c.type = protocol::CameraCommandType::kSelectAoi;
    c.rect_px[0] = x0;
    c.rect_px[1] = y0;
    c.rect_px[2] = x1;
    c.rect_px[3] = y1;
    return c;
  }
  // What the pipeline did, for a failure message.
  std::string Diagnose() const {
    const auto* p = agent_->camera();
    if (!p) return "no pipeline";
    const auto c = p->counters();
    const auto d = p->device_stats();
    const auto s = p->streamer_stats(now_);
    return "frames " + std::to_string(c.frames) + ", overviews " + std::to_string(c.overviews) +
           ", details " + std::to_string(c.details) + ", errors " +
           std::to_string(c.processing_errors) + " (" + c.last_error + "), device delivered " +
           std::to_string(d.frames_delivered) + ", timeouts " + std::to_string(d.timeouts) +
           ", dropped wrong/before/flushed/status " + std::to_string(d.dropped_wrong_settings) +
           "/" + std::to_string(d.dropped_before_settings) + "/" +
           std::to_string(d.dropped_flushed) + "/" + std::to_string(d.dropped_bad_status) + " (" +
           d.last_error + "), sent " +
           std::to_string(s.of(agent::camera::FrameMode::kOverview).sent) + "/" +
           std::to_string(s.of(agent::camera::FrameMode::kDetail).sent) + ", dropped " +
           std::to_string(s.of(agent::camera::FrameMode::kOverview).DroppedTotal()) + "/" +
           std::to_string(s.of(agent::camera::FrameMode::kDetail).DroppedTotal());
  }
  protocol::CameraCommand Simple(protocol::CameraCommandType type) {
    protocol::CameraCommand c;
    c.type = type;
    return c;
  }

  std::function<void()> every_tick_;
  std::filesystem::path archive_;
  protocol::Key key_;
  std::unique_ptr<agent::app::Agent> agent_;
  std::unique_ptr<VehicleLink> ocu_;
  Time now_{};
};

TEST_F(CameraTwinTest, SelectedAoiComesBackAsTrackedStabilizedDetailsAndIsRecorded) {
  ASSERT_TRUE(RunUntil(3.0, [&] { return ocu_->state() == protocol::LinkState::kUp; }));
  ASSERT_EQ(Command(protocol::CommandType::kTakeControl).result, AckResult::kAccepted);
  // On the platform the camera looks at the floor below the laser's plane: no map points there,
  // refused with the reason.
  ASSERT_TRUE(RunUntil(10.0, [&] { return ocu_->overviews_received() >= 1; })) << Diagnose();
  const CommandAck empty = Camera(Select(200, 280, 280, 330));
  EXPECT_EQ(empty.result, AckResult::kRefused);
  EXPECT_NE(empty.reason.find("no map points"), std::string::npos) << empty.reason;

  ASSERT_EQ(Command(protocol::CommandType::kTakeoff).result, AckResult::kAccepted);
  ASSERT_TRUE(RunUntil(15.0, [&] { return agent_->mode() == protocol::FlightMode::kHold; }));

  // Overviews only while nothing is selected: 480 × 340 gray JPEGs with the camera's pose.
  ASSERT_TRUE(RunUntil(5.0, [&] { return ocu_->overviews_received() >= 3; }))
      << "overviews received: " << ocu_->overviews_received() << "; " << Diagnose();
  const protocol::VideoFrame overview = *ocu_->overview();
  EXPECT_EQ(overview.width_px, 480);
  EXPECT_EQ(overview.height_px, 340);
  EXPECT_EQ(overview.channels, 1);
  EXPECT_EQ(overview.binning[0], 4);
  EXPECT_EQ(overview.pose_valid, 1);
  ASSERT_GT(overview.data.size(), 1000u);
  EXPECT_EQ(overview.data[0], 0xFF);  // a JPEG's SOI marker
  EXPECT_EQ(overview.data[1], 0xD8);
  EXPECT_EQ(ocu_->details_received(), 0u);

  // The end wall at the image centre: selected, then tracked in colour at full resolution.
  const CommandAck selected = Camera(Select(210, 120, 270, 220));
  ASSERT_EQ(selected.result, AckResult::kAccepted) << selected.reason;
  ASSERT_TRUE(RunUntil(10.0, [&] { return ocu_->details_received() >= 3; }))
      << "details received: " << ocu_->details_received() << "; " << Diagnose();
  const protocol::VideoFrame detail = *ocu_->detail();
  EXPECT_EQ(detail.mode, protocol::VideoMode::kDetail);
  EXPECT_EQ(detail.channels, 3);
  EXPECT_EQ(detail.binning[0], 1);
  EXPECT_EQ(detail.object_id, 1u);
  // The paper's 600 × 480 AOI less its 40 px border b; read with the object lock's 64 px margin
  // on every side, which the crop takes off again.
  EXPECT_EQ(detail.width_px, 520);
  EXPECT_EQ(detail.height_px, 400);
  EXPECT_EQ(detail.aoi_px[2], 600 + 128);
  EXPECT_EQ(detail.aoi_px[3], 480 + 128);
  ASSERT_TRUE(ocu_->camera());
  const protocol::CameraStatus& status = *ocu_->camera();
  EXPECT_EQ(status.connected, 1);
  EXPECT_EQ(status.aoi_state, protocol::AoiState::kTracking);
  EXPECT_GE(status.overviews_per_detail, 1);
  // The twin's camera profile: 0.17 s to detail settings, measured from the change to the first
  // valid frame.
  EXPECT_GE(status.switch_to_detail_s[1], 0.17f);
  EXPECT_GT(status.object_distance_m, 0.8f);
  EXPECT_LT(status.object_distance_m, 1.6f);

  // Recording: every detail losslessly, with its metadata; a still marked as such.
  ASSERT_EQ(Camera(Simple(protocol::CameraCommandType::kStartRecording)).result,
            AckResult::kAccepted);
  ASSERT_EQ(Camera(Simple(protocol::CameraCommandType::kCaptureStill)).result,
            AckResult::kAccepted);
  const auto* pipeline = agent_->camera();
  ASSERT_TRUE(pipeline);
  ASSERT_TRUE(RunUntil(10.0, [&] { return pipeline->recorder_stats().frames_written >= 3; }));
  ASSERT_EQ(Camera(Simple(protocol::CameraCommandType::kStopRecording)).result,
            AckResult::kAccepted);
  EXPECT_EQ(pipeline->recorder_stats().write_failures, 0u);
  EXPECT_EQ(pipeline->recorder_stats().stills_written, 1u);
  std::vector<std::filesystem::path> sessions;
  for (const auto& e : std::filesystem::directory_iterator(archive_)) sessions.push_back(e.path());
  ASSERT_EQ(sessions.size(), 1u);
  std::string error;
  const auto records = agent::camera::ReadSessionIndex(sessions[0].string(), &error);
  ASSERT_TRUE(records) << error;
  ASSERT_GE(records->size(), 3u);
  for (const agent::camera::RecordedFrame& r : *records) {
    EXPECT_TRUE(std::filesystem::exists(sessions[0] / r.image_file)) << r.image_file;
    EXPECT_EQ(r.metadata.object_id, 1u);
    EXPECT_EQ(r.metadata.width_px, 728);  // the detail as the camera read it, not cropped
    EXPECT_TRUE(r.metadata.pose_valid);
  }

  // Clearing the AOI: overviews only again.
  ASSERT_EQ(Camera(Simple(protocol::CameraCommandType::kClearAoi)).result, AckResult::kAccepted);
  RunUntil(1.0);
  EXPECT_EQ(ocu_->camera()->aoi_state, protocol::AoiState::kNone);
}

// The twin is lockstep with the camera: the same world and seed give the same frames (capture
// times, pixels, stabilization), however busy the machine. Two runs, overviews then details of
// the end wall selected from the platform, compared frame by frame.
TEST_F(CameraTwinTest, TheSameSeedGivesTheSameFrames) {
  using Seen = std::tuple<int, uint64_t, uint64_t, float, float>;
  auto run = [&](std::vector<Seen>* seen) {
    uint64_t last_overview = 0, last_detail = 0;
    auto hash = [](const std::vector<uint8_t>& data) {
      uint64_t h = 1469598103934665603ull;  // FNV-1a
      for (uint8_t b : data) h = (h ^ b) * 1099511628211ull;
      return h;
    };
    every_tick_ = [&] {
      for (const auto* f : {&ocu_->overview(), &ocu_->detail()}) {
        if (!f->has_value()) continue;
        const protocol::VideoFrame& v = **f;
        uint64_t& last = v.mode == protocol::VideoMode::kDetail ? last_detail : last_overview;
        if (v.capture_time_us == last) continue;
        last = v.capture_time_us;
        seen->emplace_back(static_cast<int>(v.mode), v.capture_time_us, hash(v.data),
                           v.stabilization_shift_px[0], v.stabilization_shift_px[1]);
      }
    };
    ASSERT_TRUE(RunUntil(3.0, [&] { return ocu_->state() == protocol::LinkState::kUp; }));
    ASSERT_EQ(Command(protocol::CommandType::kTakeControl).result, AckResult::kAccepted);
    ASSERT_TRUE(RunUntil(5.0, [&] { return ocu_->overviews_received() >= 2; })) << Diagnose();
    // Most of the view: from the platform the laser's band of the end wall lies off its centre.
    const CommandAck selected = Camera(Select(20, 20, 460, 320));
    ASSERT_EQ(selected.result, AckResult::kAccepted) << selected.reason;
    ASSERT_TRUE(RunUntil(10.0, [&] { return ocu_->details_received() >= 3; })) << Diagnose();
    every_tick_ = nullptr;
  };
  std::vector<Seen> first, second;
  run(&first);
  TearDown();
  now_ = Time{0};
  SetUp();
  run(&second);
  ASSERT_GE(first.size(), 10u);
  EXPECT_EQ(first, second);
}

// The paper's Figure 8: selected once, the object is inspected from other viewpoints. The vehicle
// flies a 90° arc around a point of the room's south wall with the camera 1.5 m from it, facing
// it, on its own SLAM estimate; in every detail frame the target's true projection (the twin's
// camera pose at the frame's capture) must lie inside the detail AOI, and the worst distance from
// the AOI's centre is reported (docs/camera.md: 10 mm of d_thresh alone is 32 px at 1.5 m).
// Root mean square and worst of a series of errors.
struct RunningError {
  double sum2 = 0, worst = 0;
  int count = 0;
  void Add(double e) {
    sum2 += e * e;
    worst = std::max(worst, e);
    ++count;
  }
  double Rms() const { return count > 0 ? std::sqrt(sum2 / count) : 0.0; }
};

class CameraOrbitTest : public CameraTwinTest {
 protected:
  std::string World() const override { return "room"; }
  agent::sim::StartPose Start() const override {
    agent::sim::StartPose start;
    start.position_m = ArcPoint(-kHalfArc);
    start.yaw_rad = ArcYaw(-kHalfArc);
    start.landed = true;
    start.position_m.z() = 0.1;
    return start;
  }
  // The body centre on the arc (camera 1.5 m from the target: the head is 0.3 m ahead).
  static Eigen::Vector3d ArcPoint(double angle_rad) {
    return kTarget + Eigen::Vector3d(std::sin(angle_rad), std::cos(angle_rad), 0) * 1.8 +
           Eigen::Vector3d(0, 0, kAltitude - kTarget.z());
  }
  static double ArcYaw(double angle_rad) {
    return std::atan2(-std::cos(angle_rad), -std::sin(angle_rad));
  }

  static constexpr double kHalfArc = M_PI / 4;
  static constexpr double kAltitude = 1.0;  // the takeoff altitude
  static inline const Eigen::Vector3d kTarget{5.0, 0.0, 1.0};
};

TEST_F(CameraOrbitTest, ATargetSelectedOnceStaysInTheDetailAroundA90DegreeArc) {
  ASSERT_TRUE(RunUntil(3.0, [&] { return ocu_->state() == protocol::LinkState::kUp; }));
  ASSERT_EQ(Command(protocol::CommandType::kTakeControl).result, AckResult::kAccepted);
  ASSERT_EQ(Command(protocol::CommandType::kTakeoff).result, AckResult::kAccepted);
  ASSERT_TRUE(RunUntil(15.0, [&] { return agent_->mode() == protocol::FlightMode::kHold; }));
  RunUntil(2.0);  // the climb settles
  ASSERT_TRUE(RunUntil(5.0, [&] { return ocu_->overviews_received() >= 2; })) << Diagnose();
  const CommandAck selected = Camera(Select(225, 155, 255, 185));
  ASSERT_EQ(selected.result, AckResult::kAccepted) << selected.reason;

  // The twin's camera pose by sim time, to score every detail frame.
  std::map<int64_t, agent::sim::BodyState> truth;
  every_tick_ = [&] { truth[now_.count()] = agent_->twin().truth(); };
  const agent::sim::CameraOptions& cam = agent_->twin().config().camera;
  const geometry::PinholeCamera sensor(geometry::IntrinsicsFromSensor(
      cam.sensor_width_px, cam.sensor_height_px, cam.pixel_pitch_m, cam.focal_length_m));
  auto true_camera = [&](uint64_t capture_us) -> std::optional<Eigen::Isometry3d> {
    auto it = truth.lower_bound(static_cast<int64_t>(capture_us) * 1000);
    if (it == truth.end()) return std::nullopt;
    return agent::sim::CameraPoseInWorld(cam, it->second, 0.0);
  };
  // The object as selected: O_w, from the map and the estimate at the selection.
  ASSERT_TRUE(agent_->camera()->aoi_target());
  const Eigen::Vector3d target_world = agent_->camera()->aoi_target()->center_world_m;
  EXPECT_LT(std::abs(target_world.y() - kTarget.y()), 0.1) << "O_w is not on the south wall";
  // The spot of wall that is the object: in the first detail after the selection, what the true
  // camera sees where the agent's estimate projects O_w (the agent then holds that spot by the
  // image). Every later detail is scored by where that spot appears in it (the stabilized image
  // the OCU shows) against its centre; and, for comparison, by where O_w projects with the true
  // pose against the AOI's centre on the sensor (the pose-only tracking of the paper).
  std::optional<Eigen::Vector3d> spot_world;
  RunningError in_image, aoi_on_sensor;
  int scored = 0, outside = 0;
  uint64_t last_frame = 0;
  auto score = [&] {
    if (!ocu_->detail() || ocu_->detail()->frame_id == last_frame) return;
    const protocol::VideoFrame& d = *ocu_->detail();
    last_frame = d.frame_id;
    const std::optional<Eigen::Isometry3d> world_T_camera = true_camera(d.capture_time_us);
    if (!world_T_camera) return;
    // output(u) = input(u + border - shift), input = the AOI's readout.
    const Eigen::Vector2d border((d.aoi_px[2] - d.width_px) / 2.0,
                                 (d.aoi_px[3] - d.height_px) / 2.0);
    const Eigen::Vector2d shift(d.stabilization_shift_px[0], d.stabilization_shift_px[1]);
    const Eigen::Vector2d offset(d.aoi_px[0], d.aoi_px[1]);
    const Eigen::Vector2d output_centre((d.width_px - 1) / 2.0, (d.height_px - 1) / 2.0);
    if (!spot_world) {
      // Where the agent's own estimate of the camera put O_w in this detail.
      ASSERT_TRUE(d.pose_valid);
      Eigen::Isometry3d estimated = Eigen::Isometry3d::Identity();
      estimated.translation() =
          Eigen::Vector3d(d.camera_position_m[0], d.camera_position_m[1], d.camera_position_m[2]);
      estimated.linear() =
          Eigen::Quaterniond(d.camera_orientation_wxyz[0], d.camera_orientation_wxyz[1],
                             d.camera_orientation_wxyz[2], d.camera_orientation_wxyz[3])
              .normalized()
              .toRotationMatrix();
      const std::optional<Eigen::Vector2d> sensor_px = sensor.ProjectWorld(estimated, target_world);
      ASSERT_TRUE(sensor_px);
      const Eigen::Vector3d ray = world_T_camera->linear() * sensor.Ray(*sensor_px);
      const std::optional<agent::sim::SurfaceHit> hit =
          agent_->twin().world().CastRay(world_T_camera->translation(), ray, 10.0);
      ASSERT_TRUE(hit) << "the first detail's centre sees no wall";
      spot_world = hit->point_world;
      return;
    }
    ++scored;
    const std::optional<Eigen::Vector2d> spot = sensor.ProjectWorld(*world_T_camera, *spot_world);
    const Eigen::Vector2d size(d.width_px, d.height_px);
    if (!spot ||
        ((*spot - offset - border + shift - output_centre).cwiseAbs().array() > size.array() / 2)
            .any()) {
      ++outside;
      return;
    }
    in_image.Add((*spot - offset - border + shift - output_centre).norm());
    if (const std::optional<Eigen::Vector2d> o = sensor.ProjectWorld(*world_T_camera, target_world))
      aoi_on_sensor.Add(
          (*o - offset - Eigen::Vector2d((d.aoi_px[2] - 1) / 2.0, (d.aoi_px[3] - 1) / 2.0)).norm());
  };

  // The arc at about 0.2 m/s: a virtual point moved along it, the heading on the target.
  const int steps = 140;
  for (int k = 0; k <= steps; ++k) {
    const double a = -kHalfArc + 2 * kHalfArc * k / steps;
    protocol::Command c;
    c.type = protocol::CommandType::kVirtualPoint;
    const Eigen::Vector3d p = ArcPoint(a);
    for (int i = 0; i < 3; ++i) c.position_m[i] = static_cast<float>(p[i]);
    c.yaw_rad = static_cast<float>(ArcYaw(a));
    ocu_->SendCommand(c, now_);
    RunUntil(0.1, [&] {
      score();
      return false;
    });
  }
  RunUntil(3.0, [&] {
    score();
    return false;
  });
  const auto& arrived = agent_->twin().truth();
  EXPECT_LT((arrived.position_world - ArcPoint(kHalfArc)).head<2>().norm(), 0.3)
      << "the vehicle did not fly the arc";
  RecordProperty("worst_target_error_px", std::to_string(in_image.worst));
  RecordProperty("rms_target_error_px", std::to_string(in_image.Rms()));
  std::printf(
      "orbit: %d details scored, %d with the spot outside the image; the spot %.1f px RMS and "
      "%.1f px worst from the stabilized detail's centre (O_w %.1f px RMS, %.1f px worst from "
      "the AOI's centre on the sensor)\n",
      scored, outside, in_image.Rms(), in_image.worst, aoi_on_sensor.Rms(), aoi_on_sensor.worst);
  EXPECT_GE(scored, 5) << Diagnose();  // about one a second; fewer on a loaded machine
  EXPECT_EQ(outside, 0);
  // The target: within 10 px of the detail's centre all around the arc.
  EXPECT_LE(in_image.worst, 10.0);
  EXPECT_EQ(agent_->twin().dynamics().contacts().size(), 0u);
}

}  // namespace
}  // namespace kestrel
