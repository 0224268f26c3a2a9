#pragma once
// The twin's inspection camera: the paper's IDS UI-1490SE (3840 × 2748 pixels of 1.67 µm behind an
// 8 mm lens, single-camera-interleaved-inspection.md, section 4) on a pan-tilt mount at the front
// of the vehicle, lit only by the vehicle's LEDs beside it.
//
// The renderer casts one ray per readout pixel (through the centre of the binned pixel) and so
// costs only what the sensor reads out: the AOI, binned. Shading: irradiance E = Σ_LED I
// cos(incidence) / d² (d from each LED), pixel electrons = K E albedo cos⁴(off-axis) t × (binned
// pixels summed), with K = A_pixel QE / (4 N² h ν); then shot noise (Gaussian of variance e) and
// read noise, drawn as one Gaussian of their summed variance, full-well and 8-bit clipping, gain.
// Motion blur: the image is rendered at the mid-exposure pose and each pixel is smeared along the
// image motion of its surface point between the exposure's start and end poses. Colour formats are
// the Bayer mosaic (RG/GB...) or packed RGB. Not modelled: lens distortion, rolling shutter,
// shadows cast by the LEDs (they sit a few centimetres from the lens), dark current.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "agent/sim/body_state.h"
#include "agent/sim/world_queries.h"
#include "shared/config/yaml_checker.h"
#include "shared/geometry/pinhole_camera.h"
#include "shared/time/time.h"

namespace kestrel::agent::sim {

// The defaults are the paper's camera (IDS UI-1490SE, Aptina MT9J003 sensor) and its mount; numbers
// the datasheet does not give (quantum efficiency, full well, read noise, LED intensity) are
// typical values for 1.67 µm CMOS pixels and inspection LEDs, marked as such in the shipped config.
struct CameraOptions {
  // Sensor.
  int sensor_width_px = 3840;
  int sensor_height_px = 2748;
  double pixel_pitch_m = 1.67e-6;
  double quantum_efficiency = 0.5;
  double full_well_e = 6000;  // electrons per (unbinned) pixel; 255 DN at 0 dB
  double read_noise_e = 3.0;  // rms electrons per read-out (binned) pixel
  double exposure_min_us = 50;
  double exposure_max_us = 500000;
  double gain_max_db = 10;  // the in-process Aravis fake caps its GainRaw at 10
  // Lens.
  double focal_length_m = 8e-3;
  double f_number = 2.8;
  // Camera profiles (paper, section 4.2): time to apply new settings.
  double to_detail_s = 0.17;    // to unbinned settings (AOI, exposure, image mode)
  double to_overview_s = 0.19;  // to binned settings (the extra binning write)
  // Free-running frame rate, in sim time (the in-process fake's default of 25 Hz).
  double frame_rate_hz = 25;
  // LEDs, fixed beside the lens on the tilting head: positions in the camera frame (x right, y
  // down, z forward), radiant intensity of each (isotropic).
  std::vector<Eigen::Vector3d> led_positions_camera_m = {Eigen::Vector3d(-0.06, 0, 0),
                                                         Eigen::Vector3d(0.06, 0, 0)};
  double led_intensity_w_per_sr = 1.5;
  // Mount: where the pan-tilt head sits on the body (body frame: x forward, y left, z up) and its
  // tilt axis (elevation: positive looks up). The head keeps the camera level (cancels body roll
  // and pitch up to stabilization_limit_rad) and its heading on the body's yaw.
  Eigen::Vector3d mount_offset_body_m = Eigen::Vector3d(0.30, 0.0, -0.03);
  double tilt_min_rad = -1.5707963267948966;        // -90°: straight down
  double tilt_max_rad = 0.5235987755982988;         // +30°
  double tilt_rate_max_rad_s = 1.0471975511965976;  // 60°/s servo
  double tilt_initial_rad = 0;
  double stabilization_limit_rad = 0.5235987755982988;  // 30°
  // Renderer.
  double max_range_m = 30;
  int max_blur_samples = 16;  // per pixel along its motion
  // Binned readouts (the overview): cast rays 2 pixels apart and interpolate a pixel between rays
  // that met the same smooth surface (same solid, distance within 1 %, normals within 14°, albedo
  // within 0.03): the grid rays around it or, for a pixel amid four, the rays of the pixels above
  // and below or left and right of it when those were cast; every other pixel gets its own ray.
  // Unbinned readouts (detail) cast one ray per pixel.
  bool interpolate_binned = true;
};

// Reads the `camera:` section (resources/config/sensors/camera_ids_ui1490.yaml): absent keys keep
// the defaults, unknown keys and values out of range are errors with their line. Returns
// checker->ok().
bool ParseCameraOptions(const YAML::Node& section, config::YamlChecker* checker,
                        CameraOptions* out);

enum class CameraPixelFormat : uint8_t {
  kMono8,
  kBayerRG8,
  kBayerGR8,
  kBayerGB8,
  kBayerBG8,
  kRgb8
};

// Returns 1 for Mono8 and the Bayer formats, 3 for RGB8.
int BytesPerPixel(CameraPixelFormat format);
// Returns the GenICam name ("Mono8", "BayerRG8", "RGB8", ...).
const char* PixelFormatName(CameraPixelFormat format);

// One frame's sensor settings: what the camera driver sets before it grabs.
struct CameraFrameRequest {
  geometry::SensorReadout readout{0, 0, 3840, 2748, 1, 1};  // AOI in sensor pixels, binning
  CameraPixelFormat format = CameraPixelFormat::kMono8;
  double exposure_us = 10000;
  double gain_db = 0;

