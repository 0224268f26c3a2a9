#include "agent/sim/world.h"

#include <gtest/gtest.h>

#include <cmath>

#include "shared/testing/test_files.h"

namespace kestrel::agent::sim {
namespace {

using kestrel::testing::WriteTempFile;

std::string ShippedRoom() { return kestrel::testing::SourcePath("resources/worlds/room.yaml"); }

TEST(WorldTest, ShippedRoomLoads) {
  World w;
  ASSERT_EQ(LoadWorld(ShippedRoom(), 0.35, &w), "");
  EXPECT_EQ(w.name, "room");
  EXPECT_DOUBLE_EQ(w.room_size_m.x(), 10.0);
  EXPECT_DOUBLE_EQ(w.room_size_m.y(), 8.0);
  EXPECT_EQ(w.obstacles.size(), 1u);
  EXPECT_EQ(w.segments.size(), 8u);  // four walls, four pillar faces
  EXPECT_NEAR(w.Clearance({2, 2}), 2.0, 1e-12);
}

TEST(WorldTest, RaysHitTheNearestFace) {
  World w;
  ASSERT_EQ(LoadWorld(ShippedRoom(), 0.35, &w), "");
  EXPECT_NEAR(*w.CastRay({2, 2}, 0), 8.0, 1e-9);
  EXPECT_NEAR(*w.CastRay({2, 2}, M_PI / 2), 6.0, 1e-9);
  EXPECT_NEAR(*w.CastRay({2, 2}, M_PI), 2.0, 1e-9);
  // Toward the pillar (7, 5.5), 0.6 m wide: its near face is at x = 6.7.
  EXPECT_NEAR(*w.CastRay({2, 5.5}, 0), 4.7, 1e-9);
}

TEST(WorldTest, UnknownKeyNamesLineAndAllowedKeys) {
  World w;
  const std::string e = LoadWorld(
      WriteTempFile("world:\n  room: {size_x_m: 5, size_y_m: 5, height_m: 3}\n  start: {position_m: [1, 1, 1], yaw_deg: 0}\n  lights: 3\n"),
      0.35, &w);
  EXPECT_NE(e.find(":4: unknown key 'lights' in world; allowed:"), std::string::npos) << e;
}

TEST(WorldTest, NegativeSizeIsAnError) {
  World w;
  const std::string e = LoadWorld(
      WriteTempFile("world:\n  room: {size_x_m: -5, size_y_m: 5, height_m: 3}\n  start: {position_m: [1, 1, 1], yaw_deg: 0}\n"),
      0.35, &w);
  EXPECT_NE(e.find("size_x_m must be positive"), std::string::npos) << e;
}

TEST(WorldTest, StartInsideOrTouchingASolidIsAnError) {
  World w;
  const std::string inside = LoadWorld(
      WriteTempFile("world:\n  room: {size_x_m: 5, size_y_m: 5, height_m: 3}\n  obstacles:\n    - {center_m: [2, 2], size_m: [1, 1]}\n"
                "  start: {position_m: [2, 2, 1], yaw_deg: 0}\n"),
      0.35, &w);
  EXPECT_NE(inside.find(":5: world.start.position_m is inside a solid"), std::string::npos) << inside;
  const std::string touching = LoadWorld(
      WriteTempFile("world:\n  room: {size_x_m: 5, size_y_m: 5, height_m: 3}\n  start: {position_m: [0.2, 2, 1], yaw_deg: 0}\n"),
      0.35, &w);
  EXPECT_NE(touching.find("overlapping wall"), std::string::npos) << touching;
}

TEST(WorldTest, WrongShapesAndNonFiniteNumbersAreErrorsNotCrashes) {
  World w;
  const std::string shape = LoadWorld(
      WriteTempFile("world:\n  name: [a, b]\n  room: {size_x_m: 5, size_y_m: 5, height_m: 3}\n  start: {position_m: [1, 1, 1], yaw_deg: 0}\n"),
      0.35, &w);
  EXPECT_NE(shape.find(":2: "), std::string::npos) << shape;
  const std::string nan = LoadWorld(
      WriteTempFile("world:\n  room: {size_x_m: 5, size_y_m: 5, height_m: 3}\n  start: {position_m: [.nan, 1, 1], yaw_deg: 0}\n"),
      0.35, &w);
  EXPECT_NE(nan.find("position_m must be a list of 3 numbers"), std::string::npos) << nan;
}

TEST(WorldTest, MissingFileAndBadYamlAreErrors) {
  World w;
  EXPECT_NE(LoadWorld("/nonexistent/world.yaml", 0.35, &w), "");
  EXPECT_NE(LoadWorld(WriteTempFile("world: [unclosed\n"), 0.35, &w), "");
  EXPECT_NE(LoadWorld(WriteTempFile("world:\n  room: {size_x_m: five, size_y_m: 5, height_m: 3}\n  start: {position_m: [1, 1, 1], yaw_deg: 0}\n"), 0.35, &w)
                .find("size_x_m must be a number"),
            std::string::npos);
}

}  // namespace
}  // namespace kestrel::agent::sim
