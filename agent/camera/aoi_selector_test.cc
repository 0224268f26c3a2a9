#include "agent/camera/aoi_selector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "shared/geometry/camera_mount.h"
#include "shared/geometry/pinhole_camera.h"

namespace kestrel::agent::camera {
namespace {

using geometry::PinholeCamera;
using geometry::PinholeIntrinsics;

constexpr double kPi = 3.14159265358979323846;

// The UI-1490SE behind the 8 mm lens (agent/sim/camera_sim.h's CameraOptions).
PinholeIntrinsics Ui1490() { return geometry::IntrinsicsFromSensor(3840, 2748, 1.67e-6, 8e-3); }

// The camera on its head for a level body at position_world_m with yaw_rad (head untilted).
Eigen::Isometry3d CameraAt(const Eigen::Vector3d& position_world_m, double yaw_rad) {
  Eigen::Isometry3d world_T_body = Eigen::Isometry3d::Identity();
  world_T_body.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  world_T_body.translation() = position_world_m;
  return geometry::CameraPoseInWorld(geometry::CameraMount{}, world_T_body, 0.0);
}

// Appends one point per 10 cm voxel of the box [lo, hi] (voxel centres, jittered within the voxel
// as the SLAM's per-voxel means are) and returns the points appended.
std::vector<Eigen::Vector3f> AddVoxels(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                       std::mt19937_64* rng, std::vector<Eigen::Vector3f>* cloud) {
  std::uniform_real_distribution<double> jitter(-0.02, 0.02);
  std::vector<Eigen::Vector3f> added;
  for (double x = lo.x() + 0.05; x < hi.x(); x += 0.1) {
    for (double y = lo.y() + 0.05; y < hi.y(); y += 0.1) {
      for (double z = lo.z() + 0.05; z < hi.z(); z += 0.1) {
        const Eigen::Vector3d p(x + jitter(*rng), y + jitter(*rng), z + jitter(*rng));
        added.push_back(p.cast<float>());
      }
    }
  }
  cloud->insert(cloud->end(), added.begin(), added.end());
  return added;
}

Eigen::Vector3d Mean(const std::vector<Eigen::Vector3f>& points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : points) sum += p.cast<double>();
  return sum / static_cast<double>(points.size());
}

// The overview rectangle framing the world box [lo, hi] seen from world_T_camera.
OverviewRect FrameBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                      const Eigen::Isometry3d& world_T_camera, const OverviewGeometry& overview) {
  const PinholeCamera camera(Ui1490());
  Eigen::Vector2d min_px(1e9, 1e9), max_px(-1e9, -1e9);
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                            (corner & 4) ? hi.z() : lo.z());
    const Eigen::Vector2d px = overview.SensorToOverview(*camera.ProjectWorld(world_T_camera, p));
    min_px = min_px.cwiseMin(px);
    max_px = max_px.cwiseMax(px);
  }
  return OverviewRect{min_px, max_px};
}

// A box 1.2 m in front of the camera with a wall 3 m away behind it, both inside the rectangle.
struct BoxBeforeWall {
  Eigen::Isometry3d world_T_camera;
  std::vector<Eigen::Vector3f> cloud_world;
  std::vector<Eigen::Vector3f> box_world;
  OverviewRect rect;
  Eigen::Vector3d camera_world_m;
};

BoxBeforeWall MakeBoxBeforeWall(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  BoxBeforeWall s;
  // The vehicle faces +x, its yaw a few degrees off, the camera about 1 m up.
  s.world_T_camera =
      CameraAt(Eigen::Vector3d(0.2 * u(rng), 0.2 * u(rng), 1.0), 3.0 * kPi / 180 * u(rng));
  s.camera_world_m = s.world_T_camera.translation();
  const double x0 = s.camera_world_m.x();
  // The wall: a 10 cm thick slab of voxels 3 m ahead, 4 m wide, 2.5 m tall.
  AddVoxels(Eigen::Vector3d(x0 + 2.95, -2.0, 0.0), Eigen::Vector3d(x0 + 3.05, 2.0, 2.5), &rng,
            &s.cloud_world);
  // The box (a valve housing on a pipe): 0.4 m wide, 0.3 m tall, 0.2 m deep, its front 1.2 m ahead
  // (two voxel layers); the view at 1.2 m is 0.96 m × 0.69 m.
  const Eigen::Vector3d box_lo(x0 + 1.15, s.camera_world_m.y() - 0.2, s.camera_world_m.z() - 0.15);
  const Eigen::Vector3d box_hi(x0 + 1.35, s.camera_world_m.y() + 0.2, s.camera_world_m.z() + 0.15);
  s.box_world = AddVoxels(box_lo, box_hi, &rng, &s.cloud_world);
  // The operator frames the box with about 5 cm to spare on each side.
  const Eigen::Vector3d margin(0.0, 0.05, 0.05);
  s.rect = FrameBox(box_lo - margin, box_hi + margin, s.world_T_camera, OverviewGeometry{});
  return s;
}

