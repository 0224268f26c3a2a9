#include "agent/slam/scan_matcher.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

namespace kestrel::agent::slam {
namespace {

using geometry::NormalizeAngle;
using geometry::Pose2D;

// The grid's occupancy evidence over a window of cells, blurred by the search kernel and
// max-pooled at 2^level cells: level h at (x, y) is the largest blurred evidence in
// [x, x + 2^h) × [y, y + 2^h), an upper bound for any finer candidate in that square.
class EvidencePyramid {
 public:
  EvidencePyramid(const OccupancyGrid& grid, const Eigen::Vector2i& min_cell,
                  const Eigen::Vector2i& max_cell, int levels, double blur_cells,
                  float free_penalty)
      : origin_(min_cell),
        width_(max_cell.x() - min_cell.x()),
        height_(max_cell.y() - min_cell.y()) {
    levels_.resize(levels);
    std::vector<float>& base = levels_[0];
    const size_t n = static_cast<size_t>(width_) * height_;
    // The kernel reaches this far: a point that just misses a wall (a beam between two of the
    // map's, a lattice pose half a cell off) still counts, less.
    const int reach = blur_cells > 0 ? static_cast<int>(std::ceil(2 * blur_cells)) : 0;
    std::vector<float> kernel(static_cast<size_t>(reach) + 1, 1.f);
    for (int d = 1; d <= reach; ++d)
      kernel[d] = static_cast<float>(std::exp(-0.5 * d * d / (blur_cells * blur_cells)));
    // Only evidence of a surface counts: unknown and free space score nothing.
    std::vector<float> evidence(n), evidence_free(free_penalty > 0 ? n : 0);
    for (int y = 0; y < height_; ++y) {
      for (int x = 0; x < width_; ++x) {
        const float p = grid.CellProbability(origin_.x() + x, origin_.y() + y);
        const size_t i = static_cast<size_t>(y) * width_ + x;
        evidence[i] = std::max(0.f, 2.f * p - 1.f);
        if (free_penalty > 0) evidence_free[i] = std::max(0.f, 1.f - 2.f * p);
      }
    }
    // A Gaussian factors into rows and columns, and so does the largest weighted neighbour.
    std::vector<float> rows(n);
    for (int y = 0; y < height_; ++y) {
      const float* in = &evidence[static_cast<size_t>(y) * width_];
      float* out = &rows[static_cast<size_t>(y) * width_];
      for (int x = 0; x < width_; ++x) out[x] = in[x];
      for (int x = 0; x < width_; ++x) {
        const float v = in[x];
        if (v <= 0.f) continue;
        for (int d = 1; d <= reach; ++d) {
          const float w = v * kernel[d];
          if (x - d >= 0) out[x - d] = std::max(out[x - d], w);
          if (x + d < width_) out[x + d] = std::max(out[x + d], w);
        }
      }
    }
    base = rows;
    for (int y = 0; y < height_; ++y) {
      const float* in = &rows[static_cast<size_t>(y) * width_];
      for (int x = 0; x < width_; ++x) {
        const float v = in[x];
        if (v <= 0.f) continue;
        for (int d = 1; d <= reach; ++d) {
          const float w = v * kernel[d];
          if (y - d >= 0) {
            float& o = base[static_cast<size_t>(y - d) * width_ + x];
            o = std::max(o, w);
          }
          if (y + d < height_) {
            float& o = base[static_cast<size_t>(y + d) * width_ + x];
            o = std::max(o, w);
          }
        }
      }
    }
    // A point in space the map saw through is evidence against the pose.
    if (free_penalty > 0) {
      for (size_t i = 0; i < n; ++i) {
        if (base[i] <= 0.f && evidence_free[i] > 0.f) base[i] = -free_penalty * evidence_free[i];
      }
    }
    std::vector<float> row_max(n);
    for (int h = 1; h < levels; ++h) {
      const int span = 1 << h;
      const std::vector<float>& src = levels_[0];
      // Sliding-window maximum over [x, x + span) along rows, then along columns.
      for (int y = 0; y < height_; ++y)
        SlidingMax(&src[static_cast<size_t>(y) * width_], 1, width_, span,
                   &row_max[static_cast<size_t>(y) * width_]);
      std::vector<float>& dst = levels_[h];
      dst.resize(n);
      for (int x = 0; x < width_; ++x) SlidingMax(&row_max[x], width_, height_, span, &dst[x]);
    }
  }

