#pragma once
// The shipped minimal-simulation room, loaded for the sim tests.

#include <gtest/gtest.h>

#include "agent/sim/world.h"
#include "shared/testing/test_files.h"

namespace kestrel::agent::sim {

// Loads resources/worlds/room.yaml for a vehicle of radius 0.35 m; a load error fails the test.
inline World LoadShippedRoom() {
  World w;
  EXPECT_EQ(LoadWorld(kestrel::testing::SourcePath("resources/worlds/room.yaml"), 0.35, &w), "");
  return w;
}

}  // namespace kestrel::agent::sim