TEST(AoiSelectorTest, PicksTheFrontObjectBeforeAFartherWall) {
  const AoiSelector selector(AoiSelectorOptions{});
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(seed);
    const BoxBeforeWall s = MakeBoxBeforeWall(seed);
    const AoiSelection sel =
        selector.Select(s.rect, OverviewGeometry{}, s.cloud_world, s.world_T_camera, Ui1490());
    ASSERT_TRUE(sel.ok()) << sel.error;
    // The wall is inside the rectangle too (most inliers are wall points)...
    ASSERT_GT(sel.inlier_points, 2 * static_cast<int>(s.box_world.size()));
    EXPECT_GT(sel.max_depth_m, 2.9);
    // ...but the nearest peak is the box: O_w is the centroid of the box's points.
    EXPECT_EQ(sel.selected_bin, 0);
    EXPECT_EQ(sel.selected_bin_points, static_cast<int>(s.box_world.size()));
    EXPECT_LT((sel.target.center_world_m - Mean(s.box_world)).norm(), 1e-5);
    EXPECT_NEAR(sel.center_camera_m.z(), 1.25, 0.03);
    // O_w = H_w^c O_c.
    EXPECT_LT((s.world_T_camera * sel.center_camera_m - sel.target.center_world_m).norm(), 1e-9);
    // The size is the rectangle's at the object's depth: the framed 0.5 m × 0.4 m at 1.15 m seen
    // at 1.25 m.
    const PinholeIntrinsics k = Ui1490();
    EXPECT_NEAR(sel.target.width_m,
                (sel.rect_max_sensor_px.x() - sel.rect_min_sensor_px.x()) *
                    sel.center_camera_m.z() / k.fx_px,
                1e-9);
    EXPECT_NEAR(sel.target.width_m, 0.5 * 1.25 / 1.15, 0.05);
    EXPECT_NEAR(sel.target.height_m, 0.4 * 1.25 / 1.15, 0.05);
  }
}

TEST(AoiSelectorTest, CountingPointsLetsTheWallOutvoteTheObject) {
  // Why weight_by_image_area is on: one point per voxel puts (3 / 1.25)² ≈ 6 times more wall points
  // than box points on each pixel, so with the paper's plain count the box's bin stays under 0.2.
  AoiSelectorOptions counted;
  counted.weight_by_image_area = false;
  const AoiSelector selector(counted);
  const BoxBeforeWall s = MakeBoxBeforeWall(1);
  const AoiSelection sel =
      selector.Select(s.rect, OverviewGeometry{}, s.cloud_world, s.world_T_camera, Ui1490());
  ASSERT_TRUE(sel.ok()) << sel.error;
  EXPECT_LT(sel.histogram[0], 0.2);
  EXPECT_NEAR(sel.center_camera_m.z(), 3.0, 0.05);
}