  int levels() const { return static_cast<int>(levels_.size()); }
  float At(int level, int cx, int cy) const {
    const int x = cx - origin_.x(), y = cy - origin_.y();
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return 0.f;
    return levels_[level][static_cast<size_t>(y) * width_ + x];
  }

 private:
  // out[i] = max(in[i .. i + span)) over n values spaced by stride.
  static void SlidingMax(const float* in, int stride, int n, int span, float* out) {
    std::deque<int> window;  // indices of decreasing values
    for (int i = n - 1; i >= 0; --i) {
      while (!window.empty() &&
             in[static_cast<size_t>(window.back()) * stride] <= in[static_cast<size_t>(i) * stride])
        window.pop_back();
      window.push_back(i);
      while (window.front() >= i + span) window.pop_front();
      out[static_cast<size_t>(i) * stride] = in[static_cast<size_t>(window.front()) * stride];
    }
  }

  Eigen::Vector2i origin_;
  int width_, height_;
  std::vector<std::vector<float>> levels_;
};

// The weight of each point in the search's score, summing to 1. With bins > 0, normal-space
// weighting (Rusinkiewicz & Levoy 2001, "Efficient variants of the ICP algorithm"): the points are
// binned by the direction of the surface normal (from their neighbours along the scan), and each
// bin holding a surface gets the same total weight. Along a corridor the side walls give most of
// the points but say nothing about the motion along it; the few points on the end wall or a door
// frame do, and unweighted they are drowned by the side walls' small misfits (a map slightly
// bent, a wall half cleared by grazing beams). Points without a normal keep the plain weight.
std::vector<float> SearchWeights(const std::vector<Eigen::Vector2d>& points, int bins) {
  const size_t n = points.size();
  std::vector<float> w(n, n ? 1.0f / static_cast<float>(n) : 0.f);
  if (bins <= 0 || n < 3) return w;
  std::vector<int> bin(n, -1);
  std::vector<int> count(static_cast<size_t>(bins), 0);
  for (size_t i = 1; i + 1 < n; ++i) {
    // A neighbour belongs to the same surface when it is near compared to the range.
    const double reach = 0.2 * points[i].norm();
    if ((points[i - 1] - points[i]).norm() > reach || (points[i + 1] - points[i]).norm() > reach)
      continue;
    const Eigen::Vector2d t = points[i + 1] - points[i - 1];
    // The tangent's direction modulo π, in bins centred on 0, π/bins, ...
    const double a = std::atan2(t.y(), t.x()) / M_PI * bins;  // (−bins, bins]
    const int b = ((static_cast<int>(std::lround(a)) % bins) + bins) % bins;
    bin[i] = b;
    ++count[static_cast<size_t>(b)];
  }
  // A bin needs a few points to be a surface rather than clutter.
  constexpr int kMinBinPoints = 3;
  int surfaces = 0, binned = 0;
  for (int c : count) {
    if (c >= kMinBinPoints) {
      ++surfaces;
      binned += c;
    }
  }
  if (surfaces == 0) return w;
  // The binned points share their plain total weight equally between the surfaces.
  const double binned_total = static_cast<double>(binned) / static_cast<double>(n);
  for (size_t i = 0; i < n; ++i) {
    if (bin[i] < 0 || count[static_cast<size_t>(bin[i])] < kMinBinPoints) continue;
    w[i] = static_cast<float>(binned_total / surfaces / count[static_cast<size_t>(bin[i])]);
  }
  return w;
}

struct Candidate {
  int rotation = 0;
  int dx = 0, dy = 0;  // cell offset of the translation from the window's centre
  float score = 0;
};

}  // namespace

double ScanMatcher::Score(const OccupancyGrid& grid,
                          const std::vector<Eigen::Vector2d>& points_body,
                          const Pose2D& world_T_body, double* log_likelihood) const {
  if (points_body.empty()) {
    if (log_likelihood) *log_likelihood = 0;
    return 0;
  }
  double sum = 0, sum_r2 = 0;
  const double c = std::cos(world_T_body.yaw_rad), s = std::sin(world_T_body.yaw_rad);
  const Eigen::Vector2d& t = world_T_body.translation;
  for (const Eigen::Vector2d& p : points_body) {
    const Eigen::Vector2d w(c * p.x() - s * p.y() + t.x(), s * p.x() + c * p.y() + t.y());
    const double m = grid.SurfaceLikelihood(w, options_.field_sigma_m, nullptr);
    sum += m;
    sum_r2 += (1 - m) * (1 - m);
  }
  if (log_likelihood) {
    const double s = options_.residual_sigma;
    const double n = static_cast<double>(points_body.size());
    *log_likelihood = -sum_r2 / (2 * s * s) * std::min(1.0, options_.independent_samples / n);
  }
  return sum / static_cast<double>(points_body.size());
}

ScanMatch ScanMatcher::Refine(const OccupancyGrid& grid,
                              const std::vector<Eigen::Vector2d>& points_body,
                              const Pose2D& initial, const Pose2D& prior_mean,
                              const Eigen::Matrix3d& prior_information) const {
  // Levenberg-Marquardt on Σ (1 − M(T(ξ) p_i))² (as Kohlbrecher et al. 2011, eq. 7-13, but with M
  // the grid's surface likelihood field instead of its interpolated occupancy), plus the prior. A
  // step is kept only if it lowers the cost: on a field of narrow Gaussians a bare Gauss-Newton
  // step from a point two sigmas off a wall overshoots, and the pose wanders off a good match.
  ScanMatch out;
  const double s2 = options_.residual_sigma * options_.residual_sigma;
  const double k =
      std::max(1.0, static_cast<double>(points_body.size()) / options_.independent_samples);
  // The cost at pose and, when h is given, the normal equations' h and b there (information
  // units: residuals over s², divided by the dependence factor); *sum_m and *sum_r2 get the sums of
  // M and (1 − M)², which give the score and the likelihood without another pass.
  auto evaluate = [&](const Pose2D& pose, Eigen::Matrix3d* h, Eigen::Vector3d* b, double* sum_m,
                      double* sum_r2) {
    double m_total = 0, r2_total = 0;
    if (h) {
      h->setZero();
      b->setZero();
    }
    const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
    for (const Eigen::Vector2d& p : points_body) {
      const Eigen::Vector2d w(c * p.x() - s * p.y() + pose.translation.x(),
                              s * p.x() + c * p.y() + pose.translation.y());
      Eigen::Vector2d g;
      const double m = grid.SurfaceLikelihood(w, options_.field_sigma_m, h ? &g : nullptr);
      m_total += m;
      r2_total += (1 - m) * (1 - m);
      if (!h) continue;
      // ∂w/∂yaw for w = R(yaw) p + t.
      const double dwx = -s * p.x() - c * p.y(), dwy = c * p.x() - s * p.y();
      const Eigen::Vector3d j(g.x(), g.y(), g.x() * dwx + g.y() * dwy);
      *h += j * j.transpose();
      *b += j * (1 - m);
    }
    const Eigen::Vector3d prior_residual(prior_mean.translation.x() - pose.translation.x(),
                                         prior_mean.translation.y() - pose.translation.y(),
                                         NormalizeAngle(prior_mean.yaw_rad - pose.yaw_rad));
    if (h) {
      *h /= s2 * k;
      *b /= s2 * k;
      *h += prior_information;
      *b += prior_information * prior_residual;
    }
    *sum_m = m_total;
    *sum_r2 = r2_total;
    return r2_total / (s2 * k) + prior_residual.dot(prior_information * prior_residual);
  };

  Pose2D pose = initial;
  Eigen::Matrix3d h;
  Eigen::Vector3d b;
  double sum_m = 0, sum_r2 = 0;
  double cost = evaluate(pose, &h, &b, &sum_m, &sum_r2);
  double lambda = 1e-3;
  const double max_step_m = 3 * grid.resolution_m();
  for (int it = 0; it < std::max(1, options_.iterations); ++it) {
    Eigen::Matrix3d damped = h;
    damped.diagonal() += lambda * h.diagonal() + Eigen::Vector3d::Constant(1e-6);
    Eigen::Vector3d step = damped.ldlt().solve(b);
    if (!step.allFinite()) break;
    // Bound a step to a few cells: the linearisation holds only that far.
    const double t = step.head<2>().norm();
    if (t > max_step_m) step *= max_step_m / t;
    if (std::abs(step.z()) > 0.05) step *= 0.05 / std::abs(step.z());
    // A step this small changes nothing whether or not it would lower the cost: at a minimum.
    if (step.head<2>().norm() < options_.converged_step_m &&
        std::abs(step.z()) < options_.converged_step_rad)
      break;
    Pose2D next = pose;
    next.translation += step.head<2>();
    next.yaw_rad = NormalizeAngle(pose.yaw_rad + step.z());
    Eigen::Matrix3d next_h;
    Eigen::Vector3d next_b;
    double next_sum_m = 0, next_sum_r2 = 0;
    const double next_cost = evaluate(next, &next_h, &next_b, &next_sum_m, &next_sum_r2);
    if (next_cost < cost) {
      pose = next;
      cost = next_cost;
      h = next_h;
      b = next_b;
      sum_m = next_sum_m;
      sum_r2 = next_sum_r2;
      lambda = std::max(1e-6, lambda * 0.3);
    } else {
      lambda *= 10;
      if (lambda > 1e6) break;  // no step downhill: at a minimum
    }
  }
  out.world_T_body = pose;
  // As Score at the pose (the same sums).
  const double n = static_cast<double>(std::max<size_t>(1, points_body.size()));
  out.score = points_body.empty() ? 0 : sum_m / n;
  out.log_likelihood = -sum_r2 / (2 * s2) * std::min(1.0, options_.independent_samples / n);
  Eigen::Matrix3d info = h;
  info.diagonal() +=
      Eigen::Vector3d(1e-2, 1e-2, 1e-2);  // bounded covariance where the map says nothing
  out.covariance = info.inverse();
  out.converged = out.score >= options_.min_score;
  return out;
}

ScanMatch ScanMatcher::Search(const OccupancyGrid& grid,
                              const std::vector<Eigen::Vector2d>& points_body,
                              const Pose2D& initial, double window_m, double window_rad) const {
  return Search(grid, points_body, initial, window_m, window_rad, nullptr);
}

ScanMatch ScanMatcher::Search(const OccupancyGrid& grid,
                              const std::vector<Eigen::Vector2d>& points_body,
                              const Pose2D& initial, double window_m, double window_rad,
                              const Eigen::Matrix3d* prior_covariance) const {
  ScanMatch none;
  none.world_T_body = initial;
  Eigen::Vector2i map_min, map_max;
  if (points_body.empty() || !grid.Bounds(&map_min, &map_max)) return none;
  const double res = grid.resolution_m();
  window_m = std::clamp(window_m, res, options_.max_search_m);
  window_rad = std::clamp(window_rad, 0.0, options_.max_search_rad);
  const int window_cells = static_cast<int>(std::ceil(window_m / res));
  // Levels such that the coarsest square spans the window.
  int levels = 1;
  while ((1 << (levels - 1)) < 2 * window_cells + 1 && levels < 8) ++levels;
  const int top_span = 1 << (levels - 1);

  // The scan rotated by each candidate yaw, as cells relative to the window's centre.
  double max_range = 0;
  for (const Eigen::Vector2d& p : points_body) max_range = std::max(max_range, p.norm());
  // An angular step that moves the farthest point by about one cell, at most the option's step.
  const double step_rad =
      std::min(options_.search_step_rad,
               std::acos(std::clamp(
                   1 - res * res / (2 * std::max(max_range * max_range, res * res)), -1.0, 1.0)));
  const int n_rot =
      window_rad > 0 ? static_cast<int>(std::ceil(window_rad / std::max(step_rad, 1e-4))) : 0;
  std::vector<std::vector<Eigen::Vector2i>> rotated(2 * n_rot + 1);
  Eigen::Vector2i scan_min = Eigen::Vector2i::Constant(std::numeric_limits<int>::max());
  Eigen::Vector2i scan_max = Eigen::Vector2i::Constant(std::numeric_limits<int>::min());
  for (int r = -n_rot; r <= n_rot; ++r) {
    Pose2D t = initial;
    t.yaw_rad = initial.yaw_rad + r * step_rad;
    std::vector<Eigen::Vector2i>& cells = rotated[r + n_rot];
    cells.reserve(points_body.size());
    for (const Eigen::Vector2d& p : points_body) {
      const Eigen::Vector2d w = t * p;
      cells.emplace_back(static_cast<int>(std::floor(w.x() / res)),
                         static_cast<int>(std::floor(w.y() / res)));
      scan_min = scan_min.cwiseMin(cells.back());
      scan_max = scan_max.cwiseMax(cells.back());
    }
  }
  // The pyramid covers only what the candidates can touch; beyond the map (and the kernel's reach
  // and a coarse square's span) every value is zero, so clipping there keeps the bounds exact.
  const double blur_cells = options_.search_sigma_m / res;
  const int reach = static_cast<int>(std::ceil(2 * blur_cells));
  const Eigen::Vector2i margin = Eigen::Vector2i::Constant(reach + top_span);
  const Eigen::Vector2i region_min =
      (scan_min - Eigen::Vector2i::Constant(window_cells)).cwiseMax(map_min - margin);
  const Eigen::Vector2i region_max =
      (scan_max + Eigen::Vector2i::Constant(window_cells + top_span)).cwiseMin(map_max + margin);
  if ((region_max.array() <= region_min.array()).any()) return none;
  const EvidencePyramid pyramid(grid, region_min, region_max, levels, blur_cells,
                                static_cast<float>(options_.search_free_penalty));
  const std::vector<float> weights = SearchWeights(points_body, options_.search_normal_bins);
  // The prior's cost in score units, a lower bound over the square of 2^level cells at (dx, dy)
  // (the nearest offset to the window's centre, the translation information's smaller
  // eigenvalue): the bound stays an upper bound of the finer candidates' scores.
  Eigen::Matrix2d info_t = Eigen::Matrix2d::Zero();
  double info_r = 0, info_t_min = 0;
  const double prior_weight = prior_covariance ? options_.search_prior_weight : 0;
  if (prior_weight > 0) {
    const Eigen::Matrix3d info = prior_covariance->inverse();
    if (info.allFinite()) {
      info_t = info.topLeftCorner<2, 2>();
      info_r = info(2, 2);
      info_t_min = std::max(
          0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(info_t, Eigen::EigenvaluesOnly)
                   .eigenvalues()
                   .minCoeff());
    }
  }
  auto penalty = [&](int level, int rotation, int dx, int dy) -> float {
    if (prior_weight <= 0) return 0.f;
    const double yaw = (rotation - n_rot) * step_rad;
    double q = info_r * yaw * yaw;
    if (level == 0) {
      const Eigen::Vector2d t = Eigen::Vector2d(dx, dy) * res;
      q += t.dot(info_t * t);
    } else {
      const int last = (1 << level) - 1;
      const double nx = std::clamp(0, dx, dx + last) * res, ny = std::clamp(0, dy, dy + last) * res;
      q += info_t_min * (nx * nx + ny * ny);
    }
    return static_cast<float>(prior_weight * 0.5 * q);
  };
  auto score = [&](int level, int rotation, int dx, int dy) {
    float sum = 0;
    const std::vector<Eigen::Vector2i>& cells = rotated[rotation];
    for (size_t i = 0; i < cells.size(); ++i)
      sum += weights[i] * pyramid.At(level, cells[i].x() + dx, cells[i].y() + dy);
    return sum - penalty(level, rotation, dx, dy);
  };

  // Branch and bound: best first at each level, pruning squares whose bound is below the best.
  const int top = levels - 1;
  std::vector<Candidate> roots;
  for (int r = 0; r < static_cast<int>(rotated.size()); ++r) {
    for (int dx = -window_cells; dx <= window_cells; dx += top_span) {
      for (int dy = -window_cells; dy <= window_cells; dy += top_span)
        roots.push_back({r, dx, dy, score(top, r, dx, dy)});
    }
  }
  std::sort(roots.begin(), roots.end(),
            [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  Candidate best{0, 0, 0, static_cast<float>(options_.min_score) * 0.5f};
  bool found = false;
  // Depth-first over (candidate, level) with an explicit stack.
  struct Node {
    Candidate c;
    int level;
  };
  std::vector<Node> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, top});
  while (!stack.empty()) {
    const Node node = stack.back();
    stack.pop_back();
    if (node.c.score <= best.score) continue;
    if (node.level == 0) {
      best = node.c;
      found = true;
      continue;
    }
    const int half = 1 << (node.level - 1);
    Candidate children[4] = {};
    int n = 0;
    for (int ox = 0; ox < 2; ++ox) {
      for (int oy = 0; oy < 2; ++oy) {
        const int dx = node.c.dx + ox * half, dy = node.c.dy + oy * half;
        if (dx > window_cells || dy > window_cells) continue;
        children[n++] = {node.c.rotation, dx, dy, score(node.level - 1, node.c.rotation, dx, dy)};
      }
    }
    for (int i = 1; i < n; ++i) {  // ascending, so that the best is explored first
      for (int j = i; j > 0 && children[j].score < children[j - 1].score; --j)
        std::swap(children[j], children[j - 1]);
    }
    for (int i = 0; i < n; ++i) {
      if (children[i].score > best.score) stack.push_back({children[i], node.level - 1});
    }
  }
  if (!found) return none;
  Pose2D coarse = initial;
  coarse.yaw_rad = NormalizeAngle(initial.yaw_rad + (best.rotation - n_rot) * step_rad);
  coarse.translation += Eigen::Vector2d(best.dx, best.dy) * res;
  ScanMatch refined = Refine(grid, points_body, coarse, coarse, Eigen::Matrix3d::Zero());
  refined.search_score = best.score;
  return refined;
}

}  // namespace kestrel::agent::slam
