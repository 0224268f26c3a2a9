// Collision avoidance in the twin, in lockstep: the agent flies on its own estimate toward tube
// walls, into a corner, over the banister, after a moving cart and up at a ceiling, with the
// operator's stick held (velocity commands at 20 Hz, as the OCU sends them). AVOID mode: no contact
// and the hull never nearer than d_min to anything. ALARM mode: the alarm is sent no later than one
// scan after the true time to collision drops under TTC_max.
//
// Each scenario runs KESTREL_AVOIDANCE_SEEDS seeds: 1 in the test suite (its time in CI), 50 as
// the evaluation (`KESTREL_AVOIDANCE_SEEDS=50 ctest -L avoidance`, README); one ctest entry per
// scenario.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>

#include "agent/app/agent.h"
#include "shared/testing/test_files.h"

namespace kestrel {
namespace {

using agent::app::Agent;
using agent::app::AgentParamSpecs;
using agent::app::AgentSetup;
using agent::app::ParamStore;

int Seeds() {
  const char* v = std::getenv("KESTREL_AVOIDANCE_SEEDS");
  return v ? std::max(1, std::atoi(v)) : 1;
}

// The first seed (KESTREL_AVOIDANCE_FIRST_SEED, default 1): to fly one seed again.
int FirstSeed() {
  const char* v = std::getenv("KESTREL_AVOIDANCE_FIRST_SEED");
  return v ? std::max(1, std::atoi(v)) : 1;
}

struct Scenario {
  std::string name;
  std::string world;        // resources/worlds/NAME.yaml
  Eigen::Vector3d start_m;  // body centre, airborne
  double yaw_deg;
  Eigen::Vector2d velocity_body_mps;  // what the operator holds the stick at
  double duration_s;                  // of the push, after a second of hovering
  // Take off from the world's start (the platform) and go to start_m first, as a real flight
  // does: on the ground the altitude filter learns the accelerometer's bias, which nothing in the
  // air may show it (the boiler's hopper and roof are sloped, near a wall the sensors' fans see
  // the wall). Started in the air instead, a 10 mg bias becomes a descent of metres.
  bool from_takeoff = false;
  double up_mps = 0;  // the vertical stick
  // Landed here (yaw_deg) instead of at the world's start, when set.
  std::optional<Eigen::Vector3d> takeoff_m = std::nullopt;
  // With the stick centred, an obstacle comes at the vehicle: it must make way at least this fast.
  double made_way_mps = 0;
  // The push's speed, horizontal and vertical.
  double speed_mps() const { return std::hypot(velocity_body_mps.norm(), up_mps); }
};

struct Outcome {
  size_t contacts = 0;
  double min_clearance_m = 1e9;
  double max_speed_mps = 0;  // truth, horizontal, over the push
  std::string first_contact;
  // ALARM: when the true time to collision first fell under TTC_max, and when the agent sent its
  // first laser-sector alarm (caution or worse) to the link.
  std::optional<Time> true_ttc_cross, first_alarm;
};

// The hull swept from where it is along dir (rays from 27 points of the box) against the world as
// it is now: the nearest hit, and what it is.
std::optional<agent::sim::SurfaceHit> SweepHull(const Agent& a, const Eigen::Vector3d& dir) {
  const agent::sim::BodyState& t = a.twin().truth();
  const double c = std::cos(t.yaw_rad), s = std::sin(t.yaw_rad);
  std::optional<agent::sim::SurfaceHit> nearest;
  for (double x : {-0.345, 0.0, 0.345}) {
    for (double y : {-0.28, 0.0, 0.28}) {
      for (double z : {-0.1, 0.0, 0.1}) {
        const Eigen::Vector3d p =
            t.position_world + Eigen::Vector3d(c * x - s * y, s * x + c * y, z);
        const auto hit = a.twin().world_now().CastRay(p, dir, 30.0);
        if (hit && (!nearest || hit->distance_m < nearest->distance_m)) nearest = hit;
      }
    }
  }
  return nearest;
}

// The true time to collision: the hull swept along its horizontal velocity, at the closing speed
// (the vehicle's own, plus a moving obstacle's toward it when that is what the sweep meets), and
// along its velocity relative to each moving obstacle (one coming at a hovering vehicle).
// Infinite when nothing closes.
double TrueTtc(const Agent& a, Time now) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d own(a.twin().truth().velocity_world.x(),
                            a.twin().truth().velocity_world.y(), 0);
  const double t_s = ToSeconds(now);
  auto obstacle_velocity = [&](const agent::sim::MovingObstacle& m) {
    Eigen::Vector3d v = (m.CenterAt(t_s + 0.01) - m.CenterAt(t_s)) / 0.01;
    v.z() = 0;
    return v;
  };
  double best = kInf;
  if (own.norm() >= 0.2) {
    const Eigen::Vector3d dir = own.normalized();
    if (const auto hit = SweepHull(a, dir)) {
      double closing = own.norm();
      for (const agent::sim::MovingObstacle& m : a.twin().world().moving_obstacles) {
        if (hit->what == m.name) closing -= obstacle_velocity(m).dot(dir);
      }
      if (closing > 0) best = hit->distance_m / closing;
    }
  }
  for (const agent::sim::MovingObstacle& m : a.twin().world().moving_obstacles) {
    const Eigen::Vector3d relative = own - obstacle_velocity(m);
    if (relative.norm() < 0.2) continue;
    const auto hit = SweepHull(a, relative.normalized());
    if (hit && hit->what == m.name) best = std::min(best, hit->distance_m / relative.norm());
  }
  return best;
}

std::unique_ptr<Agent> MakeAgent(const Scenario& s, uint64_t seed, bool avoid, bool serve_link,
                                 protocol::Key key = {}) {
  ParamStore params(AgentParamSpecs());
  EXPECT_EQ(params.Set("control.max_speed_mps", 2.0, true), "");
  EXPECT_EQ(params.Set("collision.mode", avoid ? 1 : 0, true), "");
  if (serve_link) {
    EXPECT_EQ(params.Set("link.port", 0, true), "");
  }
  AgentSetup setup;
  setup.world_path = testing::SourcePath("resources/worlds/" + s.world + ".yaml");
  setup.seed = seed;
  setup.serve_link = serve_link;
  setup.bind_address = "127.0.0.1";
  setup.key = key;
  setup.log = [](const std::string&) {};
  if (!s.from_takeoff || s.takeoff_m) {
    agent::sim::StartPose start;
    start.position_m = s.takeoff_m.value_or(s.start_m);
    start.yaw_rad = s.yaw_deg * M_PI / 180;
    start.landed = s.takeoff_m.has_value();
    setup.start = start;
  }
  std::string error;
  auto a = Agent::Create(setup, std::move(params), &error);
  EXPECT_TRUE(a) << error;
  return a;
}

protocol::Command Stick(const Eigen::Vector2d& v, double up_mps) {
  protocol::Command c;
  c.type = protocol::CommandType::kVelocity;
  c.velocity_mps[0] = static_cast<float>(v.x());
  c.velocity_mps[1] = static_cast<float>(v.y());
  c.velocity_mps[2] = static_cast<float>(up_mps);
  return c;
}

// Hovers a second, then holds the stick for the scenario's duration, then lets go for two seconds.
Outcome Fly(const Scenario& s, uint64_t seed, bool avoid) {
  Outcome out;
  auto a = MakeAgent(s, seed, avoid, /*serve_link=*/false);
  if (!a) return out;
  Time now{};
  int tick = 0;
  if (s.from_takeoff) {
    // Take off, then go to the scenario's start with the onboard go-to.
    protocol::Command c;
    c.type = protocol::CommandType::kTakeoff;
    EXPECT_EQ(a->ExecuteCommand(c, now), "");
    auto run_while = [&](protocol::FlightMode mode, double limit_s) {
      for (int k = 0; k < limit_s * 200 && a->mode() == mode; ++k)
        a->RunUntil(Seconds(++tick * 0.005));
    };
    run_while(protocol::FlightMode::kTakingOff, 15);
    c.type = protocol::CommandType::kGoTo;
    for (int i = 0; i < 3; ++i) c.position_m[i] = static_cast<float>(s.start_m[i]);
    c.yaw_rad = static_cast<float>(s.yaw_deg * M_PI / 180);
    EXPECT_EQ(a->ExecuteCommand(c, Seconds(tick * 0.005)), "");
    run_while(protocol::FlightMode::kGoTo, 30);
    EXPECT_EQ(a->mode(), protocol::FlightMode::kHold) << s.name << " seed " << seed;
  }
  const int push_end = static_cast<int>((1.0 + s.duration_s) * 200);
  const Time push_start = Seconds((tick + 200) * 0.005);
  const int end = push_end + 400;
  for (int i = 1; i <= end; ++i) {
    now = Seconds((tick + i) * 0.005);
    if (i >= 200 && i < push_end && i % 10 == 0) {
      const std::string r = a->ExecuteCommand(Stick(s.velocity_body_mps, s.up_mps), now);
      EXPECT_EQ(r, "") << s.name << " seed " << seed;
    }
    a->RunUntil(now);
    if (i >= 200)
      out.max_speed_mps = std::max(out.max_speed_mps, a->twin().truth().velocity_world.norm());
    if (i >= 200 && !out.true_ttc_cross && TrueTtc(*a, now) < 3.0) out.true_ttc_cross = now;
    if (!out.first_alarm && i >= 200) {
      for (const Agent::AlarmRecord& r : a->alarm_records()) {
        // An alarm during the push (not the takeoff's or the go-to's): a laser sector's, or the
        // up sensor's when the push is vertical.
        const bool guard_of_the_push =
            s.up_mps > 0 ? r.guard == agent::safety::kUpGuard : r.guard >= 0;
        if (r.time >= push_start && guard_of_the_push &&
            r.level >= protocol::AlarmLevel::kCaution) {
          out.first_alarm = r.time;
          break;
        }
      }
    }
  }
  const auto& contacts = a->twin().dynamics().contacts();
  out.contacts = contacts.size();
  if (!contacts.empty())
    out.first_contact =
        contacts.front().what + " at " + std::to_string(ToSeconds(contacts.front().time)) + " s";
  out.min_clearance_m = a->twin().dynamics().min_clearance_m();
  return out;
}

const Eigen::Vector2d kForward(1, 0);
const Eigen::Vector2d kForwardRight(M_SQRT1_2, -M_SQRT1_2);

// The boiler's y_min tube wall is at y ≈ 0.06 m (the tubes' crest); the vehicle flies at 8 m, well
// above the platform and its banister, facing -y (yaw -90°). Starting distances leave room to reach
// the commanded speed.
std::vector<Scenario> Scenarios() {
  return {
      {"HeadOn05", "boiler", {3.8, 3.0, 8.0}, -90, 0.5 * kForward, 8, true},
      {"HeadOn10", "boiler", {3.8, 4.5, 8.0}, -90, 1.0 * kForward, 7, true},
      {"HeadOn20", "boiler", {3.8, 8.5, 8.0}, -90, 2.0 * kForward, 7, true},
      // 45° to the wall: forward and right at once, the nose toward -y.
      {"Oblique05", "boiler", {3.8, 3.0, 8.0}, -90, 0.5 * kForwardRight, 8, true},
      {"Oblique10", "boiler", {2.8, 4.5, 8.0}, -90, 1.0 * kForwardRight, 7, true},
      {"Oblique20", "boiler", {6.5, 8.5, 8.0}, -90, 2.0 * kForwardRight, 7, true},
      // Into the x_min / y_min corner, nose first.
      {"Corner10", "boiler", {3.0, 3.0, 8.0}, -135, 1.0 * kForward, 7, true},
      // From the platform over the banister's top rail (6.02 m), the hull 0.53 m above it, then on
      // over the hopper to the y_max wall: the down sensor passes over the rail, the posts and the
      // platform's edge, and neither the altitude nor the floor guard may pull the hull within
      // d_min of the rail. (Flown between the rails instead, a climb of a few centimetres puts the
      // laser's plane above the top rail and the hull into it: no sensor on board sees a thin rail
      // from there.)
      {"Banister05", "boiler", {3.8, 5.3, 6.65}, 90, 0.5 * kForward, 12, true},
      // Down the multifloor corridor after the cart, which moves off at 0.4 m/s: the vehicle closes
      // on it at 0.1 m/s and must keep d_min behind it.
      {"MovingCart05", "multifloor", {1.5, 6.0, 0.8}, 0, 0.5 * kForward, 10, true},
      // The cart comes down the corridor at a vehicle hovering with the stick centred, facing it:
      // the vehicle must back away, blind, along the corridor (2 m wide: the hull passes its walls
      // 0.6 m off), until the cart turns at the corridor's end. Taken off where it hovers.
      {"OncomingCart",
       "multifloor",
       {12.0, 6.0, 0.8},
       180,
       Eigen::Vector2d::Zero(),
       30,
       true,
       0,
       Eigen::Vector3d(12.0, 6.0, 0.1),
       0.35},
      // Straight up at the ground floor's ceiling (the slab's underside at 3.0 m): the up sensor
      // guards it the same way.
      {"Ceiling05", "multifloor", {1.5, 6.0, 1.2}, 0, Eigen::Vector2d::Zero(), 8, true, 0.5},
  };
}

class AvoidanceTest : public ::testing::TestWithParam<Scenario> {};

TEST_P(AvoidanceTest, NoContactAndNeverCloserThanDmin) {
  const Scenario& s = GetParam();
  const int seeds = Seeds();
  double worst = 1e9;
  for (int seed = FirstSeed(); seed < FirstSeed() + seeds; ++seed) {
    const Outcome o = Fly(s, static_cast<uint64_t>(seed), /*avoid=*/true);
    EXPECT_EQ(o.contacts, 0u) << s.name << " seed " << seed << ": " << o.first_contact;
    EXPECT_GE(o.min_clearance_m, 0.5) << s.name << " seed " << seed;
    // It did fly toward the obstacle, at the speed asked (within the loop's overshoot).
    EXPECT_GE(o.max_speed_mps, 0.75 * s.speed_mps()) << s.name << " seed " << seed;
    EXPECT_GE(o.max_speed_mps, s.made_way_mps) << s.name << " seed " << seed;
    worst = std::min(worst, o.min_clearance_m);
  }
  RecordProperty("worst_min_clearance_m", std::to_string(worst));
  std::printf("%s AVOID: %d seeds, worst minimum clearance %.3f m\n", s.name.c_str(), seeds, worst);
}

// ALARM mode: the operator is warned no later than one scan (25 ms) after the true TTC drops
// under TTC_max (3 s). The distance limit still holds the vehicle off the wall.
TEST_P(AvoidanceTest, AlarmNoLaterThanOneScanAfterTheTrueTtc) {
  const Scenario& s = GetParam();
  const int seeds = Seeds();
  double latest = -1e9;
  for (int seed = FirstSeed(); seed < FirstSeed() + seeds; ++seed) {
    const Outcome o = Fly(s, static_cast<uint64_t>(seed), /*avoid=*/false);
    EXPECT_EQ(o.contacts, 0u) << s.name << " seed " << seed << ": " << o.first_contact;
    ASSERT_TRUE(o.first_alarm) << s.name << " seed " << seed << ": no alarm";
    if (!o.true_ttc_cross) continue;  // stopped by the distance limit before TTC fell under 3 s
    const double late_s = ToSeconds(*o.first_alarm - *o.true_ttc_cross);
    EXPECT_LE(late_s, 0.025) << s.name << " seed " << seed;
    latest = std::max(latest, late_s);
  }
  RecordProperty("latest_alarm_after_true_ttc_s", std::to_string(latest));
  std::printf("%s ALARM: %d seeds, latest alarm %.3f s after the true TTC crossed 3 s\n",
              s.name.c_str(), seeds, latest);
}

INSTANTIATE_TEST_SUITE_P(Twin, AvoidanceTest, ::testing::ValuesIn(Scenarios()),
                         [](const ::testing::TestParamInfo<Scenario>& i) { return i.param.name; });

}  // namespace
}  // namespace kestrel
