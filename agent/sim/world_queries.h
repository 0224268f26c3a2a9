#pragma once
// What the twin's sensors and vehicle ask of the world: where a ray meets a surface (with what the
// camera needs to shade it) and how far a point is from the nearest solid. The world (world.h)
// implements both; tests may use small analytic fakes.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string_view>

namespace kestrel::agent::sim {

// What a surface is made of, for the sensors that care (laser dust, camera texture).
enum class Material : uint8_t {
  kPlain,     // painted or concrete wall, floor, furniture
  kTube,      // a water tube of a boiler wall
  kMetal,     // scaffolding, banister, platform
  kTarget,    // an inspection target's surface (corrosion, crack, bulge)
  kMoving,    // a moving obstacle
};

struct SurfaceHit {
  double distance_m = 0;                        // along the ray, from its origin
  Eigen::Vector3d point_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_world = Eigen::Vector3d::UnitZ();  // unit, facing the ray's origin
  Eigen::Vector3f albedo_rgb = Eigen::Vector3f::Constant(0.5f);  // diffuse reflectance in [0, 1]
  Material material = Material::kPlain;
  int target_id = -1;                           // index into World::targets when on a target
  std::string_view what;                        // the solid's name, valid as long as the world
  uint32_t surface_id = 0;  // which primitive surface (a tube, a wall, a solid); 0: unknown
};

class RayCaster {
 public:
  virtual ~RayCaster() = default;
  // Returns the first surface along origin + t * direction (direction of unit length) for
  // t in (0, max_range_m], or nothing.
  virtual std::optional<SurfaceHit> CastRay(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& direction,
                                            double max_range_m) const = 0;

  // Casts a grid of rays from one origin, as a pinhole camera's pixels: ray (i, j) for i < columns,
  // j < rows has the direction normalize(corner + i * step_column + j * step_row). Writes
  // hits[j * columns + i] and hit_mask[j * columns + i] (1 when the ray hit). Rows before
  // first_row are not cast: the caller filled them (a band's first row copied from the band
  // above) and a world may use them as neighbours. The default casts every other ray; a world
  // may share work between neighbouring rays, with the same result.
  virtual void CastGrid(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& corner,
                        const Eigen::Vector3d& step_column, const Eigen::Vector3d& step_row,
                        int columns, int rows, double max_range_m, SurfaceHit* hits,
                        uint8_t* hit_mask, int first_row) const {
    for (int j = first_row; j < rows; ++j) {
      for (int i = 0; i < columns; ++i) {
        const auto h = CastRay(origin_world, (corner + i * step_column + j * step_row).normalized(),
                               max_range_m);
        hit_mask[j * columns + i] = h ? 1 : 0;
        if (h) hits[j * columns + i] = *h;
      }
    }
  }
};

struct Proximity {
  double distance_m = 0;                          // to the nearest solid surface; negative inside a solid
  Eigen::Vector3d away_world = Eigen::Vector3d::UnitZ();  // unit direction from the solid toward the point
  std::string_view what;                          // the nearest solid's name
};

class SolidQuery {
 public:
  virtual ~SolidQuery() = default;
  // Returns the distance from p to the nearest solid at time t_s (moving obstacles move), the
  // direction that leads away from it, and its name.
  virtual Proximity Nearest(const Eigen::Vector3d& p_world, double t_s) const = 0;
};

}  // namespace kestrel::agent::sim
