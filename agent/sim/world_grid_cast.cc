// The camera's grid cast: rays through a pinhole's pixels share work with their neighbours. A
// lattice every few pixels is cast in full; the pixels between meet only the surfaces their block's
// corners met, and take their texture from the corners. Full casts (the lattice's, and grids of one
// ray or one line) find what CastRay finds by a leaner path: the camera's single rays come here.

#include <algorithm>
#include <cmath>
#include <limits>

#include "agent/sim/internal/world_internal.h"
#include "agent/sim/world.h"

namespace kestrel::agent::sim {

using internal::IntersectSolid;
using internal::Texture;
using internal::TubeSurface;
using namespace internal::surface;

namespace {

constexpr double kRayEpsilon = 1e-9;  // world.cc's kEps: a hit nearer than this is the origin's own
constexpr int kMaxTubesPerRay = 256;  // world.cc's

// Along-wall coordinate u and the wall's plane-normal axis (as in world.cc).
int UAxis(Wall w) { return (w == Wall::kXMin || w == Wall::kXMax) ? 1 : 0; }
int NAxis(Wall w) { return (w == Wall::kXMin || w == Wall::kXMax) ? 0 : 1; }

}  // namespace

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
  const TubeLining* lining = shell.lining ? &*shell.lining : nullptr;

