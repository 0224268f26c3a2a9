// The map on the link end to end over loopback: the agent in the twin in lockstep sim time sends
// its wall cloud (MapUpdate), OCU clients accumulate it, including one that was cut off in flight
// and one that joined late; and an OCU rejects malformed and stale updates with the reason.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <unordered_map>

#include "agent/app/agent.h"
#include "ocu/model/vehicle_link.h"
#include "shared/testing/sample_messages.h"
#include "shared/testing/test_files.h"

namespace kestrel {
namespace {

using ocu::model::VehicleLink;
using protocol::AckResult;
using protocol::CommandAck;
using protocol::MapPoint;

std::array<int16_t, 3> Cm(const MapPoint& p) {
  return {p.position_cm[0], p.position_cm[1], p.position_cm[2]};
}

std::vector<std::array<int16_t, 3>> Sorted(const std::vector<MapPoint>& points) {
  std::vector<std::array<int16_t, 3>> out;
  for (const MapPoint& p : points) out.push_back(Cm(p));
  std::sort(out.begin(), out.end());
  return out;
}

// Nearest-point queries on a 0.2 m grid, for clouds of up to some 100 000 points.
class PointGrid {
 public:
  explicit PointGrid(const std::vector<Eigen::Vector3f>& points) {
    for (const Eigen::Vector3f& p : points) cells_[Key(Cell(p))].push_back(p);
  }
  // Distance to the nearest point, searched within one cell around p (at most 0.2 m).
  float Nearest(const Eigen::Vector3f& p) const {
    float best = std::numeric_limits<float>::infinity();
    const Eigen::Vector3i c = Cell(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find(Key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (const Eigen::Vector3f& q : it->second) best = std::min(best, (q - p).norm());
        }
    return best;
  }

 private:
  static Eigen::Vector3i Cell(const Eigen::Vector3f& p) {
    return (p / 0.2f).array().floor().cast<int>().matrix();
  }
  static int64_t Key(const Eigen::Vector3i& c) {
    return (int64_t{c.x()} + 5000) * 100000000 + (int64_t{c.y()} + 5000) * 10000 + c.z() + 5000;
  }
  std::unordered_map<int64_t, std::vector<Eigen::Vector3f>> cells_;
};

std::vector<Eigen::Vector3f> Meters(const std::vector<MapPoint>& points) {
  std::vector<Eigen::Vector3f> out;
  for (const MapPoint& p : points) out.emplace_back(p.x_m(), p.y_m(), p.z_m());
  return out;
}

class MapLinkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    key_.fill(23);
    agent::app::ParamStore params(agent::app::AgentParamSpecs());
    params.Set("link.port", 0, /*at_start=*/true);
    agent::app::AgentSetup setup;
    setup.world_path = testing::SourcePath("resources/worlds/room.yaml");
    setup.seed = 4;
    setup.bind_address = "127.0.0.1";
    setup.key = key_;
    setup.log = [](const std::string&) {};
    std::string error;
    agent_ = agent::app::Agent::Create(setup, std::move(params), &error);
    ASSERT_TRUE(agent_) << error;
  }
  std::unique_ptr<VehicleLink> Connect() {
    ocu::model::VehicleLinkOptions o;
    o.agent = protocol::PeerAddress{0x7F000001, agent_->socket()->port()};
    o.bind_address = "127.0.0.1";
    auto link = std::make_unique<VehicleLink>(
        o, key_, [this](const std::string& line) { log_.push_back(line); });
    EXPECT_TRUE(link->ok()) << link->error();
    return link;
  }
  // Steps the agent and the clients not cut off in 5 ms of sim time; a cut client neither sends
  // nor reads, and its socket's buffer overflows. Stops early once done() holds.
  void Run(double seconds, const std::function<void()>& every_50ms = nullptr,
           const std::function<bool()>& done = nullptr) {
    const int steps = static_cast<int>(seconds * 200 + 0.5);
    for (int i = 0; i < steps; ++i) {
      now_ += Seconds(0.005);
      agent_->RunUntil(now_);
      for (VehicleLink* c : clients_) {
        if (c) c->Poll(now_);
      }
      if (every_50ms && i % 10 == 0) every_50ms();
      if (done && done()) return;
    }
  }
  bool Complete(const VehicleLink& c) const {
    const ocu::model::MapCloud& m = c.map_cloud();
    return m.epoch == agent_->map_stream().epoch() &&
           m.agent_points == agent_->map_stream().log().size() && m.missing() == 0;
  }

