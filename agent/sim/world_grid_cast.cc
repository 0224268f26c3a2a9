// The camera's grid cast: rays through a pinhole's pixels share work with their neighbours. A
// lattice every few pixels is cast in full; the pixels between meet only the surfaces their block's
// corners met, and take their texture from the corners.

#include <algorithm>

#include "agent/sim/internal/world_internal.h"
#include "agent/sim/world.h"

namespace kestrel::agent::sim {

using internal::IntersectSolid;
using internal::Texture;
using namespace internal::surface;

bool World::CastOnSurface(uint32_t id, const Eigen::Vector3d& o, const Eigen::Vector3d& dir,
                          double max_t, const std::vector<Solid>& moving, SurfaceHit* hit,
                          bool shade) const {
  const uint32_t index = id & ~kKindMask;
  switch (id & kKindMask) {
    case kFaceSurface: {
      const Plane& plane = planes_[index];
      const double den = plane.n.dot(dir);
      if (den <= 1e-12) return false;
      const double t = (plane.d - plane.n.dot(o)) / den;
      if (t <= 0 || t > max_t) return false;
      FillFaceHit(static_cast<int>(index), t, o, dir, hit, shade);
      return true;
    }
    case kTubeSurface:
      return HitTube(static_cast<Wall>(index >> 20), static_cast<int>(index & 0xFFFFF), o, dir, 0,
                     max_t, hit, shade);
    case kOpeningSurface: {
      const Opening& op = openings[index];
      const Plane& plane = planes_[static_cast<size_t>(op.wall)];
      const double den = plane.n.dot(dir);
      if (den <= 1e-12) return false;
      return CastOpening(op, o, dir, (plane.d - plane.n.dot(o)) / den, max_t, hit);
    }
    case kSolidSurface:
    case kMovingSurface: {
      const bool is_moving = (id & kKindMask) == kMovingSurface;
      const Solid& s = is_moving ? moving[index] : solids[index];
      double t = 0;
      Eigen::Vector3d n;
      if (!IntersectSolid(s, o, dir, dir.cwiseInverse(), &t, &n) || t > max_t) return false;
      hit->distance_m = t;
      hit->point_world = o + t * dir;
      hit->normal_world = n;
      hit->material = s.material;
      hit->target_id = s.target_id;
      const Eigen::Vector3d& p = hit->point_world;
      if (shade)
        hit->albedo_rgb =
            is_moving
                ? s.albedo_rgb
                : Eigen::Vector3f(s.albedo_rgb *
                                  (0.75f + 0.5f * Texture(p.x() + p.y(), p.z() + 0.7 * p.x())));
      hit->what =
          is_moving ? std::string_view(moving_obstacles[index].name) : std::string_view(s.name);
      hit->surface_id = id;
      return true;
    }
  }
  return false;
}

void World::CastGridWith(const Eigen::Vector3d& o, const Eigen::Vector3d& corner,
                         const Eigen::Vector3d& step_column, const Eigen::Vector3d& step_row,
                         int columns, int rows, double max_range_m,
                         const std::vector<Solid>& moving, SurfaceHit* hits, uint8_t* hit_mask,
                         int first_row) const {
  // Full casts on a lattice every kBlock pixels; inside a block whose four corners met the same
  // surface, each pixel is intersected with that surface alone. A feature narrower than a block
  // that falls between lattice rays can be missed; at the camera's resolutions that is under 4
  // pixels.
  constexpr int kBlock = 4;
  auto ray = [&](int i, int j) {
    return Eigen::Vector3d((corner + i * step_column + j * step_row).normalized());
  };
  auto full = [&](int i, int j) {
    const auto h = CastRayWith(o, ray(i, j), max_range_m, moving);
    hit_mask[j * columns + i] = h ? 1 : 0;
    if (h) hits[j * columns + i] = *h;
  };
  if (rows == 1 || columns == 1) {  // no blocks to share work in
    for (int j = first_row; j < rows; ++j) {
      for (int i = 0; i < columns; ++i) full(i, j);
    }
    return;
  }
  auto lattice = [&](int i, int n) { return i % kBlock == 0 || i == n - 1; };
  for (int j = first_row; j < rows; ++j) {
    if (!lattice(j, rows)) continue;
    for (int i = 0; i < columns; ++i) {
      if (lattice(i, columns)) full(i, j);
    }
  }
  for (int j0 = 0; j0 < rows - 1; j0 += kBlock) {
    const int j1 = std::min(j0 + kBlock, rows - 1);
    for (int i0 = 0; i0 < columns - 1; i0 += kBlock) {
      const int i1 = std::min(i0 + kBlock, columns - 1);
      const int c[4] = {j0 * columns + i0, j0 * columns + i1, j1 * columns + i0, j1 * columns + i1};
      const bool same = hit_mask[c[0]] && hit_mask[c[1]] && hit_mask[c[2]] && hit_mask[c[3]] &&
                        hits[c[0]].surface_id != 0 &&
                        hits[c[0]].surface_id == hits[c[1]].surface_id &&
                        hits[c[0]].surface_id == hits[c[2]].surface_id &&
                        hits[c[0]].surface_id == hits[c[3]].surface_id;
      const uint32_t id = hits[c[0]].surface_id;
      // A block on one surface takes its corners' albedo, interpolated: the texture varies far less
      // over a block than over a texel.
      // On one target too, unless the corners' colours differ (a crack's edge runs through).
      bool smooth = same;
      for (int k = 1; k < 4 && smooth; ++k) {
        smooth = hits[c[k]].target_id == hits[c[0]].target_id &&
                 (hits[c[k]].albedo_rgb - hits[c[0]].albedo_rgb).cwiseAbs().maxCoeff() < 0.05f;
      }
      const float wi = 1.0f / static_cast<float>(i1 - i0), wj = 1.0f / static_cast<float>(j1 - j0);
      // The corners' distinct surfaces, when all four hit and none is an opening (whose wall plane
      // would hide its recess).
      uint32_t candidates[4];
      int n_candidates = 0;
      if (!same) {
        for (int k = 0; k < 4; ++k) {
          const uint32_t sid = hits[c[k]].surface_id;
          if (!hit_mask[c[k]] || sid == 0 || (sid & kKindMask) == kOpeningSurface) {
            n_candidates = 0;
            break;
          }
          if (std::find(candidates, candidates + n_candidates, sid) == candidates + n_candidates) {
            candidates[n_candidates++] = sid;
          }
        }
      }
      // The block's pixels but its lattice corners, and its last column and row when they are the
      // next block's first.
      const int i_end = i1 == columns - 1 ? i1 : i1 - 1, j_end = j1 == rows - 1 ? j1 : j1 - 1;
      for (int j = std::max(j0, first_row); j <= j_end; ++j) {
        const bool lattice_row = lattice(j, rows);
        const Eigen::Vector3d row_ray = corner + j * step_row;
        // The corners' albedo interpolated down to this row, then across it.
        const float b = static_cast<float>(j - j0) * wj;
        const Eigen::Vector3f left = (1 - b) * hits[c[0]].albedo_rgb + b * hits[c[2]].albedo_rgb;
        const Eigen::Vector3f across =
            (1 - b) * hits[c[1]].albedo_rgb + b * hits[c[3]].albedo_rgb - left;
        for (int i = i0; i <= i_end; ++i) {
          if (lattice_row && (i == i0 || i == i1)) continue;  // cast already
          const Eigen::Vector3d dir = (row_ray + i * step_column).normalized();
          SurfaceHit& out = hits[j * columns + i];
          if (smooth && CastOnSurface(id, o, dir, max_range_m, moving, &out, /*shade=*/false)) {
            out.albedo_rgb = left + (static_cast<float>(i - i0) * wi) * across;
            out.target_id = hits[c[0]].target_id;
            out.material = hits[c[0]].material;
            hit_mask[j * columns + i] = 1;
          } else if (!smooth && same && CastOnSurface(id, o, dir, max_range_m, moving, &out)) {
            hit_mask[j * columns + i] = 1;
          } else if (n_candidates > 0) {
            // An edge between surfaces (a tube and the fin behind it): the nearest of the corners'.
            SurfaceHit best, trial;
            bool any = false;
            for (int k = 0; k < n_candidates; ++k) {
              if (CastOnSurface(candidates[k], o, dir, max_range_m, moving, &trial) &&
                  (!any || trial.distance_m < best.distance_m)) {
                best = trial;
                any = true;
              }
            }
            if (any) {
              out = best;
              hit_mask[j * columns + i] = 1;
            } else {
              full(i, j);
            }
          } else {
            full(i, j);
          }
        }
      }
    }
  }
}

void World::CastGrid(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& corner,
                     const Eigen::Vector3d& step_column, const Eigen::Vector3d& step_row,
                     int columns, int rows, double max_range_m, SurfaceHit* hits, uint8_t* hit_mask,
                     int first_row) const {
  CastGridWith(origin_world, corner, step_column, step_row, columns, rows, max_range_m,
               moving_at_start_, hits, hit_mask, first_row);
}

void WorldView::CastGrid(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& corner,
                         const Eigen::Vector3d& step_column, const Eigen::Vector3d& step_row,
                         int columns, int rows, double max_range_m, SurfaceHit* hits,
                         uint8_t* hit_mask, int first_row) const {
  world_->CastGridWith(origin_world, corner, step_column, step_row, columns, rows, max_range_m,
                       moving_, hits, hit_mask, first_row);
}

}  // namespace kestrel::agent::sim
