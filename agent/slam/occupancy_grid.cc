#include "agent/slam/occupancy_grid.h"

#include <algorithm>
#include <cmath>

namespace kestrel::agent::slam {

OccupancyGrid::OccupancyGrid(const OccupancyGridOptions& options) : options_(options) {}

Eigen::Vector2i OccupancyGrid::CellOf(const Eigen::Vector2d& p_world) const {
  return Eigen::Vector2i(static_cast<int>(std::floor(p_world.x() / options_.resolution_m)),
                         static_cast<int>(std::floor(p_world.y() / options_.resolution_m)));
}

Eigen::Vector2d OccupancyGrid::CenterOf(const Eigen::Vector2i& cell) const {
  return (cell.cast<double>() + Eigen::Vector2d::Constant(0.5)) * options_.resolution_m;
}

float OccupancyGrid::LogOdds(const Eigen::Vector2i& cell) const {
  const int tx = FloorDiv(cell.x()), ty = FloorDiv(cell.y());
  const Tile* t = TileAt(tx, ty);
  if (!t) return 0;
  return t->log_odds[(cell.y() - ty * kTileCells) * kTileCells + (cell.x() - tx * kTileCells)];
}

double OccupancyGrid::Probability(const Eigen::Vector2d& p_world) const {
  const Eigen::Vector2i c = CellOf(p_world);
  return CellProbability(c.x(), c.y());
}

namespace {

template <typename CellValue>
double Interpolate(const Eigen::Vector2d& p_world, double resolution_m, const CellValue& value,
                   Eigen::Vector2d* gradient) {
  // Between the four surrounding cell centres (Kohlbrecher et al., Hector SLAM, eq. 4-6).
  const double inv = 1.0 / resolution_m;
  const double gx = p_world.x() * inv - 0.5, gy = p_world.y() * inv - 0.5;
  const double fx = std::floor(gx), fy = std::floor(gy);
  const int cx = static_cast<int>(fx), cy = static_cast<int>(fy);
  const double ax = gx - fx, ay = gy - fy;
  const double p00 = value(cx, cy), p10 = value(cx + 1, cy);
  const double p01 = value(cx, cy + 1), p11 = value(cx + 1, cy + 1);
  if (gradient) {
    gradient->x() = ((1 - ay) * (p10 - p00) + ay * (p11 - p01)) * inv;
    gradient->y() = ((1 - ax) * (p01 - p00) + ax * (p11 - p10)) * inv;
  }
  return (1 - ay) * ((1 - ax) * p00 + ax * p10) + ay * ((1 - ax) * p01 + ax * p11);
}

}  // namespace

double OccupancyGrid::InterpolatedProbability(const Eigen::Vector2d& p_world,
                                              Eigen::Vector2d* gradient) const {
  return Interpolate(
      p_world, options_.resolution_m, [this](int x, int y) { return CellProbability(x, y); },
      gradient);
}

double OccupancyGrid::SurfaceLikelihood(const Eigen::Vector2d& p_world, double sigma_m,
                                        Eigen::Vector2d* gradient) const {
  const double inv_res = 1.0 / options_.resolution_m;
  const double gx = std::floor(p_world.x() * inv_res), gy = std::floor(p_world.y() * inv_res);
  const int cx = static_cast<int>(gx), cy = static_cast<int>(gy);
  const float inv_2s2 = static_cast<float>(1.0 / (2 * sigma_m * sigma_m));
  const float res = static_cast<float>(options_.resolution_m);
  // p relative to its cell's corner, in float: the cells are near, so nothing is lost.
  const float px = static_cast<float>(p_world.x() - gx * options_.resolution_m);
  const float py = static_cast<float>(p_world.y() - gy * options_.resolution_m);
  // The largest evidence × exp(−d²/2σ²) is the largest ln(evidence) − d²/2σ²: one exp at the end.
  float best = kNoSurface, best_dx = 0, best_dy = 0;
  auto consider = [&](const Tile* t, int i, int ox, int oy) {
    const float le = t->log_evidence[i];
    if (le == kNoSurface) return;
    const float dx = px - (static_cast<float>(ox) + 0.5f) * res - t->hit_dx[i];
    const float dy = py - (static_cast<float>(oy) + 0.5f) * res - t->hit_dy[i];
    const float v = le - (dx * dx + dy * dy) * inv_2s2;
    if (v > best) {
      best = v;
      best_dx = dx;
      best_dy = dy;
    }
  };
  // Most 3 × 3 blocks lie inside one tile: look it up once.
  const int ctx = FloorDiv(cx), cty = FloorDiv(cy);
  const int lx = cx - ctx * kTileCells, ly = cy - cty * kTileCells;
  if (lx > 0 && ly > 0 && lx < kTileCells - 1 && ly < kTileCells - 1) {
    const Tile* const t = TileAt(ctx, cty);
    if (t) {
      for (int oy = -1; oy <= 1; ++oy) {
        const int row = (ly + oy) * kTileCells + lx;
        for (int ox = -1; ox <= 1; ++ox) consider(t, row + ox, ox, oy);
      }
    }
  } else {
    for (int oy = -1; oy <= 1; ++oy) {
      const int y = cy + oy, ty = FloorDiv(y);
      for (int ox = -1; ox <= 1; ++ox) {
        const int x = cx + ox, tx = FloorDiv(x);
        const Tile* t = TileAt(tx, ty);
        if (t) consider(t, (y - ty * kTileCells) * kTileCells + (x - tx * kTileCells), ox, oy);
      }
    }
  }
  if (best == kNoSurface) {
    if (gradient) gradient->setZero();
    return 0;
  }
  const float m = std::exp(best);
  if (gradient) *gradient = Eigen::Vector2d(best_dx, best_dy) * (-m * 2 * inv_2s2);
  return m;
}

void OccupancyGrid::Grow(int tx, int ty) {
  if (tiles_x_ > 0 && tx >= tile_origin_.x() && ty >= tile_origin_.y() &&
      tx < tile_origin_.x() + tiles_x_ && ty < tile_origin_.y() + tiles_y_)
    return;
  // Grow by at least half again in the direction needed, so that a flight costs few regrowths.
  Eigen::Vector2i lo = tile_origin_, hi = tile_origin_ + Eigen::Vector2i(tiles_x_, tiles_y_);
  if (tiles_x_ == 0) {
    lo = Eigen::Vector2i(tx - 2, ty - 2);
    hi = Eigen::Vector2i(tx + 3, ty + 3);
  } else {
    const int mx = std::max(2, tiles_x_ / 2), my = std::max(2, tiles_y_ / 2);
    if (tx < lo.x()) lo.x() = tx - mx;
    if (ty < lo.y()) lo.y() = ty - my;
    if (tx >= hi.x()) hi.x() = tx + 1 + mx;
    if (ty >= hi.y()) hi.y() = ty + 1 + my;
  }
  const int nx = hi.x() - lo.x(), ny = hi.y() - lo.y();
  std::vector<std::shared_ptr<Tile>> grown(static_cast<size_t>(nx) * ny);
  for (int y = 0; y < tiles_y_; ++y) {
    for (int x = 0; x < tiles_x_; ++x) {
      const int gx = x + tile_origin_.x() - lo.x(), gy = y + tile_origin_.y() - lo.y();
      grown[static_cast<size_t>(gy) * nx + gx] =
          std::move(tiles_[static_cast<size_t>(y) * tiles_x_ + x]);
    }
  }
  tiles_ = std::move(grown);
  tile_origin_ = lo;
  tiles_x_ = nx;
  tiles_y_ = ny;
}

OccupancyGrid::Tile* OccupancyGrid::MutableTile(const Eigen::Vector2i& cell, int* index) {
  const int tx = FloorDiv(cell.x()), ty = FloorDiv(cell.y());
  Grow(tx, ty);
  std::shared_ptr<Tile>& tile =
      tiles_[static_cast<size_t>(ty - tile_origin_.y()) * tiles_x_ + (tx - tile_origin_.x())];
  if (!tile) {
    tile = std::make_shared<Tile>();
  } else if (tile.use_count() > 1) {
    tile = std::make_shared<Tile>(*tile);  // shared with another particle: copy before writing
  }
  *index = (cell.y() - ty * kTileCells) * kTileCells + (cell.x() - tx * kTileCells);
  return tile.get();
}

void OccupancyGrid::Add(const Eigen::Vector2i& cell, float delta,
                        const Eigen::Vector2d* hit_world) {
  int i = 0;
  Tile* t = MutableTile(cell, &i);
  const float m = static_cast<float>(options_.max_log_odds);
  t->log_odds[i] = std::clamp(t->log_odds[i] + delta, -m, m);
  t->probability[i] = 1.0f - 1.0f / (1.0f + std::exp(t->log_odds[i]));
  if (hit_world) {
    // A running mean that keeps adapting (at most 1000 returns' memory).
    const Eigen::Vector2d offset = *hit_world - CenterOf(cell);
    if (t->hits[i] < 1000) ++t->hits[i];
    const float w = 1.0f / t->hits[i];
    t->hit_dx[i] += w * (static_cast<float>(offset.x()) - t->hit_dx[i]);
    t->hit_dy[i] += w * (static_cast<float>(offset.y()) - t->hit_dy[i]);
  }
  const float evidence = 2.f * t->probability[i] - 1.f;
  t->log_evidence[i] = t->hits[i] > 0 && evidence > 0.f ? std::log(evidence) : kNoSurface;
  if (empty_) {
    min_cell_ = cell;
    max_cell_ = cell + Eigen::Vector2i::Ones();
    empty_ = false;
  } else {
    min_cell_ = min_cell_.cwiseMin(cell);
    max_cell_ = max_cell_.cwiseMax(cell + Eigen::Vector2i::Ones());
  }
}

double OccupancyGrid::FreeGap(const std::vector<Eigen::Vector2d>& ends, size_t k,
                              const Eigen::Vector2d& ray, double length) const {
  const double res = options_.resolution_m;
  if (options_.max_grazing_gap_m <= res || length <= 0) return res;
  // The surface's direction from the neighbouring returns, when they lie on the same surface
  // (near compared to the range: a step to another object is no tangent).
  const double reach = 0.2 * length;
  const Eigen::Vector2d& p = ends[k];
  const bool before = k > 0 && ends[k - 1].allFinite() && (ends[k - 1] - p).norm() <= reach;
  const bool after =
      k + 1 < ends.size() && ends[k + 1].allFinite() && (ends[k + 1] - p).norm() <= reach;
  if (!before && !after) return res;
  const Eigen::Vector2d tangent = (after ? ends[k + 1] : p) - (before ? ends[k - 1] : p);
  const double t = tangent.norm();
  if (t <= 0) return res;
  const double sin_incidence =
      std::abs(ray.x() * tangent.y() - ray.y() * tangent.x()) / (length * t);
  // Steeper than 30°, a ray crosses a wall's cell within two cells of its end anyway.
  if (sin_incidence >= 0.5) return res;
  return std::clamp(res / std::max(sin_incidence, 1e-3), res, options_.max_grazing_gap_m);
}

void OccupancyGrid::InsertRays(const Eigen::Vector2d& origin_world,
                               const std::vector<Eigen::Vector2d>& ends_world,
                               const std::vector<uint8_t>& hit) {
  const Eigen::Vector2i o = CellOf(origin_world);
  const float hit_l = static_cast<float>(options_.hit_log_odds);
  const float miss_l = static_cast<float>(options_.miss_log_odds);
  for (size_t k = 0; k < ends_world.size(); ++k) {
    if (!ends_world[k].allFinite()) continue;
    const Eigen::Vector2i e = CellOf(ends_world[k]);
    // Free space ends at least a cell short of the return: a ray ending just behind a cell
    // boundary would otherwise clear the cell in front of it, and every wall would sit half a
    // cell too deep. At grazing incidence, further (see max_grazing_gap_m).
    const Eigen::Vector2d ray = ends_world[k] - origin_world;
    const double length = ray.norm();
    const double gap = std::min(length, FreeGap(ends_world, k, ray, length));
    const Eigen::Vector2i f =
        length > options_.resolution_m ? CellOf(ends_world[k] - ray * (gap / length)) : o;
    // Bresenham from the origin's cell up to (not including) that cell.
    int x = o.x(), y = o.y();
    const int dx = std::abs(f.x() - x), dy = -std::abs(f.y() - y);
    const int sx = x < f.x() ? 1 : -1, sy = y < f.y() ? 1 : -1;
    int err = dx + dy;
    while (x != f.x() || y != f.y()) {
      Add({x, y}, miss_l);
      const int e2 = 2 * err;
      if (e2 >= dy) {
        err += dy;
        x += sx;
      }
      if (e2 <= dx) {
        err += dx;
        y += sy;
      }
    }
    if (k < hit.size() && hit[k]) Add(e, hit_l, &ends_world[k]);
  }
}

bool OccupancyGrid::Bounds(Eigen::Vector2i* min_cell, Eigen::Vector2i* max_cell) const {
  if (empty_) return false;
  *min_cell = min_cell_;
  *max_cell = max_cell_;
  return true;
}

size_t OccupancyGrid::tiles() const {
  size_t n = 0;
  for (const auto& t : tiles_) n += t != nullptr;
  return n;
}

size_t OccupancyGrid::unshared_bytes() const {
  size_t n = tiles_.capacity() * sizeof(std::shared_ptr<Tile>);
  for (const auto& t : tiles_) {
    if (t && t.use_count() == 1) n += sizeof(Tile);
  }
  return n;
}

}  // namespace kestrel::agent::slam