  protocol::Key key_;
  std::unique_ptr<agent::app::Agent> agent_;
  std::vector<VehicleLink*> clients_;
  std::vector<std::string> log_;
  Time now_{};
};

TEST_F(MapLinkTest, OcusAccumulateTheAgentsCloudAfterAGapAndAfterJoiningLate) {
  auto pilot = Connect();
  auto watcher = Connect();
  clients_ = {pilot.get(), watcher.get()};
  Run(0.3);
  std::optional<CommandAck> ack;
  pilot->TakeControl(now_, [&](protocol::RequestOutcome, const CommandAck* a) {
    if (a) ack = *a;
  });
  Run(0.2);
  ASSERT_TRUE(ack && ack->result == AckResult::kAccepted);
  // Climbing and turning: the laser's plane sweeps new heights and walls all along.
  auto fly = [&] { pilot->SendVelocity(0.2f, 0, 0.3f, 0.6f, now_); };
  Run(2.0, fly);
  clients_[1] = nullptr;  // the watcher's radio goes quiet for 3 s
  Run(3.0, fly);
  clients_[1] = watcher.get();
  bool gap_seen = false;
  Run(0.5, fly, [&] { return gap_seen = watcher->map_cloud().missing() > 0; });
  EXPECT_TRUE(gap_seen) << "the cut should have cost the watcher map points";
  Run(1.0, fly);
  protocol::Command hold;
  hold.type = protocol::CommandType::kHold;
  pilot->SendCommand(hold, now_);
  auto late = Connect();
  clients_.push_back(late.get());
  Run(1.0);
  EXPECT_GT(late->map_cloud().missing(), 0u) << "the late client should start with a gap";

  Run(40.0, nullptr, [&] {
    return std::all_of(clients_.begin(), clients_.end(),
                       [&](VehicleLink* c) { return Complete(*c); });
  });
  const std::vector<MapPoint>& log = agent_->map_stream().log();
  ASSERT_GT(log.size(), 3000u);
  for (VehicleLink* c : clients_) {
    ASSERT_TRUE(Complete(*c)) << "missing " << c->map_cloud().missing() << " of "
                              << c->map_cloud().agent_points << ", the log has " << log.size();
    EXPECT_EQ(Sorted(c->map_cloud().points), Sorted(log));
    EXPECT_EQ(c->map_cloud().rejected, 0u) << c->map_cloud().last_error;
    EXPECT_FALSE(c->wall_lines().empty());
  }

  // The log is the agent's cloud: each voxel once, at its mean when first seen (within the voxel's
  // diagonal and the centimetre rounding of where it is now).
  const std::vector<Eigen::Vector3f> cloud = agent_->localization().Cloud();
  const float tolerance_m = 0.1f * std::sqrt(3.0f) + 0.01f;
  const PointGrid cloud_grid(cloud);
  for (const Eigen::Vector3f& p : Meters(log)) ASSERT_LE(cloud_grid.Nearest(p), tolerance_m);
  const PointGrid log_grid(Meters(log));
  size_t covered = 0;
  for (const Eigen::Vector3f& p : cloud) covered += log_grid.Nearest(p) <= tolerance_m;
  // Voxels made since the last update are not logged yet.
  EXPECT_GE(covered, cloud.size() * 99 / 100) << covered << " of " << cloud.size();
  EXPECT_LE(log.size(), cloud.size());
}

// An agent's end of the link without the agent, to send hand-made updates.
class RawAgent {
 public:
  explicit RawAgent(const protocol::Key& key)
      : socket_("127.0.0.1", 0),
        endpoint_(
            Options(), key,
            [this](const protocol::PeerAddress& to, const std::vector<uint8_t>& d) {
              socket_.SendTo(to, d);
            },
            [](const std::string&) {}) {}
  uint16_t port() const { return socket_.port(); }
  void Poll(Time now) {
    while (std::optional<protocol::UdpSocket::Datagram> d = socket_.Receive()) {
      endpoint_.OnDatagram(d->from, d->data.data(), d->data.size(), now);
    }
    endpoint_.Update(now);
    endpoint_.TakeReceived();
  }
  void Send(const protocol::MapUpdate& m, Time now) {
    for (const protocol::PeerAddress& p : endpoint_.Peers()) endpoint_.Send(p, m, now);
  }

