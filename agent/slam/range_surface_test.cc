#include "agent/slam/range_surface.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <vector>

namespace kestrel::agent::slam {
namespace {

constexpr double kDeg = M_PI / 180;

Eigen::Matrix3d Attitude(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// A plane n . p = d, seen from the side its normal points to.
struct Plane {
  Eigen::Vector3d normal;
  double d;
};

double NearestHit(const Eigen::Vector3d& sensor, const Eigen::Vector3d& ray,
                  const std::vector<Plane>& planes) {
  double nearest = std::numeric_limits<double>::quiet_NaN();
  for (const Plane& p : planes) {
    const double denom = p.normal.dot(ray);
    if (denom >= 0) continue;  // seen from behind or edge-on
    const double t = (p.d - p.normal.dot(sensor)) / denom;
    if (t > 0 && !(t >= nearest)) nearest = t;
  }
  return nearest;
}

// A Leddar M16 at sensor (world) with attitude world_R_body over planes: each segment (2.8° across
// by 7.5° along) reads its nearest return, sampled densely, without noise.
drivers::RangeReading Leddar(drivers::RangeDirection direction, const Eigen::Vector3d& sensor,
                             const Eigen::Matrix3d& world_R_body,
                             const std::vector<Plane>& planes) {
  drivers::RangeReading r;
  r.direction = direction;
  r.range_min_m = 0;
  r.range_max_m = 50;
  r.segment_width_rad = static_cast<float>(2.8 * kDeg);
  r.segment_height_rad = static_cast<float>(7.5 * kDeg);
  const double sign = direction == drivers::RangeDirection::kDown ? -1 : 1;
  constexpr int kSamples = 41;
  for (int i = 0; i < 16; ++i) {
    double nearest = std::numeric_limits<double>::quiet_NaN();
    for (int a = 0; a < kSamples; ++a) {
      const double across = (i - 8 + a / (kSamples - 1.0)) * r.segment_width_rad;
      for (int b = 0; b < kSamples; ++b) {
        const double along = (b / (kSamples - 1.0) - 0.5) * r.segment_height_rad;
        const Eigen::Vector3d ray =
            world_R_body * Eigen::Vector3d(std::tan(along), std::tan(across), sign).normalized();
        const double t = NearestHit(sensor, ray, planes);
        if (!(t >= nearest)) nearest = t;
      }
    }
    r.ranges_m.push_back(static_cast<float>(nearest));
  }
  return r;
}

const Plane kFloor{Eigen::Vector3d::UnitZ(), 0.0};       // z = 0, seen from above
const Plane kCeiling{-Eigen::Vector3d::UnitZ(), -21.0};  // z = 21, seen from below
// Ground rising toward +x at slope_rad through z = 0 at x = 0 (the hopper's side).
Plane Slope(double slope_rad) {
  return {Eigen::Vector3d(-std::sin(slope_rad), 0, std::cos(slope_rad)), 0.0};
}

TEST(MeasureSurfaceTest, SonarIsTiltCompensated) {
  drivers::RangeReading r;
  r.range_min_m = 0.2f;
  r.range_max_m = 7.6f;
  r.segment_width_rad = 0.5f;
  r.ranges_m = {2.0f};
  const RangeSurfaceOptions o;
  // Tilted less than the beam's half-width, the nearest return is straight below; beyond, along
  // the beam's edge nearest the vertical.
  std::optional<SurfaceMeasurement> m = MeasureSurface(r, Attitude(0.1, -0.2, 1.0), o);
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->vertical_m, 2.0, 1e-6);
  ASSERT_EQ(m->points.size(), 1u);
  EXPECT_NEAR(m->points[0].offset_xy_m.norm(), 0, 1e-6);
  m = MeasureSurface(r, Attitude(0.4, 0, 0), o);
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->vertical_m, 2.0 * std::cos(0.4 - 0.25), 1e-6);
  r.ranges_m = {NAN};
  EXPECT_FALSE(MeasureSurface(r, Attitude(0, 0, 0), o).has_value());
  r.ranges_m = {9.0f};  // beyond range_max_m
  EXPECT_FALSE(MeasureSurface(r, Attitude(0, 0, 0), o).has_value());
  r.ranges_m = {2.0f};
  EXPECT_FALSE(MeasureSurface(r, Attitude(NAN, 0, 0), o).has_value());
}

TEST(MeasureSurfaceTest, LeddarOverFlatGroundAtAnyAttitude) {
  const RangeSurfaceOptions o;
  for (const auto dir : {drivers::RangeDirection::kDown, drivers::RangeDirection::kUp}) {
    const Eigen::Vector3d sensor(0, 0, dir == drivers::RangeDirection::kDown ? 1.7 : 19.3);
    for (const double roll : {0.0, 0.15, -0.25}) {
      for (const double yaw : {0.0, 2.0}) {
        const Eigen::Matrix3d att = Attitude(roll, 0.1, yaw);
        drivers::RangeReading r = Leddar(dir, sensor, att, {kFloor, kCeiling});
        std::optional<SurfaceMeasurement> m = MeasureSurface(r, att, o);
        ASSERT_TRUE(m.has_value());
        EXPECT_NEAR(m->vertical_m, 1.7, 1e-4) << "roll " << roll;
        EXPECT_EQ(m->segments_valid, 16);
        EXPECT_EQ(m->segments_outliers, 0);
        // No return in a few segments and a cable seen by two: both are left out.
        r.ranges_m[0] = r.ranges_m[5] = r.ranges_m[15] = NAN;
        r.ranges_m[8] = r.ranges_m[9] = 0.4f;
        m = MeasureSurface(r, att, o);
        ASSERT_TRUE(m.has_value());
        EXPECT_NEAR(m->vertical_m, 1.7, 1e-4);
        EXPECT_EQ(m->segments_valid, 13);
        EXPECT_EQ(m->segments_outliers, 2);
      }
    }
  }
  drivers::RangeReading none =
      Leddar(drivers::RangeDirection::kDown, Eigen::Vector3d(0, 0, 1), Attitude(0, 0, 0), {});
  EXPECT_FALSE(MeasureSurface(none, Attitude(0, 0, 0), o).has_value());
}

TEST(MeasureSurfaceTest, OuterSegmentsOnAWallDoNotPullTheCeilingDown) {
  // The boiler from the platform: the up fan spans the chamber's x, its outer segments hit the
  // wall 1.5 m away long before the ceiling 16 m up (the median of all segments would be the
  // wall's).
  const Eigen::Matrix3d att = Attitude(0.02, -0.01, M_PI / 2);  // body y = world -x
  const Eigen::Vector3d sensor(0, 0, 5.0);
  const drivers::RangeReading r = Leddar(drivers::RangeDirection::kUp, sensor, att,
                                         {kCeiling, {Eigen::Vector3d::UnitX(), -1.5}});
  int wall_hits = 0;
  for (float range : r.ranges_m) wall_hits += range < 15.0f;
  ASSERT_GE(wall_hits, 4);
  const std::optional<SurfaceMeasurement> m = MeasureSurface(r, att, RangeSurfaceOptions());
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->vertical_m, 16.0, 1e-4);
  EXPECT_EQ(m->segments_outliers, wall_hits);
}

