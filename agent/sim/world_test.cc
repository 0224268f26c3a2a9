#include "agent/sim/world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "shared/testing/test_files.h"

namespace kestrel::agent::sim {
namespace {

using Eigen::Vector3d;
using kestrel::testing::SourcePath;
using kestrel::testing::WriteTempFile;

World Load(const std::string& text) {
  World w;
  const std::string e = LoadWorld(WriteTempFile(text), &w);
  EXPECT_EQ(e, "");
  return w;
}

World LoadShipped(const std::string& name) {
  World w;
  EXPECT_EQ(LoadWorld(SourcePath("resources/worlds/" + name + ".yaml"), &w), "");
  return w;
}

std::string Error(const std::string& text) {
  World w;
  return LoadWorld(WriteTempFile(text), &w);
}

double Range(const World& w, const Vector3d& o, const Vector3d& d, double max = 100) {
  const auto h = w.CastRay(o, d.normalized(), max);
  return h ? h->distance_m : NAN;
}

const char* kBoxRoom =
    "world:\n"
    "  shell: {size_m: [10, 8, 3]}\n"
    "  solids:\n"
    "    - {name: pillar, type: cylinder, center_m: [7, 4], radius_m: 0.5, z_range_m: [0, 2]}\n"
    "    - {name: crate, type: box, min_m: [2, 5, 0], max_m: [3, 6, 1]}\n"
    "    - {name: ball, type: sphere, center_m: [5, 1, 1.5], radius_m: 0.25}\n"
    "  start: {position_m: [2, 2, 1], yaw_deg: 0}\n";

TEST(WorldTest, RaysMeetTheBoxWallsAtTheirAnalyticDistance) {
  const World w = Load(kBoxRoom);
  const Vector3d o(2, 2, 1);
  EXPECT_NEAR(Range(w, o, {-1, 0, 0}), 2.0, 1e-9);
  EXPECT_NEAR(Range(w, o, {0, -1, 0}), 2.0, 1e-9);
  EXPECT_NEAR(Range(w, o, {0, 0, 1}), 2.0, 1e-9);
  EXPECT_NEAR(Range(w, o, {0, 0, -1}), 1.0, 1e-9);
  // Diagonally to the x_min wall: 2 / cos(30°).
  EXPECT_NEAR(Range(w, o, {-std::cos(M_PI / 6), std::sin(M_PI / 6), 0}), 2.0 / std::cos(M_PI / 6),
              1e-9);
  // Across the room to x_max, passing below nothing: 8 m.
  EXPECT_NEAR(Range(w, {2, 1, 2.5}, {1, 0, 0}), 8.0, 1e-9);
  const auto h = w.CastRay(o, Vector3d(-1, 0, 0), 100);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->normal_world.x(), 1.0, 1e-12);
  EXPECT_EQ(h->what, "x_min");
  EXPECT_FALSE(w.CastRay(o, Vector3d(-1, 0, 0), 1.5)) << "beyond max range: no hit";
}

TEST(WorldTest, RaysMeetCylindersBoxesAndSpheresAtTheirAnalyticDistance) {
  const World w = Load(kBoxRoom);
  // Toward the pillar's axis from (2, 4): its surface is at x = 6.5.
  EXPECT_NEAR(Range(w, {2, 4, 1}, {1, 0, 0}), 4.5, 1e-9);
  // Off-axis by 0.3 m: chord entry at x = 7 - sqrt(0.25 - 0.09) = 6.6.
  EXPECT_NEAR(Range(w, {2, 4.3, 1}, {1, 0, 0}), 4.6, 1e-9);
  // Above the pillar's top (2 m) the ray goes on to the wall.
  EXPECT_NEAR(Range(w, {2, 4, 2.5}, {1, 0, 0}), 8.0, 1e-9);
  // Down onto the pillar's cap.
  EXPECT_NEAR(Range(w, {7, 4, 2.8}, {0, 0, -1}), 0.8, 1e-9);
  // The crate's face at x = 2 seen from x = 1.
  EXPECT_NEAR(Range(w, {1, 5.5, 0.5}, {1, 0, 0}), 1.0, 1e-9);
  // The sphere from (2, 1, 1.5): its surface at x = 4.75.
  EXPECT_NEAR(Range(w, {2, 1, 1.5}, {1, 0, 0}), 2.75, 1e-9);
  const auto h = w.CastRay({2, 4.3, 1}, Vector3d(1, 0, 0), 100);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->what, "pillar");
  EXPECT_NEAR(h->normal_world.norm(), 1.0, 1e-9);
  EXPECT_LT(h->normal_world.x(), 0);
}

