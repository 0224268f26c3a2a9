#include "ocu/widgets/map_view_3d.h"

#include <QVTKOpenGLNativeWidget.h>
#include <vtkActor.h>
#include <vtkArrowSource.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkCubeSource.h>
#include <vtkFloatArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkImageData.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkPlaneSource.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkSphereSource.h>
#include <vtkTexture.h>
#include <vtkTransform.h>

#include <QHBoxLayout>
#include <QTimer>
#include <QToolButton>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>

namespace kestrel::ocu::widgets {
namespace {

constexpr int kRenderIntervalMs = 33;
constexpr double kTrajectoryMinStepM = 0.02;
constexpr double kVehicleRedrawM = 0.01;
constexpr double kVehicleRedrawRad = 1.0 * M_PI / 180;

// Points with their vertices and heights, drawn by one actor.
struct PointSet {
  vtkNew<vtkPoints> points;
  vtkNew<vtkCellArray> vertices;
  vtkNew<vtkFloatArray> heights;
  vtkNew<vtkPolyData> data;
  vtkNew<vtkPolyDataMapper> mapper;
  vtkNew<vtkActor> actor;

  void Add(const Eigen::Vector3f& p) {
    const vtkIdType id = points->InsertNextPoint(p.x(), p.y(), p.z());
    vertices->InsertNextCell(1, &id);
    heights->InsertNextValue(p.z());
  }
  void Modified() {
    points->Modified();
    vertices->Modified();
    heights->Modified();
    data->Modified();
  }
};

// A block of the cloud: its own polydata, so that a full block is never uploaded again, and its
// every kCoarseStride-th point for the renders while the view moves.
struct CloudBlock {
  PointSet full;
  PointSet coarse;
};

struct DetailImage {
  vtkSmartPointer<vtkActor> actor;
};

vtkSmartPointer<vtkImageData> ToVtkImage(const QImage& image) {
  const QImage rgb = image.convertToFormat(QImage::Format_RGB888);
  auto out = vtkSmartPointer<vtkImageData>::New();
  out->SetDimensions(rgb.width(), rgb.height(), 1);
  out->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  auto* dst = static_cast<unsigned char*>(out->GetScalarPointer());
  const size_t row_bytes = static_cast<size_t>(rgb.width()) * 3;
  for (int y = 0; y < rgb.height(); ++y) {
    // VTK's rows go up from the bottom, QImage's down from the top.
    std::memcpy(dst + static_cast<size_t>(rgb.height() - 1 - y) * row_bytes, rgb.constScanLine(y),
                row_bytes);
  }
  return out;
}

// The point at pixel (u, v) of the image, distance_m along the camera's axis.
Eigen::Vector3d PixelAtDepth(const Eigen::Isometry3d& world_T_camera,
                             const geometry::PinholeIntrinsics& k, double u, double v,
                             double distance_m) {
  const Eigen::Vector3d p_camera((u - k.cx_px) / k.fx_px * distance_m,
                                 (v - k.cy_px) / k.fy_px * distance_m, distance_m);
  return world_T_camera * p_camera;
}

}  // namespace

struct MapView3D::Scene {
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkLookupTable> height_colors;
  std::vector<std::unique_ptr<CloudBlock>> cloud;
  size_t cloud_points = 0;
  size_t cloud_dropped = 0;
  double height_min_m = 0, height_max_m = 0;  // the colour scale, whole metres, only widened
  bool have_heights = false;

  std::vector<Eigen::Vector3d> trajectory;
  vtkNew<vtkPoints> trajectory_points;
  vtkNew<vtkCellArray> trajectory_lines;
  vtkNew<vtkPolyData> trajectory_data;
  vtkNew<vtkActor> trajectory_actor;

  vtkNew<vtkTransform> vehicle_transform;
  vtkNew<vtkActor> vehicle_body;
  vtkNew<vtkActor> vehicle_heading;
  bool have_vehicle = false;
  Eigen::Vector3d vehicle_position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d drawn_vehicle_position_m = Eigen::Vector3d::Zero();  // at the last render asked
  double drawn_vehicle_yaw_rad = 0;

