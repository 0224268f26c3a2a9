#include "agent/slam/eval/relation_metric.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "agent/slam/eval/carmen_log.h"

namespace kestrel::agent::slam::eval {
namespace {

constexpr double kDeg = M_PI / 180;

TimedPose At(double t, double x, double y, double yaw_deg) {
  return TimedPose{t, geometry::Pose2D{Eigen::Vector2d(x, y), yaw_deg * kDeg}};
}

Relation Between(double t1, double t2, double x, double y, double yaw_deg) {
  Relation r;
  r.t1_s = t1;
  r.t2_s = t2;
  r.t1_T_t2 = geometry::Pose2D{Eigen::Vector2d(x, y), yaw_deg * kDeg};
  return r;
}

TEST(RelationMetricTest, ReadsRelationsAndReportsMalformedLines) {
  std::istringstream in(
      "976052905.167303 976052911.885496 -0.056990 -0.128430 0.000000 0.000000 0.000000 "
      "-1.682210\n"
      "# a comment\n"
      "\n"
      "1 2 3 4 5 6 7\n"
      "1 2 3 4 5 6 7 x8\n"
      "1 2 3 nan 5 6 7 8\n"
      "1 2 3 4 5 6 7 8 9\n"
      "10 11 0.5 0.25 9 9 9 -0.5\r\n");
  std::vector<Relation> relations;
  std::vector<RelationProblem> problems;
  ReadRelations(in, &relations, &problems);
  ASSERT_EQ(relations.size(), 2u);
  EXPECT_EQ(relations[0].line, 1);
  EXPECT_DOUBLE_EQ(relations[0].t1_s, 976052905.167303);
  EXPECT_DOUBLE_EQ(relations[0].t2_s, 976052911.885496);
  EXPECT_DOUBLE_EQ(relations[0].t1_T_t2.translation.x(), -0.056990);
  EXPECT_DOUBLE_EQ(relations[0].t1_T_t2.translation.y(), -0.128430);
  EXPECT_DOUBLE_EQ(relations[0].t1_T_t2.yaw_rad, -1.682210);
  EXPECT_EQ(relations[1].line, 8);
  EXPECT_DOUBLE_EQ(relations[1].t1_T_t2.yaw_rad, -0.5);  // yaw, not roll or pitch

  ASSERT_EQ(problems.size(), 4u);
  EXPECT_EQ(problems[0].line, 4);
  EXPECT_NE(problems[0].what.find("the line has 7"), std::string::npos);
  EXPECT_EQ(problems[1].line, 5);
  EXPECT_NE(problems[1].what.find("yaw 'x8'"), std::string::npos);
  EXPECT_EQ(problems[2].line, 6);
  EXPECT_NE(problems[2].what.find("y 'nan'"), std::string::npos);
  EXPECT_EQ(problems[3].line, 7);
  EXPECT_NE(problems[3].what.find("the line has 9"), std::string::npos);
}

// By hand: x0 = (0, 0, 0°), x1 = (1, 0, 90°), x2 = (1, 1, 180°).
// x0⁻¹ x1 = (1, 0, 90°): against (1, 0, 90°) the errors are 0 m and 0°.
// x1⁻¹ x2 = R(-90°)(0, 1) = (1, 0), 90°: against (1.3, 0.4, 90° + 5°) they are 0.5 m and 5°.
TEST(RelationMetricTest, ScoresHandComputedRelations) {
  const std::vector<TimedPose> poses = {At(0, 0, 0, 0), At(1, 1, 0, 90), At(2, 1, 1, 180)};
  const std::vector<Relation> relations = {Between(0, 1, 1, 0, 90), Between(1, 2, 1.3, 0.4, 95)};
  const RelationMetric m = EvaluateRelations(poses, relations, {});
  EXPECT_EQ(m.relations_used, 2);
  EXPECT_EQ(m.relations_skipped, 0);
  ASSERT_EQ(m.errors.size(), 2u);
  EXPECT_NEAR(m.errors[0].trans_m, 0, 1e-12);
  EXPECT_NEAR(m.errors[0].rot_deg, 0, 1e-12);
  EXPECT_NEAR(m.errors[1].trans_m, 0.5, 1e-12);
  EXPECT_NEAR(m.errors[1].rot_deg, 5, 1e-9);
  EXPECT_NEAR(m.trans_mean_m, 0.25, 1e-12);
  EXPECT_NEAR(m.trans_std_m, std::sqrt(2 * 0.25 * 0.25), 1e-12);  // sample std, n - 1 = 1
  EXPECT_NEAR(m.rot_mean_deg, 2.5, 1e-9);
  EXPECT_NEAR(m.rot_std_deg, std::sqrt(2 * 2.5 * 2.5), 1e-9);
  EXPECT_NEAR(m.trans2_mean_m2, 0.125, 1e-12);
  EXPECT_NEAR(m.trans2_std_m2, std::sqrt(2 * 0.125 * 0.125), 1e-12);
  EXPECT_NEAR(m.rot2_mean_deg2, 12.5, 1e-7);
  EXPECT_NEAR(m.rot2_std_deg2, std::sqrt(2 * 12.5 * 12.5), 1e-7);
}

TEST(RelationMetricTest, TheCompositionIsInTheFirstPosesFrame) {
  // x1 = (2, 3, 90°), x2 = (2, 5, 90°): 2 m straight ahead of x1, i.e. (2, 0) in its frame.
  const std::vector<TimedPose> poses = {At(0, 2, 3, 90), At(1, 2, 5, 90)};
  const RelationMetric m = EvaluateRelations(poses, {Between(0, 1, 2, 0, 0)}, {});
  ASSERT_EQ(m.relations_used, 1);
  EXPECT_NEAR(m.errors[0].trans_m, 0, 1e-12);
  // Reversed ends: x2⁻¹ x1 = (-2, 0, 0°).
  const RelationMetric back = EvaluateRelations(poses, {Between(1, 0, 2, 0, 0)}, {});
  EXPECT_NEAR(back.errors[0].trans_m, 4, 1e-12);
}

TEST(RelationMetricTest, WrapsTheRotationalError) {
  // δθ = wrap(-179° - 179°) = 2°.
  const std::vector<TimedPose> poses = {At(0, 0, 0, 179), At(1, 0, 0, -179)};
  const RelationMetric m = EvaluateRelations(
      poses, {Between(0, 1, 0, 0, 3), Between(0, 1, 0, 0, -357), Between(0, 1, 0, 0, -178)}, {});
  ASSERT_EQ(m.relations_used, 3);
  EXPECT_NEAR(m.errors[0].rot_deg, 1, 1e-9);
  EXPECT_NEAR(m.errors[1].rot_deg, 1, 1e-9);    // -357° is 3°
  EXPECT_NEAR(m.errors[2].rot_deg, 180, 1e-9);  // 2° against -178°: half a turn
  // δθ = 179° - (-179°) wraps to -2°; against 179° that is 181° → 179°.
  const RelationMetric back = EvaluateRelations(poses, {Between(1, 0, 0, 0, 179)}, {});
  EXPECT_NEAR(back.errors[0].rot_deg, 179, 1e-9);
}

TEST(RelationMetricTest, TakesTheNearestPoseWithinTheToleranceAndSkipsTheRest) {
  // Poses at 1.0 and 1.06 s; a relation end at 1.04 s takes the one at 1.06 s.
  const std::vector<TimedPose> poses = {At(0, 0, 0, 0), At(1.0, 1, 0, 0), At(1.06, 2, 0, 0),
                                        At(3, 5, 0, 0)};
  const std::vector<Relation> relations = {
      Between(0.05, 1.04, 2, 0, 0),  // used: 0 → 1.06
      Between(0, 1.2, 0, 0, 0),      // 1.2 is 0.14 s from 1.06: skipped
      Between(2.5, 3, 0, 0, 0),      // 2.5 is 0.5 s from 3: skipped
      Between(-1, 0, 0, 0, 0),       // before the first pose: skipped
      Between(3.09, 0.0, -5, 0, 0),  // 3.09 within 0.1 of the last pose: used
      Between(3, 4, 0, 0, 0),        // after the last pose: skipped
  };
  const RelationMetric m = EvaluateRelations(poses, relations, {});
  EXPECT_EQ(m.relations_used, 2);
  EXPECT_EQ(m.relations_skipped, 4);
  ASSERT_EQ(m.errors.size(), 2u);
  EXPECT_EQ(m.errors[0].relation, 0);
  EXPECT_NEAR(m.errors[0].trans_m, 0, 1e-12);
  EXPECT_EQ(m.errors[1].relation, 4);
  EXPECT_NEAR(m.errors[1].trans_m, 0, 1e-12);

  RelationMetricOptions wide;
  wide.max_time_difference_s = 0.6;
  EXPECT_EQ(EvaluateRelations(poses, relations, wide).relations_used, 4);
}

TEST(RelationMetricTest, AppliesTheTimeOffsetAndAcceptsUnsortedPoses) {
  const std::vector<TimedPose> poses = {At(2, 1, 1, 180), At(0, 0, 0, 0), At(1, 1, 0, 90)};
  const std::vector<Relation> relations = {Between(100, 101, 1, 0, 90),
                                           Between(101, 102, 1.3, 0.4, 95)};
  RelationMetricOptions options;
  options.time_offset_s = 100;
  const RelationMetric m = EvaluateRelations(poses, relations, options);
  EXPECT_EQ(m.relations_used, 2);
  EXPECT_NEAR(m.trans_mean_m, 0.25, 1e-12);
  EXPECT_NEAR(m.rot_mean_deg, 2.5, 1e-9);
  EXPECT_EQ(EvaluateRelations(poses, relations, {}).relations_skipped, 2);  // without the offset
}

TEST(RelationMetricTest, RelationsWhoseEndsTakeOnePoseAreCountedApart) {
  // Poses at 0, 1 and 2 s; the relation 1.0 → 1.05 s takes the pose at 1 s at both ends, so its
  // error is its own motion, 0.3 m and 10°, whatever the trajectory.
  const std::vector<TimedPose> poses = {At(0, 0, 0, 0), At(1, 1, 0, 0), At(2, 2.1, 0, 0)};
  const std::vector<Relation> relations = {Between(0, 1, 1, 0, 0), Between(1, 2, 1, 0, 0),
                                           Between(1.0, 1.05, 0.3, 0, 10)};
  const RelationMetric m = EvaluateRelations(poses, relations, {});
  EXPECT_EQ(m.relations_used, 3);
  EXPECT_EQ(m.relations_same_pose, 1);
  ASSERT_EQ(m.errors.size(), 3u);
  EXPECT_TRUE(m.errors[2].same_pose);
  EXPECT_FALSE(m.errors[0].same_pose);
  EXPECT_NEAR(m.trans_mean_m, (0 + 0.1 + 0.3) / 3, 1e-12);
  EXPECT_NEAR(m.distinct_trans_mean_m, 0.05, 1e-12);
  EXPECT_NEAR(m.rot_mean_deg, 10.0 / 3, 1e-9);
  EXPECT_NEAR(m.distinct_rot_mean_deg, 0, 1e-9);
}

TEST(RelationMetricTest, StatisticsOfFewRelationsAreNaN) {
  const std::vector<TimedPose> poses = {At(0, 0, 0, 0), At(1, 1, 0, 0)};
  const RelationMetric one = EvaluateRelations(poses, {Between(0, 1, 1, 0, 0)}, {});
  EXPECT_EQ(one.relations_used, 1);
  EXPECT_NEAR(one.trans_mean_m, 0, 1e-12);
  EXPECT_TRUE(std::isnan(one.trans_std_m));
  const RelationMetric none = EvaluateRelations({}, {Between(0, 1, 1, 0, 0)}, {});
  EXPECT_EQ(none.relations_used, 0);
  EXPECT_EQ(none.relations_skipped, 1);
  EXPECT_TRUE(std::isnan(none.trans_mean_m));
  EXPECT_TRUE(std::isnan(none.rot_std_deg));
}

// The metric at the scale of a real data set: the corrected poses that intel.gfs.log stores (a
// SLAM run's output, allowed here because this scores them, it does not feed a SLAM) against the
// published Intel relations.
TEST(RelationMetricTest, TheIntelLogsCorrectedPosesScoreAbout13CmAnd3Point5Degrees) {
  const char* dir = std::getenv("KESTREL_SOURCE_DIR");
  const std::string data = std::string(dir ? dir : ".") + "/../shared/data/laser/";
  std::ifstream log(data + "intel.gfs.log");
  std::ifstream relations_file(data + "intel.relations");
  if (!log || !relations_file) GTEST_SKIP() << "no Intel data set in " << data;

  std::vector<CarmenScan> scans;
  std::vector<CarmenProblem> log_problems;
  ReadCarmenLog(log, &scans, &log_problems);
  EXPECT_TRUE(log_problems.empty());
  EXPECT_EQ(scans.size(), 910u);
  std::vector<TimedPose> poses;
  for (const CarmenScan& s : scans) poses.push_back({s.timestamp_s, s.laser_pose});

  std::vector<Relation> relations;
  std::vector<RelationProblem> relation_problems;
  ReadRelations(relations_file, &relations, &relation_problems);
  EXPECT_TRUE(relation_problems.empty());
  EXPECT_EQ(relations.size(), 2984u);

  RelationMetricOptions options;
  options.time_offset_s = 976052857.34;
  const RelationMetric m = EvaluateRelations(poses, relations, options);
  EXPECT_EQ(m.relations_used, 195);
  EXPECT_EQ(m.relations_skipped, 2984 - 195);
  EXPECT_NEAR(m.trans_mean_m, 0.13, 0.02);
  EXPECT_NEAR(m.rot_mean_deg, 3.5, 0.5);
  // The spread is large: a few relations are off by tens of degrees.
  EXPECT_NEAR(m.trans_std_m, 0.148, 0.01);
  EXPECT_NEAR(m.rot_std_deg, 7.5, 0.5);
  // 52 relations fall between two kept scans; on the other 143 the stored poses score better.
  EXPECT_EQ(m.relations_same_pose, 52);
  EXPECT_NEAR(m.distinct_trans_mean_m, 0.074, 0.005);
  EXPECT_NEAR(m.distinct_rot_mean_deg, 2.2, 0.2);
}

}  // namespace
}  // namespace kestrel::agent::slam::eval
