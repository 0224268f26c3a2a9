#pragma once
// The 3D view of the map (VTK in a QVTKOpenGLNativeWidget): the flown trajectory, the wall cloud
// coloured by height, the vehicle with its heading, the camera's frustum, the selected AOI point
// and the captured detail images where they were taken. Orbit, pan and zoom with the trackball
// camera style; "follow vehicle" keeps the view on the vehicle. The inputs are plain values
// (points, poses, images) so that the widget knows nothing of the link.
//
// The cloud is kept in blocks of kCloudBlockPoints points, each its own polydata and actor:
// appending touches only the last block, so the GPU re-uploads at most one block per update.
// Level of detail: above kFullDetailMaxPoints, the renders that follow changes (orbiting, the
// vehicle moving, new points) draw every kCoarseStride-th point only, and kStillRenderDelayMs
// after the last change one render draws them all; so a million points stay fluid while the view
// moves, and the whole cloud shows once it stands still (the idea of VTK's LOD actors).
//
// QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat()) must be called before
// the QApplication is constructed.

#include <Eigen/Geometry>
#include <QImage>
#include <QWidget>
#include <memory>
#include <optional>
#include <vector>

#include "shared/geometry/pinhole_camera.h"

class QToolButton;
class QVTKOpenGLNativeWidget;

namespace kestrel::ocu::widgets {

class MapView3D : public QWidget {
  Q_OBJECT

 public:
  static constexpr size_t kCloudBlockPoints = 1 << 16;
  static constexpr size_t kMaxCloudPoints = 2000000;  // as VehicleLinkOptions::max_map_points
  static constexpr size_t kMaxTrajectoryPoints = 100000;
  static constexpr size_t kMaxDetailImages = 64;
  static constexpr size_t kFullDetailMaxPoints = 80000;
  static constexpr size_t kCoarseStride = 64;
  static constexpr int kStillRenderDelayMs = 400;

  explicit MapView3D(QWidget* parent = nullptr);
  ~MapView3D() override;

  // Appends wall points (world frame, metres) to the cloud; points beyond kMaxCloudPoints are
  // counted in cloudPointsDropped().
  void appendCloudPoints(const std::vector<Eigen::Vector3f>& points_world_m);
  // Empties the cloud (the agent's map started over).
  void clearCloud();
  size_t cloudPoints() const;
  size_t cloudPointsDropped() const;

  // Appends a position to the flown trajectory; one closer than 2 cm to the last is skipped.
  // Beyond kMaxTrajectoryPoints the older half is thinned to every other point.
  void appendTrajectoryPoint(const Eigen::Vector3d& position_world_m);
  void clearTrajectory();
  size_t trajectoryPoints() const;

  // Places the vehicle at position_world_m with heading yaw_rad (counter-clockwise from world x).
  void setVehiclePose(const Eigen::Vector3d& position_world_m, double yaw_rad);

  // Draws the camera's frustum out to depth_m: world_T_camera (camera x right, y down, z ahead) and
  // the intrinsics of the image it took (e.g. SensorReadout::ReadoutIntrinsics of a VideoFrame's
  // readout).
  void setCameraFrustum(const Eigen::Isometry3d& world_T_camera,
                        const geometry::PinholeIntrinsics& image, double depth_m);
  void clearCameraFrustum();

  // Marks the selected AOI point (world frame); nothing hides the mark.
  void setAoiPoint(const std::optional<Eigen::Vector3d>& point_world_m);

  // Places a captured detail image where it was taken: a textured quad across the image's view at
  // distance_m along the camera's axis, so that it covers what it shows. Beyond kMaxDetailImages
  // the oldest goes.
  void addDetailImage(const QImage& image, const Eigen::Isometry3d& world_T_camera,
                      const geometry::PinholeIntrinsics& intrinsics, double distance_m);
  void clearDetailImages();
  size_t detailImages() const;

  // Keeps the view's focal point on the vehicle as it moves (the view's offset is kept).
  void setFollowVehicle(bool follow);
  bool followVehicle() const;
  // Looks at everything drawn, obliquely from above.
  void resetView();

  // The VTK widget, for screenshots (grabFramebuffer) and benchmarks.
  QVTKOpenGLNativeWidget* renderWidget() const;
  // Renders at once, as after a change (coarse above kFullDetailMaxPoints, the full cloud
  // kStillRenderDelayMs later); otherwise changes are rendered at most 30 times a second.
  void renderNow();
  // Renders the full cloud at once, as when the view stands still.
  void renderStill();
  // Whether the last render drew the thinned cloud.
  bool showingCoarseCloud() const;

 private:
  struct Scene;
  void ScheduleRender();
  // Shows the thinned or the full cloud for the renders to come.
  void ShowCoarse(bool coarse);

  std::unique_ptr<Scene> scene_;
  QVTKOpenGLNativeWidget* vtk_widget_ = nullptr;
  QToolButton* follow_button_ = nullptr;
  bool render_pending_ = false;
  class QTimer* still_timer_ = nullptr;
};

}  // namespace kestrel::ocu::widgets
