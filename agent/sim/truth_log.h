#pragma once
// The twin's ground truth, written beside the run report (FILE.truth.csv) so estimators can be
// scored against it: the true pose, velocity and body rates, and the sensors' hidden truth (the
// flight controller's pitch bias, the IMU biases, the true up/down ranges), one row per sample.

#include <string>

#include "agent/sim/body_state.h"
#include "agent/sim/csv_log.h"

namespace kestrel::agent::sim {

struct TruthRow {
  BodyState body;
  double pitch_bias_rad = 0;
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_mps2 = Eigen::Vector3d::Zero();
  double range_down_true_m = 0;  // NaN: nothing within range
  double range_up_true_m = 0;
  double battery_percent = 0;
  int contacts = 0;  // contact episodes so far
};

class TruthLog {
 public:
  // Opens path for writing (replacing it) and writes the header; ok() tells whether it worked.
  explicit TruthLog(const std::string& path);

  // Appends one row.
  void Write(const TruthRow& row);

  bool ok() const { return log_.ok(); }
  const std::string& error() const { return log_.error(); }
  const std::string& path() const { return log_.path(); }
  uint64_t rows() const { return log_.rows(); }

 private:
  CsvLog log_;
};

}  // namespace kestrel::agent::sim