  // Returns the size of the frame in bytes (readout width × height × bytes per pixel).
  size_t bytes() const;
  bool operator==(const CameraFrameRequest& o) const {
    return readout == o.readout && format == o.format && exposure_us == o.exposure_us &&
           gain_db == o.gain_db;
  }
  bool operator!=(const CameraFrameRequest& o) const { return !(*this == o); }
};

// What the twin publishes for the camera at one instant: the body and the mount's tilt.
struct CameraMountState {
  BodyState body;
  double tilt_rad = 0;
};

// Returns world_T_camera for the body state and tilt (geometry::CameraPoseInWorld, which the agent
// uses too): the head at the mount offset, level (roll and pitch cancelled up to the
// stabilization limit), heading on the body's yaw, tilted by tilt_rad.
Eigen::Isometry3d CameraPoseInWorld(const CameraOptions& options, const BodyState& body,
                                    double tilt_rad);

// The camera profiles of the paper: detail (unbinned) and overview (binned) settings.
enum class CameraProfile : uint8_t { kDetail, kOverview };

// Returns the profile of a request: overview when binned in either direction, else detail.
CameraProfile ProfileOf(const CameraFrameRequest& request);

// Returns how long the camera takes to go from settings `from` to `to`: the profile's switch time
// of `to` when the AOI, binning, pixel format or exposure change (the paper's measured switch sets
// all of them); 0 when they are the same (a gain change applies from the next frame).
double SwitchTimeS(const CameraOptions& options, const CameraFrameRequest& from,
                   const CameraFrameRequest& to);

// The pan-tilt head's tilt servo: a commanded elevation reached at a limited rate.
class PanTiltMount {
 public:
  explicit PanTiltMount(const CameraOptions& options);

  // Sets the tilt to turn to, clamped to the mount's limits; returns false (command unchanged) when
  // tilt_rad is not finite.
  bool CommandTilt(double tilt_rad);
  // Moves the tilt toward the command at no more than the rate limit, up to time now.
  void Update(Time now);

  double tilt_rad() const { return tilt_rad_; }
  double commanded_tilt_rad() const { return commanded_rad_; }

 private:
  const CameraOptions options_;
  double tilt_rad_;
  double commanded_rad_;
  bool started_ = false;
  Time last_{};
};

class CameraSim {
 public:
  // world must outlive the camera; seed fixes the noise sequence.
  CameraSim(const CameraOptions& options, const RayCaster* world, uint64_t seed);

  // Returns an empty string when the request is one the camera accepts, else what is wrong (binning
  // not 1, 2 or 4, AOI outside the sensor or not a multiple of the binning, exposure or gain out of
  // range).
  std::string CheckRequest(const CameraFrameRequest& request) const;