  vtkNew<vtkPolyData> frustum_data;
  vtkNew<vtkActor> frustum_actor;
  vtkNew<vtkActor> aoi_actor;
  std::deque<DetailImage> images;
  bool follow = false;

  bool coarse_shown = false;

  void SetUp(PointSet* set, size_t capacity, float point_size, bool visible) {
    set->points->SetDataTypeToFloat();
    set->points->Allocate(static_cast<vtkIdType>(capacity));
    set->vertices->AllocateEstimate(static_cast<vtkIdType>(capacity), 1);
    set->heights->Allocate(static_cast<vtkIdType>(capacity));
    set->data->SetPoints(set->points);
    set->data->SetVerts(set->vertices);
    set->data->GetPointData()->SetScalars(set->heights);
    set->mapper->SetInputData(set->data);
    set->mapper->SetLookupTable(height_colors);
    set->mapper->SetScalarModeToUsePointData();
    set->mapper->SetScalarRange(height_min_m, height_max_m);
    set->actor->SetMapper(set->mapper);
    set->actor->GetProperty()->SetPointSize(point_size);
    set->actor->GetProperty()->LightingOff();  // the colour is the height, whatever the light
    set->actor->SetVisibility(visible);
    renderer->AddActor(set->actor);
  }

  CloudBlock& AddBlock() {
    auto block = std::make_unique<CloudBlock>();
    SetUp(&block->full, kCloudBlockPoints, 2, !coarse_shown);
    // Bigger points: the thinned cloud still reads as walls.
    SetUp(&block->coarse, kCloudBlockPoints / kCoarseStride + 1, 3, coarse_shown);
    cloud.push_back(std::move(block));
    return *cloud.back();
  }

  // Widens the colour scale to whole metres around [low, high]; every block is recoloured then.
  void WidenHeights(double low_m, double high_m) {
    const double new_min =
        have_heights ? std::min(height_min_m, std::floor(low_m)) : std::floor(low_m);
    double new_max = have_heights ? std::max(height_max_m, std::ceil(high_m)) : std::ceil(high_m);
    new_max = std::max(new_max, new_min + 1.0);
    if (have_heights && new_min == height_min_m && new_max == height_max_m) return;
    have_heights = true;
    height_min_m = new_min;
    height_max_m = new_max;
    for (auto& b : cloud) {
      b->full.mapper->SetScalarRange(height_min_m, height_max_m);
      b->coarse.mapper->SetScalarRange(height_min_m, height_max_m);
    }
  }

