#pragma once
// The relation-based SLAM metric of Kümmerle et al. 2009, "On measuring the accuracy of SLAM
// algorithms" (Autonomous Robots 27(4)): the error of the relative motions between pairs
// of our poses against reference relations, not of the absolute poses. docs/slam_eval.md.

#include <istream>
#include <string>
#include <vector>

#include "shared/geometry/pose2d.h"

namespace kestrel::agent::slam::eval {

// One reference relation: the motion from the pose at t1 to the pose at t2, in the t1 frame.
struct Relation {
  int line = 0;  // 1-based line number in the relations file
  double t1_s = 0;
  double t2_s = 0;
  geometry::Pose2D t1_T_t2;  // x y yaw of the file; z, roll and pitch are ignored (planar)
};

// A relations line that was malformed; the line is skipped.
struct RelationProblem {
  int line = 0;
  std::string what;
};

// Reads `t1 t2 x y z roll pitch yaw` lines (metres, radians) into *relations and records every
// malformed line (field count, non-numeric or non-finite value) in *problems, skipping it. Blank
// lines and '#' comments are skipped. Never throws on bad data.
void ReadRelations(std::istream& in, std::vector<Relation>* relations,
                   std::vector<RelationProblem>* problems);

// One pose of the trajectory under test.
struct TimedPose {
  double time_s = 0;  // on the trajectory's clock (time_offset_s maps it to the relations' clock)
  geometry::Pose2D world_T_body;
};

struct RelationMetricOptions {
  // Added to every pose time before matching (intel.gfs.log: 976052857.34).
  double time_offset_s = 0;
  // A relation end takes the nearest pose within this time, else the relation is skipped.
  double max_time_difference_s = 0.1;
};

// The error of one relation that had poses at both ends.
struct RelationError {
  int relation = 0;        // index into the relations
  bool same_pose = false;  // both ends took the same pose
  double trans_m = 0;
  double rot_deg = 0;
};

// Means and sample standard deviations (NaN with fewer than two relations used; means NaN with
// none) of the errors and of their squares, as Kümmerle et al. report them.
struct RelationMetric {
  int relations_used = 0;
  int relations_skipped = 0;  // no pose within max_time_difference_s of t1 or t2
  double trans_mean_m = 0;
  double trans_std_m = 0;
  double rot_mean_deg = 0;
  double rot_std_deg = 0;
  double trans2_mean_m2 = 0;
  double trans2_std_m2 = 0;
  double rot2_mean_deg2 = 0;
  double rot2_std_deg2 = 0;
  // Relations whose two ends took the same pose: δ is the identity there whatever the trajectory,
  // so their error is the relation's own motion (in a subsampled log, such as intel.gfs.log, the
  // relations of the full log that fall between two kept scans). The means over the others
  // measure the trajectory alone.
  int relations_same_pose = 0;
  double distinct_trans_mean_m = 0;
  double distinct_rot_mean_deg = 0;
  std::vector<RelationError> errors;  // one per used relation, in the relations' order
};

// Scores poses against relations: for each relation, x1 and x2 are the poses nearest to t1 and t2
// (binary search over the poses sorted by time; poses need not be given sorted) within
// max_time_difference_s, δ = x1⁻¹ ⊕ x2, the translational error is |δ.xy − δ*.xy| and the
// rotational error |wrap(δ.yaw − δ*.yaw)| in degrees.
RelationMetric EvaluateRelations(const std::vector<TimedPose>& poses,
                                 const std::vector<Relation>& relations,
                                 const RelationMetricOptions& options);

}  // namespace kestrel::agent::slam::eval
