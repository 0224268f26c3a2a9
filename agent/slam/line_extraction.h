#pragma once
// Wall lines from one laser scan: split-and-merge, then the paper's five filters
// (confined-space-lrf-inspection, "Feature extraction"), each line as Hessian (r, α) with its
// least-squares covariance.

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "agent/drivers/laser_scanner.h"
#include "agent/slam/line_feature.h"

namespace YAML {
class Node;
}

namespace kestrel::config {
class YamlChecker;
}

namespace kestrel::agent::slam {

// The paper picks its thresholds "by experience"; these defaults are tuned on the twin's boiler
// (tube walls with a 30 mm ripple) and the UTM-30LX's noise. YAML keys are the names below, angles
// in degrees (`..._deg`) instead of radians.
struct LineExtractionOptions {
  // Range noise (1σ) of one beam, for the covariance and the breakpoint margin (UTM-30LX < 10 m).
  double range_sigma_m = 0.015;
  // Consecutive points stay in one run while the surface between them makes at least this angle
  // with the beam (adaptive breakpoint, Borges & Aldon 2004); 10° matches the laser's 80° cut-off.
  double breakpoint_min_surface_angle_rad = 10.0 * M_PI / 180;
  // A segment splits where a point (median of 3, so lone noise spikes do not split) lies further
  // than this from the chord: above the tube ripple (30 mm) plus ~3σ of the median-filtered noise.
  double split_distance_m = 0.08;
  // Filter 1: points dropped at each end of every segment (corner and mixed-pixel artefacts).
  int edge_cut_points = 3;
  // Filter 2: a segment whose beam span has more than this fraction of beams not in it is dropped.
  double max_hole_fraction = 0.3;
  // Filter 3: a segment whose centroid is further than this is dropped (far noise ≥ 25 mm).
  double max_view_range_m = 15.0;
  // Filter 3: a segment seen at its centroid at a larger incidence (beam vs normal) is dropped.
  double max_view_incidence_rad = 70.0 * M_PI / 180;
  // Filter 4: non-consecutive segments whose r differ by less than this may be merged.
  double merge_r_tolerance_m = 0.06;
  // Filter 4: ... and whose α differ by less than this.
  double merge_alpha_tolerance_rad = 3.0 * M_PI / 180;
  // Filter 4: both tolerances widen by this many σ of the (r, α) difference (from the two lines'
  // covariances), so short noisy pieces of one wall still merge; the union must pass the split
  // test.
  double merge_gate_sigmas = 3.0;
  // Filter 5: a line of fewer points than this is dropped; in the twin's boiler shorter pieces of
  // tube wall (near corners, far and oblique) are off by up to 15 cm.
  int min_points = 30;
  // Filter 5: a line shorter than this (between its end points) is dropped.
  double min_length_m = 0.5;
};

// Reads the `lines:` section of a config into *out, validated: unknown keys and out-of-range values
// are recorded in the checker with their file and line. Returns false then, leaving *out unchanged.
bool ParseLineExtractionOptions(const YAML::Node& section, config::YamlChecker* checker,
                                LineExtractionOptions* out);

// The paper's acos2: the counter-clockwise angle in [0, 2π) from i to n (0 if either is zero).
double Acos2(const Eigen::Vector2d& i, const Eigen::Vector2d& n);

// Fits points (sensor frame) by total least squares: (r, α) with the normal toward the line, the
// first-order covariance for independent range noise range_sigma_m on each point's beam from the
// origin, the end points projected on the line, the rms residual. point_count is 0 for fewer than
// two distinct points.
LineFeature FitLine(const std::vector<Eigen::Vector2d>& points_m, double range_sigma_m);

// What each stage did to one scan, for tests and the health figures.
struct LineExtractionStats {
  int valid_points = 0;           // beams finite and within [range_min, range_max]
  int runs = 0;                   // contiguous runs between breakpoints
  int split_segments = 0;         // segments out of split-and-merge
  int merged_adjacent = 0;        // adjacent collinear segments merged by split-and-merge
  int edge_points_cut = 0;        // filter 1: points dropped at segment ends
  int removed_scattered = 0;      // filter 2
  int removed_point_of_view = 0;  // filter 3
  int merged = 0;                 // filter 4: non-consecutive segments merged into another
  int removed_short = 0;  // filter 5, and segments the edge cut left with fewer than two points
};

// Extracts the walls of one scan in the sensor frame (x forward, y left, beams counter-clockwise),
// in beam order of their first point. NaN, infinite and out-of-range beams are ignored.
std::vector<LineFeature> ExtractLines(const drivers::RangeScan& scan,
                                      const LineExtractionOptions& options,
                                      LineExtractionStats* stats = nullptr);

}  // namespace kestrel::agent::slam
