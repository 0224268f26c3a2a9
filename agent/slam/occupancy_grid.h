#pragma once
// A particle's occupancy grid for the scan-matching proposal: log-odds cells in square tiles that
// particles share after resampling and copy only when they write one (copy on write), so 30
// particles cost little more than one map where their histories agree.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

namespace kestrel::agent::slam {

struct OccupancyGridOptions {
  double resolution_m = 0.05;
  // Log-odds added per observation (hit, pass) and the clamp.
  double hit_log_odds = 1.5;
  double miss_log_odds = -0.4;
  double max_log_odds = 3.5;
  // A beam that meets a wall at a grazing angle runs along it over its last cells, and clearing
  // them eats the wall that steeper beams saw (a tube row passed at 1.4 m, a narrow corridor seen
  // from its end): the wall's evidence moves behind it and the pose estimate toward it. So free
  // space ends resolution / sin(incidence) short of the return (the incidence from the
  // neighbouring returns), at most this far (incidences past 80°: there the tangent of a noisy,
  // sparse far return is little better than a guess; at 0.5 m the along-track estimate in
  // planar_slam_test's corridor fell 0.3 % behind); 0: always one cell short.
  double max_grazing_gap_m = 0.3;
};

class OccupancyGrid {
 public:
  static constexpr int kTileCells = 32;  // a tile is kTileCells × kTileCells cells
  static int FloorDiv(int c) {
    return c >= 0 ? c / kTileCells : -((-c + kTileCells - 1) / kTileCells);
  }

  explicit OccupancyGrid(const OccupancyGridOptions& options);

  // Marks the cells along each ray from origin to short of its end point as free (see
  // max_grazing_gap_m; ends_world in scan order, so that neighbours give the incidence) and the
  // end cell as occupied (when hit[i]; an end without a return only clears the way).
  void InsertRays(const Eigen::Vector2d& origin_world,
                  const std::vector<Eigen::Vector2d>& ends_world, const std::vector<uint8_t>& hit);

  // Occupancy probability in [0, 1] of the cell holding p (0.5 where never observed).
  double Probability(const Eigen::Vector2d& p_world) const;
  // Bilinearly interpolated probability and its gradient in world units (Hector SLAM's map access).
  double InterpolatedProbability(const Eigen::Vector2d& p_world, Eigen::Vector2d* gradient) const;
  // How well a surface explains a point, in [0, 1], and its gradient: over the 3 × 3 cells around
  // p, the largest of evidence × exp(−d² / 2σ²), with the evidence max(0, 2p − 1) and d the
  // distance to the mean of the returns in that cell (a likelihood field with sub-cell accuracy;
  // unknown space explains nothing, so it cannot pull points out of the free space).
  double SurfaceLikelihood(const Eigen::Vector2d& p_world, double sigma_m,
                           Eigen::Vector2d* gradient) const;

  double resolution_m() const { return options_.resolution_m; }
  // Cell index of a world point and the centre of a cell.
  Eigen::Vector2i CellOf(const Eigen::Vector2d& p_world) const;
  Eigen::Vector2d CenterOf(const Eigen::Vector2i& cell) const;
  // Log-odds of a cell (0 when unknown).
  float LogOdds(const Eigen::Vector2i& cell) const;
  // The bounding box of the cells written so far (min inclusive, max exclusive); empty if none.
  bool Bounds(Eigen::Vector2i* min_cell, Eigen::Vector2i* max_cell) const;
  // Tiles written, and the bytes of those this grid does not share with another (memory
  // accounting).
  size_t tiles() const;
  size_t unshared_bytes() const;
  // Probability of a cell (0.5 when unknown): the matcher's fast path.
  float CellProbability(int cx, int cy) const {
    const int tx = FloorDiv(cx), ty = FloorDiv(cy);
    const Tile* t = TileAt(tx, ty);
    if (!t) return 0.5f;
    return t->probability[(cy - ty * kTileCells) * kTileCells + (cx - tx * kTileCells)];
  }

 private:
  // How far short of ends[k] the free space of its ray ends (max_grazing_gap_m).
  double FreeGap(const std::vector<Eigen::Vector2d>& ends, size_t k, const Eigen::Vector2d& ray,
                 double length) const;
  struct Tile {
    float log_odds[kTileCells * kTileCells] = {};
    float
        probability[kTileCells * kTileCells];  // kept beside the log-odds: matching reads it often
    // The mean of the returns that fell in each cell, from the cell's centre: where the surface is
    // inside the cell, which a probability per cell cannot say.
    float hit_dx[kTileCells * kTileCells] = {};
    float hit_dy[kTileCells * kTileCells] = {};
    uint16_t hits[kTileCells * kTileCells] = {};
    // ln(2p − 1) where the cell holds returns and p > 0.5, else kNoSurface: SurfaceLikelihood
    // compares its candidates in the log domain and takes a single exp.
    float log_evidence[kTileCells * kTileCells];
    Tile() {
      for (float& p : probability) p = 0.5f;
      for (float& e : log_evidence) e = kNoSurface;
    }
  };
  static constexpr float kNoSurface = -1e30f;
  // The tile holding a cell, or null; tiles live in a dense array that grows to cover what is
  // written, so a lookup is arithmetic, not a hash.
  const Tile* TileAt(int tx, int ty) const {
    const int ix = tx - tile_origin_.x(), iy = ty - tile_origin_.y();
    if (ix < 0 || iy < 0 || ix >= tiles_x_ || iy >= tiles_y_) return nullptr;
    return tiles_[static_cast<size_t>(iy) * tiles_x_ + ix].get();
  }
  Tile* MutableTile(const Eigen::Vector2i& cell, int* index);
  void Grow(int tx, int ty);
  void Add(const Eigen::Vector2i& cell, float delta, const Eigen::Vector2d* hit_world = nullptr);

  OccupancyGridOptions options_;
  Eigen::Vector2i tile_origin_{0, 0};  // tile index of tiles_[0]
  int tiles_x_ = 0, tiles_y_ = 0;
  std::vector<std::shared_ptr<Tile>> tiles_;  // row-major, null where nothing was written
  Eigen::Vector2i min_cell_{0, 0}, max_cell_{0, 0};
  bool empty_ = true;
};

}  // namespace kestrel::agent::slam