 private:
  static protocol::EndpointOptions Options() {
    protocol::EndpointOptions o;
    o.direction = protocol::Direction::kAgentToOcu;
    return o;
  }
  protocol::UdpSocket socket_;
  protocol::LinkEndpoint endpoint_;
};

TEST(MapLinkRejectTest, MalformedAndStaleUpdatesAreRejectedWithTheReason) {
  protocol::Key key;
  key.fill(5);
  RawAgent agent(key);
  ocu::model::VehicleLinkOptions o;
  o.agent = protocol::PeerAddress{0x7F000001, agent.port()};
  o.bind_address = "127.0.0.1";
  o.max_map_points = 1010;
  std::vector<std::string> log;
  VehicleLink ocu(o, key, [&](const std::string& line) { log.push_back(line); });
  Time now{};
  ocu::model::PollChanges changes;
  auto step = [&](double seconds) {
    changes = {};
    for (int i = 0; i < static_cast<int>(seconds * 200); ++i) {
      now += Seconds(0.005);
      agent.Poll(now);
      const ocu::model::PollChanges c = ocu.Poll(now);
      changes.map_cloud |= c.map_cloud;
      changes.wall_lines |= c.wall_lines;
    }
  };
  step(0.5);  // the session proves live
  auto send = [&](const protocol::MapUpdate& m) {
    log.clear();
    agent.Send(m, now);
    step(0.05);
  };

  protocol::MapUpdate good = testing::SampleMapUpdate(4);  // indices 1000..1003 of 1054
  send(good);
  EXPECT_TRUE(changes.map_cloud && changes.wall_lines);
  EXPECT_EQ(ocu.map_cloud().points.size(), 4u);
  EXPECT_EQ(ocu.map_cloud().agent_points, 1054u);
  EXPECT_EQ(ocu.map_cloud().dropped, 1054u - 1010u);  // beyond max_map_points
  EXPECT_EQ(ocu.wall_lines().size(), 2u);

  protocol::MapUpdate beyond = good;
  beyond.update_id = 18;
  beyond.cloud_points = 1002;
  send(beyond);
  EXPECT_FALSE(changes.map_cloud || changes.wall_lines);
  EXPECT_EQ(ocu.map_cloud().last_error, "points [1000, 1004) beyond the 1002 of the cloud");
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0], "map update rejected: points [1000, 1004) beyond the 1002 of the cloud");

  protocol::MapUpdate stale = good;  // update 17 again
  stale.first_index = 0;
  send(stale);
  EXPECT_EQ(ocu.map_cloud().last_error, "stale: update 17 after 17");
  protocol::MapUpdate nan_wall = good;
  nan_wall.update_id = 19;
  nan_wall.walls[0].start_m[1] = std::nanf("");
  send(nan_wall);
  EXPECT_EQ(ocu.map_cloud().last_error, "wall line 0 not finite");
  EXPECT_EQ(ocu.map_cloud().rejected, 3u);
  EXPECT_EQ(ocu.map_cloud().points.size(), 4u);

  // A resent slice overlapping what is kept adds only the new indices, and none past the cap.
  protocol::MapUpdate resend = testing::SampleMapUpdate(20);  // indices 1000..1019
  resend.update_id = 20;
  send(resend);
  EXPECT_EQ(ocu.map_cloud().points.size(), 10u);
  EXPECT_EQ(Cm(ocu.map_cloud().points.back()), Cm(resend.points[9]));

  // A new epoch (the agent restarted) starts the cloud over, whatever its update ids.
  protocol::MapUpdate restarted = testing::SampleMapUpdate(2);
  restarted.epoch = 77;
  restarted.update_id = 1;
  send(restarted);
  EXPECT_TRUE(changes.map_cloud);
  EXPECT_EQ(ocu.map_cloud().epoch, 77u);
  EXPECT_EQ(ocu.map_cloud().points.size(), 2u);
  EXPECT_EQ(ocu.map_cloud().updates, 1u);
  EXPECT_EQ(ocu.map_cloud().rejected, 3u);
}

}  // namespace
}  // namespace kestrel
