#pragma once
// The digital twin's world: a chamber (a box, optionally with a funnel-shaped hopper at the bottom
// and its side walls lined with vertical water tubes, with recessed openings such as burners),
// solids inside it (boxes, vertical cylinders, spheres), inspection targets on the walls, and boxes
// moving along paths. Loaded from a world file (resources/worlds/*.yaml, docs/worlds.md).
//
// Ray casting is analytic: the chamber is a convex polyhedron left through one face, the tubes of a
// wall are found by stepping along that wall's slab, and the solids sit in a 2D grid so a ray tests
// only those near its path. The static world is immutable after loading, so any thread may cast.
// Files: world.cc (geometry, ray casting, proximity), world_appearance.cc (texture, targets),
// world_grid_cast.cc (the camera's shared-work grid cast), world_loader.cc (the YAML file).

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "agent/sim/world_queries.h"

namespace kestrel::agent::sim {

// The chamber's side walls, by the coordinate plane they lie on.
enum class Wall : uint8_t { kXMin, kXMax, kYMin, kYMax };

struct TubeLining {
  double tube_diameter_m = 0.06;
  double tube_pitch_m = 0.075;
  double z_min_m = 0, z_max_m = 0;  // the tubes' vertical extent
  std::array<bool, 4> walls{};      // which side walls carry tubes, indexed by Wall
  Eigen::Vector3f albedo_rgb{0.42f, 0.40f, 0.38f};
};

struct Hopper {
  double height_m = 0;  // the funnel spans z in [0, height]
  Eigen::Vector2d entrance_center_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d entrance_size_m = Eigen::Vector2d::Zero();  // the opening at z = 0
};

struct Shell {
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();  // the interior spans [0, size]
  Material material = Material::kPlain;
  Eigen::Vector3f albedo_rgb{0.6f, 0.6f, 0.6f};
  std::optional<TubeLining> lining;
  std::optional<Hopper> hopper;
};

// A recess in a side wall (a burner throat, a doorway into a closed space): no tubes, the wall
// surface set back by depth_m.
struct Opening {
  std::string name;
  Wall wall = Wall::kXMin;
  double u_min_m = 0, u_max_m = 0;  // along the wall (y on x walls, x on y walls)
  double z_min_m = 0, z_max_m = 0;
  double depth_m = 0;
};

enum class SolidShape : uint8_t { kBox, kCylinder, kSphere };

struct Solid {
  std::string name;
  SolidShape shape = SolidShape::kBox;
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();  // the axis-aligned bounds (all shapes)
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  // cylinder: axis in x, y; sphere: centre
  double radius_m = 0;                                 // cylinder and sphere
  Material material = Material::kPlain;
  Eigen::Vector3f albedo_rgb{0.5f, 0.5f, 0.5f};
  int target_id = -1;  // a bulge belongs to its target
};

enum class TargetKind : uint8_t { kCorrosion, kCrack, kBulge };

// An inspection target on a wall: what the inspector is sent to look at.
struct Target {
  int id = 0;
  std::string name;
  TargetKind kind = TargetKind::kCorrosion;
  Wall wall = Wall::kXMin;
  double u_m = 0, z_m = 0;  // centre, on the wall
  double width_m = 0, height_m = 0;
  Eigen::Vector3d center_world = Eigen::Vector3d::Zero();  // on the wall's inner surface
};

struct MovingObstacle {
  std::string name;
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> path_m;  // centre waypoints
  double speed_mps = 0;
  bool loop = false;  // false: back and forth along the path
  // Returns the centre at time t_s.
  Eigen::Vector3d CenterAt(double t_s) const;
};

struct WorldAirflow {
  double gust_strength_n = 0;  // peak disturbance force; 0 disables gusts
  double gust_mean_interval_s = 8;
  double gust_duration_s = 1.5;
};

struct StartPose {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // the body's centre
  double yaw_rad = 0;
  bool landed = false;  // resting on the surface below, motors off
};

class World;

// The world at one instant: moving obstacles placed. Cheap to make; holds a pointer to the world.
class WorldView : public RayCaster {
 public:
  WorldView(const World* world, double t_s);
  std::optional<SurfaceHit> CastRay(const Eigen::Vector3d& origin_world,
                                    const Eigen::Vector3d& direction,
                                    double max_range_m) const override;
  void CastGrid(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& corner,
                const Eigen::Vector3d& step_column, const Eigen::Vector3d& step_row, int columns,
                int rows, double max_range_m, SurfaceHit* hits, uint8_t* hit_mask,
                int first_row) const override;
  double time_s() const { return t_s_; }
  // Moves the view to time t_s in place (the moving boxes updated, nothing allocated).
  void MoveTo(double t_s);

 private:
  const World* world_;
  double t_s_;
  std::vector<Solid> moving_;  // boxes at t_s
};

class World : public RayCaster, public SolidQuery {
 public:
  std::string name;
  Shell shell;
  std::vector<Opening> openings;
  std::vector<Solid> solids;
  std::vector<Target> targets;
  std::vector<MovingObstacle> moving_obstacles;
  WorldAirflow airflow;
  StartPose start;

