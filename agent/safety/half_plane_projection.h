#pragma once
// The collision guard's limit as geometry: a velocity projected onto the intersection of
// half-planes u . v <= cap (one per laser bin), the smallest change that respects them all.

#include <Eigen/Core>
#include <vector>

namespace kestrel::agent::safety {

// The half-plane direction . v <= cap.
struct HalfPlane {
  Eigen::Vector2d direction;
  double cap;
};

// Returns the point nearest to p of the intersection of the half-planes and the square of half
// side bound around 0, or NaN when the intersection is empty.
Eigen::Vector2d ProjectOntoHalfPlanes(const Eigen::Vector2d& p,
                                      const std::vector<HalfPlane>& planes, double bound);

struct EasedProjection {
  Eigen::Vector2d point;  // NaN when even fully eased nothing is left
  double eased_by = 0;    // how much every negative cap was raised
};

// Returns the projection of p once every negative cap (a back-off) is raised by the least amount,
// at most max_ease and never past 0, that leaves the intersection non-empty (to 1/65536 of
// max_ease): when back-offs on opposite sides exclude each other, the deepest still backs off
// the fastest.
EasedProjection ProjectEasingBackOffs(const Eigen::Vector2d& p,
                                      const std::vector<HalfPlane>& planes, double bound,
                                      double max_ease);

}  // namespace kestrel::agent::safety
