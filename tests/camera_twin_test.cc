// The camera pipeline end to end: the agent flies in the twin with its camera served through
// Aravis, an OCU client on loopback selects the area of interest in the overview, and the detail
// frames come back tracking it; recording writes the archive; a rectangle without map points is
// refused with the reason. The camera's thread renders in wall-clock time, so the sim is paced at
// real time (this test is not bit-deterministic: which frames arrive depends on the machine).

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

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
  void SetUp() override {
    archive_ = std::filesystem::temp_directory_path() /
               ("kestrel_camera_twin_" + std::to_string(::getpid()));
    std::filesystem::remove_all(archive_);
    key_.fill(9);
    agent::app::ParamStore params(agent::app::AgentParamSpecs());
    params.Set("link.port", 0, /*at_start=*/true);
    agent::app::AgentSetup setup;
    // The multifloor corridor's west end wall, 1.5 m ahead of the vehicle on its platform.
    setup.world_path = testing::SourcePath("resources/worlds/multifloor.yaml");
    agent::sim::StartPose start;
    start.position_m = Eigen::Vector3d(1.5, 6.0, 0.1);
    start.yaw_rad = M_PI;
    start.landed = true;
    setup.start = start;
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
    wall_start_ = std::chrono::steady_clock::now();
  }
  void TearDown() override {
    agent_.reset();
    std::filesystem::remove_all(archive_);
  }

  // Steps sim time in 5 ms ticks, no faster than real time, until done() or the time is up.
  bool RunUntil(double seconds, const std::function<bool()>& done = nullptr) {
    const int steps = static_cast<int>(seconds * 200 + 0.5);
    for (int i = 0; i < steps; ++i) {
      now_ += Seconds(0.005);
      agent_->RunUntil(now_);
      ocu_->Poll(now_);
      std::this_thread::sleep_until(wall_start_ + std::chrono::nanoseconds(now_.count()));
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

  std::filesystem::path archive_;
  protocol::Key key_;
  std::unique_ptr<agent::app::Agent> agent_;
  std::unique_ptr<VehicleLink> ocu_;
  Time now_{};
  std::chrono::steady_clock::time_point wall_start_;
};

TEST_F(CameraTwinTest, SelectedAoiComesBackAsTrackedStabilizedDetailsAndIsRecorded) {
  ASSERT_TRUE(RunUntil(3.0, [&] { return ocu_->state() == protocol::LinkState::kUp; }));
  ASSERT_EQ(Command(protocol::CommandType::kTakeControl).result, AckResult::kAccepted);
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

  // Above the highest wall the laser swept there are no map points: refused, with the reason.
  const CommandAck empty = Camera(Select(200, 2, 280, 30));
  EXPECT_EQ(empty.result, AckResult::kRefused);
  EXPECT_NE(empty.reason.find("no map points"), std::string::npos) << empty.reason;

  // The end wall at the image centre: selected, then tracked in colour at full resolution.
  const CommandAck selected = Camera(Select(215, 150, 265, 190));
  ASSERT_EQ(selected.result, AckResult::kAccepted) << selected.reason;
  ASSERT_TRUE(RunUntil(10.0, [&] { return ocu_->details_received() >= 3; }))
      << "details received: " << ocu_->details_received() << "; " << Diagnose();
  const protocol::VideoFrame detail = *ocu_->detail();
  EXPECT_EQ(detail.mode, protocol::VideoMode::kDetail);
  EXPECT_EQ(detail.channels, 3);
  EXPECT_EQ(detail.binning[0], 1);
  EXPECT_EQ(detail.object_id, 1u);
  // The 600 × 480 AOI less the stabilizer's 40 px border.
  EXPECT_EQ(detail.width_px, 520);
  EXPECT_EQ(detail.height_px, 400);
  EXPECT_EQ(detail.aoi_px[2], 600);
  EXPECT_EQ(detail.aoi_px[3], 480);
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
    EXPECT_EQ(r.metadata.width_px, 600);  // the detail as the camera took it, not cropped
    EXPECT_TRUE(r.metadata.pose_valid);
  }

  // Clearing the AOI: overviews only again.
  ASSERT_EQ(Camera(Simple(protocol::CameraCommandType::kClearAoi)).result, AckResult::kAccepted);
  RunUntil(1.0);
  EXPECT_EQ(ocu_->camera()->aoi_state, protocol::AoiState::kNone);
}

}  // namespace
}  // namespace kestrel