  // Rays cast in full (the lattice's, and those of grids too thin for blocks) meet what
  // CastRayWith meets, by its arithmetic but for a leaner tube search: walls the ray moves away
  // from are skipped at once, and the slab and the candidate tubes are found with one division
  // where CastTubes chains two pairs of them (its latency was the largest part of a camera frame).
  double radius = 0, pitch = 0, inverse_pitch = 0;
  if (lining) {
    radius = lining->tube_diameter_m / 2;
    pitch = lining->tube_pitch_m;
    inverse_pitch = 1 / pitch;
  }
  // World::CastTubes: the first tube of wall k along the ray within t_max, shaded.
  auto cast_tubes = [&](int k, const Eigen::Vector3d& dir, double t_max, SurfaceHit* hit) {
    const Wall w = static_cast<Wall>(k);
    const int na = NAxis(w), ua = UAxis(w);
    const double inward = k % 2 == 0 ? 1 : -1;  // World::WallInwardNormal along na
    const double toward = -(inward * dir[na]);  // speed toward the wall plane
    if (toward <= 1e-12) return false;
    const double plane = WallPlane(w);
    const double depth = inward * o[na] - inward * plane;  // the origin's, in front of the wall
    const double inverse_toward = 1 / toward;
    const double t_a = std::max(0.0, (depth - radius) * inverse_toward);
    const double t_b = std::min(depth * inverse_toward, t_max);
    if (t_a >= t_b) return false;
    const double u_a = o[ua] + t_a * dir[ua], u_b = o[ua] + t_b * dir[ua];
    const double u0 = pitch / 2;  // the first tube's axis, half a pitch from the corner
    const int k_lo =
        static_cast<int>(std::floor((std::min(u_a, u_b) - radius - u0) * inverse_pitch)) + 1;
    const int k_hi =
        static_cast<int>(std::floor((std::max(u_a, u_b) + radius - u0) * inverse_pitch));
    const int step = dir[ua] >= 0 ? 1 : -1;
    const bool has_openings = !wall_index_[k].openings.empty();
    const double dn = dir[na], du = dir[ua];
    const double a = dn * dn + du * du;
    if (a < 1e-18) return false;
    const int last_tube = static_cast<int>(std::floor((shell.size_m[ua] - radius - u0) / pitch));
    for (int n = 0, tube = step > 0 ? k_lo : k_hi;
         n < kMaxTubesPerRay && (step > 0 ? tube <= k_hi : tube >= k_lo); ++n, tube += step) {
      if (tube < 0 || tube > last_tube) continue;
      // World::HitTube: a circle in the (n, u) plane, centred on the wall plane.
      const double uc = u0 + tube * pitch;
      const double px = o[na] - plane, py = o[ua] - uc;
      const double b = px * dn + py * du;
      const double c = px * px + py * py - radius * radius;
      const double disc = b * b - a * c;
      if (disc < 0) continue;
      const double root = std::sqrt(disc);
      double t = (-b - root) / a;
      if (t <= kRayEpsilon) t = c < 0 ? -1 : (-b + root) / a;
      if (t <= kRayEpsilon || t < t_a - 1e-9 || t > t_b) continue;
      const double z = o.z() + t * dir.z();
      if (z < lining->z_min_m || z > lining->z_max_m) continue;
      if (has_openings && OpeningAt(w, uc, z)) continue;
      const Eigen::Vector3d p = o + t * dir;
      Eigen::Vector3d normal = Eigen::Vector3d::Zero();
      normal[na] = p[na] - plane;
      normal[ua] = p[ua] - uc;
      hit->distance_m = t;
      hit->point_world = p;
      hit->normal_world = normal / radius;
      int target = -1;
      hit->albedo_rgb = WallAlbedo(w, p[ua], z, true, &target);
      hit->target_id = target;
      hit->material = target >= 0 ? Material::kTarget : Material::kTube;
      hit->what = "tube";
      hit->surface_id = TubeSurface(w, tube);
      return true;
    }
    return false;
  };
  // World::CastRayWith: the shell (World::CastShell), then the solids and the moving boxes.
  auto cast_full = [&](const Eigen::Vector3d& dir, SurfaceHit* hit) {
    *hit = SurfaceHit();
    bool shell_hit = false;
    double t_exit = std::numeric_limits<double>::infinity();
    const Plane* exit = nullptr;
    for (const Plane& plane : planes_) {  // leaving the convex chamber: the nearest plane ahead
      const double den = plane.n.dot(dir);
      if (den <= 1e-12) continue;
      const double t = (plane.d - plane.n.dot(o)) / den;
      if (t < t_exit) {
        t_exit = t;
        exit = &plane;
      }
    }
    if (exit) {
      t_exit = std::max(t_exit, 0.0);
      for (int k = 0; k < 4 && lining && !shell_hit; ++k) {
        shell_hit = lining->walls[k] && cast_tubes(k, dir, std::min(t_exit, max_range_m), hit);
      }
      if (!shell_hit && t_exit <= max_range_m && !(exit->face == 4 && shell.hopper)) {
        const Eigen::Vector3d p = o + t_exit * dir;
        const Opening* opening = nullptr;
        if (exit->face < 4) {
          const Wall w = static_cast<Wall>(exit->face);
          opening = OpeningAt(w, p[UAxis(w)], p.z());
        }
        if (opening) {
          shell_hit = CastOpening(*opening, o, dir, t_exit, max_range_m, hit);
        } else {
          FillFaceHit(exit->face, t_exit, o, dir, hit);
          shell_hit = true;
        }
      }
    }
    double best = shell_hit ? hit->distance_m : max_range_m;
    const double before = best;
    SurfaceHit solid_hit;
    CastSolidsInGrid(o, dir, &best, &solid_hit);
    const Eigen::Vector3d inv = dir.cwiseInverse();
    for (size_t i = 0; i < moving.size(); ++i) {
      const Solid& s = moving[i];
      double t = 0;
      Eigen::Vector3d n;
      if (IntersectSolid(s, o, dir, inv, &t, &n) && t < best) {
        best = t;
        solid_hit.distance_m = t;
        solid_hit.point_world = o + t * dir;
        solid_hit.normal_world = n;
        solid_hit.material = s.material;
        solid_hit.albedo_rgb = s.albedo_rgb;
        solid_hit.target_id = -1;
        solid_hit.surface_id = kMovingSurface | static_cast<uint32_t>(i);
        solid_hit.what = i < moving_obstacles.size() ? std::string_view(moving_obstacles[i].name)
                                                     : std::string_view();
      }
    }
    if (best < before) {
      *hit = solid_hit;
      return true;
    }
    return shell_hit;
  };
  auto full = [&](int i, int j) {
    const Eigen::Vector3d dir = (corner + i * step_column + j * step_row).normalized();
    hit_mask[j * columns + i] = cast_full(dir, &hits[j * columns + i]) ? 1 : 0;
  };
  if (rows == 1 || columns == 1) {  // no blocks to share work in
    for (int j = first_row; j < rows; ++j) {
      for (int i = 0; i < columns; ++i) full(i, j);
    }
    return;
  }

