#include "shared/protocol/fragmenter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

namespace kestrel::protocol {
namespace {

using Bytes = std::vector<uint8_t>;
using std::chrono::milliseconds;

constexpr size_t kFragmentPayload = 1168;  // a 1200-byte datagram minus the 32-byte overhead
constexpr size_t kChunk = kFragmentPayload - Fragment::kHeaderBytes;

// An encoded message of `size` bytes starting with message id `id`.
Bytes MakeObject(size_t size, uint16_t id = 4, uint32_t seed = 1) {
  Bytes b(size);
  std::mt19937 rng(seed);
  for (auto& x : b) x = static_cast<uint8_t>(rng());
  b[0] = static_cast<uint8_t>(id);
  b[1] = static_cast<uint8_t>(id >> 8);
  return b;
}

Fragment Parse(const Bytes& payload) {
  auto f = ParseFragment(payload.data(), payload.size());
  EXPECT_TRUE(f.has_value());
  return f.value_or(Fragment{});
}

// Raw fragment payload with arbitrary header fields and data_bytes bytes of data.
Bytes RawFragment(uint32_t object_id, uint16_t message_id, uint16_t index, uint16_t count,
                  uint32_t total, size_t data_bytes) {
  Bytes out;
  ByteWriter w(&out);
  w(kFragmentId);
  w(object_id);
  w(message_id);
  w(index);
  w(count);
  w(total);
  out.resize(out.size() + data_bytes, 0xAB);
  return out;
}

// Splits, checks every fragment, feeds them (in the given order) and returns the completions.
std::vector<Bytes> FeedAll(Reassembler& r, const std::vector<Bytes>& fragments, Time now = Time{}) {
  std::vector<Bytes> done;
  for (const Bytes& payload : fragments) {
    bool inconsistent = true;
    auto whole = r.Add(Parse(payload), now, &inconsistent);
    EXPECT_FALSE(inconsistent);
    if (whole) done.push_back(std::move(*whole));
  }
  return done;
}

void ExpectSplitAndReassemble(size_t size, size_t expected_fragments) {
  SCOPED_TRACE("size " + std::to_string(size));
  const Bytes object = MakeObject(size);
  const auto fragments = SplitIntoFragments(object, 7, kFragmentPayload);
  ASSERT_EQ(fragments.size(), expected_fragments);
  size_t data_bytes = 0;
  for (size_t i = 0; i < fragments.size(); ++i) {
    ASSERT_LE(fragments[i].size(), kFragmentPayload);
    const Fragment f = Parse(fragments[i]);
    EXPECT_EQ(f.object_id, 7u);
    EXPECT_EQ(f.message_id, 4u);
    EXPECT_EQ(f.index, i);
    EXPECT_EQ(f.count, fragments.size());
    EXPECT_EQ(f.total_bytes, size);
    data_bytes += f.data.size();
  }
  EXPECT_EQ(data_bytes, size);
  Reassembler r(ReassemblyOptions{});
  const auto done = FeedAll(r, fragments);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_TRUE(done[0] == object);
  EXPECT_EQ(r.stats().completed, 1u);
  EXPECT_EQ(r.buffered_bytes(), 0u);
}

TEST(FragmenterTest, TwoBytes) { ExpectSplitAndReassemble(2, 1); }

TEST(FragmenterTest, ExactlyOneFragment) {
  ExpectSplitAndReassemble(kChunk, 1);
  ExpectSplitAndReassemble(kChunk + 1, 2);
}

TEST(FragmenterTest, OneMebibyte) {
  ExpectSplitAndReassemble(1 << 20, ((1 << 20) + kChunk - 1) / kChunk);
}

TEST(FragmenterTest, MaximumObject) {
  ExpectSplitAndReassemble(kMaxObjectBytes, (kMaxObjectBytes + kChunk - 1) / kChunk);
}

TEST(FragmenterTest, RefusesWhatItCannotSplit) {
  EXPECT_TRUE(SplitIntoFragments(MakeObject(kMaxObjectBytes + 1), 1, kFragmentPayload).empty());
  EXPECT_TRUE(SplitIntoFragments(Bytes{4}, 1, kFragmentPayload).empty());  // no message id
  EXPECT_TRUE(SplitIntoFragments(MakeObject(100), 1, Fragment::kHeaderBytes).empty());
  // More than 65535 fragments do not fit the u16 count.
  EXPECT_TRUE(SplitIntoFragments(MakeObject(70000), 1, Fragment::kHeaderBytes + 1).empty());
}

TEST(FragmenterTest, SpreadsDataEvenly) {
  // Every fragment but the last carries the same amount, so the receiver can place any of them.
  const auto fragments = SplitIntoFragments(MakeObject(3 * kChunk + 10), 1, kFragmentPayload);
  ASSERT_EQ(fragments.size(), 4u);
  const size_t first = Parse(fragments[0]).data.size();
  for (size_t i = 1; i + 1 < fragments.size(); ++i)
    EXPECT_EQ(Parse(fragments[i]).data.size(), first);
  EXPECT_LE(Parse(fragments.back()).data.size(), first);
}

TEST(ReassemblerTest, OutOfOrderAndDuplicatedFragments) {
  const Bytes object = MakeObject(50000);
  auto fragments = SplitIntoFragments(object, 3, kFragmentPayload);
  ASSERT_GT(fragments.size(), 10u);
  std::mt19937 rng(7);
  std::shuffle(fragments.begin(), fragments.end(), rng);
  // Duplicate a few before the last one arrives.
  auto with_duplicates = fragments;
  with_duplicates.insert(with_duplicates.begin() + 5, fragments[0]);
  with_duplicates.insert(with_duplicates.begin() + 9, fragments[3]);
  std::swap(with_duplicates.back(), with_duplicates[with_duplicates.size() / 2]);
  Reassembler r(ReassemblyOptions{});
  const auto done = FeedAll(r, with_duplicates);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_TRUE(done[0] == object);
  // A duplicate after completion does not complete the object a second time.
  bool inconsistent = false;
  EXPECT_FALSE(r.Add(Parse(fragments[2]), Time{}, &inconsistent).has_value());
  EXPECT_EQ(r.stats().completed, 1u);
  EXPECT_EQ(r.buffered_bytes(), 0u);
}

TEST(ReassemblerTest, InterleavedObjectsOfDifferentMessages) {
  const Bytes a = MakeObject(5000, 4, 1);
  const Bytes b = MakeObject(7000, 20, 2);
  const auto fa = SplitIntoFragments(a, 1, kFragmentPayload);
  const auto fb = SplitIntoFragments(b, 2, kFragmentPayload);
  std::vector<Bytes> mixed;
  for (size_t i = 0; i < std::max(fa.size(), fb.size()); ++i) {
    if (i < fb.size()) mixed.push_back(fb[i]);
    if (i < fa.size()) mixed.push_back(fa[i]);
  }
  Reassembler r(ReassemblyOptions{});
  const auto done = FeedAll(r, mixed);
  ASSERT_EQ(done.size(), 2u);
  EXPECT_TRUE(done[0] == a || done[1] == a);
  EXPECT_TRUE(done[0] == b || done[1] == b);
  EXPECT_EQ(r.stats().overtaken, 0u);
}

TEST(ReassemblerTest, InconsistentFragmentIsFlagged) {
  const auto fragments = SplitIntoFragments(MakeObject(5000), 9, kFragmentPayload);
  Reassembler r(ReassemblyOptions{});
  bool inconsistent = false;
  ASSERT_FALSE(r.Add(Parse(fragments[0]), Time{}, &inconsistent).has_value());
  ASSERT_FALSE(inconsistent);
  // Same object id, a different total (and so a different data size for the same index).
  Fragment other_total = Parse(SplitIntoFragments(MakeObject(5001), 9, kFragmentPayload)[1]);
  EXPECT_FALSE(r.Add(other_total, Time{}, &inconsistent).has_value());
  EXPECT_TRUE(inconsistent);
  Fragment other_message = Parse(fragments[1]);
  other_message.message_id = 20;
  EXPECT_FALSE(r.Add(other_message, Time{}, &inconsistent).has_value());
  EXPECT_TRUE(inconsistent);
  EXPECT_EQ(r.stats().inconsistent, 2u);
  // The object itself is unharmed and still completes.
  std::vector<Bytes> rest(fragments.begin() + 1, fragments.end());
  EXPECT_EQ(FeedAll(r, rest).size(), 1u);
}

TEST(ReassemblerTest, TimeoutDropsPartialObject) {
  const auto fragments = SplitIntoFragments(MakeObject(5000), 1, kFragmentPayload);
  ReassemblyOptions options;
  options.object_timeout_s = 1.0;
  Reassembler r(options);
  bool inconsistent = false;
  r.Add(Parse(fragments[0]), Time{}, &inconsistent);
  EXPECT_EQ(r.buffered_bytes(), 5000u);
  r.Expire(milliseconds(1000));  // not older than the timeout yet
  EXPECT_EQ(r.stats().timed_out, 0u);
  r.Expire(milliseconds(1001));
  EXPECT_EQ(r.stats().timed_out, 1u);
  EXPECT_EQ(r.buffered_bytes(), 0u);
  // The rest arriving late never makes a whole object out of the dropped first fragment.
  std::vector<Bytes> rest(fragments.begin() + 1, fragments.end());
  EXPECT_TRUE(FeedAll(r, rest, milliseconds(1002)).empty());
  EXPECT_EQ(r.stats().completed, 0u);
}

TEST(ReassemblerTest, MemoryCapEvictsTheOldest) {
  ReassemblyOptions options;
  options.memory_cap_bytes = 10000;
  Reassembler r(options);
  const Bytes a = MakeObject(4000, 4, 1), b = MakeObject(4000, 5, 2), c = MakeObject(4000, 6, 3);
  const auto fa = SplitIntoFragments(a, 1, kFragmentPayload);
  const auto fb = SplitIntoFragments(b, 2, kFragmentPayload);
  const auto fc = SplitIntoFragments(c, 3, kFragmentPayload);
  bool inconsistent = false;
  r.Add(Parse(fa[0]), Time{}, &inconsistent);
  r.Add(Parse(fb[0]), Time{}, &inconsistent);
  EXPECT_EQ(r.buffered_bytes(), 8000u);
  r.Add(Parse(fc[0]), Time{}, &inconsistent);  // 12000 > 10000: object 1 goes
  EXPECT_EQ(r.stats().evicted, 1u);
  EXPECT_EQ(r.buffered_bytes(), 8000u);
  EXPECT_LE(r.buffered_bytes(), options.memory_cap_bytes);
  const auto done_b = FeedAll(r, std::vector<Bytes>(fb.begin() + 1, fb.end()));
  const auto done_c = FeedAll(r, std::vector<Bytes>(fc.begin() + 1, fc.end()));
  ASSERT_EQ(done_b.size(), 1u);
  ASSERT_EQ(done_c.size(), 1u);
  EXPECT_TRUE(done_b[0] == b);
  EXPECT_TRUE(done_c[0] == c);
}

TEST(ReassemblerTest, ObjectLargerThanTheCapIsRefusedWithoutEvictingOthers) {
  ReassemblyOptions options;
  options.memory_cap_bytes = 10000;
  Reassembler r(options);
  const Bytes small = MakeObject(4000, 4, 1);
  const auto fs = SplitIntoFragments(small, 1, kFragmentPayload);
  const auto fbig = SplitIntoFragments(MakeObject(20000, 5, 2), 2, kFragmentPayload);
  bool inconsistent = false;
  r.Add(Parse(fs[0]), Time{}, &inconsistent);
  EXPECT_FALSE(r.Add(Parse(fbig[0]), Time{}, &inconsistent).has_value());
  EXPECT_EQ(r.stats().evicted, 1u);  // the big one
  EXPECT_EQ(r.buffered_bytes(), 4000u);
  const auto done = FeedAll(r, std::vector<Bytes>(fs.begin() + 1, fs.end()));
  ASSERT_EQ(done.size(), 1u);
  EXPECT_TRUE(done[0] == small);
}

TEST(ReassemblerTest, NewerCompleteObjectOvertakesOlderPartial) {
  const Bytes old_scan = MakeObject(5000, 4, 1);
  const Bytes new_scan = MakeObject(5000, 4, 2);
  const Bytes other = MakeObject(5000, 20, 3);
  const auto f_old = SplitIntoFragments(old_scan, 10, kFragmentPayload);
  const auto f_other = SplitIntoFragments(other, 11, kFragmentPayload);
  const auto f_new = SplitIntoFragments(new_scan, 12, kFragmentPayload);
  Reassembler r(ReassemblyOptions{});
  bool inconsistent = false;
  r.Add(Parse(f_old[0]), Time{}, &inconsistent);
  r.Add(Parse(f_other[0]), Time{}, &inconsistent);
  const auto done = FeedAll(r, f_new);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_TRUE(done[0] == new_scan);
  EXPECT_EQ(r.stats().overtaken, 1u);
  EXPECT_EQ(r.buffered_bytes(), 5000u);  // only the other message's object is left
  // Later fragments of the old scan are ignored and buffer nothing.
  EXPECT_TRUE(FeedAll(r, std::vector<Bytes>(f_old.begin() + 1, f_old.end())).empty());
  EXPECT_EQ(r.buffered_bytes(), 5000u);
  EXPECT_EQ(r.stats().overtaken, 1u + (f_old.size() - 1));
  // An object of a different message id is not affected.
  const auto done_other = FeedAll(r, std::vector<Bytes>(f_other.begin() + 1, f_other.end()));
  ASSERT_EQ(done_other.size(), 1u);
  EXPECT_TRUE(done_other[0] == other);
}

TEST(ParseFragmentTest, AcceptsAConsistentFragment) {
  const Bytes raw = RawFragment(5, 4, 1, 3, 3000, 1000);
  const auto f = ParseFragment(raw.data(), raw.size());
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->object_id, 5u);
  EXPECT_EQ(f->message_id, 4u);
  EXPECT_EQ(f->index, 1u);
  EXPECT_EQ(f->count, 3u);
  EXPECT_EQ(f->total_bytes, 3000u);
  EXPECT_EQ(f->data.size(), 1000u);
  const Bytes last = RawFragment(5, 4, 2, 3, 2999, 999);  // chunk 1000, the last one short
  EXPECT_TRUE(ParseFragment(last.data(), last.size()).has_value());
}

TEST(ParseFragmentTest, RejectsInconsistentHeaders) {
  auto rejects = [](const Bytes& raw) {
    return !ParseFragment(raw.data(), raw.size()).has_value();
  };
  EXPECT_TRUE(rejects(RawFragment(5, 4, 3, 3, 3000, 1000)));              // index == count
  EXPECT_TRUE(rejects(RawFragment(5, 4, 9, 3, 3000, 1000)));              // index > count
  EXPECT_TRUE(rejects(RawFragment(5, 4, 0, 0, 3000, 1000)));              // count 0
  EXPECT_TRUE(rejects(RawFragment(5, 4, 0, 1, kMaxObjectBytes + 1, 0)));  // over 16 MiB
  EXPECT_TRUE(rejects(RawFragment(5, 4, 0, 1, 0xFFFFFFFF, 0)));
  EXPECT_TRUE(rejects(RawFragment(5, 4, 0, 1, 1, 1)));        // smaller than a message id
  EXPECT_TRUE(rejects(RawFragment(5, 4, 1, 3, 3000, 999)));   // data one short
  EXPECT_TRUE(rejects(RawFragment(5, 4, 1, 3, 3000, 1001)));  // data one long
  EXPECT_TRUE(rejects(RawFragment(5, 4, 2, 3, 2999, 1000)));  // last fragment too long
  EXPECT_TRUE(rejects(RawFragment(5, 4, 0, 3, 2, 1)));        // more fragments than data
  Bytes wrong_id = RawFragment(5, 4, 1, 3, 3000, 1000);
  wrong_id[1] = 0xFE;
  EXPECT_TRUE(rejects(wrong_id));
  const Bytes header_only = RawFragment(5, 4, 0, 1, 2, 2);
  for (size_t len = 0; len < Fragment::kHeaderBytes; ++len) {
    EXPECT_FALSE(ParseFragment(header_only.data(), len).has_value()) << len;
  }
  EXPECT_TRUE(ParseFragment(header_only.data(), header_only.size()).has_value());
}

TEST(ParseFragmentTest, AcceptsTheLargestObject) {
  const uint16_t count = (kMaxObjectBytes + kChunk - 1) / kChunk;
  const size_t chunk = (kMaxObjectBytes + count - 1) / count;
  const Bytes raw = RawFragment(1, 4, 0, count, kMaxObjectBytes, chunk);
  EXPECT_TRUE(ParseFragment(raw.data(), raw.size()).has_value());
}

}  // namespace
}  // namespace kestrel::protocol