  // Renders the frame exposed from exposure_start to exposure_end into out (out_bytes at least
  // request.bytes(), row-major, no padding); returns an empty string, or the problem (then out is
  // untouched). Reuses its buffers: no allocation unless the readout grew.
  std::string Render(const CameraFrameRequest& request, const CameraMountState& exposure_start,
                     const CameraMountState& exposure_end, uint8_t* out, size_t out_bytes);

  // Restarts the noise sequence from seed: the twin's camera seeds each frame from its camera's
  // seed and the frame's exposure time, so a frame's noise does not depend on how many frames
  // were rendered before it.
  void SetNoiseSeed(uint64_t seed) { rng_.seed(seed); }

  // As Render, from the camera's poses at the exposure's start and end.
  std::string RenderFromPoses(const CameraFrameRequest& request,
                              const Eigen::Isometry3d& world_T_camera_start,
                              const Eigen::Isometry3d& world_T_camera_end, uint8_t* out,
                              size_t out_bytes);

  // The full sensor's pinhole model.
  const geometry::PinholeCamera& pinhole() const { return pinhole_; }
  const CameraOptions& options() const { return options_; }
  // Electrons per unbinned pixel per second per W/m² of irradiance on a surface of albedo 1, on
  // axis: A_pixel QE / (4 N² h ν) at 550 nm.
  double electrons_per_irradiance_s() const { return electrons_per_irradiance_s_; }
  // Digital numbers per electron at 0 dB gain (255 / full well).
  double dn_per_electron() const { return 255.0 / options_.full_well_e; }

 private:
  const CameraOptions options_;
  const RayCaster* world_;
  const geometry::PinholeCamera pinhole_;
  const double electrons_per_irradiance_s_;
  std::mt19937_64 rng_;  // one draw a frame seeds the frame's noise
  // Per-frame scratch, grown on demand.
  std::vector<float> radiance_;        // electrons over the exposure, per readout pixel and channel
  std::vector<float> motion_;          // image motion over the exposure, readout pixels (dx, dy)
  std::vector<float> signal_, noise_;  // one output row: electrons, and their noise
  std::vector<double> column_x_, row_y_;   // normalized image coordinates of the pixel centres
  std::vector<float> column_x2_, row_y2_;  // their squares
  // What the rays of a row of pixels met, to decide whether to interpolate between them: one entry
  // a pixel, field by field so that testing a whole row vectorizes.
  struct KeyRow {
    std::vector<uint32_t> identity;  // 0: nothing; else 1 + the index of (what, material, target)
    std::vector<float> distance_m, normal_x, normal_y, normal_z, red, green, blue;
    std::vector<uint8_t> cast;  // the pixel's own ray was cast (else it was interpolated: no key)

    void Resize(size_t n);
    // Sets entry k from what its ray met (nullptr: nothing) and the hit's identity.
    void Set(size_t k, const SurfaceHit* hit, uint32_t hit_identity);
  };
  // Writes whether entries a0 + k of a and b0 + k of b, k < n, met the same smooth surface (the
  // same solid, distances within 1 %, normals within 14°, albedo within 0.03) into coherent[k].
  static void Coherent(const KeyRow& a, size_t a0, const KeyRow& b, size_t b0, size_t n,
                       bool* coherent);
  KeyRow grid_keys_[2];  // two rows of the binned grid: this one and the one above
  KeyRow odd_keys_[2];   // the same rows' odd pixels
  KeyRow between_keys_;  // the even pixels of the row between them
  // Per grid key of those rows: coherent with its right neighbour; and the row between's tests (in
  // arrays of bool, not vectors of bytes: a byte may alias the keys, which keeps the tests from
  // vectorizing).
  std::unique_ptr<bool[]> right_[2], down_, diagonal_;
  size_t tests_size_ = 0;
  // The (what, material, target) of this frame's hits, for KeyRow::identity.
  std::vector<std::tuple<const char*, Material, int>> identities_;
  std::vector<SurfaceHit> band_hits_;  // one band of rows cast with RayCaster::CastGrid
  std::vector<uint8_t> band_mask_;
};

}  // namespace kestrel::agent::sim