  // A block's surface, with the terms of its intersection that depend on the origin alone worked
  // out once for all the block's rays: CastOnSurface's arithmetic, so its hits but for rounding.
  struct Prepared {
    uint32_t id = 0;
    // Tubes: the circle in the wall's (normal, along) plane, as offsets from the origin.
    Wall wall = Wall::kXMin;
    int na = 0, ua = 0;
    double plane = 0, uc = 0, px = 0, py = 0, c = 0;
    bool behind_opening = false;  // an opening spans the tube's axis: some heights are no tube
    // Faces: the plane and d - n · o.
    const Plane* face = nullptr;
    double face_numerator = 0;
    // Any other surface (opening, solid, moving box) is cast with CastOnSurface into here.
    SurfaceHit other;
  };
  const double inverse_radius = lining ? 1 / radius : 0;
  auto prepare = [&](uint32_t id, Prepared* s) {
    s->id = id;
    const uint32_t index = id & ~kKindMask;
    if ((id & kKindMask) == kTubeSurface) {
      s->wall = static_cast<Wall>(index >> 20);
      s->na = NAxis(s->wall);
      s->ua = UAxis(s->wall);
      s->plane = WallPlane(s->wall);
      s->uc = pitch / 2 + static_cast<int>(index & 0xFFFFF) * pitch;
      s->px = o[s->na] - s->plane;
      s->py = o[s->ua] - s->uc;
      s->c = s->px * s->px + s->py * s->py - radius * radius;
      s->behind_opening = false;
      for (const int k : wall_index_[static_cast<int>(s->wall)].openings) {
        const Opening& op = openings[static_cast<size_t>(k)];
        s->behind_opening |= s->uc >= op.u_min_m && s->uc <= op.u_max_m;
      }
    } else if ((id & kKindMask) == kFaceSurface) {
      s->face = &planes_[index];
      s->face_numerator = s->face->d - s->face->n.dot(o);
    }
  };
  // The distance along dir to surface s, or 0 when the ray misses it; ray is dir before
  // normalization, length its norm.
  auto distance = [&](Prepared& s, const Eigen::Vector3d& ray, double length,
                      const Eigen::Vector3d& dir, bool shade) -> double {
    switch (s.id & kKindMask) {
      case kTubeSurface: {
        // World::HitTube's RayCircle, z range and opening test, along ray rather than dir: the
        // normalization's square root and division then run beside the circle's.
        const double dx = ray[s.na], dy = ray[s.ua];
        const double a = dx * dx + dy * dy;
        if (a < 1e-18 * length * length) return 0;
        const double b = s.px * dx + s.py * dy;
        const double disc = b * b - a * s.c;
        if (disc < 0) return 0;
        const double root = std::sqrt(disc);
        double t = (-b - root) / a * length;
        if (t <= kRayEpsilon) t = s.c < 0 ? -1 : (-b + root) / a * length;
        if (t <= kRayEpsilon || t > max_range_m) return 0;
        const double z = o.z() + t * dir.z();
        if (z < lining->z_min_m || z > lining->z_max_m) return 0;
        if (s.behind_opening && OpeningAt(s.wall, s.uc, z)) return 0;
        return t;
      }
      case kFaceSurface: {
        const double den = s.face->n.dot(dir);
        if (den <= 1e-12) return 0;
        const double t = s.face_numerator / den;
        return t <= 0 || t > max_range_m ? 0 : t;
      }
      default:
        return CastOnSurface(s.id, o, dir, max_range_m, moving, &s.other, shade)
                   ? s.other.distance_m
                   : 0;
    }
  };
  // Fills hit from what distance() found at t; unshaded leaves albedo_rgb (and for tubes and faces
  // target_id) to the caller, as CastOnSurface does.
  auto fill = [&](const Prepared& s, const Eigen::Vector3d& dir, double t, bool shade,
                  SurfaceHit* hit) {
    switch (s.id & kKindMask) {
      case kTubeSurface: {  // as World::HitTube
        const Eigen::Vector3d p = o + t * dir;
        Eigen::Vector3d normal = Eigen::Vector3d::Zero();
        normal[s.na] = p[s.na] - s.plane;
        normal[s.ua] = p[s.ua] - s.uc;
        hit->distance_m = t;
        hit->point_world = p;
        hit->normal_world = normal * inverse_radius;
        hit->material = Material::kTube;
        int target = -1;
        if (shade) hit->albedo_rgb = WallAlbedo(s.wall, p[s.ua], p.z(), true, &target);
        hit->target_id = target;
        if (target >= 0) hit->material = Material::kTarget;
        hit->what = "tube";
        hit->surface_id = s.id;
        return;
      }
      case kFaceSurface:
        FillFaceHit(static_cast<int>(s.id & ~kKindMask), t, o, dir, hit, shade);
        return;
      default:
        *hit = s.other;
    }
  };