TEST(MeasureSurfaceTest, AWallIsNoSurfaceButAHopperSideIs) {
  const RangeSurfaceOptions o;
  // Only a vertical wall in view (every segment on it): no floor there.
  const Eigen::Matrix3d rolled = Attitude(-50 * kDeg, 0, 0);  // the fan leans toward -y
  drivers::RangeReading wall = Leddar(drivers::RangeDirection::kDown, Eigen::Vector3d(0, 0, 30),
                                      rolled, {{Eigen::Vector3d::UnitY(), -1.0}});
  EXPECT_FALSE(MeasureSurface(wall, rolled, o).has_value());
  // A 50° side across the fan: a surface, about at the distance straight below (each segment's
  // nearest return lies up the slope, so not exactly).
  const Eigen::Matrix3d across = Attitude(0, 0, -M_PI / 2);  // body y = world +x
  const drivers::RangeReading side = Leddar(drivers::RangeDirection::kDown,
                                            Eigen::Vector3d(0, 0, 2.0), across, {Slope(50 * kDeg)});
  const std::optional<SurfaceMeasurement> m = MeasureSurface(side, across, o);
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->vertical_m, 2.0, 0.1);
  EXPECT_EQ(m->segments_outliers, 0);
}

TEST(LevelJudgeTest, TheFanAloneShowsASlopeAcrossIt) {
  const RangeSurfaceOptions o;
  const Eigen::Matrix3d across = Attitude(0, 0, -M_PI / 2);
  const drivers::RangeReading side = Leddar(drivers::RangeDirection::kDown,
                                            Eigen::Vector3d(0, 0, 2.0), across, {Slope(50 * kDeg)});
  const std::optional<SurfaceMeasurement> m = MeasureSurface(side, across, o);
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->across_slope_rad, 50 * kDeg, 3 * kDeg);
  LevelJudge judge(o);
  EXPECT_EQ(
      judge.Add(drivers::RangeDirection::kDown, Seconds(1.0), Eigen::Vector2d::Zero(), 2.0, *m),
      SurfaceVerdict::kSlopedAcrossFan);

  const drivers::RangeReading ground =
      Leddar(drivers::RangeDirection::kDown, Eigen::Vector3d(0, 0, 2.0), across, {kFloor});
  const std::optional<SurfaceMeasurement> flat = MeasureSurface(ground, across, o);
  ASSERT_TRUE(flat.has_value());
  EXPECT_NEAR(flat->across_slope_rad, 0, 1e-4);
  LevelJudge level(o);
  EXPECT_EQ(
      level.Add(drivers::RangeDirection::kDown, Seconds(1.0), Eigen::Vector2d::Zero(), 2.0, *flat),
      SurfaceVerdict::kLevel);
}

