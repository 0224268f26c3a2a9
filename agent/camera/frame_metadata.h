#pragma once
// What travels with every frame the camera pipeline streams or records
// (single-camera-interleaved-inspection.md, §3): enough for the operator to place the image in 3D
// (the camera pose), to relate it to the sensor (the AOI and settings), and to judge the
// stabilization (§3.5) — without the image itself.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "agent/camera/camera_frame.h"
#include "shared/geometry/pinhole_camera.h"
#include "shared/time/time.h"

namespace kestrel::agent::camera {

struct FrameMetadata {
  uint64_t frame_id = 0;  // the camera's, increasing
  Time capture_time{};    // exposure start, on the clock the streamer's `now` is on
  FrameMode mode = FrameMode::kOverview;

  // world_T_camera at capture (camera frame: x right, y down, z along the optical axis).
  Eigen::Vector3d camera_position_world_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond world_R_camera = Eigen::Quaterniond::Identity();
  bool pose_valid = false;  // false when localization had no pose; the pose fields are then stale

  geometry::SensorReadout readout;  // the AOI on the sensor, sensor pixels, and the binning
  double exposure_us = 0;
  double gain_db = 0;

  // The shift the NCC stabilizer applied (detail frames; zero for overviews), its peak score in
  // [-1, 1], and whether it re-initialized on this frame (a large view change, §3.5).
  double stabilization_shift_x_px = 0;
  double stabilization_shift_y_px = 0;
  double stabilization_score = 0;
  bool stabilization_reset = false;

  uint32_t object_id = 0;  // the object of interest the AOI tracks; 0: none

  // The image as sent or recorded (after binning, pyramid and stabilization crop).
  int width_px = 0;
  int height_px = 0;
  int channels = 1;  // 1: gray, 3: RGB

  // Returns world_T_camera built from the position and rotation fields.
  Eigen::Isometry3d world_T_camera() const {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = world_R_camera.normalized().toRotationMatrix();
    t.translation() = camera_position_world_m;
    return t;
  }

  // Sets the position and rotation fields from world_T_camera and marks the pose valid.
  void SetWorldTCamera(const Eigen::Isometry3d& world_T_camera) {
    camera_position_world_m = world_T_camera.translation();
    world_R_camera = Eigen::Quaterniond(world_T_camera.rotation());
    pose_valid = true;
  }
};

// A frame ready for the link: its metadata and its JPEG bytes.
struct EncodedFrame {
  FrameMetadata metadata;
  std::vector<uint8_t> jpeg;
};

}  // namespace kestrel::agent::camera