// A grid-accelerated cast must agree with testing every solid: random rays in a cluttered world.
TEST(WorldTest, GridAgreesWithTheShellAndEverySolid) {
  World w = LoadShipped("multifloor");
  w.moving_obstacles.clear();  // brute force below knows only static solids
  w.Finalize();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(0.3, 19.7), uy(0.3, 11.7), uz(0.3, 6.0), ud(-1, 1);
  int compared = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vector3d o(ux(rng), uy(rng), uz(rng));
    if (w.Nearest(o, 0).distance_m <= 0.01) continue;
    const Vector3d d = Vector3d(ud(rng), ud(rng), ud(rng)).normalized();
    const auto got = w.CastRay(o, d, 100);
    // Brute force: the shell, then every solid by its own test through a one-solid world.
    double expect = 1e9;
    World shell_only;
    shell_only.shell = w.shell;
    shell_only.Finalize();
    if (auto h = shell_only.CastRay(o, d, 100)) expect = h->distance_m;
    for (const Solid& s : w.solids) {
      World one;
      one.shell = w.shell;
      one.solids = {s};
      one.Finalize();
      if (auto h = one.CastRay(o, d, 100)) expect = std::min(expect, h->distance_m);
    }
    ASSERT_TRUE(got);
    EXPECT_NEAR(got->distance_m, expect, 1e-9) << "ray " << i;
    ++compared;
  }
  EXPECT_GT(compared, 2000);
}

// The camera's shared-work grid cast gives what casting every ray gives, up to interpolation
// inside blocks on one surface.
TEST(WorldTest, GridCastMatchesCastingEveryRay) {
  const World w = LoadShipped("boiler");
  const int columns = 320, rows = 240;
  std::vector<SurfaceHit> fast(columns * rows), exact(columns * rows);
  std::vector<uint8_t> fast_mask(columns * rows), exact_mask(columns * rows);
  // Looking at the y_min wall from 1.5 m, across a corrosion target and a tube-row edge.
  const Vector3d origin(2.2, 1.5, 6.1), corner(-0.5, -1, 0.35);
  const Vector3d step_column(1.0 / columns, 0, 0), step_row(0, 0, -0.7 / rows);
  w.CastGrid(origin, corner, step_column, step_row, columns, rows, 30, fast.data(),
             fast_mask.data(), 0);
  w.RayCaster::CastGrid(origin, corner, step_column, step_row, columns, rows, 30, exact.data(),
                        exact_mask.data(), 0);
  int mask_differs = 0, within_1mm = 0, targets_differ = 0;
  double worst = 0;
  for (int i = 0; i < columns * rows; ++i) {
    if (fast_mask[i] != exact_mask[i]) ++mask_differs;
    if (!fast_mask[i] || !exact_mask[i]) continue;
    const double e = std::abs(fast[i].distance_m - exact[i].distance_m);
    worst = std::max(worst, e);
    if (e < 1e-3) ++within_1mm;
    if (fast[i].target_id != exact[i].target_id) ++targets_differ;
  }
  EXPECT_EQ(mask_differs, 0);
  EXPECT_GT(within_1mm, columns * rows * 97 / 100);
  EXPECT_LT(worst, 0.03) << "at most a tube's radius, at its silhouette";
  EXPECT_LT(targets_differ, columns * rows / 1000);
}