  auto lattice = [&](int i, int n) { return i % kBlock == 0 || i == n - 1; };
  for (int j = first_row; j < rows; ++j) {
    if (!lattice(j, rows)) continue;
    for (int i = 0; i < columns; ++i) {
      if (lattice(i, columns)) full(i, j);
    }
  }
  Prepared surfaces[4];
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
      int n_surfaces = 0;
      if (same) {
        prepare(hits[c[0]].surface_id, &surfaces[n_surfaces++]);
      } else {
        uint32_t candidates[4];
        for (int k = 0; k < 4; ++k) {
          const uint32_t sid = hits[c[k]].surface_id;
          if (!hit_mask[c[k]] || sid == 0 || (sid & kKindMask) == kOpeningSurface) {
            n_surfaces = 0;
            break;
          }
          if (std::find(candidates, candidates + n_surfaces, sid) == candidates + n_surfaces) {
            candidates[n_surfaces++] = sid;
          }
        }
        for (int k = 0; k < n_surfaces; ++k) prepare(candidates[k], &surfaces[k]);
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
          const Eigen::Vector3d ray = row_ray + i * step_column;
          const double length = ray.norm();
          const Eigen::Vector3d dir = ray * (1 / length);
          // The nearest of the block's surfaces (the first on a tie); shaded only once found.
          int nearest = -1;
          double t_nearest = 0;
          for (int k = 0; k < n_surfaces; ++k) {
            const double t = distance(surfaces[k], ray, length, dir, !smooth);
            if (t > 0 && (nearest < 0 || t < t_nearest)) {
              nearest = k;
              t_nearest = t;
            }
          }
          if (nearest < 0) {
            full(i, j);
            continue;
          }
          SurfaceHit& out = hits[j * columns + i];
          fill(surfaces[nearest], dir, t_nearest, !smooth, &out);
          hit_mask[j * columns + i] = 1;
          if (smooth) {
            out.albedo_rgb = left + (static_cast<float>(i - i0) * wi) * across;
            out.target_id = hits[c[0]].target_id;
            out.material = hits[c[0]].material;
            out.what = hits[c[0]].what;  // unshaded floor, ceiling and hopper hits leave it unset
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