// Flies along x at speed_mps for duration_s over floor (below) and, when ceiling is set, under it,
// feeding both Leddars to a judge with an inertial altitude that drifts at drift_mps; returns the
// last verdict of each.
struct Verdicts {
  SurfaceVerdict down = SurfaceVerdict::kLevel, up = SurfaceVerdict::kLevel;
  double down_slope_rad = 0;
};
Verdicts FlyAlongX(const Plane& floor, const Plane* ceiling, double speed_mps, double duration_s,
                   double drift_mps, Time start = Time{}, LevelJudge* judge = nullptr) {
  const RangeSurfaceOptions o;
  LevelJudge own(o);
  if (!judge) judge = &own;
  const Eigen::Matrix3d att = Attitude(0, 0, 0);  // the fans lie along y
  const double z = 4.0;
  Verdicts v;
  for (int i = 0; i * 0.02 <= duration_s; ++i) {  // 50 Hz
    const double t = 0.02 * i;
    const Time now = start + Seconds(t);
    const Eigen::Vector3d sensor(speed_mps * t, 0, z);
    const double inertial_z = z + drift_mps * t;
    const std::optional<SurfaceMeasurement> d =
        MeasureSurface(Leddar(drivers::RangeDirection::kDown, sensor, att, {floor}), att, o);
    EXPECT_TRUE(d.has_value());
    if (!d) return v;
    v.down = judge->Add(drivers::RangeDirection::kDown, now, sensor.head<2>(), inertial_z, *d);
    v.down_slope_rad = judge->slope_rad(drivers::RangeDirection::kDown);
    if (ceiling) {
      const std::optional<SurfaceMeasurement> u =
          MeasureSurface(Leddar(drivers::RangeDirection::kUp, sensor, att, {*ceiling}), att, o);
      EXPECT_TRUE(u.has_value());
      if (!u) return v;
      v.up = judge->Add(drivers::RangeDirection::kUp, now, sensor.head<2>(), inertial_z, *u);
    }
  }
  return v;
}