  // Builds the lookup structures; call after filling the members (LoadWorld does).
  void Finalize();

  // The world at time t_s.
  WorldView At(double t_s) const { return WorldView(this, t_s); }

  // RayCaster at time 0; SolidQuery at any time.
  std::optional<SurfaceHit> CastRay(const Eigen::Vector3d& origin_world,
                                    const Eigen::Vector3d& direction,
                                    double max_range_m) const override;
  Proximity Nearest(const Eigen::Vector3d& p_world, double t_s) const override;
  // Shares work between neighbouring rays (see CastGridWith).
  void CastGrid(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& corner,
                const Eigen::Vector3d& step_column, const Eigen::Vector3d& step_row, int columns,
                int rows, double max_range_m, SurfaceHit* hits, uint8_t* hit_mask,
                int first_row) const override;

  // Casts against the static world and the given moving boxes.
  std::optional<SurfaceHit> CastRayWith(const Eigen::Vector3d& origin,
                                        const Eigen::Vector3d& direction, double max_range_m,
                                        const std::vector<Solid>& moving) const;
  void CastGridWith(const Eigen::Vector3d& origin, const Eigen::Vector3d& corner,
                    const Eigen::Vector3d& step_column, const Eigen::Vector3d& step_row,
                    int columns, int rows, double max_range_m, const std::vector<Solid>& moving,
                    SurfaceHit* hits, uint8_t* hit_mask, int first_row) const;
  // Moving obstacle i as a box at time t_s.
  Solid MovingSolidAt(size_t i, double t_s) const;
  // The moving obstacles as boxes at time t_s.
  std::vector<Solid> MovingSolidsAt(double t_s) const;

  // The inner surface of a wall: its plane coordinate and inward normal.
  double WallPlane(Wall w) const;
  static Eigen::Vector3d WallInwardNormal(Wall w);
  // World point of (u, z) on a wall at depth d into the chamber from the wall plane.
  Eigen::Vector3d WallPoint(Wall w, double u_m, double z_m, double depth_m) const;

 private:
  struct Plane {
    Eigen::Vector3d n;  // outward unit normal
    double d = 0;       // n · p = d on the plane
    int face = 0;       // 0..3 side walls (Wall), 4 floor, 5 ceiling, 6..9 hopper panels
  };
  std::optional<SurfaceHit> CastShell(const Eigen::Vector3d& o, const Eigen::Vector3d& dir,
                                      double max_t) const;
  // shade = false leaves albedo_rgb and target_id alone (the grid cast interpolates them).
  void FillFaceHit(int face, double t, const Eigen::Vector3d& o, const Eigen::Vector3d& dir,
                   SurfaceHit* hit, bool shade = true) const;
  bool HitTube(Wall w, int k, const Eigen::Vector3d& o, const Eigen::Vector3d& dir, double t_lo,
               double t_hi, SurfaceHit* hit, bool shade = true) const;
  // Intersects the one surface id (see SurfaceHit::surface_id) only; false when the ray misses it.
  bool CastOnSurface(uint32_t id, const Eigen::Vector3d& o, const Eigen::Vector3d& dir,
                     double max_t, const std::vector<Solid>& moving, SurfaceHit* hit,
                     bool shade = true) const;
  bool CastTubes(Wall w, const Eigen::Vector3d& o, const Eigen::Vector3d& dir, double t_max,
                 SurfaceHit* hit) const;
  bool CastOpening(const Opening& op, const Eigen::Vector3d& o, const Eigen::Vector3d& dir,
                   double t_in, double max_t, SurfaceHit* hit) const;
  const Opening* OpeningAt(Wall w, double u, double z) const;
  Eigen::Vector3f WallAlbedo(Wall w, double u, double z, bool on_tube, int* target_id) const;
  void CastSolidsInGrid(const Eigen::Vector3d& o, const Eigen::Vector3d& dir, double* best_t,
                        SurfaceHit* hit) const;

  std::vector<Plane> planes_;
  std::vector<Solid> moving_at_start_;  // what CastRay and CastGrid (time 0) see, made once
  // Per side wall: its openings (and their vertical span) and its targets.
  struct WallIndex {
    std::vector<int> openings;
    double openings_z_min = 1e300, openings_z_max = -1e300;
    std::vector<int> targets;
  };
  std::array<WallIndex, 4> wall_index_;
  // 2D grid of static solids over the shell's footprint.
  double cell_m_ = 0.5;
  int grid_nx_ = 0, grid_ny_ = 0;
  std::vector<std::vector<int>> grid_;
};

// Loads and validates a world file. Returns an empty string or every problem found, one per line,
// each naming the file, the line and the key. vehicle_half_extent_m is the largest horizontal
// half-size of the vehicle: the start pose must leave it that much room.
std::string LoadWorld(const std::string& path, World* world, double vehicle_half_extent_m = 0.35);

// Returns a name for a wall ("x_min") and for a material.
const char* WallName(Wall w);

}  // namespace kestrel::agent::sim
