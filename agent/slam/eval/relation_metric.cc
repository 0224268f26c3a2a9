#include "agent/slam/eval/relation_metric.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "agent/slam/eval/carmen_log.h"

namespace kestrel::agent::slam::eval {
namespace {

constexpr size_t kRelationFields = 8;  // t1 t2 x y z roll pitch yaw
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDegPerRad = 180.0 / M_PI;

void MeanAndSampleStd(const std::vector<double>& values, double* mean, double* std_dev) {
  const size_t n = values.size();
  *mean = n == 0 ? kNaN : std::accumulate(values.begin(), values.end(), 0.0) / n;
  if (n < 2) {
    *std_dev = kNaN;
    return;
  }
  double sum_squares = 0;
  for (const double v : values) sum_squares += (v - *mean) * (v - *mean);
  *std_dev = std::sqrt(sum_squares / (n - 1));
}

// Index into sorted_times of the time nearest to t within tolerance_s, or -1.
int Nearest(const std::vector<double>& sorted_times, double t, double tolerance_s) {
  const auto it = std::lower_bound(sorted_times.begin(), sorted_times.end(), t);
  int best = -1;
  double best_difference = tolerance_s;
  auto consider = [&](std::vector<double>::const_iterator candidate) {
    const double difference = std::abs(*candidate - t);
    if (difference <= best_difference) {
      best_difference = difference;
      best = static_cast<int>(candidate - sorted_times.begin());
    }
  };
  if (it != sorted_times.end()) consider(it);
  if (it != sorted_times.begin()) consider(std::prev(it));
  return best;
}

}  // namespace

void ReadRelations(std::istream& in, std::vector<Relation>* relations,
                   std::vector<RelationProblem>* problems) {
  static const char* const kNames[kRelationFields] = {"t1", "t2",   "x",     "y",
                                                      "z",  "roll", "pitch", "yaw"};
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::vector<std::string_view> fields = SplitFields(line);
    if (fields.empty() || fields[0].front() == '#') continue;
    if (fields.size() != kRelationFields) {
      problems->push_back({line_number,
                           "a relation needs 8 fields (t1 t2 x y z roll pitch yaw), "
                           "the line has " +
                               std::to_string(fields.size())});
      continue;
    }
    double v[kRelationFields];
    size_t bad = kRelationFields;
    for (size_t i = 0; i < kRelationFields && bad == kRelationFields; ++i) {
      if (!ParseFiniteDouble(fields[i], &v[i])) bad = i;
    }
    if (bad != kRelationFields) {
      problems->push_back({line_number, std::string(kNames[bad]) + " '" +
                                            std::string(fields[bad].substr(0, 24)) +
                                            "' is not a finite number"});
      continue;
    }
    Relation r;
    r.line = line_number;
    r.t1_s = v[0];
    r.t2_s = v[1];
    r.t1_T_t2.translation = Eigen::Vector2d(v[2], v[3]);
    r.t1_T_t2.yaw_rad = v[7];
    relations->push_back(r);
  }
}

RelationMetric EvaluateRelations(const std::vector<TimedPose>& poses,
                                 const std::vector<Relation>& relations,
                                 const RelationMetricOptions& options) {
  // Logs are not always in time order (intel.gfs.log has four steps back), so sort an index.
  std::vector<size_t> order(poses.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return poses[a].time_s < poses[b].time_s; });
  std::vector<double> times(poses.size());
  for (size_t i = 0; i < order.size(); ++i) {
    times[i] = poses[order[i]].time_s + options.time_offset_s;
  }

  RelationMetric metric;
  std::vector<double> trans, rot, trans2, rot2, distinct_trans, distinct_rot;
  for (size_t k = 0; k < relations.size(); ++k) {
    const Relation& relation = relations[k];
    const int i1 = Nearest(times, relation.t1_s, options.max_time_difference_s);
    const int i2 = Nearest(times, relation.t2_s, options.max_time_difference_s);
    if (i1 < 0 || i2 < 0) {
      ++metric.relations_skipped;
      continue;
    }
    const geometry::Pose2D& world_T_1 = poses[order[i1]].world_T_body;
    const geometry::Pose2D& world_T_2 = poses[order[i2]].world_T_body;
    const geometry::Pose2D delta = world_T_1.Inverse() * world_T_2;
    RelationError e;
    e.relation = static_cast<int>(k);
    e.same_pose = i1 == i2;
    e.trans_m = (delta.translation - relation.t1_T_t2.translation).norm();
    e.rot_deg =
        std::abs(geometry::NormalizeAngle(delta.yaw_rad - relation.t1_T_t2.yaw_rad)) * kDegPerRad;
    metric.errors.push_back(e);
    trans.push_back(e.trans_m);
    rot.push_back(e.rot_deg);
    trans2.push_back(e.trans_m * e.trans_m);
    rot2.push_back(e.rot_deg * e.rot_deg);
    if (e.same_pose) {
      ++metric.relations_same_pose;
    } else {
      distinct_trans.push_back(e.trans_m);
      distinct_rot.push_back(e.rot_deg);
    }
  }
  metric.relations_used = static_cast<int>(metric.errors.size());
  MeanAndSampleStd(trans, &metric.trans_mean_m, &metric.trans_std_m);
  MeanAndSampleStd(rot, &metric.rot_mean_deg, &metric.rot_std_deg);
  MeanAndSampleStd(trans2, &metric.trans2_mean_m2, &metric.trans2_std_m2);
  MeanAndSampleStd(rot2, &metric.rot2_mean_deg2, &metric.rot2_std_deg2);
  double unused_std = 0;
  MeanAndSampleStd(distinct_trans, &metric.distinct_trans_mean_m, &unused_std);
  MeanAndSampleStd(distinct_rot, &metric.distinct_rot_mean_deg, &unused_std);
  return metric;
}

}  // namespace kestrel::agent::slam::eval
