// The camera's options, pixel formats, readout profiles and switch times, and the camera's pose
// on the vehicle (declared in camera_sim.h).
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>

#include "agent/sim/camera_sim.h"
#include "shared/geometry/camera_mount.h"

namespace kestrel::agent::sim {
namespace {
constexpr double kDegToRad = M_PI / 180.0;
}  // namespace

bool ParseCameraOptions(const YAML::Node& section, config::YamlChecker* checker,
                        CameraOptions* out) {
  CameraOptions o = *out;
  const std::string w = "camera";
  checker->OnlyKeys(section, w, {"sensor", "lens", "profiles", "leds", "mount", "render"});
  if (const YAML::Node s = section["sensor"]) {
    const std::string ws = w + ".sensor";
    checker->OnlyKeys(
        s, ws,
        {"width_px", "height_px", "pixel_pitch_um", "quantum_efficiency", "full_well_e",
         "read_noise_e", "exposure_min_us", "exposure_max_us", "gain_max_db"});
    checker->IntegerIn(s, "width_px", ws, 16, 20000, &o.sensor_width_px);
    checker->IntegerIn(s, "height_px", ws, 16, 20000, &o.sensor_height_px);
    double pitch_um = o.pixel_pitch_m * 1e6;
    if (checker->NumberIn(s, "pixel_pitch_um", ws, 0.5, 50, &pitch_um))
      o.pixel_pitch_m = pitch_um * 1e-6;
    checker->NumberIn(s, "quantum_efficiency", ws, 0.01, 1, &o.quantum_efficiency);
    checker->NumberIn(s, "full_well_e", ws, 100, 1e6, &o.full_well_e);
    checker->NumberIn(s, "read_noise_e", ws, 0, 1000, &o.read_noise_e);
    checker->NumberIn(s, "exposure_min_us", ws, 1, 1e7, &o.exposure_min_us);
    checker->NumberIn(s, "exposure_max_us", ws, 1, 1e7, &o.exposure_max_us);
    checker->NumberIn(s, "gain_max_db", ws, 0, 10, &o.gain_max_db);
    if (o.exposure_min_us >= o.exposure_max_us) {
      checker->Error(s, ws + ".exposure_min_us must be below exposure_max_us");
    }
  }
  if (const YAML::Node l = section["lens"]) {
    const std::string wl = w + ".lens";
    checker->OnlyKeys(l, wl, {"focal_length_mm", "f_number"});
    double f_mm = o.focal_length_m * 1e3;
    if (checker->NumberIn(l, "focal_length_mm", wl, 1, 500, &f_mm)) o.focal_length_m = f_mm * 1e-3;
    checker->NumberIn(l, "f_number", wl, 0.7, 64, &o.f_number);
  }
  if (const YAML::Node p = section["profiles"]) {
    const std::string wp = w + ".profiles";
    checker->OnlyKeys(p, wp, {"to_detail_s", "to_overview_s", "frame_rate_hz"});
    checker->NumberIn(p, "to_detail_s", wp, 0, 10, &o.to_detail_s);
    checker->NumberIn(p, "to_overview_s", wp, 0, 10, &o.to_overview_s);
    checker->NumberIn(p, "frame_rate_hz", wp, 0.1, 500, &o.frame_rate_hz);
  }
  if (const YAML::Node l = section["leds"]) {
    const std::string wl = w + ".leds";
    checker->OnlyKeys(l, wl, {"intensity_w_per_sr", "positions_camera_m"});
    checker->NumberIn(l, "intensity_w_per_sr", wl, 0, 1000, &o.led_intensity_w_per_sr);
    std::vector<std::vector<double>> pts;
    if (checker->Points(l, "positions_camera_m", wl, 3, &pts, false) && !pts.empty()) {
      o.led_positions_camera_m.clear();
      for (const auto& p : pts) {
        if (std::abs(p[0]) > 1 || std::abs(p[1]) > 1 || std::abs(p[2]) > 1) {
          checker->Error(l["positions_camera_m"],
                         wl + ".positions_camera_m: an LED more than 1 m from the lens");
        }
        o.led_positions_camera_m.emplace_back(p[0], p[1], p[2]);
      }
    }
  }
  if (const YAML::Node m = section["mount"]) {
    const std::string wm = w + ".mount";
    checker->OnlyKeys(m, wm,
                      {"offset_body_m", "tilt_min_deg", "tilt_max_deg", "tilt_rate_deg_s",
                       "tilt_initial_deg", "stabilization_limit_deg"});
    double v[3] = {o.mount_offset_body_m.x(), o.mount_offset_body_m.y(), o.mount_offset_body_m.z()};
    if (checker->Vector(m, "offset_body_m", wm, 3, v, false))
      o.mount_offset_body_m = Eigen::Vector3d(v[0], v[1], v[2]);
    double deg = o.tilt_min_rad / kDegToRad;
    if (checker->NumberIn(m, "tilt_min_deg", wm, -180, 180, &deg)) o.tilt_min_rad = deg * kDegToRad;
    deg = o.tilt_max_rad / kDegToRad;
    if (checker->NumberIn(m, "tilt_max_deg", wm, -180, 180, &deg)) o.tilt_max_rad = deg * kDegToRad;
    deg = o.tilt_rate_max_rad_s / kDegToRad;
    if (checker->NumberIn(m, "tilt_rate_deg_s", wm, 0.1, 3600, &deg))
      o.tilt_rate_max_rad_s = deg * kDegToRad;
    deg = o.tilt_initial_rad / kDegToRad;
    if (checker->NumberIn(m, "tilt_initial_deg", wm, -180, 180, &deg))
      o.tilt_initial_rad = deg * kDegToRad;
    deg = o.stabilization_limit_rad / kDegToRad;
    if (checker->NumberIn(m, "stabilization_limit_deg", wm, 0, 90, &deg))
      o.stabilization_limit_rad = deg * kDegToRad;
    if (!(o.tilt_min_rad <= o.tilt_initial_rad && o.tilt_initial_rad <= o.tilt_max_rad)) {
      checker->Error(m, wm + ": tilt_initial_deg must lie within [tilt_min_deg, tilt_max_deg]");
    }
  }
  if (const YAML::Node r = section["render"]) {
    const std::string wr = w + ".render";
    checker->OnlyKeys(r, wr, {"max_range_m", "max_blur_samples", "interpolate_binned"});
    checker->Boolean(r, "interpolate_binned", wr, &o.interpolate_binned);
    checker->NumberIn(r, "max_range_m", wr, 0.1, 1000, &o.max_range_m);
    checker->IntegerIn(r, "max_blur_samples", wr, 1, 256, &o.max_blur_samples);
  }
  if (checker->ok()) *out = o;
  return checker->ok();
}

int BytesPerPixel(CameraPixelFormat format) { return format == CameraPixelFormat::kRgb8 ? 3 : 1; }

const char* PixelFormatName(CameraPixelFormat format) {
  switch (format) {
    case CameraPixelFormat::kMono8:
      return "Mono8";
    case CameraPixelFormat::kBayerRG8:
      return "BayerRG8";
    case CameraPixelFormat::kBayerGR8:
      return "BayerGR8";
    case CameraPixelFormat::kBayerGB8:
      return "BayerGB8";
    case CameraPixelFormat::kBayerBG8:
      return "BayerBG8";
    case CameraPixelFormat::kRgb8:
      return "RGB8";
  }
  return "?";
}

size_t CameraFrameRequest::bytes() const {
  const int w = readout.readout_width_px(), h = readout.readout_height_px();
  if (w <= 0 || h <= 0) return 0;
  return static_cast<size_t>(w) * static_cast<size_t>(h) * BytesPerPixel(format);
}

Eigen::Isometry3d CameraPoseInWorld(const CameraOptions& options, const BodyState& body,
                                    double tilt_rad) {
  geometry::CameraMount mount;
  mount.offset_body_m = options.mount_offset_body_m;
  mount.stabilization_limit_rad = options.stabilization_limit_rad;
  Eigen::Isometry3d world_T_body = Eigen::Isometry3d::Identity();
  world_T_body.linear() = body.world_R_body.normalized().toRotationMatrix();
  world_T_body.translation() = body.position_world;
  return geometry::CameraPoseInWorld(mount, world_T_body, tilt_rad);
}

CameraProfile ProfileOf(const CameraFrameRequest& request) {
  return request.readout.binning_h > 1 || request.readout.binning_v > 1 ? CameraProfile::kOverview
                                                                        : CameraProfile::kDetail;
}

double SwitchTimeS(const CameraOptions& options, const CameraFrameRequest& from,
                   const CameraFrameRequest& to) {
  if (from.readout == to.readout && from.format == to.format && from.exposure_us == to.exposure_us)
    return 0;
  return ProfileOf(to) == CameraProfile::kOverview ? options.to_overview_s : options.to_detail_s;
}

}  // namespace kestrel::agent::sim
