#pragma once
// A wall seen in one scan: the paper's Hessian triplet (r, α, v) relative to the sensor, with its
// least-squares covariance. Seen from the sensor, v is always 1 (the sensor is in front of what it
// sees), so only (r, α) are stored.

#include <Eigen/Core>

namespace kestrel::agent::slam {

struct LineFeature {
  double r_m = 0;        // distance from the sensor to the line's closest point P*
  double alpha_rad = 0;  // direction of P* from the sensor (the normal toward the line), in [0, 2π)
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();  // of (r_m, alpha_rad)
  Eigen::Vector2d start_m =
      Eigen::Vector2d::Zero();  // the fitted segment's end points, sensor frame,
  Eigen::Vector2d end_m = Eigen::Vector2d::Zero();  // in beam order
  int point_count = 0;   // points in the fit (after the edge cut, merged segments summed)
  double fit_rms_m = 0;  // rms distance of those points from the line
};

}  // namespace kestrel::agent::slam
