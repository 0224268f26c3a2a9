#include "shared/protocol/replay_window.h"

#include <gtest/gtest.h>

#include <limits>

namespace kestrel::protocol {
namespace {

// Checks and, when fresh, accepts: what the link does with every authentic datagram.
bool Receive(ReplayWindow& w, uint64_t sequence) {
  if (!w.Check(sequence)) return false;
  w.Accept(sequence);
  return true;
}

TEST(ReplayWindowTest, AcceptsInOrderOnce) {
  ReplayWindow w;
  for (uint64_t s = 1; s <= 1000; ++s) {
    ASSERT_TRUE(Receive(w, s)) << s;
    ASSERT_FALSE(Receive(w, s)) << s;
  }
  EXPECT_EQ(w.highest(), 1000u);
}

TEST(ReplayWindowTest, CheckDoesNotRecord) {
  ReplayWindow w;
  EXPECT_TRUE(w.Check(5));
  EXPECT_TRUE(w.Check(5));
  EXPECT_EQ(w.highest(), 0u);
  w.Accept(5);
  EXPECT_FALSE(w.Check(5));
}

TEST(ReplayWindowTest, RejectsSequenceZero) {
  ReplayWindow w;
  EXPECT_FALSE(w.Check(0));
  ASSERT_TRUE(Receive(w, 10));
  EXPECT_FALSE(w.Check(0));
}

TEST(ReplayWindowTest, AcceptsOutOfOrderWithinTheWindow) {
  ReplayWindow w;
  ASSERT_TRUE(Receive(w, 300));
  // Ages 1..255 are inside the 256-entry window, newest first and then in a scrambled order.
  for (uint64_t s = 299; s >= 200; --s) ASSERT_TRUE(Receive(w, s)) << s;
  for (uint64_t s = 45; s < 200; s += 2) ASSERT_TRUE(Receive(w, s)) << s;
  for (uint64_t s = 46; s < 200; s += 2) ASSERT_TRUE(Receive(w, s)) << s;
  for (uint64_t s = 45; s <= 300; ++s) EXPECT_FALSE(Receive(w, s)) << "duplicate " << s;
  EXPECT_EQ(w.highest(), 300u);
}

TEST(ReplayWindowTest, RejectsTooOld) {
  ReplayWindow w;
  ASSERT_TRUE(Receive(w, 300));
  EXPECT_TRUE(w.Check(300 - 255));   // age 255: the oldest the window holds
  EXPECT_FALSE(w.Check(300 - 256));  // age 256: beyond it, even though never seen
  EXPECT_FALSE(w.Check(1));
}

TEST(ReplayWindowTest, SlidesForwardKeepingHistory) {
  ReplayWindow w;
  ASSERT_TRUE(Receive(w, 10));
  ASSERT_TRUE(Receive(w, 10 + 255));  // 10 is now the oldest entry and still marked
  EXPECT_FALSE(w.Check(10));
  EXPECT_TRUE(w.Check(11));
  ASSERT_TRUE(Receive(w, 10 + 256));  // 10 falls out of the window: too old, not fresh
  EXPECT_FALSE(w.Check(10));
  EXPECT_TRUE(w.Check(11));
  EXPECT_FALSE(w.Check(10 + 255));
}

TEST(ReplayWindowTest, HandlesBigJumps) {
  ReplayWindow w;
  ASSERT_TRUE(Receive(w, 1));
  ASSERT_TRUE(Receive(w, 1000000));
  EXPECT_FALSE(w.Check(1));         // far too old now
  EXPECT_TRUE(Receive(w, 999999));  // skipped, inside the window
  EXPECT_FALSE(Receive(w, 1000000));
  const uint64_t top = std::numeric_limits<uint64_t>::max();
  ASSERT_TRUE(Receive(w, top - 1));
  EXPECT_FALSE(w.Check(1000000));
  EXPECT_FALSE(w.Check(top - 1));
  EXPECT_TRUE(Receive(w, top - 2));
  EXPECT_TRUE(Receive(w, top));
  EXPECT_FALSE(Receive(w, top));
  EXPECT_EQ(w.highest(), top);
}

TEST(ReplayWindowTest, JumpShorterThanTheWindowKeepsMarks) {
  ReplayWindow w;
  for (uint64_t s = 1; s <= 100; ++s) ASSERT_TRUE(Receive(w, s));
  ASSERT_TRUE(Receive(w, 200));
  for (uint64_t s = 1; s <= 100; ++s) EXPECT_FALSE(w.Check(s)) << s;
  for (uint64_t s = 101; s < 200; ++s) EXPECT_TRUE(w.Check(s)) << s;
}

}  // namespace
}  // namespace kestrel::protocol