TEST(AoiSelectorTest, AFlatWallIsOneSurfaceDespiteItsNoise) {
  // The wall's points lie within ±2 cm of its plane: spread over ten bins of their own range, no
  // bin would hold a fifth; the bins' floor of 10 cm (a voxel) keeps them in one.
  const AoiSelector selector(AoiSelectorOptions{});
  std::mt19937_64 rng(5);
  std::vector<Eigen::Vector3f> wall;
  AddVoxels(Eigen::Vector3d(2.95, -1.0, 0.0), Eigen::Vector3d(3.05, 1.0, 2.0), &rng, &wall);
  const Eigen::Isometry3d world_T_camera = CameraAt(Eigen::Vector3d(0, 0, 1.0), 0.0);
  const OverviewGeometry overview;
  const Eigen::Vector2d center = overview.SensorToOverview(
      *PinholeCamera(Ui1490()).ProjectWorld(world_T_camera, Eigen::Vector3d(3.0, 0.0, 1.0)));
  const AoiSelection sel =
      selector.Select({center - Eigen::Vector2d(40, 40), center + Eigen::Vector2d(40, 40)},
                      overview, wall, world_T_camera, Ui1490());
  ASSERT_TRUE(sel.ok()) << sel.error;
  EXPECT_EQ(sel.selected_bin_points, sel.inlier_points);
  EXPECT_GE(sel.inlier_points, 9);
  EXPECT_LT((sel.target.center_world_m - Eigen::Vector3d(3.0, 0.0, 1.0)).norm(), 0.05);

  // Without the floor, the same noise leaves no bin over the threshold.
  AoiSelectorOptions no_floor;
  no_floor.min_bin_width_m = 1e-6;
  const AoiSelection spread = AoiSelector(no_floor).Select(
      {center - Eigen::Vector2d(40, 40), center + Eigen::Vector2d(40, 40)}, overview, wall,
      world_T_camera, Ui1490());
  EXPECT_LT(spread.bin_width_m, 0.01);
  EXPECT_FALSE(spread.ok());
}

TEST(AoiSelectorTest, RefusesWhenNoMapPointsAreInsideTheRectangle) {
  const AoiSelector selector(AoiSelectorOptions{});
  const BoxBeforeWall s = MakeBoxBeforeWall(2);
  // Only the box: a rectangle in the overview's upper-left corner holds none of it.
  const AoiSelection sel = selector.Select(OverviewRect{{0, 0}, {40, 30}}, OverviewGeometry{},
                                           s.box_world, s.world_T_camera, Ui1490());
  EXPECT_FALSE(sel.ok());
  EXPECT_NE(sel.error.find("no map points inside the rectangle"), std::string::npos) << sel.error;
  EXPECT_EQ(sel.inlier_points, 0);

  // Points behind the camera that would project into the rectangle through the mirror do not count.
  std::vector<Eigen::Vector3f> behind;
  for (const Eigen::Vector3f& p : s.box_world) {
    const Eigen::Vector3d p_camera = s.world_T_camera.inverse() * p.cast<double>();
    behind.push_back((s.world_T_camera * (-p_camera)).cast<float>());
  }
  const AoiSelection mirrored =
      selector.Select(s.rect, OverviewGeometry{}, behind, s.world_T_camera, Ui1490());
  EXPECT_FALSE(mirrored.ok());
  EXPECT_NE(mirrored.error.find("no map points inside the rectangle"), std::string::npos);
}

TEST(AoiSelectorTest, OverviewPixelsMapToTheirSensorPixels) {
  const OverviewGeometry overview;
  EXPECT_EQ(overview.width_px(), 480);
  EXPECT_EQ(overview.height_px(), 340);
  // Overview pixel (0, 0) is pyrDown's weighted sum centred on binned pixel (0, 0), which sums
  // sensor pixels 0..3 × 12..15.
  EXPECT_TRUE(overview.OverviewToSensor({0, 0}).isApprox(Eigen::Vector2d(1.5, 13.5)));
  EXPECT_TRUE(overview.OverviewToSensor({479, 339}).isApprox(Eigen::Vector2d(3833.5, 2725.5)));
  // One overview pixel is 8 × 8 sensor pixels.
  EXPECT_TRUE((overview.OverviewToSensor({11, 7}) - overview.OverviewToSensor({10, 6}))
                  .isApprox(Eigen::Vector2d(8, 8)));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 400);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector2d o(u(rng), u(rng));
    EXPECT_LT((overview.SensorToOverview(overview.OverviewToSensor(o)) - o).norm(), 1e-9);
  }
  // Another geometry: the whole sensor binned 2 × 2, reduced twice, so 480 × 344 pixels of 8 × 8
  // sensor pixels with overview (0, 0) on sensor (0.5, 0.5).
  const OverviewGeometry other{{0, 0, 3840, 2748, 2, 2}, 2};
  EXPECT_EQ(other.width_px(), 480);
  EXPECT_EQ(other.height_px(), 344);
  EXPECT_TRUE(other.OverviewToSensor({0, 0}).isApprox(Eigen::Vector2d(0.5, 0.5)));
  EXPECT_TRUE(other.OverviewToSensor({10, 20}).isApprox(Eigen::Vector2d(80.5, 160.5)));
}