TEST(WorldTest, TubesAreCylindersAtTheirPitch) {
  const World w = LoadShipped("boiler");
  ASSERT_TRUE(w.shell.lining);
  const double r = 0.03, pitch = 0.075;
  // Toward the y_min wall, straight at the axis of tube k (x = pitch/2 + k pitch): the crest at y =
  // r.
  const double x_axis = pitch / 2 + 40 * pitch;
  EXPECT_NEAR(Range(w, {x_axis, 3, 12}, {0, -1, 0}), 3 - r, 1e-9);
  // Between two tubes the ray reaches the fin at the wall plane.
  EXPECT_NEAR(Range(w, {x_axis + pitch / 2, 3, 12}, {0, -1, 0}), 3.0, 1e-9);
  // 20 mm off a tube's axis: the circle's chord, y = sqrt(r² - 0.02²).
  EXPECT_NEAR(Range(w, {x_axis + 0.02, 3, 12}, {0, -1, 0}), 3 - std::sqrt(r * r - 0.02 * 0.02),
              1e-9);
  const auto h = w.CastRay({x_axis + 0.02, 3, 12}, Vector3d(0, -1, 0), 30);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->material, Material::kTube);
  EXPECT_NEAR(h->normal_world.x(), 0.02 / r, 1e-9);  // the cylinder's normal, not the wall's
  // Sweeping along the wall, the range ripples between crest and fin with the tube pitch.
  int crests = 0;
  bool on_tube = false;
  for (int i = 0; i < 750; ++i) {
    const double x = 2.025 + i * 0.001;  // from a fin
    const double range = Range(w, {x, 3, 12}, {0, -1, 0});
    EXPECT_GE(range, 3 - r - 1e-9);
    EXPECT_LE(range, 3 + 1e-9);
    const bool now = range < 3 - 1e-6;
    if (now && !on_tube) ++crests;
    on_tube = now;
  }
  EXPECT_EQ(crests, 10);  // 0.75 m / 0.075 m
}

TEST(WorldTest, HopperFunnelsDownToItsEntrance) {
  const World w = LoadShipped("boiler");
  ASSERT_TRUE(w.shell.hopper);
  // Straight down through the entrance's centre there is nothing: the ray leaves the chamber.
  EXPECT_FALSE(w.CastRay({3.8, 5.5, 4.0}, Vector3d(0, 0, -1), 30));
  // Down at x = 1.0 (beside the scaffolding) onto the x_min panel: z = h (1 - x / ex0), ex0 = 3.48.
  const double z_panel = 4.5 * (1 - 1.0 / 3.48);
  EXPECT_NEAR(Range(w, {1.0, 2.0, 4.4}, {0, 0, -1}), 4.4 - z_panel, 1e-9);
  const auto h = w.CastRay({1.0, 2.0, 4.4}, Vector3d(0, 0, -1), 30);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->what, "hopper");
}

TEST(WorldTest, BurnerOpeningsAreRecessesWithoutTubes) {
  const World w = LoadShipped("boiler");
  // burner_x_min_11 at y = 2.5, z = 7.0, 0.7 m square, 0.8 m deep: straight in, the back at x =
  // -0.8.
  EXPECT_NEAR(Range(w, {2.0, 2.5, 7.0}, {-1, 0, 0}), 2.8, 1e-9);
  const auto h = w.CastRay({2.0, 2.5, 7.0}, Vector3d(-1, 0, 0), 30);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->what, "burner_x_min_11");
  // Just beside it, tubes again.
  EXPECT_LT(Range(w, {2.0, 3.5, 7.0}, {-1, 0, 0}), 2.0);
}

TEST(WorldTest, TargetsSitOnTheirWallAndColourIt) {
  const World w = LoadShipped("boiler");
  ASSERT_EQ(w.targets.size(), 8u);
  const Target& t = w.targets[0];  // corrosion_south_low on y_min at x = 2, z = 6
  EXPECT_EQ(t.name, "corrosion_south_low");
  EXPECT_NEAR(t.center_world.y(), 0.03, 1e-12);
  const auto on = w.CastRay({2.0, 2.0, 6.0}, Vector3d(0, -1, 0), 30);
  ASSERT_TRUE(on);
  EXPECT_EQ(on->target_id, 0);
  EXPECT_EQ(on->material, Material::kTarget);
  EXPECT_GT(on->albedo_rgb.x(), on->albedo_rgb.z() * 2) << "rust is red-brown";
  const auto off = w.CastRay({3.0, 2.0, 6.0}, Vector3d(0, -1, 0), 30);
  ASSERT_TRUE(off);
  EXPECT_EQ(off->target_id, -1);
  // A bulge stands out of the wall: the range to it is shorter than to the tubes' crests.
  const Target& b = w.targets[2];  // bulge_north on y_max at x = 5.5, z = 9
  EXPECT_EQ(b.kind, TargetKind::kBulge);
  const auto bulge = w.CastRay({5.5, 9.0, 9.0}, Vector3d(0, 1, 0), 30);
  ASSERT_TRUE(bulge);
  EXPECT_EQ(bulge->target_id, 2);
  EXPECT_LT(bulge->distance_m, 11.0 - 9.0 - 0.03 - 0.02);
}

