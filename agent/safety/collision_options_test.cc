#include "agent/safety/collision_options.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "agent/safety/collision_guard.h"

namespace kestrel::agent::safety {
namespace {

TEST(CollisionOptionsTest, DefaultsAreValid) { EXPECT_EQ(ValidateCollisionOptions({}), ""); }

TEST(CollisionOptionsTest, SaysWhatIsWrong) {
  CollisionOptions o;
  o.sectors = 0;
  EXPECT_EQ(ValidateCollisionOptions(o), "collision.sectors must be 1..32, got 0");
  o = CollisionOptions();
  o.span_deg = 400;
  EXPECT_EQ(ValidateCollisionOptions(o), "collision.span_deg must be 1..360, got 400");
  o = CollisionOptions();
  o.limiter_bin_deg = 7;
  EXPECT_EQ(ValidateCollisionOptions(o), "collision.limiter_bin_deg must divide 360, got 7");
  o = CollisionOptions();
  o.warning_ttc_s = 4;
  EXPECT_EQ(ValidateCollisionOptions(o), "collision.warning_ttc_s must be 1..3, got 4");
  o = CollisionOptions();
  o.filter.measurement_noise_m = 0;
  EXPECT_EQ(ValidateCollisionOptions(o), "collision.filter.measurement_noise_m must be > 0, got 0");
  o = CollisionOptions();
  o.braking_decel_mps2 = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ValidateCollisionOptions(o), "collision.braking_decel_mps2 must be > 0, got nan");
  o = CollisionOptions();
  o.warning_clearance_m = 0.3;
  EXPECT_EQ(ValidateCollisionOptions(o),
            "collision.warning_clearance_m must be 0.5..1e+06, got 0.3");
  o = CollisionOptions();
  o.expected_beams = -1;
  EXPECT_EQ(ValidateCollisionOptions(o), "collision.expected_beams must be 0..100000, got -1");
}

TEST(CollisionOptionsTest, GuardThrowsOnInvalidOptions) {
  CollisionOptions o;
  o.hull_half_size_m.y() = -0.28;
  try {
    CollisionGuard guard(o);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "collision.hull_half_size_m.y must be 0..10, got -0.28");
  }
}

}  // namespace
}  // namespace kestrel::agent::safety
