#include "agent/slam/eval/carmen_log.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace kestrel::agent::slam::eval {
namespace {

constexpr double kDeg = M_PI / 180;

// A FLASER line with the given ranges and poses.
std::string Flaser(const std::string& ranges_and_count,
                   const std::string& rest = "1 2 0.5 1.1 2.1 0.6 12.25 host 12.3") {
  return "FLASER " + ranges_and_count + " " + rest;
}

struct Read {
  std::vector<CarmenScan> scans;
  std::vector<CarmenProblem> problems;
  CarmenReadStats stats;
};

Read ReadText(const std::string& text) {
  Read r;
  std::istringstream in(text);
  r.stats = ReadCarmenLog(in, &r.scans, &r.problems);
  return r;
}

// Reads one line that must be rejected and returns the problem's text.
std::string RejectedBecause(const std::string& line) {
  const Read r = ReadText("ODOM 0 0 0 0 0 0 1 host 1\n" + line + "\n");
  EXPECT_TRUE(r.scans.empty()) << line;
  if (r.problems.size() != 1) {
    ADD_FAILURE() << "expected one problem for: " << line;
    return "";
  }
  EXPECT_EQ(r.problems[0].line, 2) << line;
  return r.problems[0].what;
}

TEST(CarmenLogTest, ReadsAGoodFlaserLine) {
  const Read r = ReadText(Flaser("3 1.5 2.25 81.83") + "\n");
  ASSERT_EQ(r.scans.size(), 1u);
  EXPECT_TRUE(r.problems.empty());
  const CarmenScan& s = r.scans[0];
  EXPECT_EQ(s.line, 1);
  EXPECT_DOUBLE_EQ(s.timestamp_s, 12.25);
  ASSERT_EQ(s.ranges_m.size(), 3u);
  EXPECT_FLOAT_EQ(s.ranges_m[0], 1.5f);
  EXPECT_FLOAT_EQ(s.ranges_m[1], 2.25f);
  EXPECT_FLOAT_EQ(s.ranges_m[2], 81.83f);
  EXPECT_DOUBLE_EQ(s.laser_pose.translation.x(), 1);
  EXPECT_DOUBLE_EQ(s.laser_pose.translation.y(), 2);
  EXPECT_DOUBLE_EQ(s.laser_pose.yaw_rad, 0.5);
  EXPECT_DOUBLE_EQ(s.odometry.translation.x(), 1.1);
  EXPECT_DOUBLE_EQ(s.odometry.translation.y(), 2.1);
  EXPECT_DOUBLE_EQ(s.odometry.yaw_rad, 0.6);
  EXPECT_FALSE(s.first_angle_rad.has_value());
}

TEST(CarmenLogTest, AcceptsAnEmptyScanAndCrlfAndTabs) {
  const Read r = ReadText(Flaser("0") + "\r\nFLASER\t2\t1\t2\t0 0 0 0 0 0 3.5 h 3.5\r\n");
  ASSERT_EQ(r.scans.size(), 2u) << (r.problems.empty() ? "" : r.problems[0].what);
  EXPECT_TRUE(r.scans[0].ranges_m.empty());
  EXPECT_EQ(r.scans[1].ranges_m.size(), 2u);
  EXPECT_DOUBLE_EQ(r.scans[1].timestamp_s, 3.5);
}

TEST(CarmenLogTest, SkipsOtherMessagesAndComments) {
  const Read r = ReadText(
      "# message formats defined: PARAM SYNC ODOM FLASER\n"
      "PARAM robot_front_laser_max 81.9 nohost 0\n"
      "\n"
      "ODOM 0.6 -0.03 -0.35 0 0 0 32.9 pippo 32.9\n" +
      Flaser("2 1 2") +
      "\n"
      "NEFF 15\n"
      "   # indented comment\n" +
      Flaser("1 3") + "\n");
  EXPECT_TRUE(r.problems.empty());
  ASSERT_EQ(r.scans.size(), 2u);
  EXPECT_EQ(r.scans[0].line, 5);
  EXPECT_EQ(r.scans[1].line, 8);
  EXPECT_EQ(r.stats.lines, 8);
  EXPECT_EQ(r.stats.other_messages, 3);
  EXPECT_EQ(r.stats.comments, 3);
}

TEST(CarmenLogTest, ReportsEveryKindOfMalformedLineWithItsNumberAndKeepsReading) {
  EXPECT_NE(RejectedBecause("FLASER").find("without a beam count"), std::string::npos);
  // Truncated: the count promises more beams than the line has.
  EXPECT_NE(RejectedBecause("FLASER 180 1 2 3 0 0 0 0 0 0 1 h 1").find("truncated"),
            std::string::npos);
  // One field too many or too few after the ranges.
  EXPECT_NE(RejectedBecause(Flaser("2 1 2") + " extra").find("needs 13 fields, the line has 14"),
            std::string::npos);
  EXPECT_NE(RejectedBecause("FLASER 2 1 2 0 0 0 0 0 0 1 h").find("needs 13 fields"),
            std::string::npos);
  // The beam count itself.
  EXPECT_NE(RejectedBecause(Flaser("-3 1 2 3")).find("negative"), std::string::npos);
  EXPECT_NE(RejectedBecause(Flaser("2.0 1 2")).find("not an integer"), std::string::npos);
  EXPECT_NE(RejectedBecause(Flaser("x 1 2")).find("not an integer"), std::string::npos);
  EXPECT_NE(RejectedBecause(Flaser("99999999999999999999 1")).find("not an integer"),
            std::string::npos);
  // An absurd count on a short line: rejected before anything is allocated from it.
  EXPECT_NE(RejectedBecause(Flaser("2000000000 1 2")).find("above the limit of 10000"),
            std::string::npos);
  EXPECT_NE(RejectedBecause(Flaser("10001 1 2")).find("above the limit"), std::string::npos);
  // Values.
  EXPECT_NE(RejectedBecause(Flaser("3 1 2.5x 3")).find("range 1 '2.5x'"), std::string::npos);
  EXPECT_NE(RejectedBecause(Flaser("3 1 nan 3")).find("not a finite number"), std::string::npos);
  EXPECT_NE(RejectedBecause(Flaser("2 1 inf")).find("range 1"), std::string::npos);
  EXPECT_NE(RejectedBecause(Flaser("2 1 2", "1 NaN 0 0 0 0 1 h 1")).find("y 'NaN'"),
            std::string::npos);
  EXPECT_NE(RejectedBecause(Flaser("2 1 2", "1 2 0 0 0 zero 1 h 1")).find("odom_theta"),
            std::string::npos);
  EXPECT_NE(RejectedBecause(Flaser("2 1 2", "1 2 0 0 0 0 - h 1")).find("ipc_timestamp"),
            std::string::npos);
  EXPECT_NE(RejectedBecause(Flaser("2 1 2", "1 2 0 0 0 0 1 h 1e999")).find("logger_timestamp"),
            std::string::npos);

  // Good lines around bad ones are read, each problem with its own line.
  const Read r = ReadText(Flaser("1 1") + "\nFLASER 5 1 2\n" + Flaser("1 2") + "\n" +
                          Flaser("1 nan") + "\n" + Flaser("1 3") + "\n");
  ASSERT_EQ(r.scans.size(), 3u);
  EXPECT_EQ(r.scans[0].line, 1);
  EXPECT_EQ(r.scans[1].line, 3);
  EXPECT_EQ(r.scans[2].line, 5);
  ASSERT_EQ(r.problems.size(), 2u);
  EXPECT_EQ(r.problems[0].line, 2);
  EXPECT_EQ(r.problems[1].line, 4);
}

TEST(CarmenLogTest, ReadsRobotLaser1WithItsOwnGeometry) {
  // type start fov res max accuracy remission_mode n ranges m remissions laser_pose robot_pose
  // tv rv forward side turn_axis timestamp host logger_timestamp
  const std::string line =
      "ROBOTLASER1 0 -1.5708 3.14159 0.0174533 81.9 0.01 0 3 1 2 3 2 0.5 0.5 "
      "1 2 0.1 1.1 2.1 0.2 0 0 0 0 0 7.5 host 7.6";
  const Read r = ReadText(line + "\n");
  ASSERT_EQ(r.scans.size(), 1u) << (r.problems.empty() ? "" : r.problems[0].what);
  const CarmenScan& s = r.scans[0];
  EXPECT_EQ(s.ranges_m.size(), 3u);
  EXPECT_DOUBLE_EQ(s.timestamp_s, 7.5);
  EXPECT_DOUBLE_EQ(s.laser_pose.yaw_rad, 0.1);
  EXPECT_DOUBLE_EQ(s.odometry.translation.x(), 1.1);
  EXPECT_DOUBLE_EQ(s.odometry.yaw_rad, 0.2);
  ASSERT_TRUE(s.first_angle_rad.has_value());
  EXPECT_DOUBLE_EQ(*s.first_angle_rad, -1.5708);
  EXPECT_DOUBLE_EQ(*s.angle_increment_rad, 0.0174533);

  EXPECT_NE(RejectedBecause("ROBOTLASER1 0 -1.5 3.1 0.01").find("before its beam count"),
            std::string::npos);
  EXPECT_NE(RejectedBecause("ROBOTLASER1 0 -1.5 3.1 0.01 81 0.01 0 3 1 2").find("truncated"),
            std::string::npos);
  EXPECT_NE(RejectedBecause("ROBOTLASER1 0 -1.5 3.1 0.01 81 0.01 0 1 1 -1 0 0 0 0 0 0 0 0 0 0 0 "
                            "1 h 1")
                .find("remission count -1 is negative"),
            std::string::npos);
}

TEST(CarmenLogTest, BeamGeometryOf180And361Beams) {
  // 180 beams (Intel): 1° apart from -90°, the last at +89°.
  EXPECT_DOUBLE_EQ(DefaultAngleIncrement(180, kDefaultFovRad), 1 * kDeg);
  EXPECT_DOUBLE_EQ(DefaultAngleIncrement(360, kDefaultFovRad), 0.5 * kDeg);
  // 181 and 361 beams (MIT CSAIL): both ends are beams.
  EXPECT_DOUBLE_EQ(DefaultAngleIncrement(181, kDefaultFovRad), 1 * kDeg);
  EXPECT_DOUBLE_EQ(DefaultAngleIncrement(361, kDefaultFovRad), 0.5 * kDeg);
  EXPECT_DOUBLE_EQ(DefaultAngleIncrement(1, kDefaultFovRad), 0);
  EXPECT_DOUBLE_EQ(DefaultAngleIncrement(0, kDefaultFovRad), 0);

  CarmenScan scan;
  scan.ranges_m.assign(361, 1.0f);
  drivers::RangeScan out = ToRangeScan(scan, kDefaultFovRad, kDefaultFirstAngleRad, 50);
  EXPECT_FLOAT_EQ(out.angle_min_rad, static_cast<float>(-M_PI / 2));
  EXPECT_FLOAT_EQ(out.angle_increment_rad, static_cast<float>(0.5 * kDeg));
  EXPECT_NEAR(out.angle_min_rad + 360 * out.angle_increment_rad, M_PI / 2, 1e-5);

  scan.ranges_m.assign(180, 1.0f);
  out = ToRangeScan(scan, kDefaultFovRad, kDefaultFirstAngleRad, 50);
  EXPECT_FLOAT_EQ(out.angle_increment_rad, static_cast<float>(kDeg));
  EXPECT_NEAR(out.angle_min_rad + 179 * out.angle_increment_rad, 89 * kDeg, 1e-5);

  // Overrides: 240° from -120°.
  out = ToRangeScan(scan, 240 * kDeg, -120 * kDeg, 50);
  EXPECT_FLOAT_EQ(out.angle_min_rad, static_cast<float>(-120 * kDeg));
  EXPECT_FLOAT_EQ(out.angle_increment_rad, static_cast<float>(240 * kDeg / 180));
}

TEST(CarmenLogTest, MaxRangeAndInvalidRangesBecomeNoReturn) {
  CarmenScan scan;
  scan.line = 42;
  scan.timestamp_s = 1134864629.895182;
  scan.ranges_m = {1.5f, 49.9f, 50.0f, 81.83f, 0.0f, -1.0f, std::nanf(""), INFINITY};
  const drivers::RangeScan out = ToRangeScan(scan, kDefaultFovRad, kDefaultFirstAngleRad, 50);
  ASSERT_EQ(out.ranges_m.size(), 8u);
  EXPECT_FLOAT_EQ(out.ranges_m[0], 1.5f);
  EXPECT_FLOAT_EQ(out.ranges_m[1], 49.9f);
  for (size_t i = 2; i < 8; ++i) EXPECT_TRUE(std::isnan(out.ranges_m[i])) << i;
  EXPECT_FLOAT_EQ(out.range_max_m, 50.0f);
  EXPECT_EQ(out.scan_id, 42u);
  // A double holds a Unix time to a few hundred ns: the microseconds of the log survive.
  EXPECT_NEAR(static_cast<double>(out.time.count()), 1134864629895182000.0, 1000.0);
}

// An excerpt of ../shared/data/laser/intel.gfs.log, read by path (never copied into the
// repository): two comment lines, then its first 10 FLASER lines, each with the ODOM line before it
// and the ODOM and NEFF lines after it. Empty when the data set is not there.
std::string IntelExcerpt() {
  const char* dir = std::getenv("KESTREL_SOURCE_DIR");
  std::ifstream log(std::string(dir ? dir : ".") + "/../shared/data/laser/intel.gfs.log");
  if (!log) return "";
  std::vector<std::string> lines;
  for (std::string line; std::getline(log, line);) lines.push_back(line);
  std::string out = "# Excerpt of the Intel log\n# (the first 10 scans with their neighbours)\n";
  int scans = 0;
  for (size_t i = 1; i + 2 < lines.size() && scans < 10; ++i) {
    if (lines[i].rfind("FLASER ", 0) != 0) continue;
    for (size_t j = i - 1; j <= i + 2; ++j) out += lines[j] + "\n";
    ++scans;
  }
  return out;
}

TEST(CarmenLogTest, ReadsTheIntelExcerpt) {
  const std::string excerpt = IntelExcerpt();
  if (excerpt.empty()) GTEST_SKIP() << "no Intel data set beside the source";
  std::istringstream in(excerpt);
  std::vector<CarmenScan> scans;
  std::vector<CarmenProblem> problems;
  const CarmenReadStats stats = ReadCarmenLog(in, &scans, &problems);
  EXPECT_TRUE(problems.empty());
  ASSERT_EQ(scans.size(), 10u);
  EXPECT_EQ(stats.comments, 2);
  EXPECT_EQ(stats.other_messages, 30);  // ODOM before, ODOM and NEFF after each scan
  EXPECT_EQ(scans[0].line, 4);
  EXPECT_EQ(scans[0].ranges_m.size(), 180u);
  EXPECT_DOUBLE_EQ(scans[0].timestamp_s, 32.9068);
  EXPECT_FLOAT_EQ(scans[0].ranges_m[0], 1.09f);
  EXPECT_DOUBLE_EQ(scans[9].timestamp_s, 49.2872);
  // The corrected log's odometry triplet is its laser pose: both are SLAM output.
  EXPECT_DOUBLE_EQ(scans[0].odometry.yaw_rad, scans[0].laser_pose.yaw_rad);
}

}  // namespace
}  // namespace kestrel::agent::slam::eval