TEST(WorldTest, NearestGivesSignedDistanceAndTheWayOut) {
  const World w = Load(kBoxRoom);
  Proximity p = w.Nearest({1.0, 3.0, 1.5}, 0);
  EXPECT_NEAR(p.distance_m, 1.0, 1e-12);
  EXPECT_EQ(p.what, "x_min");
  EXPECT_NEAR(p.away_world.x(), 1.0, 1e-12);
  p = w.Nearest({6.2, 4.0, 1.0}, 0);  // 0.3 m from the pillar's surface
  EXPECT_NEAR(p.distance_m, 0.3, 1e-12);
  EXPECT_EQ(p.what, "pillar");
  EXPECT_NEAR(p.away_world.x(), -1.0, 1e-12);
  p = w.Nearest({2.5, 5.5, 0.9}, 0);  // inside the crate, 0.1 m below its top
  EXPECT_NEAR(p.distance_m, -0.1, 1e-12);
  EXPECT_NEAR(p.away_world.z(), 1.0, 1e-12);
  // Tubes stand 30 mm out of the boiler's walls.
  const World b = LoadShipped("boiler");
  EXPECT_NEAR(b.Nearest({1.0, 5.5, 12.0}, 0).distance_m, 0.97, 1e-12);
}

TEST(WorldTest, MovingObstaclesFollowTheirPath) {
  const World w = LoadShipped("multifloor");
  ASSERT_EQ(w.moving_obstacles.size(), 1u);
  const MovingObstacle& cart = w.moving_obstacles[0];
  EXPECT_NEAR(cart.CenterAt(0).x(), 3.0, 1e-12);
  EXPECT_NEAR(cart.CenterAt(10).x(), 7.0, 1e-12);   // 0.4 m/s
  EXPECT_NEAR(cart.CenterAt(35).x(), 17.0, 1e-12);  // the far end
  EXPECT_NEAR(cart.CenterAt(45).x(), 13.0, 1e-12);  // and back
  // The laser's view moves with it: from the corridor's west end the cart's near face is at x = c -
  // 0.4.
  for (const double t : {0.0, 10.0, 20.0}) {
    const WorldView view = w.At(t);
    const auto h = view.CastRay({1.0, 6.0, 0.5}, Vector3d(1, 0, 0), 30);
    ASSERT_TRUE(h);
    EXPECT_EQ(h->what, "corridor_cart");
    EXPECT_NEAR(h->distance_m, cart.CenterAt(t).x() - 0.4 - 1.0, 1e-9);
  }
  EXPECT_EQ(w.Nearest({cart.CenterAt(20).x() - 0.6, 6.0, 0.5}, 20).what, "corridor_cart");
}

TEST(WorldTest, ShippedWorldsLoad) {
  for (const char* name : {"boiler", "multifloor", "room"}) {
    World w;
    EXPECT_EQ(LoadWorld(SourcePath(std::string("resources/worlds/") + name + ".yaml"), &w), "")
        << name;
    EXPECT_EQ(w.name, name);
  }
  const World b = LoadShipped("boiler");
  EXPECT_DOUBLE_EQ(b.shell.size_m.x(), 7.6);
  EXPECT_DOUBLE_EQ(b.shell.size_m.y(), 11.0);
  EXPECT_DOUBLE_EQ(b.shell.size_m.z(), 21.0);
  EXPECT_EQ(b.openings.size(), 24u);
  EXPECT_TRUE(b.start.landed);
  EXPECT_GT(b.airflow.gust_strength_n, 0);
}

