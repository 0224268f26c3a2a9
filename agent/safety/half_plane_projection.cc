#include "agent/safety/half_plane_projection.h"

#include <algorithm>
#include <limits>

namespace kestrel::agent::safety {
namespace {

using Polygon = std::vector<Eigen::Vector2d>;

// Clips the convex polygon in by the half-plane into out (empty when nothing is left).
void Clip(const Polygon& in, const HalfPlane& plane, Polygon* out) {
  out->clear();
  const size_t n = in.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = in[i];
    const Eigen::Vector2d& b = in[(i + 1) % n];
    const double da = plane.direction.dot(a) - plane.cap;
    const double db = plane.direction.dot(b) - plane.cap;
    if (da <= 0) out->push_back(a);
    if ((da < 0 && db > 0) || (da > 0 && db < 0)) out->push_back(a + (da / (da - db)) * (b - a));
  }
}

}  // namespace

Eigen::Vector2d ProjectOntoHalfPlanes(const Eigen::Vector2d& p,
                                      const std::vector<HalfPlane>& planes, double bound) {
  bool inside = true;
  for (const HalfPlane& plane : planes) inside = inside && plane.direction.dot(p) <= plane.cap;
  if (inside) return p;
  Polygon polygon = {{bound, bound}, {-bound, bound}, {-bound, -bound}, {bound, -bound}};
  Polygon clipped;
  clipped.reserve(planes.size() + 4);
  polygon.reserve(planes.size() + 4);
  for (const HalfPlane& plane : planes) {
    Clip(polygon, plane, &clipped);
    polygon.swap(clipped);
    if (polygon.empty()) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  Eigen::Vector2d best = polygon.front();
  double best_d2 = (best - p).squaredNorm();
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d e = polygon[(i + 1) % polygon.size()] - a;
    const double e2 = e.squaredNorm();
    const double t = e2 > 0 ? std::clamp((p - a).dot(e) / e2, 0.0, 1.0) : 0.0;
    const Eigen::Vector2d q = a + t * e;
    const double d2 = (q - p).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = q;
    }
  }
  return best;
}

EasedProjection ProjectEasingBackOffs(const Eigen::Vector2d& p,
                                      const std::vector<HalfPlane>& planes, double bound,
                                      double max_ease) {
  auto eased = [&](double by) {
    std::vector<HalfPlane> out = planes;
    for (HalfPlane& plane : out) {
      if (plane.cap < 0) plane.cap = std::min(0.0, plane.cap + by);
    }
    return out;
  };
  double feasible = max_ease, infeasible = 0;
  for (int k = 0; k < 16; ++k) {
    const double mid = 0.5 * (feasible + infeasible);
    if (ProjectOntoHalfPlanes(p, eased(mid), bound).allFinite()) {
      feasible = mid;
    } else {
      infeasible = mid;
    }
  }
  return {ProjectOntoHalfPlanes(p, eased(feasible), bound), feasible};
}

}  // namespace kestrel::agent::safety