TEST(LevelJudgeTest, FlyingAlongASlopeTheFanCannotSeeShowsIt) {
  // The fan lies along y, the hopper side rises along x: no reading sees the slope, the flight
  // along x does, within 10 cm.
  Verdicts v = FlyAlongX(Slope(50 * kDeg), nullptr, 0.5, 0.2, 0);
  EXPECT_EQ(v.down, SurfaceVerdict::kSloped);
  EXPECT_NEAR(v.down_slope_rad, 50 * kDeg, 3 * kDeg);
  v = FlyAlongX(kFloor, nullptr, 0.5, 0.2, 0);
  EXPECT_EQ(v.down, SurfaceVerdict::kLevel);
  EXPECT_NEAR(v.down_slope_rad, 0, 1e-3);
  // A slope flown over is forgotten once it leaves the window.
  const RangeSurfaceOptions o;
  LevelJudge judge(o);
  ASSERT_EQ(FlyAlongX(Slope(50 * kDeg), nullptr, 0.5, 0.5, 0, Time{}, &judge).down,
            SurfaceVerdict::kSloped);
  EXPECT_EQ(FlyAlongX(kFloor, nullptr, 0.5, 0.2, 0, Seconds(0.5 + o.slope_window_s), &judge).down,
            SurfaceVerdict::kLevel);
}

TEST(LevelJudgeTest, TheClearanceTellsWhichSurfaceSlopesDespiteADriftingAltitude) {
  // At 10 cm/s, an inertial altitude drifting 4 cm/s makes every surface look 22° steep; the
  // clearance between floor and ceiling does not drift.
  Verdicts v = FlyAlongX(kFloor, &kCeiling, 0.1, 2.0, 0.04);
  EXPECT_EQ(v.down, SurfaceVerdict::kLevel);
  EXPECT_EQ(v.up, SurfaceVerdict::kLevel);
  EXPECT_GT(v.down_slope_rad, 15 * kDeg) << "the drift alone would have failed the floor";
  // Over the hopper under the boiler's flat top, the hopper is the one that slopes.
  v = FlyAlongX(Slope(50 * kDeg), &kCeiling, 0.5, 0.5, 0.05);
  EXPECT_EQ(v.down, SurfaceVerdict::kSloped);
  EXPECT_EQ(v.up, SurfaceVerdict::kLevel);
  // Under a roof that slopes too (20° down toward +x through z = 12), neither is a level: the
  // less steep one is no level for being less steep.
  const double s = 20 * kDeg;
  const Plane roof{Eigen::Vector3d(-std::sin(s), 0, -std::cos(s)), -12 * std::cos(s)};
  v = FlyAlongX(Slope(40 * kDeg), &roof, 0.5, 0.5, 0.02);
  EXPECT_EQ(v.down, SurfaceVerdict::kSloped);
  EXPECT_EQ(v.up, SurfaceVerdict::kSloped);
}

TEST(RangeSurfaceOptionsTest, ParsesAndNamesBadKeys) {
  {
    config::YamlChecker checker("loc.yaml");
    RangeSurfaceOptions o;
    EXPECT_TRUE(ParseRangeSurfaceOptions(YAML::Load("{max_level_slope_deg: 5, min_inliers: 4}"),
                                         &checker, &o));
    EXPECT_DOUBLE_EQ(o.max_level_slope_deg, 5);
    EXPECT_EQ(o.min_inliers, 4);
  }
  {
    config::YamlChecker checker("loc.yaml");
    RangeSurfaceOptions o;
    EXPECT_FALSE(ParseRangeSurfaceOptions(YAML::Load("{max_level_slop_deg: 5}"), &checker, &o));
    EXPECT_NE(checker.errors().find("max_level_slop_deg"), std::string::npos) << checker.errors();
  }
  {
    config::YamlChecker checker("loc.yaml");
    RangeSurfaceOptions o;
    EXPECT_FALSE(ParseRangeSurfaceOptions(YAML::Load("{slope_window_s: -1}"), &checker, &o));
  }
}

}  // namespace
}  // namespace kestrel::agent::slam