TEST(AoiSelectorTest, ARectangleAroundAPointsOverviewPixelSelectsIt) {
  const AoiSelector selector(AoiSelectorOptions{});
  const PinholeIntrinsics k = Ui1490();
  const PinholeCamera camera(k);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Isometry3d world_T_camera = CameraAt(Eigen::Vector3d(1, 2, 1.2), 0.4);
  // Points scattered over the view, 1.5 to 2.5 m away, one chosen as the target.
  std::vector<Eigen::Vector3f> cloud;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p_camera(0.8 * u(rng), 0.6 * u(rng), 2.0 + 0.5 * u(rng));
    cloud.push_back((world_T_camera * p_camera).cast<float>());
  }
  for (const OverviewGeometry& overview :
       {OverviewGeometry{}, OverviewGeometry{{0, 0, 3840, 2748, 2, 2}, 2}}) {
    const bool paper_overview = overview.readout.binning_h == 4;
    // The overview pixel by hand: sensor = origin + 8 × overview, origin (1.5, 13.5) for the
    // paper's overview and (0.5, 0.5) for the other.
    const Eigen::Vector2d origin =
        paper_overview ? Eigen::Vector2d(1.5, 13.5) : Eigen::Vector2d(0.5, 0.5);
    int checked = 0;
    for (int i = 0; i < 200 && checked < 20; ++i) {
      const Eigen::Vector3d p_world = cloud[i].cast<double>();
      const Eigen::Vector2d sensor_px = *camera.ProjectWorld(world_T_camera, p_world);
      const Eigen::Vector2d overview_px = (sensor_px - origin) / 8.0;
      // Only points with no other point within 2 overview pixels, and not at the image's edge.
      bool alone = overview_px.x() > 3 && overview_px.y() > 3 &&
                   overview_px.x() < overview.width_px() - 4 &&
                   overview_px.y() < overview.height_px() - 4;
      for (int j = 0; j < 200 && alone; ++j) {
        if (j == i) continue;
        const Eigen::Vector2d other =
            (*camera.ProjectWorld(world_T_camera, cloud[j].cast<double>()) - origin) / 8.0;
        alone = (other - overview_px).cwiseAbs().maxCoeff() > 2.0;
      }
      if (!alone) continue;
      ++checked;
      const Eigen::Vector2d half(1.0, 1.0);
      const AoiSelection sel = selector.Select({overview_px - half, overview_px + half}, overview,
                                               cloud, world_T_camera, k);
      ASSERT_TRUE(sel.ok()) << sel.error;
      EXPECT_EQ(sel.inlier_points, 1);
      EXPECT_LT((sel.target.center_world_m - p_world).norm(), 1e-5);
      // Shifted by 1.5 overview pixels (12 sensor pixels) the rectangle misses it.
      const Eigen::Vector2d shift(1.5, 0.0);
      const AoiSelection miss =
          selector.Select({overview_px - half + shift, overview_px + half + shift}, overview, cloud,
                          world_T_camera, k);
      EXPECT_TRUE(!miss.ok() || (miss.target.center_world_m - p_world).norm() > 1e-3);
    }
    EXPECT_GE(checked, 10);
  }
}

