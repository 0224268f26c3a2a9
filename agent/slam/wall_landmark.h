#pragma once
// A wall in a particle's map: an EKF on its Hessian coordinates (r, α) in the world frame, with the
// side v of the wall the world origin lies on and the paper's visibility counter
// (confined-space-lrf-inspection, "Measurement model", "Resampling phase").

#include <Eigen/Core>

#include "agent/slam/line_feature.h"
#include "shared/geometry/pose2d.h"

namespace kestrel::agent::slam {

struct WallLandmarkOptions {
  // Likelihood below which an extracted line is a new landmark (the paper's p0), as a Mahalanobis
  // gate: p0 = exp(-gate² / 2).
  double new_landmark_gate = 3.0;
  int initial_visibility = 2;       // the paper: new landmark 2
  int associated_bonus = 2;         // +2 when associated
  int remove_below = 0;             // removed when the counter falls under this
  int max_visibility = 20;          // counters saturate so that an old wall can still fade
  double max_visible_range_m = 30;  // decremented only when the wall should be in view
  // Floors under a line's least-squares spread: its fit knows only the range noise, not the tube
  // ripple, a wall that is not quite flat, or the laser's calibration.
  double min_line_sigma_m = 0.01;
  double min_line_sigma_rad = 0.0087;
};

// The line's covariance with the floors above added.
Eigen::Matrix2d InflatedCovariance(const LineFeature& line, const WallLandmarkOptions& options);

struct WallLandmark {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();  // (r_m, alpha_rad), r >= 0, alpha in [0, 2π)
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();
  int v = 1;  // +1: the world origin is on the side the wall was seen from, -1 otherwise
  int visibility = 2;
  // The extent seen so far, as the interval of the wall's tangent coordinate.
  double extent_min_m = 0, extent_max_m = 0;
};

// The paper's measurement model h(f, x): the line as seen from the body pose x = (x, y, ψ), as
// (r̂, α̂) with α̂ in [0, 2π). The paper writes α̂ = α − ψ; when v = −1 the normal toward the wall
// points the other way, so π is added (a constant: the Jacobians are the paper's).
Eigen::Vector2d PredictMeasurement(const WallLandmark& wall, const geometry::Pose2D& world_T_body);
// H_F = ∂h/∂(r, α) and H_x = ∂h/∂(x, y, ψ), the paper's.
Eigen::Matrix2d MeasurementJacobianWall(const WallLandmark& wall,
                                        const geometry::Pose2D& world_T_body);
Eigen::Matrix<double, 2, 3> MeasurementJacobianPose(const WallLandmark& wall,
                                                    const geometry::Pose2D& world_T_body);
// The innovation z − ẑ with its angle wrapped to (−π, π].
Eigen::Vector2d Innovation(const Eigen::Vector2d& z, const Eigen::Vector2d& z_hat);
// A new landmark from a line seen from world_T_body (the inverse of h), with its covariance
// propagated from the line's.
WallLandmark WallFromLine(const LineFeature& line, const geometry::Pose2D& world_T_body,
                          const WallLandmarkOptions& options);
// Normalizes a landmark's (r, α) after an update: r >= 0 (flipping α and v), α in [0, 2π).
void Normalize(WallLandmark* wall);

}  // namespace kestrel::agent::slam