TEST(WorldTest, UnknownKeyNamesTheLineAndTheAllowedKeys) {
  const std::string e = Error(
      "world:\n  shell: {size_m: [5, 5, 3]}\n  start: {position_m: [1, 1, 1], yaw_deg: 0}\n  "
      "lights: 3\n");
  EXPECT_NE(e.find(":4: unknown key 'lights' in world; allowed:"), std::string::npos) << e;
}

TEST(WorldTest, NegativeSizesAreErrorsNamingTheLine) {
  std::string e =
      Error("world:\n  shell: {size_m: [-5, 5, 3]}\n  start: {position_m: [1, 1, 1]}\n");
  EXPECT_NE(e.find(":2: world.shell.size_m: every size must be positive"), std::string::npos) << e;
  e = Error(
      "world:\n  shell: {size_m: [5, 5, 3]}\n  solids:\n"
      "    - {name: bad, type: box, min_m: [2, 2, 0], max_m: [1, 3, 1]}\n"
      "  start: {position_m: [4, 4, 1]}\n");
  EXPECT_NE(e.find(":4: world.solids[0]: max_m must exceed min_m"), std::string::npos) << e;
  e = Error(
      "world:\n  shell: {size_m: [5, 5, 3]}\n  solids:\n"
      "    - {name: post, type: cylinder, center_m: [2, 2], radius_m: -0.1, z_range_m: [0, 1]}\n"
      "  start: {position_m: [4, 4, 1]}\n");
  EXPECT_NE(e.find(":4: world.solids[0].radius_m must be positive"), std::string::npos) << e;
}

TEST(WorldTest, SolidsOverlappingTheStartPoseAreErrors) {
  // The start inside a solid.
  std::string e = Error(
      "world:\n  shell: {size_m: [5, 5, 3]}\n  solids:\n"
      "    - {name: crate, type: box, min_m: [0.5, 0.5, 0], max_m: [1.5, 1.5, 2]}\n"
      "  start:\n    position_m: [1, 1, 1]\n");
  EXPECT_NE(e.find(":6: world.start.position_m lies inside 'crate'"), std::string::npos) << e;
  // Too close for the vehicle's hull.
  e = Error(
      "world:\n  shell: {size_m: [5, 5, 3]}\n  solids:\n"
      "    - {name: post, type: cylinder, center_m: [1.2, 1], radius_m: 0.05, z_range_m: [0, 3]}\n"
      "  start: {position_m: [1, 1, 1]}\n");
  EXPECT_NE(e.find(":5: world.start.position_m leaves the vehicle"), std::string::npos) << e;
  EXPECT_NE(e.find("'post'"), std::string::npos) << e;
  // Landed in mid-air.
  e = Error(
      "world:\n  shell: {size_m: [5, 5, 3]}\n  start: {position_m: [2, 2, 2], landed: true}\n");
  EXPECT_NE(e.find("no surface within 0.5 m below"), std::string::npos) << e;
}

TEST(WorldTest, MalformedValuesAreErrorsNotCrashes) {
  EXPECT_NE(Error("world:\n  shell: {size_m: [5, 5]}\n  start: {position_m: [1, 1, 1]}\n")
                .find(":2: world.shell.size_m must be a list of 3 numbers"),
            std::string::npos);
  EXPECT_NE(
      Error("world:\n  shell: {size_m: [5, 5, 3]}\n  targets:\n    - {id: 1, kind: dent, wall: "
            "x_min, center_m: [1, 1], size_m: [1, 1]}\n  start: {position_m: [2, 2, 1]}\n")
          .find(":4: world.targets[0].kind = 'dent' is not one of"),
      std::string::npos);
  EXPECT_NE(Error("world:\n  shell: {size_m: [5, 5, 3], lining: {tube_diameter_m: 0.08, "
                  "tube_pitch_m: 0.07}}\n  start: {position_m: [2, 2, 1]}\n")
                .find("tube_pitch_m must exceed tube_diameter_m"),
            std::string::npos);
  EXPECT_NE(Error("world: [1, 2").find(":1"), std::string::npos);
  EXPECT_NE(Error("").find("top-level 'world' map"), std::string::npos);
  World w;
  EXPECT_NE(LoadWorld("/nonexistent/world.yaml", &w).find("cannot read"), std::string::npos);
}

}  // namespace
}  // namespace kestrel::agent::sim