TEST(AoiSelectorTest, RefusesBadRectanglesPosesAndGeometry) {
  const AoiSelector selector(AoiSelectorOptions{});
  const BoxBeforeWall s = MakeBoxBeforeWall(3);
  const OverviewGeometry overview;
  auto select = [&](const OverviewRect& rect, const Eigen::Isometry3d& pose) {
    return selector.Select(rect, overview, s.cloud_world, pose, Ui1490());
  };
  auto error_of = [&](const OverviewRect& rect) { return select(rect, s.world_T_camera).error; };
  EXPECT_NE(error_of({{200, 100}, {100, 200}}).find("empty or inverted"), std::string::npos);
  EXPECT_NE(error_of({{100, 100}, {100, 200}}).find("empty or inverted"), std::string::npos);
  EXPECT_NE(error_of({{400, 100}, {481, 200}}).find("outside the 480 x 340 overview"),
            std::string::npos);
  EXPECT_NE(error_of({{-2, 100}, {40, 200}}).find("outside"), std::string::npos);
  EXPECT_NE(error_of({{NAN, 100}, {40, 200}}).find("not finite"), std::string::npos);
  // The whole image is allowed.
  EXPECT_TRUE(select({{-0.5, -0.5}, {479.5, 339.5}}, s.world_T_camera).ok());

  Eigen::Isometry3d bad_pose = s.world_T_camera;
  bad_pose.translation().x() = NAN;
  EXPECT_NE(select(s.rect, bad_pose).error.find("no valid pose"), std::string::npos);
  bad_pose = s.world_T_camera;
  bad_pose.linear() *= 1.1;
  EXPECT_NE(select(s.rect, bad_pose).error.find("no valid pose"), std::string::npos);

  PinholeIntrinsics no_focal = Ui1490();
  no_focal.fx_px = 0;
  EXPECT_FALSE(selector.Select(s.rect, overview, s.cloud_world, s.world_T_camera, no_focal).ok());
  const OverviewGeometry too_deep{{0, 12, 3840, 2720, 4, 4}, 7};
  EXPECT_NE(selector.Select(s.rect, too_deep, s.cloud_world, s.world_T_camera, Ui1490())
                .error.find("pyramid_levels"),
            std::string::npos);
  const OverviewGeometry off_sensor{{0, 100, 3840, 2720, 4, 4}, 1};
  EXPECT_NE(selector.Select(s.rect, off_sensor, s.cloud_world, s.world_T_camera, Ui1490())
                .error.find("outside the 3840 x 2748 sensor"),
            std::string::npos);
}

TEST(AoiSelectorTest, RefusesWhenNoDepthStandsOut) {
  // Points evenly spread from 2 to 3 m along the rectangle's ray: every bin holds about a tenth.
  const AoiSelector selector(AoiSelectorOptions{});
  const Eigen::Isometry3d world_T_camera = CameraAt(Eigen::Vector3d::Zero(), 0.0);
  const PinholeIntrinsics k = Ui1490();
  std::vector<Eigen::Vector3f> cloud;
  for (int i = 0; i < 100; ++i) {
    cloud.push_back((world_T_camera * Eigen::Vector3d(0, 0, 2.0 + 0.01 * i + 0.005)).cast<float>());
  }
  const Eigen::Vector2d center =
      OverviewGeometry{}.SensorToOverview(Eigen::Vector2d(k.cx_px, k.cy_px));
  const AoiSelection sel =
      selector.Select({center - Eigen::Vector2d(5, 5), center + Eigen::Vector2d(5, 5)},
                      OverviewGeometry{}, cloud, world_T_camera, k);
  EXPECT_FALSE(sel.ok());
  EXPECT_NE(sel.error.find("no depth holds more than 0.2"), std::string::npos) << sel.error;
  EXPECT_EQ(sel.inlier_points, 100);
}

TEST(AoiSelectorTest, ValidatesOptions) {
  EXPECT_EQ(ValidateAoiSelectorOptions(AoiSelectorOptions{}), "");
  AoiSelectorOptions o;
  o.histogram_bins = 0;
  EXPECT_NE(ValidateAoiSelectorOptions(o).find("histogram_bins"), std::string::npos);
  EXPECT_THROW(AoiSelector{o}, std::invalid_argument);
  o = AoiSelectorOptions{};
  o.histogram_threshold = 1.0;
  EXPECT_NE(ValidateAoiSelectorOptions(o).find("histogram_threshold"), std::string::npos);
  o.histogram_threshold = NAN;
  EXPECT_NE(ValidateAoiSelectorOptions(o).find("histogram_threshold"), std::string::npos);
  o = AoiSelectorOptions{};
  o.min_depth_m = 0;
  EXPECT_NE(ValidateAoiSelectorOptions(o).find("min_depth_m"), std::string::npos);
}

}  // namespace
}  // namespace kestrel::agent::camera
