#include "agent/safety/collision_guard.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "agent/safety/fake_range_scan.h"

namespace kestrel::agent::safety {
namespace {

using drivers::RangeDirection;
using testing::AddBox;
using testing::HokuyoScan;
using testing::kHokuyoPeriodS;
using testing::Room;
using testing::Segment;
using testing::SonarReading;
using testing::Wall;

constexpr double kPi = testing::kPi;
constexpr double kHullX = 0.345;

double Rad(double deg) { return deg * kPi / 180.0; }
Time Step(int k) { return Seconds(k * kHokuyoPeriodS); }

// The limiter's formula, written out again: the largest speed from which the vehicle stops before
// d_min after latency t at deceleration a.
double ExpectedAllowed(double clearance_m, double latency_s) {
  const double a = 1.5, d_min = 0.5;
  if (clearance_m < d_min) return -std::min(0.3, 1.0 * (d_min - clearance_m));
  const double at = a * latency_s;
  return std::max(0.0, -at + std::sqrt(at * at + 2 * a * (clearance_m - d_min)));
}

// A scan free to range_max but for beam k and its two neighbours toward `neighbour` (an echo
// two nearby beams do not confirm is dust and ignored).
drivers::RangeScan OneBeamScan(int k, double range_m, Time time, int neighbour = -1) {
  drivers::RangeScan scan = HokuyoScan(time, {});
  for (float& r : scan.ranges_m) r = scan.range_max_m;
  for (int j : {k, k + neighbour, k + 2 * neighbour})
    scan.ranges_m[j] = static_cast<float>(range_m);
  return scan;
}

// Feeds fresh up and down readings far from anything, so the vertical guards do not interfere.
void FeedFreeVertical(CollisionGuard* guard, Time time) {
  guard->AddRange(SonarReading(RangeDirection::kUp, 5.0, time));
  guard->AddRange(SonarReading(RangeDirection::kDown, 5.0, time));
}

TEST(CollisionGuardTest, SectorLayoutFollowsThePaper) {
  CollisionGuard guard{CollisionOptions{}};
  ASSERT_EQ(guard.sectors().size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(guard.sectors()[i].direction_rad, Rad(-112.5 + 45 * i), 1e-12);
  }
  EXPECT_EQ(guard.SectorOfAngle(Rad(-135)), 0);
  EXPECT_EQ(guard.SectorOfAngle(Rad(-90.01)), 0);
  EXPECT_EQ(guard.SectorOfAngle(Rad(-90)), 1);
  EXPECT_EQ(guard.SectorOfAngle(Rad(-0.01)), 2);
  EXPECT_EQ(guard.SectorOfAngle(0.0), 3);
  EXPECT_EQ(guard.SectorOfAngle(Rad(45)), 4);
  EXPECT_EQ(guard.SectorOfAngle(Rad(134.99)), 5);
  EXPECT_EQ(guard.SectorOfAngle(Rad(135)), 5);  // the span's last beam
  EXPECT_EQ(guard.SectorOfAngle(Rad(135.1)), -1);
  EXPECT_EQ(guard.SectorOfAngle(Rad(-135.1)), -1);
  EXPECT_EQ(guard.SectorOfAngle(kPi), -1);
}

TEST(CollisionGuardTest, BeamsGoToTheirSectorIncludingTheBoundaries) {
  // Beam k is at -135 + 0.25 k degrees: 179 is the last of sector 0, 180 (-90°) the first of 1.
  const struct {
    int beam;
    int sector;
  } cases[] = {{0, 0},   {179, 0}, {180, 1}, {359, 1}, {360, 2},
               {539, 2}, {540, 3}, {720, 4}, {900, 5}, {1080, 5}};
  for (const auto& c : cases) {
    CollisionGuard guard{CollisionOptions{}};
    // The confirming neighbour inside the same sector.
    const int neighbour = c.beam % 180 == 0 && c.beam < 1080 ? 1 : -1;
    ASSERT_EQ(guard.AddScan(OneBeamScan(c.beam, 1.0, Step(1), neighbour)), "");
    guard.Update(Step(1));
    for (int i = 0; i < 6; ++i) {
      const double expected = i == c.sector ? 1.0 : 30.0;
      EXPECT_NEAR(guard.sectors()[i].range_m, expected, 1e-6)
          << "beam " << c.beam << " sector " << i;
    }
  }
}

TEST(CollisionGuardTest, AnEchoNoNeighbourConfirmsIsDustAndIgnored) {
  CollisionGuard guard{CollisionOptions{}};
  drivers::RangeScan scan = HokuyoScan(Step(1), {});
  for (float& r : scan.ranges_m) r = 4.0f;
  scan.ranges_m[540] = 0.6f;  // a dust echo straight ahead
  scan.ranges_m[600] = 0.7f;  // two that happen to be side by side
  scan.ranges_m[601] = 0.71f;
  scan.ranges_m[760] = 0.9f;  // and three (55°): a real, thin obstacle
  scan.ranges_m[761] = 0.91f;
  scan.ranges_m[762] = 0.9f;
  ASSERT_EQ(guard.AddScan(scan), "");
  guard.Update(Step(1));
  EXPECT_NEAR(guard.sectors()[3].range_m, 4.0, 1e-6);
  EXPECT_NEAR(guard.sectors()[4].range_m, 0.9, 1e-6);
  EXPECT_EQ(guard.counters().isolated_returns, 3u);
}

TEST(CollisionGuardTest, WallAheadGivesRangeAndHullClearance) {
  CollisionGuard guard{CollisionOptions{}};
  ASSERT_EQ(guard.AddScan(HokuyoScan(Step(1), Room(2.0, 3.0, 3.0, 3.0))), "");
  guard.Update(Step(1));
  // Forward is the boundary between sectors 2 and 3.
  EXPECT_NEAR(guard.sectors()[3].range_m, 2.0, 1e-6);
  EXPECT_NEAR(guard.sectors()[3].clearance_m, 2.0 - kHullX, 1e-6);
  EXPECT_NEAR(guard.sectors()[2].clearance_m, 2.0 - kHullX, 1e-4);
  EXPECT_NEAR(guard.sectors()[0].clearance_m, 3.0 - 0.28, 1e-4);  // the right wall, at -90°
  EXPECT_EQ(guard.MaxLevel(), AlarmLevel::kClear);
}

TEST(CollisionGuardTest, WallAt45DegreesGivesTheBoxDistance) {
  CollisionGuard guard{CollisionOptions{}};
  std::vector<Segment> walls = Room(10, 10, 10, 10);
  walls.push_back(Wall(1.5, Rad(45)));
  ASSERT_EQ(guard.AddScan(HokuyoScan(Step(1), walls)), "");
  guard.Update(Step(1));
  // The hull's corner (at atan(0.28 / 0.345) = 39°) is nearest: 1.5 - (0.345 + 0.28) cos 45°.
  const double box_distance = 1.5 - (0.345 + 0.28) * std::cos(Rad(45));
  EXPECT_NEAR(guard.sectors()[3].clearance_m, box_distance, 0.01);
  EXPECT_GE(guard.sectors()[3].clearance_m, box_distance - 1e-9);
  EXPECT_NEAR(guard.sectors()[4].range_m, 1.5, 1e-6);  // the 45° beam opens sector 4
  EXPECT_NEAR(guard.HullExtentM(Rad(45)), 0.28 / std::sin(Rad(45)), 1e-12);
  EXPECT_NEAR(guard.HullExtentM(0), kHullX, 1e-12);
  EXPECT_NEAR(guard.HullExtentM(Rad(-90)), 0.28, 1e-12);
}

TEST(CollisionGuardTest, InvalidBeamsAreIgnoredAndCounted) {
  CollisionGuard guard{CollisionOptions{}};
  drivers::RangeScan scan = HokuyoScan(Step(1), Room(2.0, 2.0, 2.0, 2.0));
  scan.ranges_m[540] = std::numeric_limits<float>::quiet_NaN();
  scan.ranges_m[541] = std::numeric_limits<float>::infinity();
  scan.ranges_m[542] = 0.05f;  // under range_min: the vehicle itself, not a wall
  scan.ranges_m[543] = 31.0f;  // over range_max
  scan.ranges_m[544] = -1.0f;
  ASSERT_EQ(guard.AddScan(scan), "");
  guard.Update(Step(1));
  EXPECT_EQ(guard.counters().invalid_beams, 5u);
  EXPECT_NEAR(guard.sectors()[3].range_m, 2.0 / std::cos(Rad(1.25)), 1e-5);  // beam 545
}

// A room 1 m (laser range) from the front wall; walls around so that no sector is empty.
std::vector<Segment> HoverRoom() { return Room(1.0, 1.5, 3.0, 1.5); }

TEST(CollisionGuardTest, HoveringOneMetreFromAWallWithNoiseStaysClear) {
  for (const double noise_m : {0.01, 0.02}) {
    CollisionGuard guard{CollisionOptions{}};
    std::mt19937 rng(42);
    int not_clear = 0;
    for (int k = 0; k < 2400; ++k) {  // 60 s at 40 Hz
      ASSERT_EQ(guard.AddScan(HokuyoScan(Step(k), HoverRoom(), noise_m, &rng, k)), "");
      FeedFreeVertical(&guard, Step(k));
      guard.Update(Step(k));
      ASSERT_LE(guard.MaxLevel(), AlarmLevel::kCaution) << "scan " << k << " noise " << noise_m;
      if (guard.MaxLevel() != AlarmLevel::kClear) ++not_clear;
    }
    EXPECT_EQ(not_clear, 0) << "noise " << noise_m;
    EXPECT_TRUE(guard.TakeLevelChanges().empty());
  }
}

// Flies forward at speed_mps from start_m (laser range to the front wall) in a room wide enough
// that the front wall is the nearest object of sectors 2 and 3 (a sector's nearest object masks
// the others: in a corridor the side wall at 45° is), and returns the first scan at which
// sector 3 reaches level, or -1; *true_step gets the first scan whose true TTC is under ttc_s.
int ApproachUntil(AlarmLevel level, double speed_mps, double start_m, double ttc_s, double noise_m,
                  int* true_step) {
  CollisionGuard guard{CollisionOptions{}};
  std::mt19937 rng(5);
  *true_step = -1;
  for (int k = 0; k < 400 && *true_step < 0; ++k) {
    if ((start_m - speed_mps * k * kHokuyoPeriodS - kHullX) / speed_mps < ttc_s) *true_step = k;
  }
  for (int k = 0; k < 400; ++k) {
    const double front_m = start_m - speed_mps * k * kHokuyoPeriodS;
    guard.AddScan(HokuyoScan(Step(k), Room(front_m, 6.0, 6.0, 6.0), noise_m,
                             noise_m > 0 ? &rng : nullptr, k));
    FeedFreeVertical(&guard, Step(k));
    guard.Update(Step(k));
    if (guard.sectors()[3].level >= level) return k;
  }
  return -1;
}

TEST(CollisionGuardTest, ApproachAtOneMetrePerSecondRaisesCautionOnTime) {
  int true_step = -1;
  const int step = ApproachUntil(AlarmLevel::kCaution, 1.0, 7.0, 3.0, 0.0, &true_step);
  ASSERT_GE(true_step, 0);
  // The filter has converged long before (2.7 s of approach): at most two scans late, never early.
  EXPECT_GE(step, true_step);
  EXPECT_LE(step, true_step + 2);
}

TEST(CollisionGuardTest, ApproachRaisesWarningAndDangerOnTime) {
  int true_step = -1;
  int step = ApproachUntil(AlarmLevel::kWarning, 1.0, 7.0, 1.5, 0.0, &true_step);
  ASSERT_GE(true_step, 0);
  EXPECT_GE(step, true_step);
  EXPECT_LE(step, true_step + 2);
  step = ApproachUntil(AlarmLevel::kDanger, 1.0, 7.0, 1.0, 0.0, &true_step);
  EXPECT_GE(step, true_step);
  EXPECT_LE(step, true_step + 2);
}

TEST(CollisionGuardTest, NoisyApproachRaisesCautionWithinAQuarterSecond) {
  int true_step = -1;
  const int step = ApproachUntil(AlarmLevel::kCaution, 1.0, 7.0, 3.0, 0.015, &true_step);
  ASSERT_GE(step, 0);
  // The minimum of noisy beams reads a little short: a scan or two early is expected.
  EXPECT_LE(std::abs(step - true_step), 10) << step << " vs " << true_step;  // 10 scans = 0.25 s
}

TEST(CollisionGuardTest, LevelRisesAreReportedAtOnceAndFallsAfterTheHold) {
  CollisionGuard guard{CollisionOptions{}};
  int k = 0;
  bool saw_caution = false;
  for (; k < 400 && !saw_caution; ++k) {
    guard.AddScan(HokuyoScan(Step(k), Room(8.0 - k * kHokuyoPeriodS, 6.0, 6.0, 6.0)));
    FeedFreeVertical(&guard, Step(k));
    guard.Update(Step(k));
    for (const LevelChange& change : guard.TakeLevelChanges()) {
      EXPECT_GT(change.level, change.previous);
      EXPECT_EQ(change.time, Step(k));
      if (change.guard == 3 && change.level == AlarmLevel::kCaution) saw_caution = true;
    }
    EXPECT_EQ(saw_caution, guard.sectors()[3].level >= AlarmLevel::kCaution);
  }
  ASSERT_TRUE(saw_caution);
  // Stop dead: the level holds alarm_hold_s, then falls without a report.
  const double front_m = 8.0 - (k - 1) * kHokuyoPeriodS;
  int cleared_at = -1;
  for (int i = 0; i < 80; ++i, ++k) {
    guard.AddScan(HokuyoScan(Step(k), Room(front_m, 6.0, 6.0, 6.0)));
    FeedFreeVertical(&guard, Step(k));
    guard.Update(Step(k));
    EXPECT_TRUE(guard.TakeLevelChanges().empty());
    if (cleared_at < 0 && guard.sectors()[3].level == AlarmLevel::kClear) cleared_at = i;
  }
  EXPECT_GE(cleared_at, 19);  // 20 scans = 0.5 s after the last scan at kCaution (i = -1)
}

TEST(CollisionGuardTest, NewNearestObjectGivesNoFalseClosingSpeed) {
  CollisionGuard guard{CollisionOptions{}};
  std::mt19937 rng(9);
  for (int k = 0; k < 400; ++k) {
    std::vector<Segment> walls = Room(3.0, 3.0, 3.0, 3.0);
    // At 5 s a pole appears 1.2 m ahead-left: sector 3's minimum jumps 2.66 -> 0.85 m clearance.
    if (k >= 200)
      AddBox(Eigen::Vector2d(1.2 * std::cos(Rad(20)), 1.2 * std::sin(Rad(20))), 0.1, &walls);
    guard.AddScan(HokuyoScan(Step(k), walls, 0.01, &rng, k));
    FeedFreeVertical(&guard, Step(k));
    guard.Update(Step(k));
    ASSERT_GT(guard.sectors()[3].v_rho_mps, -0.15) << "scan " << k;
    ASSERT_EQ(guard.sectors()[3].level, AlarmLevel::kClear) << "scan " << k;
  }
  EXPECT_LT(guard.sectors()[3].clearance_m, 1.2);
  EXPECT_GE(guard.counters().filter_jumps, 1u);
}

TEST(CollisionGuardTest, ApproachingBoxIsTracked) {
  CollisionGuard guard{CollisionOptions{}};
  std::mt19937 rng(4);
  const Eigen::Vector2d bearing(std::cos(Rad(22.5)), std::sin(Rad(22.5)));
  for (int k = 0; k < 160; ++k) {  // a 0.3 m box at 6 m closing at 1 m/s, 4 s
    std::vector<Segment> walls = Room(10, 10, 10, 10);
    AddBox((6.0 - k * kHokuyoPeriodS) * bearing, 0.3, &walls);
    guard.AddScan(HokuyoScan(Step(k), walls, 0.01, &rng, k));
    FeedFreeVertical(&guard, Step(k));
    guard.Update(Step(k));
  }
  const SectorState& s = guard.sectors()[3];
  EXPECT_NEAR(s.v_rho_mps, -1.0, 0.1);
  EXPECT_NEAR(s.ttc_s, s.clearance_m, 0.15);  // at 1 m/s
  EXPECT_GE(s.level, AlarmLevel::kCaution);
  EXPECT_GT(s.alpha_mps, 0.0);
  EXPECT_EQ(guard.sectors()[0].level, AlarmLevel::kClear);
}

TEST(CollisionGuardTest, RepulsionPointsAwayFromTheWall) {
  CollisionGuard guard{CollisionOptions{}};
  for (int k = 0; k < 160; ++k) {
    guard.AddScan(HokuyoScan(Step(k), Room(6.0 - k * kHokuyoPeriodS, 3.0, 3.0, 3.0)));
    FeedFreeVertical(&guard, Step(k));
    guard.Update(Step(k));
  }
  // Clearance 1.655 m at 1 m/s: TTC 1.65 s, alpha = 0.5 (1 - 1.65 / 3) ~ 0.22 on sectors 2 and 3.
  const Eigen::Vector2d v = guard.RepulsionBody();
  EXPECT_LT(v.x(), -0.2);
  EXPECT_NEAR(v.y(), 0.0, 1e-3);
  const SectorState& s3 = guard.sectors()[3];
  // alpha from the paper's TTC, the filter's (the sector's TTC also counts the wall as an
  // oncoming object: the vehicle's own velocity is not given, the wall moves).
  const double filter_ttc_s = RangeTtcFilter::TimeToCollision(s3.clearance_m, s3.v_rho_mps);
  EXPECT_NEAR(s3.alpha_mps, 0.5 * (1.0 - filter_ttc_s / 3.0), 1e-9);
  EXPECT_NEAR(s3.ttc_s, filter_ttc_s, 0.02);
  EXPECT_NEAR(s3.ttc_s, 6.0 - 159 * kHokuyoPeriodS - kHullX, 0.02);
}

TEST(CollisionGuardTest, RepulsionUsesTheFourthSectorsOwnAlpha) {
  // Only the paper's sector 4 (index 3, centred at 22.5°) sees something closing.
  CollisionGuard guard{CollisionOptions{}};
  const Eigen::Vector2d bearing(std::cos(Rad(22.5)), std::sin(Rad(22.5)));
  for (int k = 0; k < 160; ++k) {
    std::vector<Segment> walls = Room(10, 10, 10, 10);
    AddBox((5.0 - k * kHokuyoPeriodS) * bearing, 0.3, &walls);
    guard.AddScan(HokuyoScan(Step(k), walls));
    FeedFreeVertical(&guard, Step(k));
    guard.Update(Step(k));
  }
  const double alpha_4 = guard.sectors()[3].alpha_mps;
  ASSERT_GT(alpha_4, 0.05);
  EXPECT_EQ(guard.sectors()[0].alpha_mps, 0.0);  // the paper's alpha_1
  const Eigen::Vector2d v = guard.RepulsionBody();
  EXPECT_NEAR(v.x(), -alpha_4 * bearing.x(), 1e-9);
  EXPECT_NEAR(v.y(), -alpha_4 * bearing.y(), 1e-9);
}

// A guard that has seen one noise-free scan of walls at time and fresh free vertical readings.
CollisionGuard GuardSeeing(const std::vector<Segment>& walls, Time time,
                           CollisionOptions options = {}) {
  CollisionGuard guard{options};
  EXPECT_EQ(guard.AddScan(HokuyoScan(time, walls)), "");
  FeedFreeVertical(&guard, time);
  guard.Update(time);
  return guard;
}

TEST(CollisionGuardTest, AnObstacleComingTowardAHoveringVehicleMakesItBackAway) {
  // A wall (the cart's face) comes at 0.5 m/s from 2 m; the vehicle hovers (own velocity 0).
  // The same scans, with the vehicle flying at 0.5 m/s at a static wall, are the second guard's.
  CollisionGuard guard{CollisionOptions{}};
  CollisionGuard flying{CollisionOptions{}};
  const double hull = 0.345;
  Time t{};
  for (int k = 0; k <= 112; ++k) {  // 2.8 s: to 0.6 m of clearance
    t = Seconds(1.0 + 0.025 * k);
    const drivers::RangeScan scan = HokuyoScan(t, Room(hull + 2.0 - 0.5 * 0.025 * k, 8, 8, 8));
    ASSERT_EQ(guard.AddScan(scan), "");
    ASSERT_EQ(flying.AddScan(scan), "");
    FeedFreeVertical(&guard, t);
    FeedFreeVertical(&flying, t);
    guard.Update(t);
    flying.Update(t, Eigen::Vector2d(0.5, 0.0));
  }
  ASSERT_NEAR(guard.sectors()[3].v_rho_mps, -0.5, 0.05);
  // Standing still is not allowed: the limit backs off at what the stopping law leaves less the
  // obstacle's own speed, and may do so into the blind cone.
  const LimitResult r = guard.Limit({0.0, 0.0, 0.0}, t, false);
  // It is kept d_min plus a second of its speed off (obstacle_headway_s): 0.1 m inside that.
  const double expected = ExpectedAllowed(0.6 - 0.5 * 1.0, 0.3) - 0.5;
  EXPECT_NEAR(expected, -0.8, 1e-9);
  EXPECT_NEAR(r.velocity_body_mps.x(), expected, 0.1);
  EXPECT_TRUE(r.limited);
  // The same closing speed made by the vehicle itself flying at 0.5 m/s: a static wall, no
  // back-off asked beyond the stopping law.
  const LimitResult own = flying.Limit({0.0, 0.0, 0.0}, t, false);
  EXPECT_NEAR(own.velocity_body_mps.x(), 0.0, 1e-9);
}

TEST(CollisionGuardTest, TheVehiclesOwnVelocityGivesTheTtcAtOnce) {
  // A wall 3 m ahead of the hull, first scan: the filter knows no closing speed yet, the vehicle's
  // own 1.5 m/s toward it does.
  const double hull = 0.345;
  CollisionGuard guard{CollisionOptions{}};
  ASSERT_EQ(guard.AddScan(HokuyoScan(Step(1), Room(hull + 3.0, 8, 8, 8))), "");
  FeedFreeVertical(&guard, Step(1));
  guard.Update(Step(1), Eigen::Vector2d(1.5, 0));
  EXPECT_NEAR(guard.sectors()[3].ttc_s, 3.0 / 1.5, 0.02);
  EXPECT_EQ(guard.sectors()[3].level, AlarmLevel::kCaution);
  // Flying away from it, or commanded along it, no alarm.
  CollisionGuard away{CollisionOptions{}};
  ASSERT_EQ(away.AddScan(HokuyoScan(Step(1), Room(hull + 3.0, 8, 8, 8))), "");
  FeedFreeVertical(&away, Step(1));
  away.Update(Step(1), Eigen::Vector2d(-0.3, 0), Eigen::Vector2d(0, 1.0));
  EXPECT_EQ(away.sectors()[3].level, AlarmLevel::kClear);
}

TEST(CollisionGuardTest, AllowedSpeedIsTheStoppingFormula) {
  CollisionGuard guard{CollisionOptions{}};
  for (const double c : {0.0, 0.2, 0.49, 0.5, 0.51, 0.8, 1.5, 4.0}) {
    for (const double t : {0.0, 0.3, 0.5}) {
      EXPECT_NEAR(guard.AllowedSpeedMps(c, t), ExpectedAllowed(c, t), 1e-12) << c << " " << t;
    }
  }
  // Stopping from v_allow: v t + v^2 / (2 a) = c - d_min.
  const double v = guard.AllowedSpeedMps(1.3, 0.35);
  EXPECT_NEAR(v * 0.35 + v * v / 3.0, 0.8, 1e-12);
}

TEST(CollisionGuardTest, LimitHeadOnWallFollowsTheFormula) {
  for (const double clearance : {0.3, 0.5, 0.55, 0.8, 1.5, 3.0}) {
    for (const double age_s : {0.0, 0.1}) {
      const Time t = Seconds(1.0);
      CollisionGuard guard = GuardSeeing(Room(clearance + kHullX, 8, 8, 8), t);
      const LimitResult r = guard.Limit({2.0, 0.0, 0.0}, t + Seconds(age_s), false);
      // Inside d_min it backs off, into the blind cone if need be: standing would not help.
      const double expected = std::min(2.0, ExpectedAllowed(clearance, age_s + 0.3));
      // The nearest bins are centred 1.25° off the normal.
      EXPECT_NEAR(r.velocity_body_mps.x(), expected, 2e-3 + 3e-4 * std::abs(expected))
          << "clearance " << clearance << " age " << age_s;
      EXPECT_NEAR(r.velocity_body_mps.y(), 0.0, 2e-3);
      EXPECT_EQ(r.limited, expected < 2.0);
      if (r.limited && clearance >= 0.5) {
        // A bin that sees the wall beside the hull's front face: all have the wall's normal.
        EXPECT_LE(std::abs(guard.BinCenterRad(r.limiting_bin_or_sector)),
                  std::atan2(0.28, clearance + kHullX) + Rad(2.5));
        EXPECT_NE(r.reason.find("clearance"), std::string::npos) << r.reason;
      }
    }
  }
}

TEST(CollisionGuardTest, FlyingAlongACorridorIsNotApproachingItsWalls) {
  // Walls 0.55 m from the hull on both sides, nothing ahead for 8 m; the vehicle flies along the
  // corridor at 1 m/s. The TTC sweeps the hull along the velocity: it passes beside the walls'
  // echoes, no alarm. The limit counts each echo by the hull's distance to it and the normal
  // there (not the bearing from the centre), so the echoes beside the hull do not hold it back;
  // the ones just ahead of its corners, linearised, slow it to about 0.65 m/s this near d_min.
  CollisionGuard guard{CollisionOptions{}};
  Time t{};
  for (int k = 0; k <= 40; ++k) {
    t = Seconds(1.0 + 0.025 * k);
    ASSERT_EQ(guard.AddScan(HokuyoScan(t, Room(8, 0.55 + 0.28, 8, 0.55 + 0.28))), "");
    FeedFreeVertical(&guard, t);
    guard.Update(t, Eigen::Vector2d(1.0, 0.0), Eigen::Vector2d(1.0, 0.0));
  }
  for (const SectorState& s : guard.sectors()) EXPECT_EQ(s.level, AlarmLevel::kClear);
  const LimitResult r = guard.Limit({1.0, 0.0, 0.0}, t, false);
  EXPECT_GT(r.velocity_body_mps.x(), 0.6) << r.reason;
  EXPECT_NEAR(r.velocity_body_mps.y(), 0.0, 1e-3);
  // Slowly it is not held back at all, and nothing backs it off the walls.
  EXPECT_FALSE(guard.Limit({0.5, 0.0, 0.0}, t, false).limited);
}

TEST(CollisionGuardTest, LimitLeavesFreeMotionAlone) {
  const Time t = Seconds(1.0);
  CollisionGuard guard = GuardSeeing(Room(1.345, 8, 8, 8), t);
  const LimitResult away = guard.Limit({0.0, -1.0, 0.3}, t, false);
  EXPECT_FALSE(away.limited);
  EXPECT_EQ(away.velocity_body_mps, Eigen::Vector3d(0.0, -1.0, 0.3));
  EXPECT_EQ(away.reason, "");
  EXPECT_EQ(away.limiting_bin_or_sector, kNoGuard);
}

TEST(CollisionGuardTest, LimitKeepsTheTangentialComponentAlongAnObliqueWall) {
  const Time t = Seconds(1.0);
  std::vector<Segment> walls = Room(8, 8, 8, 8);
  walls.push_back(Wall(1.5, Rad(45)));  // box distance 1.058 m
  CollisionGuard guard = GuardSeeing(walls, t);
  const Eigen::Vector2d n(std::cos(Rad(45)), std::sin(Rad(45)));
  const Eigen::Vector2d tangent(n.y(), -n.x());
  // Along the wall: untouched.
  const LimitResult along = guard.Limit({0.5 * tangent.x(), 0.5 * tangent.y(), 0.0}, t, false);
  EXPECT_FALSE(along.limited);
  // Into it as well: the normal part is limited, most of the tangential part kept (the echoes
  // off the hull's corner, a little farther, take a quarter of it: every echo is a point the hull
  // must be able to stop short of, which is conservative along a wall).
  const Eigen::Vector2d command = 0.5 * tangent + 1.5 * n;
  const LimitResult r = guard.Limit({command.x(), command.y(), 0.0}, t, false);
  ASSERT_TRUE(r.limited);
  const Eigen::Vector2d out = r.velocity_body_mps.head<2>();
  const double box_distance = 1.5 - (0.345 + 0.28) * std::cos(Rad(45));
  EXPECT_LE(out.dot(n), ExpectedAllowed(box_distance, 0.3) + 0.05);
  EXPECT_GE(out.dot(n), 0.8 * ExpectedAllowed(box_distance, 0.3));
  EXPECT_GE(out.dot(tangent), 0.7 * 0.5);
  EXPECT_LE(out.dot(tangent), 0.5 + 1e-9);
}

TEST(CollisionGuardTest, LimitInACornerBlocksBothWalls) {
  const Time t = Seconds(1.0);
  // Front and left walls at d_min + 2 cm of the hull.
  CollisionGuard guard = GuardSeeing(Room(0.52 + kHullX, 0.52 + 0.28, 8, 8), t);
  const double allowed = ExpectedAllowed(0.52, 0.3);
  const LimitResult r = guard.Limit({1.0, 1.0, 0.0}, t, false);
  EXPECT_TRUE(r.limited);
  EXPECT_LE(r.velocity_body_mps.x(), allowed + 2e-3);
  EXPECT_LE(r.velocity_body_mps.y(), allowed + 2e-3);
  // Sliding out along the front wall at 0.3 m/s is untouched; at 1 m/s the bins seeing the wall
  // obliquely slow it (the per-bin model is conservative along a wall near d_min).
  EXPECT_FALSE(guard.Limit({0.0, -0.3, 0.0}, t, false).limited);
  const LimitResult out = guard.Limit({0.3, -1.0, 0.0}, t, false);
  EXPECT_LE(out.velocity_body_mps.x(), allowed + 2e-3);
  EXPECT_LT(out.velocity_body_mps.y(), -0.7);
}

TEST(CollisionGuardTest, LimitBacksOffInsideDMin) {
  const Time t = Seconds(1.0);
  // The left wall 0.3 m from the hull: backs off to the right, which the laser sees.
  CollisionGuard guard = GuardSeeing(Room(8, 0.3 + 0.28, 8, 8), t);
  const LimitResult r = guard.Limit({0.0, 0.0, 0.0}, t, false);
  EXPECT_TRUE(r.limited);
  EXPECT_NEAR(r.velocity_body_mps.y(), -0.2, 2e-3);  // gain 1/s times 0.2 m
  EXPECT_NEAR(r.velocity_body_mps.x(), 0.0, 2e-3);
  // Much closer, the retreat speed is capped.
  CollisionGuard closer = GuardSeeing(Room(8, 0.05 + 0.28, 8, 8), t);
  const LimitResult capped = closer.Limit({0.0, 0.5, 0.0}, t, false);
  EXPECT_NEAR(capped.velocity_body_mps.norm(), 0.3, 1e-9);
  // Away from the wall, and back from the echoes off the front corner (those off the rear one
  // are in the blind cone).
  EXPECT_LT(capped.velocity_body_mps.y(), -0.2);
  EXPECT_LE(capped.velocity_body_mps.x(), 0.0);
  // From the front wall the retreat is backward, into the blind cone: only when allowed there.
  CollisionOptions blind_ok;
  blind_ok.blind_max_speed_mps = 0.3;
  CollisionGuard front = GuardSeeing(Room(0.3 + kHullX, 8, 8, 8), t, blind_ok);
  EXPECT_NEAR(front.Limit({0.5, 0.0, 0.0}, t, false).velocity_body_mps.x(), -0.2, 2e-3);
}

TEST(CollisionGuardTest, BoxedInBetweenWallsInsideDMinHolds) {
  const Time t = Seconds(1.0);
  // A passage 0.6 m wider than the hull: both side walls inside d_min.
  CollisionGuard guard = GuardSeeing(Room(8, 0.3 + 0.28, 8, 0.3 + 0.28), t);
  const LimitResult r = guard.Limit({0.3, 0.5, 0.0}, t, false);
  EXPECT_TRUE(r.limited);
  // No retreat satisfies both sides, and the bins seeing the walls obliquely (inside d_min too)
  // block forward: the vehicle holds.
  EXPECT_NEAR(r.velocity_body_mps.y(), 0.0, 1e-3);
  EXPECT_NEAR(r.velocity_body_mps.x(), 0.0, 1e-3);
  EXPECT_NE(r.reason.find("opposite sides"), std::string::npos) << r.reason;
}

TEST(CollisionGuardTest, StaleScanBlocksEveryDirection) {
  const Time t = Seconds(1.0);
  CollisionGuard guard = GuardSeeing(Room(8, 8, 8, 8), t);
  EXPECT_FALSE(guard.Limit({0.5, 0.5, 0.0}, t + Seconds(0.49), true).limited);
  const LimitResult r = guard.Limit({0.5, 0.5, 0.0}, t + Seconds(0.5), true);
  EXPECT_TRUE(r.limited);
  EXPECT_NEAR(r.velocity_body_mps.head<2>().norm(), 0.0, 1e-9);
  EXPECT_NE(r.reason.find("no laser data"), std::string::npos) << r.reason;
  // Before any scan too.
  CollisionGuard fresh{CollisionOptions{}};
  EXPECT_NEAR(fresh.Limit({0.5, 0.0, 0.0}, t, true).velocity_body_mps.norm(), 0.0, 1e-9);
}

TEST(CollisionGuardTest, SectorWithoutReturnsGoesStaleAndIsBlocked) {
  CollisionGuard guard{CollisionOptions{}};
  for (int k = 0; k <= 30; ++k) {  // 0.75 s with sector 0 (-135..-90°) returning nothing
    drivers::RangeScan scan = HokuyoScan(Step(k), Room(3, 3, 3, 3));
    for (int b = 0; b < 180; ++b) scan.ranges_m[b] = std::numeric_limits<float>::quiet_NaN();
    guard.AddScan(scan);
    FeedFreeVertical(&guard, Step(k));
    guard.Update(Step(k));
  }
  EXPECT_TRUE(guard.sectors()[0].stale);
  EXPECT_EQ(guard.sectors()[0].level, AlarmLevel::kWarning);
  EXPECT_FALSE(guard.sectors()[1].stale);
  const Eigen::Vector2d into(std::cos(Rad(-112.5)), std::sin(Rad(-112.5)));
  const LimitResult r = guard.Limit({into.x(), into.y(), 0.0}, Step(30), false);
  EXPECT_NEAR(r.velocity_body_mps.norm(), 0.0, 1e-9);
  // Sideways to the right (sector 1) is still allowed.
  EXPECT_FALSE(guard.Limit({0.0, -0.5, 0.0}, Step(30), false).limited);
}

TEST(CollisionGuardTest, BlindConeBehindIsBlocked) {
  const Time t = Seconds(1.0);
  CollisionGuard guard = GuardSeeing(Room(8, 8, 8, 8), t);
  const LimitResult back = guard.Limit({-1.0, 0.0, 0.0}, t, false);
  EXPECT_TRUE(back.limited);
  EXPECT_NEAR(back.velocity_body_mps.norm(), 0.0, 1e-9);
  EXPECT_NE(back.reason.find("blind"), std::string::npos) << back.reason;
  EXPECT_NEAR(guard.Limit({-0.87, 0.5, 0.0}, t, false).velocity_body_mps.norm(), 0.0, 1e-9);
  // Sideways and just inside the laser's field are not affected by the cone.
  EXPECT_FALSE(guard.Limit({0.0, 1.0, 0.0}, t, false).limited);
  EXPECT_FALSE(guard.Limit({std::cos(Rad(134)), std::sin(Rad(134)), 0.0}, t, false).limited);

  CollisionOptions slow;
  slow.blind_max_speed_mps = 0.2;
  CollisionGuard slow_guard = GuardSeeing(Room(8, 8, 8, 8), t, slow);
  const LimitResult r = slow_guard.Limit({-1.0, 0.0, 0.0}, t, false);
  EXPECT_NEAR(r.velocity_body_mps.x(), -0.2, 1e-9);
}

TEST(CollisionGuardTest, CeilingAndFloorLimitTheVerticalSpeed) {
  const Time t = Seconds(1.0);
  CollisionGuard guard{CollisionOptions{}};
  guard.AddScan(HokuyoScan(t, Room(8, 8, 8, 8)));
  // Sensors at the hull's faces (offset 0.10 = half height): clearance is the range.
  guard.AddRange(SonarReading(RangeDirection::kUp, 0.9, t));
  guard.AddRange(SonarReading(RangeDirection::kDown, 0.3, t));
  guard.Update(t);
  EXPECT_NEAR(guard.up().clearance_m, 0.9, 1e-6);
  EXPECT_NEAR(guard.down().clearance_m, 0.3, 1e-6);
  EXPECT_EQ(guard.down().level, AlarmLevel::kDanger);

  LimitResult r = guard.Limit({0.0, 0.0, 2.0}, t, false);
  EXPECT_NEAR(r.velocity_body_mps.z(), ExpectedAllowed(0.9, 0.3), 1e-6);
  EXPECT_EQ(r.limiting_bin_or_sector, kUpGuard);
  EXPECT_NE(r.reason.find("ceiling"), std::string::npos) << r.reason;
  // 0.3 m over the floor, inside d_min: pushed up unless landing.
  r = guard.Limit({0.0, 0.0, -0.5}, t, false);
  EXPECT_NEAR(r.velocity_body_mps.z(), 0.2, 1e-6);
  EXPECT_EQ(r.limiting_bin_or_sector, kDownGuard);
  r = guard.Limit({0.0, 0.0, -0.5}, t, true);
  EXPECT_NEAR(r.velocity_body_mps.z(), -0.5, 1e-12);
  EXPECT_FALSE(r.limited);
}

TEST(CollisionGuardTest, StaleVerticalGuardBlocksItsDirection) {
  const Time t = Seconds(1.0);
  CollisionGuard guard{CollisionOptions{}};
  guard.AddScan(HokuyoScan(t, Room(8, 8, 8, 8)));
  guard.AddRange(SonarReading(RangeDirection::kDown, 2.0, t));
  guard.Update(t);
  // No up reading ever: climbing blocked; descending allowed.
  EXPECT_NEAR(guard.Limit({0.0, 0.0, 0.5}, t, false).velocity_body_mps.z(), 0.0, 1e-12);
  EXPECT_NEAR(guard.Limit({0.0, 0.0, -0.5}, t, false).velocity_body_mps.z(), -0.5, 1e-12);
  // 0.6 s later the floor sensor is stale too: descending blocked, unless landing.
  const Time later = t + Seconds(0.6);
  const LimitResult r = guard.Limit({0.0, 0.0, -0.5}, later, false);
  EXPECT_NEAR(r.velocity_body_mps.z(), 0.0, 1e-12);
  EXPECT_NE(r.reason.find("stale"), std::string::npos) << r.reason;
  EXPECT_NEAR(guard.Limit({0.0, 0.0, -0.5}, later, true).velocity_body_mps.z(), -0.5, 1e-12);
}

TEST(CollisionGuardTest, HoldRequiredWithoutValidScans) {
  CollisionGuard guard{CollisionOptions{}};
  EXPECT_FALSE(guard.HoldRequired(Seconds(100)));  // no Update yet: no reference
  guard.Update(Seconds(10));
  EXPECT_FALSE(guard.HoldRequired(Seconds(14.9)));
  EXPECT_TRUE(guard.HoldRequired(Seconds(15.0)));

  guard.AddScan(HokuyoScan(Seconds(16), Room(3, 3, 3, 3)));
  EXPECT_FALSE(guard.HoldRequired(Seconds(16)));
  // NaN-only scans keep coming: they are not valid scans.
  for (int k = 1; k <= 240; ++k) {
    const std::string error = guard.AddScan(HokuyoScan(Seconds(16) + Step(k), {}));
    ASSERT_NE(error.find("no valid beam"), std::string::npos) << error;
    guard.Update(Seconds(16) + Step(k));
    EXPECT_EQ(guard.HoldRequired(Seconds(16) + Step(k)), k * kHokuyoPeriodS >= 5.0) << k;
  }
  EXPECT_EQ(guard.counters().empty_scans, 240u);
  EXPECT_EQ(guard.counters().invalid_beams, 240u * 1081u);
  for (const SectorState& s : guard.sectors()) {
    EXPECT_TRUE(s.stale);
    EXPECT_GE(s.level, AlarmLevel::kWarning);
  }
}

TEST(CollisionGuardTest, BadScansAreRefusedAndCounted) {
  CollisionGuard guard{CollisionOptions{}};
  ASSERT_EQ(guard.AddScan(HokuyoScan(Seconds(1), Room(2, 2, 2, 2))), "");
  guard.Update(Seconds(1));
  const double range_before = guard.sectors()[3].range_m;

  drivers::RangeScan short_scan = HokuyoScan(Seconds(2), Room(1, 1, 1, 1));
  short_scan.ranges_m.pop_back();
  EXPECT_NE(guard.AddScan(short_scan).find("1080 beams, expected 1081"), std::string::npos);
  EXPECT_NE(guard.AddScan(HokuyoScan(Seconds(0.5), Room(1, 1, 1, 1))).find("not after"),
            std::string::npos);
  EXPECT_NE(guard.AddScan(HokuyoScan(Seconds(1), Room(1, 1, 1, 1))).find("not after"),
            std::string::npos);
  drivers::RangeScan bad = HokuyoScan(Seconds(2), Room(1, 1, 1, 1));
  bad.angle_increment_rad = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(guard.AddScan(bad).find("bad geometry"), std::string::npos);
  bad = HokuyoScan(Seconds(2), Room(1, 1, 1, 1));
  bad.angle_increment_rad = 0.01f;  // 1081 beams would wrap 1.7 turns
  EXPECT_NE(guard.AddScan(bad).find("bad geometry"), std::string::npos);
  bad = HokuyoScan(Seconds(2), Room(1, 1, 1, 1));
  bad.range_max_m = 0.0f;
  EXPECT_NE(guard.AddScan(bad).find("bad range limits"), std::string::npos);
  bad.ranges_m.clear();
  EXPECT_NE(guard.AddScan(bad).find("0 beams"), std::string::npos);
  EXPECT_EQ(guard.counters().rejected_scans, 7u);
  EXPECT_EQ(guard.counters().scans, 1u);
  EXPECT_NE(guard.counters().last_error.find("refused"), std::string::npos);
  guard.Update(Seconds(2));
  EXPECT_DOUBLE_EQ(guard.sectors()[3].range_m, range_before);
}

TEST(CollisionGuardTest, BadRangeReadingsAreRefusedAndCounted) {
  CollisionGuard guard{CollisionOptions{}};
  EXPECT_EQ(guard.AddRange(SonarReading(RangeDirection::kUp, 1.0, Seconds(2))), "");
  EXPECT_NE(guard.AddRange(SonarReading(RangeDirection::kUp, 1.0, Seconds(1))).find("not after"),
            std::string::npos);
  drivers::RangeReading empty = SonarReading(RangeDirection::kDown, 1.0, Seconds(3));
  empty.ranges_m.clear();
  EXPECT_NE(guard.AddRange(empty).find("0 segments"), std::string::npos);
  EXPECT_NE(guard.AddRange(SonarReading(RangeDirection::kDown, std::nan(""), Seconds(3)))
                .find("no valid segment"),
            std::string::npos);
  EXPECT_EQ(guard.counters().rejected_readings, 2u);
  EXPECT_EQ(guard.counters().empty_readings, 1u);
  EXPECT_EQ(guard.counters().invalid_segments, 1u);
  // A Leddar's sixteen segments: the nearest valid one counts.
  drivers::RangeReading leddar = SonarReading(RangeDirection::kDown, 2.0, Seconds(4));
  leddar.ranges_m.assign(16, 2.0f);
  leddar.ranges_m[3] = 1.2f;
  leddar.ranges_m[4] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(guard.AddRange(leddar), "");
  guard.Update(Seconds(4));
  EXPECT_NEAR(guard.down().range_m, 1.2, 1e-6);
}

TEST(CollisionGuardTest, NonFiniteCommandGivesZero) {
  const Time t = Seconds(1.0);
  CollisionGuard guard = GuardSeeing(Room(8, 8, 8, 8), t);
  const LimitResult r = guard.Limit({std::nan(""), 0.0, 0.0}, t, false);
  EXPECT_TRUE(r.limited);
  EXPECT_EQ(r.velocity_body_mps, Eigen::Vector3d::Zero());
}

}  // namespace
}  // namespace kestrel::agent::safety