  void RebuildTrajectory() {
    trajectory_points->Reset();
    trajectory_lines->Reset();
    for (const Eigen::Vector3d& p : trajectory) AppendTrajectoryVertex(p);
  }
  void AppendTrajectoryVertex(const Eigen::Vector3d& p) {
    const vtkIdType id = trajectory_points->InsertNextPoint(p.x(), p.y(), p.z());
    if (id > 0) {
      const vtkIdType segment[2] = {id - 1, id};
      trajectory_lines->InsertNextCell(2, segment);
    }
    trajectory_points->Modified();
    trajectory_lines->Modified();
    trajectory_data->Modified();
  }
};

MapView3D::MapView3D(QWidget* parent) : QWidget(parent), scene_(std::make_unique<Scene>()) {
  Scene& s = *scene_;
  s.renderer->SetBackground(0.08, 0.09, 0.11);
  s.height_colors->SetHueRange(0.667, 0.0);  // blue low, red high
  s.height_colors->SetSaturationRange(1, 1);
  s.height_colors->SetValueRange(1, 1);
  s.height_colors->Build();

  s.trajectory_data->SetPoints(s.trajectory_points);
  s.trajectory_data->SetLines(s.trajectory_lines);
  vtkNew<vtkPolyDataMapper> trajectory_mapper;
  trajectory_mapper->SetInputData(s.trajectory_data);
  s.trajectory_actor->SetMapper(trajectory_mapper);
  s.trajectory_actor->GetProperty()->SetColor(1.0, 0.85, 0.2);
  s.trajectory_actor->GetProperty()->SetLineWidth(2);
  s.trajectory_actor->GetProperty()->LightingOff();
  s.renderer->AddActor(s.trajectory_actor);

  vtkNew<vtkCubeSource> body;
  body->SetXLength(0.45);
  body->SetYLength(0.45);
  body->SetZLength(0.12);
  vtkNew<vtkPolyDataMapper> body_mapper;
  body_mapper->SetInputConnection(body->GetOutputPort());
  s.vehicle_body->SetMapper(body_mapper);
  s.vehicle_body->GetProperty()->SetColor(0.9, 0.9, 0.95);
  s.vehicle_body->SetUserTransform(s.vehicle_transform);
  vtkNew<vtkArrowSource> arrow;  // along +x: the heading
  vtkNew<vtkPolyDataMapper> arrow_mapper;
  arrow_mapper->SetInputConnection(arrow->GetOutputPort());
  s.vehicle_heading->SetMapper(arrow_mapper);
  s.vehicle_heading->SetScale(0.7);
  s.vehicle_heading->GetProperty()->SetColor(1.0, 0.35, 0.1);
  s.vehicle_heading->SetUserTransform(s.vehicle_transform);
  for (vtkActor* a : {s.vehicle_body.Get(), s.vehicle_heading.Get()}) {
    a->SetVisibility(false);
    s.renderer->AddActor(a);
  }

  vtkNew<vtkPolyDataMapper> frustum_mapper;
  frustum_mapper->SetInputData(s.frustum_data);
  s.frustum_actor->SetMapper(frustum_mapper);
  s.frustum_actor->GetProperty()->SetColor(0.3, 1.0, 0.5);
  s.frustum_actor->GetProperty()->LightingOff();
  s.frustum_actor->SetVisibility(false);
  s.renderer->AddActor(s.frustum_actor);

  vtkNew<vtkSphereSource> aoi;
  aoi->SetRadius(0.07);
  vtkNew<vtkPolyDataMapper> aoi_mapper;
  aoi_mapper->SetInputConnection(aoi->GetOutputPort());
  s.aoi_actor->SetMapper(aoi_mapper);
  s.aoi_actor->GetProperty()->SetColor(1.0, 0.2, 0.9);
  s.aoi_actor->SetVisibility(false);
  s.renderer->AddActor(s.aoi_actor);

  vtk_widget_ = new QVTKOpenGLNativeWidget(this);
  vtkNew<vtkGenericOpenGLRenderWindow> window;
  vtk_widget_->setRenderWindow(window);
  window->AddRenderer(s.renderer);
  vtkNew<vtkInteractorStyleTrackballCamera> style;
  vtk_widget_->interactor()->SetInteractorStyle(style);
  still_timer_ = new QTimer(this);
  still_timer_->setSingleShot(true);
  still_timer_->setInterval(kStillRenderDelayMs);
  connect(still_timer_, &QTimer::timeout, this, &MapView3D::renderStill);
  // Orbiting, panning and zooming render through the interactor: coarse from the first move of
  // a drag, the full cloud once it ends and the view stood still.
  vtkNew<vtkCallbackCommand> interaction;
  interaction->SetClientData(this);
  interaction->SetCallback([](vtkObject*, unsigned long event, void* client, void*) {
    auto* view = static_cast<MapView3D*>(client);
    if (view->scene_->cloud_points <= kFullDetailMaxPoints) return;
    if (event == vtkCommand::StartInteractionEvent) {
      view->still_timer_->stop();
      view->ShowCoarse(true);
    } else {
      view->still_timer_->start();
    }
  });
  style->AddObserver(vtkCommand::StartInteractionEvent, interaction);
  style->AddObserver(vtkCommand::EndInteractionEvent, interaction);

  follow_button_ = new QToolButton(this);
  follow_button_->setText(tr("Follow vehicle"));
  follow_button_->setCheckable(true);
  connect(follow_button_, &QToolButton::toggled, this, &MapView3D::setFollowVehicle);
  auto* reset_button = new QToolButton(this);
  reset_button->setText(tr("Reset view"));
  connect(reset_button, &QToolButton::clicked, this, &MapView3D::resetView);
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(follow_button_);
  buttons->addWidget(reset_button);
  buttons->addStretch();
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addLayout(buttons);
  layout->addWidget(vtk_widget_, 1);
  resetView();
}

MapView3D::~MapView3D() {
  delete vtk_widget_;  // releases the GL resources while the scene still exists
}

void MapView3D::appendCloudPoints(const std::vector<Eigen::Vector3f>& points_world_m) {
  Scene& s = *scene_;
  const size_t room = kMaxCloudPoints - s.cloud_points;
  const size_t count = std::min(room, points_world_m.size());
  s.cloud_dropped += points_world_m.size() - count;
  if (count == 0) return;
  float low = points_world_m[0].z(), high = low;
  for (size_t i = 0; i < count; ++i) {
    low = std::min(low, points_world_m[i].z());
    high = std::max(high, points_world_m[i].z());
  }
  s.WidenHeights(low, high);
  size_t i = 0;
  while (i < count) {
    CloudBlock& block =
        (s.cloud.empty() ||
         static_cast<size_t>(s.cloud.back()->full.points->GetNumberOfPoints()) >= kCloudBlockPoints)
            ? s.AddBlock()
            : *s.cloud.back();
    const size_t in_block = static_cast<size_t>(block.full.points->GetNumberOfPoints());
    const size_t n = std::min(count - i, kCloudBlockPoints - in_block);
    for (size_t j = 0; j < n; ++j, ++i) {
      block.full.Add(points_world_m[i]);
      if ((s.cloud_points + i) % kCoarseStride == 0) block.coarse.Add(points_world_m[i]);
    }
    block.full.Modified();
    block.coarse.Modified();
  }
  s.cloud_points += count;
  ScheduleRender();
}

void MapView3D::clearCloud() {
  Scene& s = *scene_;
  for (auto& b : s.cloud) {
    s.renderer->RemoveActor(b->full.actor);
    s.renderer->RemoveActor(b->coarse.actor);
  }
  s.cloud.clear();
  s.cloud_points = 0;
  s.cloud_dropped = 0;
  s.have_heights = false;
  ScheduleRender();
}

size_t MapView3D::cloudPoints() const { return scene_->cloud_points; }
size_t MapView3D::cloudPointsDropped() const { return scene_->cloud_dropped; }

void MapView3D::appendTrajectoryPoint(const Eigen::Vector3d& position_world_m) {
  Scene& s = *scene_;
  if (!s.trajectory.empty() &&
      (s.trajectory.back() - position_world_m).norm() < kTrajectoryMinStepM) {
    return;
  }
  if (s.trajectory.size() >= kMaxTrajectoryPoints) {
    std::vector<Eigen::Vector3d> thinned;
    const size_t half = s.trajectory.size() / 2;
    for (size_t i = 0; i < half; i += 2) thinned.push_back(s.trajectory[i]);
    thinned.insert(thinned.end(), s.trajectory.begin() + static_cast<std::ptrdiff_t>(half),
                   s.trajectory.end());
    s.trajectory = std::move(thinned);
    s.RebuildTrajectory();
  }
  s.trajectory.push_back(position_world_m);
  s.AppendTrajectoryVertex(position_world_m);
  ScheduleRender();
}

void MapView3D::clearTrajectory() {
  scene_->trajectory.clear();
  scene_->RebuildTrajectory();
  ScheduleRender();
}

size_t MapView3D::trajectoryPoints() const { return scene_->trajectory.size(); }

void MapView3D::setVehiclePose(const Eigen::Vector3d& position_world_m, double yaw_rad) {
  Scene& s = *scene_;
  s.vehicle_transform->Identity();
  s.vehicle_transform->Translate(position_world_m.data());
  s.vehicle_transform->RotateZ(yaw_rad * 180.0 / M_PI);
  s.vehicle_body->SetVisibility(true);
  s.vehicle_heading->SetVisibility(true);
  if (s.follow && s.have_vehicle) {
    vtkCamera* camera = s.renderer->GetActiveCamera();
    const Eigen::Vector3d delta = position_world_m - s.vehicle_position_m;
    double focal[3], position[3];
    camera->GetFocalPoint(focal);
    camera->GetPosition(position);
    camera->SetFocalPoint(focal[0] + delta.x(), focal[1] + delta.y(), focal[2] + delta.z());
    camera->SetPosition(position[0] + delta.x(), position[1] + delta.y(), position[2] + delta.z());
    s.renderer->ResetCameraClippingRange();
  }
  // A hovering vehicle's estimate wanders by millimetres: not worth a render (which would keep a
  // large cloud coarse), until it moved visibly.
  const bool moved =
      !s.have_vehicle ||
      (position_world_m - s.drawn_vehicle_position_m).norm() >= kVehicleRedrawM ||
      std::abs(std::remainder(yaw_rad - s.drawn_vehicle_yaw_rad, 2 * M_PI)) >= kVehicleRedrawRad;
  s.vehicle_position_m = position_world_m;
  s.have_vehicle = true;
  if (moved) {
    s.drawn_vehicle_position_m = position_world_m;
    s.drawn_vehicle_yaw_rad = yaw_rad;
    ScheduleRender();
  }
}

void MapView3D::setCameraFrustum(const Eigen::Isometry3d& world_T_camera,
                                 const geometry::PinholeIntrinsics& image, double depth_m) {
  Scene& s = *scene_;
  vtkNew<vtkPoints> points;
  const Eigen::Vector3d apex = world_T_camera.translation();
  points->InsertNextPoint(apex.data());
  const double w = image.width_px - 0.5, h = image.height_px - 0.5;
  const std::pair<double, double> corners[] = {{-0.5, -0.5}, {w, -0.5}, {w, h}, {-0.5, h}};
  for (const auto& [u, v] : corners) {
    points->InsertNextPoint(PixelAtDepth(world_T_camera, image, u, v, depth_m).data());
  }
  vtkNew<vtkCellArray> lines;
  for (vtkIdType c = 1; c <= 4; ++c) {
    const vtkIdType ray[2] = {0, c};
    const vtkIdType edge[2] = {c, c % 4 + 1};
    lines->InsertNextCell(2, ray);
    lines->InsertNextCell(2, edge);
  }
  s.frustum_data->SetPoints(points);
  s.frustum_data->SetLines(lines);
  s.frustum_actor->SetVisibility(true);
  ScheduleRender();
}

void MapView3D::clearCameraFrustum() {
  scene_->frustum_actor->SetVisibility(false);
  ScheduleRender();
}

void MapView3D::setAoiPoint(const std::optional<Eigen::Vector3d>& point_world_m) {
  Scene& s = *scene_;
  s.aoi_actor->SetVisibility(point_world_m.has_value());
  if (point_world_m)
    s.aoi_actor->SetPosition(point_world_m->x(), point_world_m->y(), point_world_m->z());
  ScheduleRender();
}

void MapView3D::addDetailImage(const QImage& image, const Eigen::Isometry3d& world_T_camera,
                               const geometry::PinholeIntrinsics& intrinsics, double distance_m) {
  if (image.isNull()) return;
  Scene& s = *scene_;
  const double w = intrinsics.width_px - 0.5, h = intrinsics.height_px - 0.5;
  vtkNew<vtkPlaneSource> quad;  // texture (0, 0) at the origin: the image's bottom-left corner
  quad->SetOrigin(PixelAtDepth(world_T_camera, intrinsics, -0.5, h, distance_m).data());
  quad->SetPoint1(PixelAtDepth(world_T_camera, intrinsics, w, h, distance_m).data());
  quad->SetPoint2(PixelAtDepth(world_T_camera, intrinsics, -0.5, -0.5, distance_m).data());
  vtkNew<vtkTexture> texture;
  texture->SetInputData(ToVtkImage(image));
  texture->InterpolateOn();
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputConnection(quad->GetOutputPort());
  DetailImage d;
  d.actor = vtkSmartPointer<vtkActor>::New();
  d.actor->SetMapper(mapper);
  d.actor->SetTexture(texture);
  d.actor->GetProperty()->LightingOff();
  s.renderer->AddActor(d.actor);
  s.images.push_back(std::move(d));
  if (s.images.size() > kMaxDetailImages) {
    s.renderer->RemoveActor(s.images.front().actor);
    s.images.pop_front();
  }
  ScheduleRender();
}

void MapView3D::clearDetailImages() {
  for (DetailImage& d : scene_->images) scene_->renderer->RemoveActor(d.actor);
  scene_->images.clear();
  ScheduleRender();
}

size_t MapView3D::detailImages() const { return scene_->images.size(); }

void MapView3D::setFollowVehicle(bool follow) {
  Scene& s = *scene_;
  if (follow_button_->isChecked() != follow) follow_button_->setChecked(follow);  // re-enters
  if (s.follow == follow) return;
  s.follow = follow;
  if (follow && s.have_vehicle) {
    vtkCamera* camera = s.renderer->GetActiveCamera();
    double focal[3], position[3];
    camera->GetFocalPoint(focal);
    camera->GetPosition(position);
    const Eigen::Vector3d& v = s.vehicle_position_m;
    camera->SetFocalPoint(v.data());
    camera->SetPosition(position[0] - focal[0] + v.x(), position[1] - focal[1] + v.y(),
                        position[2] - focal[2] + v.z());
    s.renderer->ResetCameraClippingRange();
    ScheduleRender();
  }
}

bool MapView3D::followVehicle() const { return scene_->follow; }

void MapView3D::resetView() {
  Scene& s = *scene_;
  double bounds[6];
  s.renderer->ComputeVisiblePropBounds(bounds);
  if (bounds[0] > bounds[1]) {  // nothing visible yet: a 10 m room around the origin
    const double room[6] = {-5, 5, -5, 5, 0, 3};
    std::copy(room, room + 6, bounds);
  }
  vtkCamera* camera = s.renderer->GetActiveCamera();
  const Eigen::Vector3d centre((bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2,
                               (bounds[4] + bounds[5]) / 2);
  const Eigen::Vector3d from = centre + Eigen::Vector3d(-0.5, -0.7, 0.6).normalized();
  camera->SetFocalPoint(centre.data());
  camera->SetPosition(from.data());
  camera->SetViewUp(0, 0, 1);
  s.renderer->ResetCamera(bounds);  // keeps the direction, backs off until everything shows
  if (s.follow && s.have_vehicle) {
    s.follow = false;
    setFollowVehicle(true);
  }
  ScheduleRender();
}

QVTKOpenGLNativeWidget* MapView3D::renderWidget() const { return vtk_widget_; }

void MapView3D::renderNow() {
  render_pending_ = false;
  const bool coarse = scene_->cloud_points > kFullDetailMaxPoints;
  ShowCoarse(coarse);
  vtk_widget_->renderWindow()->Render();
  if (coarse) still_timer_->start();  // restarted by every change
}

void MapView3D::renderStill() {
  render_pending_ = false;
  still_timer_->stop();
  ShowCoarse(false);
  vtk_widget_->renderWindow()->Render();
}

bool MapView3D::showingCoarseCloud() const { return scene_->coarse_shown; }

void MapView3D::ShowCoarse(bool coarse) {
  Scene& s = *scene_;
  if (s.coarse_shown == coarse) return;
  s.coarse_shown = coarse;
  for (auto& b : s.cloud) {
    b->full.actor->SetVisibility(!coarse);
    b->coarse.actor->SetVisibility(coarse);
  }
}

void MapView3D::ScheduleRender() {
  if (render_pending_) return;
  render_pending_ = true;
  QTimer::singleShot(kRenderIntervalMs, this, [this] {
    if (render_pending_) renderNow();
  });
}

}  // namespace kestrel::ocu::widgets
