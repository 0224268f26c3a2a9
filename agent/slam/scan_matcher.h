#pragma once
// Matches a scan against an occupancy grid: a correlative search over a window of poses on a
// coarse-to-fine pyramid (for large, unknown motion) and Gauss-Newton refinement on the
// interpolated map (Hector SLAM's), giving a pose, a score and the Hessian's covariance.

#include <Eigen/Core>
#include <vector>

#include "agent/slam/occupancy_grid.h"
#include "shared/geometry/pose2d.h"

namespace kestrel::agent::slam {

struct ScanMatcherOptions {
  // Correlative search: window half-sizes cap the motion prior's 3σ, and its steps.
  double max_search_m = 1.5;
  double max_search_rad = 0.8;
  double search_step_rad = 0.01;
  // The search scores a point by the nearest surface evidence weighted by a Gaussian of this
  // sigma: a scan seldom hits the very cells an earlier one did (beams between the map's beams,
  // the pose lattice half a cell off), and a bare cell lookup then misses the right pose.
  double search_sigma_m = 0.075;
  // A point in free space scores −this × (1 − 2p): a corridor's walls fit a scan shifted along it,
  // but the shifted scan's far wall then lies in space the map saw through.
  double search_free_penalty = 1.0;
  // Normal-space weighting of the search's score over this many surface directions (0: every point
  // weighs the same; see SearchWeights in scan_matcher.cc). Off by default: on the Intel log it
  // moved the failures rather than removing them (docs/slam_eval.md). The search then needs the
  // points in scan order (neighbours along the scan give the normals).
  int search_normal_bins = 0;
  // The weight of the motion prior in the search's score (see Search with a prior covariance).
  double search_prior_weight = 0.05;
  // Skip the correlative search when the prior's 3σ is within this (small, IMU-predicted motion).
  double refine_only_below_m = 0.05;
  double refine_only_below_rad = 0.05;
  // The likelihood field's spread around each cell's mean return
  // (OccupancyGrid::SurfaceLikelihood).
  double field_sigma_m = 0.05;
  // Gauss-Newton refinement: at most this many iterations, stopping once a proposed step is below
  // these (1 mm, 0.06°: far below a 5 cm cell; at 0.1 mm most refinements ran to the iteration cap,
  // 30 particles in kestrel-slam-bench cost about twice as much, and no pose was better for it).
  int iterations = 10;
  double converged_step_m = 1e-3;
  double converged_step_rad = 1e-3;
  // The likelihood of a scan: each point's residual 1 − M (M the surface likelihood) is Gaussian
  // with this sigma, but neighbouring points are far from independent, so a scan counts as at
  // most independent_samples measurements (GMapping's beam skipping has the same aim): without
  // this the particle weights collapse at every scan.
  double residual_sigma = 0.3;
  double independent_samples = 30;
  // Below this score (mean surface likelihood at the points) the match is not trusted.
  double min_score = 0.2;
};

struct ScanMatch {
  geometry::Pose2D world_T_body;
  double score = 0;  // mean surface likelihood at the points, 0..1
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  // of (x, y, yaw), from the Hessian
  double log_likelihood = 0;  // of the scan at the pose, tempered (for particle weights)
  bool converged = false;
  // Search only: the correlative score of the lattice pose it chose (weighted, prior cost taken
  // off), before the refinement; 0 from Refine.
  double search_score = 0;
};

class ScanMatcher {
 public:
  explicit ScanMatcher(const ScanMatcherOptions& options) : options_(options) {}

  // Searches the window around initial (half-sizes window_m, window_rad) for the pose that best
  // explains points_body (end points of beams with a return) by branch and bound over a max-pooled
  // pyramid of the grid (Hess et al. 2016, "Real-time loop closure in 2D LIDAR SLAM"), then
  // refines it. Returns initial with converged = false when nothing in the window fits.
  ScanMatch Search(const OccupancyGrid& grid, const std::vector<Eigen::Vector2d>& points_body,
                   const geometry::Pose2D& initial, double window_m, double window_rad) const;
  // As above, with initial the mean of a prior of this covariance (world frame, (x, y, yaw)) whose
  // cost (search_prior_weight per unit of ½ Mahalanobis²) is taken off each candidate's score:
  // it decides between poses the scan cannot tell apart, as along a featureless corridor.
  ScanMatch Search(const OccupancyGrid& grid, const std::vector<Eigen::Vector2d>& points_body,
                   const geometry::Pose2D& initial, double window_m, double window_rad,
                   const Eigen::Matrix3d* prior_covariance) const;
  // Refines initial by Gauss-Newton on the interpolated grid, pulled toward prior_mean with the
  // information matrix prior_information (zero: no prior), which keeps a corridor's free direction
  // from running away.
  ScanMatch Refine(const OccupancyGrid& grid, const std::vector<Eigen::Vector2d>& points_body,
                   const geometry::Pose2D& initial, const geometry::Pose2D& prior_mean,
                   const Eigen::Matrix3d& prior_information) const;
  // The score of the scan at a pose and its tempered log-likelihood (no search).
  double Score(const OccupancyGrid& grid, const std::vector<Eigen::Vector2d>& points_body,
               const geometry::Pose2D& world_T_body, double* log_likelihood) const;

 private:
  ScanMatcherOptions options_;
};

}  // namespace kestrel::agent::slam
