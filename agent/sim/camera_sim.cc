#include "agent/sim/camera_sim.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace kestrel::agent::sim {

namespace {

constexpr double kPhotonEnergyJ = 6.62607015e-34 * 2.99792458e8 / 550e-9;  // h c / λ at 550 nm

// A fast generator for the per-pixel noise indices (xorshift64*), seeded per frame from the
// camera's mt19937_64 so that the sequence stays reproducible.
struct FastRandom {
  uint64_t s;
  uint64_t Next() {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    return s * 2685821657736338717ULL;
  }
};

// The standard normal distribution as 4096 equally likely values: its quantiles at the middle of
// each 1/4096 of probability, scaled to unit variance. Indexed by 12 random bits, a sample follows
// the normal law far more closely than 8-bit pixels can show, from a table that stays in cache.
const std::array<float, 4096>& NormalQuantiles() {
  static const std::array<float, 4096> table = [] {
    std::array<double, 4096> z{};
    const int n = static_cast<int>(z.size());
    for (int k = 0; k < n / 2; ++k) {
      // Newton's method on the normal CDF, from the median: it converges for any probability.
      const double p = (k + 0.5) / n;
      double x = 0;
      for (int it = 0; it < 100; ++it) {
        const double cdf = 0.5 * std::erfc(-x / std::sqrt(2.0));
        const double step = (cdf - p) / (std::exp(-0.5 * x * x) / std::sqrt(2 * M_PI));
        x -= step;
        if (std::abs(step) < 1e-12) break;
      }
      z[k] = x;
      z[n - 1 - k] = -x;
    }
    double variance = 0;
    for (const double v : z) variance += v * v / n;
    std::array<float, 4096> t{};
    for (int k = 0; k < n; ++k) t[k] = static_cast<float>(z[k] / std::sqrt(variance));
    return t;
  }();
  return table;
}

Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double f) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.linear() =
      Eigen::Quaterniond(a.linear()).slerp(f, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  m.translation() = (1 - f) * a.translation() + f * b.translation();
  return m;
}

bool Finite(const Eigen::Isometry3d& m) { return m.matrix().allFinite(); }

}  // namespace

CameraSim::CameraSim(const CameraOptions& options, const RayCaster* world, uint64_t seed)
    : options_(options),
      world_(world),
      pinhole_(geometry::IntrinsicsFromSensor(options.sensor_width_px, options.sensor_height_px,
                                              options.pixel_pitch_m, options.focal_length_m)),
      electrons_per_irradiance_s_(options.pixel_pitch_m * options.pixel_pitch_m *
                                  options.quantum_efficiency /
                                  (4 * options.f_number * options.f_number * kPhotonEnergyJ)),
      rng_(seed) {}

std::string CameraSim::CheckRequest(const CameraFrameRequest& r) const {
  std::string e =
      geometry::CheckReadout(r.readout, options_.sensor_width_px, options_.sensor_height_px);
  if (!e.empty()) return e;
  if (!(r.exposure_us >= options_.exposure_min_us && r.exposure_us <= options_.exposure_max_us)) {
    return "exposure " + std::to_string(r.exposure_us) + " us is outside [" +
           std::to_string(options_.exposure_min_us) + ", " +
           std::to_string(options_.exposure_max_us) + "] us";
  }
  if (!(r.gain_db >= 0 && r.gain_db <= options_.gain_max_db)) {
    return "gain " + std::to_string(r.gain_db) + " dB is outside [0, " +
           std::to_string(options_.gain_max_db) + "] dB";
  }
  return "";
}

void CameraSim::KeyRow::Resize(size_t n) {
  if (identity.size() >= n) return;
  identity.resize(n);
  for (std::vector<float>* field :
       {&distance_m, &normal_x, &normal_y, &normal_z, &red, &green, &blue}) {
    field->resize(n);
  }
  cast.resize(n);
}

void CameraSim::KeyRow::Set(size_t k, const SurfaceHit* hit, uint32_t hit_identity) {
  cast[k] = 1;
  identity[k] = hit_identity;
  if (!hit) {
    // Neutral numbers: two entries of nothing pass the numeric tests against each other.
    distance_m[k] = normal_x[k] = normal_y[k] = red[k] = green[k] = blue[k] = 0;
    normal_z[k] = 1;
    return;
  }
  distance_m[k] = static_cast<float>(hit->distance_m);
  normal_x[k] = static_cast<float>(hit->normal_world.x());
  normal_y[k] = static_cast<float>(hit->normal_world.y());
  normal_z[k] = static_cast<float>(hit->normal_world.z());
  red[k] = hit->albedo_rgb.x();
  green[k] = hit->albedo_rgb.y();
  blue[k] = hit->albedo_rgb.z();
}

void CameraSim::Coherent(const KeyRow& a, size_t a0, const KeyRow& b, size_t b0, size_t n,
                         bool* coherent) {
  const uint32_t* ia = &a.identity[a0];
  const uint32_t* ib = &b.identity[b0];
  const float *da = &a.distance_m[a0], *db = &b.distance_m[b0];
  const float *xa = &a.normal_x[a0], *xb = &b.normal_x[b0];
  const float *ya = &a.normal_y[a0], *yb = &b.normal_y[b0];
  const float *za = &a.normal_z[a0], *zb = &b.normal_z[b0];
  const float *ra = &a.red[a0], *rb = &b.red[b0];
  const float *ga = &a.green[a0], *gb = &b.green[b0];
  const float *ba = &a.blue[a0], *bb = &b.blue[b0];
  // Every test at once, without branches (they mispredict on edges): the loop vectorizes.
  for (size_t k = 0; k < n; ++k) {
    const bool same = ia[k] == ib[k];
    const bool near = std::abs(da[k] - db[k]) <= 0.01f * da[k];
    const bool aligned = xa[k] * xb[k] + ya[k] * yb[k] + za[k] * zb[k] >= 0.97f;
    const bool alike = (std::abs(ra[k] - rb[k]) <= 0.03f) & (std::abs(ga[k] - gb[k]) <= 0.03f) &
                       (std::abs(ba[k] - bb[k]) <= 0.03f);
    coherent[k] = same & near & aligned & alike;
  }
}

std::string CameraSim::Render(const CameraFrameRequest& request,
                              const CameraMountState& exposure_start,
                              const CameraMountState& exposure_end, uint8_t* out,
                              size_t out_bytes) {
  return RenderFromPoses(
      request, CameraPoseInWorld(options_, exposure_start.body, exposure_start.tilt_rad),
      CameraPoseInWorld(options_, exposure_end.body, exposure_end.tilt_rad), out, out_bytes);
}

std::string CameraSim::RenderFromPoses(const CameraFrameRequest& request,
                                       const Eigen::Isometry3d& world_T_camera_start,
                                       const Eigen::Isometry3d& world_T_camera_end, uint8_t* out,
                                       size_t out_bytes) {
  if (std::string e = CheckRequest(request); !e.empty()) return e;
  if (out == nullptr || out_bytes < request.bytes()) {
    return "the output buffer holds " + std::to_string(out_bytes) + " bytes, the frame needs " +
           std::to_string(request.bytes());
  }
  if (!Finite(world_T_camera_start) || !Finite(world_T_camera_end))
    return "the camera pose is not finite";

  const geometry::SensorReadout& ro = request.readout;
  const int w = ro.readout_width_px(), h = ro.readout_height_px();
  const size_t n = static_cast<size_t>(w) * h;
  const CameraPixelFormat format = request.format;
  const bool mono = format == CameraPixelFormat::kMono8;
  const int channels = mono ? 1 : 3;
  if (radiance_.size() < n * channels) radiance_.resize(n * channels);

  // Rays through the centres of the binned pixels, in normalized image coordinates.
  const geometry::PinholeIntrinsics& k = pinhole_.intrinsics();
  column_x_.resize(w);
  row_y_.resize(h);
  for (int i = 0; i < w; ++i) column_x_[i] = (ro.ReadoutToSensor({i, 0}).x() - k.cx_px) / k.fx_px;
  for (int j = 0; j < h; ++j) row_y_[j] = (ro.ReadoutToSensor({0, j}).y() - k.cy_px) / k.fy_px;

  const bool moving = !world_T_camera_start.isApprox(world_T_camera_end, 1e-12);
  const Eigen::Isometry3d world_T_mid =
      moving ? Interpolate(world_T_camera_start, world_T_camera_end, 0.5) : world_T_camera_start;
  const Eigen::Matrix3d rot = world_T_mid.linear();
  const Eigen::Vector3d origin = world_T_mid.translation();
  Eigen::Vector3f leds[8];
  const int n_leds = std::min<int>(8, static_cast<int>(options_.led_positions_camera_m.size()));
  for (int l = 0; l < n_leds; ++l)
    leds[l] = (world_T_mid * options_.led_positions_camera_m[l]).cast<float>();
  const double binned = ro.binning_h * ro.binning_v;
  const double t_s = request.exposure_us * 1e-6;
  // Electrons collected over the exposure per W/m² on albedo 1, for the binned pixel.
  const float light_scale = static_cast<float>(electrons_per_irradiance_s_ * binned * t_s *
                                               options_.led_intensity_w_per_sr);

  // Image motion: the hit point projected into the start and end cameras, in readout pixels.
  const geometry::PinholeIntrinsics kr = ro.ReadoutIntrinsics(k);
  const Eigen::Isometry3d start_T_world = world_T_camera_start.inverse();
  const Eigen::Isometry3d end_T_world = world_T_camera_end.inverse();
  if (moving && motion_.size() < 2 * n) motion_.resize(2 * n);
  float max_motion = 0;

  // Pass 1: the sharp image at mid-exposure, in electrons (before noise), and each pixel's motion.
  // Lighting in float: its precision is ample and its square root and division are faster. The
  // off-axis cos⁴ is (1 / (1 + x² + y²))², from x² per column and y² per row.
  column_x2_.resize(w);
  row_y2_.resize(h);
  for (int i = 0; i < w; ++i) column_x2_[i] = static_cast<float>(column_x_[i] * column_x_[i]);
  for (int j = 0; j < h; ++j) row_y2_[j] = static_cast<float>(row_y_[j] * row_y_[j]);
  float* const radiance = radiance_.data();
  float* const motion = motion_.data();
  const float* const column_x2 = column_x2_.data();
  const float* const row_y2 = row_y2_.data();
  // The image motion of pixel p, whose ray met hit, over the exposure (kept apart from shading,
  // which then stays small enough to inline).
  auto move = [=, &max_motion](size_t p, const SurfaceHit* hit) {
    float dx = 0, dy = 0;
    if (hit) {
      const Eigen::Vector3d ps = start_T_world * hit->point_world;
      const Eigen::Vector3d pe = end_T_world * hit->point_world;
      if (ps.z() > 1e-6 && pe.z() > 1e-6) {
        dx = static_cast<float>(kr.fx_px * (pe.x() / pe.z() - ps.x() / ps.z()));
        dy = static_cast<float>(kr.fy_px * (pe.y() / pe.z() - ps.y() / ps.z()));
      }
    }
    motion[2 * p] = dx;
    motion[2 * p + 1] = dy;
    max_motion = std::max(max_motion, std::max(std::abs(dx), std::abs(dy)));
  };
  // Shades readout pixel (i, j) from what its ray met (nullptr: nothing).
  auto shade_hit = [=, &leds, &move](int i, int j, const SurfaceHit* hit) {
    const size_t p = static_cast<size_t>(j) * w + i;
    if (moving) move(p, hit);
    float* rad = &radiance[p * channels];
    if (!hit) {
      for (int c = 0; c < channels; ++c) rad[c] = 0;
      return;
    }
    float irradiance = 0;
    const Eigen::Vector3f normal = hit->normal_world.cast<float>();
    const Eigen::Vector3f point = hit->point_world.cast<float>();
    for (int l = 0; l < n_leds; ++l) {
      const Eigen::Vector3f to_led = leds[l] - point;
      const float cos_d = normal.dot(to_led);  // cos(incidence) · d
      const float d2 = to_led.squaredNorm();
      if (cos_d > 0) irradiance += cos_d / (d2 * std::sqrt(d2));
    }
    const float cos2 = 1.0f / (1.0f + column_x2[i] + row_y2[j]);
    const float e = light_scale * irradiance * cos2 * cos2;
    const Eigen::Vector3f& a = hit->albedo_rgb;
    if (mono) {
      rad[0] = e * (0.299f * a.x() + 0.587f * a.y() + 0.114f * a.z());
    } else {
      rad[0] = e * a.x();
      rad[1] = e * a.y();
      rad[2] = e * a.z();
    }
  };
  // Casts the ray of readout pixel (i, j) on its own into hit; false when it met nothing. As a grid
  // of one ray rather than with CastRay: the grid cast is the path a world makes fast for the
  // camera (World's meets the same surfaces in a sixth less time).
  auto cast = [&](int i, int j, SurfaceHit* hit) {
    const Eigen::Vector3d ray = rot.col(0) * column_x_[i] + rot.col(1) * row_y_[j] + rot.col(2);
    uint8_t met = 0;
    world_->CastGrid(origin, ray, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 1, 1,
                     options_.max_range_m, hit, &met, 0);
    return met != 0;
  };
  SurfaceHit single;  // what cast() met
  auto shade = [&](int i, int j) { shade_hit(i, j, cast(i, j, &single) ? &single : nullptr); };
  // The rays are linear in the pixel indices (the readout is an affine map of the sensor), so the
  // world casts them a band of rows at a time and shares work between neighbours. Each band
  // starts with the last row of the band above (copied, not cast again): blocks straddling the
  // band's edge need both. Calls row_done(r, hits, mask) for each of the band's own rows.
  constexpr int kBand = 8;
  auto cast_bands = [&](int columns, int rows_total, int row_stride,
                        const Eigen::Vector3d& step_column, const Eigen::Vector3d& step_row,
                        const auto& row_done) {
    const size_t band_size = static_cast<size_t>(kBand + 1) * columns;
    if (band_hits_.size() < band_size) {
      band_hits_.resize(band_size);
      band_mask_.resize(band_size);
    }
    for (int r0 = 0; r0 < rows_total; r0 += kBand) {
      const int rows = std::min(kBand + 1, rows_total - r0);
      int first_row = 0;
      if (r0 > 0) {
        std::copy_n(&band_hits_[static_cast<size_t>(kBand) * columns], columns, &band_hits_[0]);
        std::copy_n(&band_mask_[static_cast<size_t>(kBand) * columns], columns, &band_mask_[0]);
        first_row = 1;
      }
      const Eigen::Vector3d corner =
          rot.col(0) * column_x_[0] + rot.col(1) * row_y_[r0 * row_stride] + rot.col(2);
      world_->CastGrid(origin, corner, step_column, step_row, columns, rows, options_.max_range_m,
                       band_hits_.data(), band_mask_.data(), first_row);
      for (int r = 0; r < std::min(kBand, rows); ++r) {
        row_done(r0 + r, &band_hits_[static_cast<size_t>(r) * columns],
                 &band_mask_[static_cast<size_t>(r) * columns]);
      }
    }
  };

  const bool interpolate = options_.interpolate_binned && binned > 1 && w >= 3 && h >= 3;
  if (!interpolate) {
    const double dx = w > 1 ? column_x_[1] - column_x_[0] : 0,
                 dy = h > 1 ? row_y_[1] - row_y_[0] : 0;
    cast_bands(w, h, 1, rot.col(0) * dx, rot.col(1) * dy,
               [&](int j, const SurfaceHit* hits, const uint8_t* mask) {
                 for (int i = 0; i < w; ++i) shade_hit(i, j, mask[i] ? &hits[i] : nullptr);
               });
  } else {
    // Rays on the grid of even pixels (and the last column and row when they are odd); a pixel
    // between grid rays that all met the same smooth surface is interpolated, any other pixel
    // gets its own ray. The grid is processed a row at a time: its keys, which pairs of grid
    // neighbours are coherent, then the pixels between this row and the one above.
    const int gw = (w + 1) / 2, gh = (h + 1) / 2;                  // the even columns and rows
    const bool extra_column = w % 2 == 0, extra_row = h % 2 == 0;  // w - 1, h - 1: odd
    const int kw = gw + (extra_column ? 1 : 0);
    auto grid_column = [&](int gi) { return gi < gw ? 2 * gi : w - 1; };
    for (KeyRow* row :
         {&grid_keys_[0], &grid_keys_[1], &odd_keys_[0], &odd_keys_[1], &between_keys_}) {
      row->Resize(kw);
    }
    if (tests_size_ < static_cast<size_t>(kw)) {
      tests_size_ = kw;
      for (std::unique_ptr<bool[]>* tests : {&right_[0], &right_[1], &down_, &diagonal_}) {
        tests->reset(new bool[tests_size_]);
      }
    }
    identities_.clear();
    // A hit's identity: its (what, material, target) interned; consecutive hits mostly share one.
    size_t last_identity = 0;
    auto identify = [&](const SurfaceHit& hit) -> uint32_t {
      const auto id = std::make_tuple(hit.what.data(), hit.material, hit.target_id);
      if (last_identity >= identities_.size() || identities_[last_identity] != id) {
        last_identity = std::find(identities_.begin(), identities_.end(), id) - identities_.begin();
        if (last_identity == identities_.size()) identities_.push_back(id);
      }
      return static_cast<uint32_t>(last_identity + 1);
    };
    // Shades pixel (i, j) from what its ray met (nullptr: nothing) and keeps that in keys[k].
    auto record = [&](int i, int j, const SurfaceHit* hit, KeyRow* keys, size_t k) {
      shade_hit(i, j, hit);
      keys->Set(k, hit, hit ? identify(*hit) : 0);
    };
    auto coherent_at = [](const KeyRow& a, size_t ka, const KeyRow& b, size_t kb) {
      bool coherent = false;
      Coherent(a, ka, b, kb, 1, &coherent);
      return coherent;
    };
    // Pixels p, p + 2, ... (count of them) as the means of pixels q0..q3, q0 + 2..q3 + 2, ...
    // (one repeated for a pixel between two). Written for whole rows, before the coherence tests
    // replace what they reject: a loop without branches.
    auto mean = [=](size_t p, size_t q0, size_t q1, size_t q2, size_t q3, int count) {
      if (channels == 1) {  // mono: a loop the compiler vectorizes
        for (int k = 0; k < count; ++k) {
          radiance[p + 2 * k] = 0.25f * (radiance[q0 + 2 * k] + radiance[q1 + 2 * k] +
                                         radiance[q2 + 2 * k] + radiance[q3 + 2 * k]);
        }
      } else {
        for (int k = 0; k < count; ++k) {
          for (int c = 0; c < channels; ++c) {
            radiance[(p + 2 * k) * channels + c] =
                0.25f *
                (radiance[(q0 + 2 * k) * channels + c] + radiance[(q1 + 2 * k) * channels + c] +
                 radiance[(q2 + 2 * k) * channels + c] + radiance[(q3 + 2 * k) * channels + c]);
          }
        }
      }
      if (!moving) return;
      for (int k = 0; k < count; ++k) {
        for (int c = 0; c < 2; ++c) {
          motion[2 * (p + 2 * k) + c] =
              0.25f * (motion[2 * (q0 + 2 * k) + c] + motion[2 * (q1 + 2 * k) + c] +
                       motion[2 * (q2 + 2 * k) + c] + motion[2 * (q3 + 2 * k) + c]);
        }
      }
    };
    // Casts pixel (i, j)'s own ray, shades it and keeps its key in keys[k].
    auto cast_and_record = [&](int i, int j, KeyRow* keys, size_t k) {
      record(i, j, cast(i, j, &single) ? &single : nullptr, keys, k);
    };
    auto both_cast_coherent = [&](const KeyRow& a, size_t ka, const KeyRow& b, size_t kb) {
      return a.cast[ka] && b.cast[kb] && coherent_at(a, ka, b, kb);
    };
    int previous_j = -1;
    // Grid row gj at readout row j: hits and mask for its gw even columns.
    auto grid_row = [&](int gj, int j, const SurfaceHit* hits, const uint8_t* mask) {
      KeyRow& key = grid_keys_[gj & 1];
      const KeyRow& above = grid_keys_[(gj + 1) & 1];
      bool* right = right_[gj & 1].get();  // (gi, gi + 1)
      const bool* right_above = right_[(gj + 1) & 1].get();
      // The odd pixels of this row and of the grid row above, and the row between's even pixels:
      // keys where their own rays were cast.
      KeyRow& odd = odd_keys_[gj & 1];
      const KeyRow& odd_above = odd_keys_[(gj + 1) & 1];
      KeyRow& between = between_keys_;
      for (int gi = 0; gi < gw; ++gi) record(2 * gi, j, mask[gi] ? &hits[gi] : nullptr, &key, gi);
      if (extra_column) cast_and_record(w - 1, j, &key, gw);
      // The odd pixels: the mean of the grid pixels left and right, or their own ray.
      const size_t row = static_cast<size_t>(j) * w;
      mean(row + 1, row, row + 2, row, row + 2, gw - 1);
      Coherent(key, 0, key, 1, gw - 1, right);
      for (int gi = 0; gi + 1 < gw; ++gi) {
        odd.cast[gi] = 0;
        if (!right[gi]) cast_and_record(2 * gi + 1, j, &odd, gi);
      }
      if (previous_j == j - 2) {
        // The row between: below a grid pixel its two neighbours above and below; elsewhere the
        // four diagonal ones, else two cast pixels that met the same surface, above and below (a
        // vertical edge runs beside) or left and right (a horizontal one); else its own ray.
        const int jm = j - 1;
        const size_t mid = static_cast<size_t>(jm) * w, top = mid - w;
        mean(mid, top, top, row, row, gw);
        if (extra_column) mean(mid + w - 1, top + w - 1, top + w - 1, row + w - 1, row + w - 1, 1);
        bool* down = down_.get();
        Coherent(above, 0, key, 0, kw, down);
        for (int gi = 0; gi < kw; ++gi) {
          between.cast[gi] = 0;
          if (!down[gi]) cast_and_record(grid_column(gi), jm, &between, gi);
        }
        mean(mid + 1, top, top + 2, row, row + 2, gw - 1);
        bool* diagonal = diagonal_.get();
        Coherent(above, 0, key, 1, gw - 1, diagonal);
        for (int gi = 0; gi + 1 < gw; ++gi) {
          const size_t i = 2 * gi;
          if (down[gi] && right_above[gi] && diagonal[gi]) continue;
          if (both_cast_coherent(odd_above, gi, odd, gi)) {
            mean(mid + i + 1, top + i + 1, top + i + 1, row + i + 1, row + i + 1, 1);
          } else if (both_cast_coherent(between, gi, between, gi + 1)) {
            mean(mid + i + 1, mid + i, mid + i, mid + i + 2, mid + i + 2, 1);
          } else {
            shade(static_cast<int>(i) + 1, jm);
          }
        }
      }
      previous_j = j;
    };
    cast_bands(gw, gh, 2, rot.col(0) * (2 * (column_x_[1] - column_x_[0])),
               rot.col(1) * (2 * (row_y_[1] - row_y_[0])),
               [&](int gj, const SurfaceHit* hits, const uint8_t* mask) {
                 grid_row(gj, 2 * gj, hits, mask);
               });
    if (extra_row) {
      // The last row is odd: its grid pixels cast ray by ray (into the band buffer, now free).
      for (int gi = 0; gi < gw; ++gi) band_mask_[gi] = cast(2 * gi, h - 1, &band_hits_[gi]);
      grid_row(gh, h - 1, band_hits_.data(), band_mask_.data());
    }
  }

  // Pass 2: blur, shot and read noise, full well, gain, 8 bits, mosaic, a row at a time: the row's
  // signal first, then its noise, then the arithmetic, which the compiler vectorizes.
  const float full_well = static_cast<float>(options_.full_well_e * binned);
  const float dn_per_e =
      static_cast<float>(dn_per_electron() * std::pow(10.0, request.gain_db / 20.0));
  const float read_variance = static_cast<float>(options_.read_noise_e * options_.read_noise_e);
  const bool blur = moving && max_motion >= 0.5f;
  const int max_samples = std::max(1, options_.max_blur_samples);
  FastRandom random{rng_() | 1};
  const float* table = NormalQuantiles().data();
  // Bayer: the colour of readout pixel (i, j) from the pattern at the buffer's top-left.
  int bayer[2][2] = {{0, 1}, {1, 2}};  // RG / GB
  if (format == CameraPixelFormat::kBayerGR8)
    bayer[0][0] = 1, bayer[0][1] = 0, bayer[1][0] = 2, bayer[1][1] = 1;
  if (format == CameraPixelFormat::kBayerGB8)
    bayer[0][0] = 1, bayer[0][1] = 2, bayer[1][0] = 0, bayer[1][1] = 1;
  if (format == CameraPixelFormat::kBayerBG8)
    bayer[0][0] = 2, bayer[0][1] = 1, bayer[1][0] = 1, bayer[1][1] = 0;
  const int out_channels = format == CameraPixelFormat::kRgb8 ? 3 : 1;
  const int row_samples = w * out_channels;
  const size_t padded = static_cast<size_t>(row_samples + 3) & ~size_t{3};  // noise comes in fours
  if (signal_.size() < padded) {
    signal_.resize(padded);
    noise_.resize(padded);
  }
  float* signal = signal_.data();
  float* noise = noise_.data();
  std::fill(signal + row_samples, signal + padded, 0.f);  // the last four's partners

  for (int j = 0; j < h; ++j) {
    const float* rad = &radiance_[static_cast<size_t>(j) * w * channels];
    const int* colour = bayer[j & 1];
    if (!blur) {
      if (mono || out_channels == 3) {
        std::copy_n(rad, row_samples, signal);
      } else {
        for (int i = 0; i < w; ++i) signal[i] = rad[3 * i + colour[i & 1]];
      }
    } else {
      for (int i = 0; i < w; ++i) {
        const size_t p = static_cast<size_t>(j) * w + i;
        const float dx = motion_[2 * p], dy = motion_[2 * p + 1];
        const float extent = std::max(std::abs(dx), std::abs(dy));
        for (int oc = 0; oc < out_channels; ++oc) {
          const int c = mono ? 0 : (out_channels == 3 ? oc : colour[i & 1]);
          if (extent < 0.5f) {
            signal[i * out_channels + oc] = radiance_[p * channels + c];
            continue;
          }
          // Average the sharp image along this pixel's motion, centred on the mid-exposure
          // position; Bayer sites keep their own colour (the sharp image is full colour).
          const int samples = std::min(max_samples, 1 + static_cast<int>(extent + 0.999f));
          const float inv = 1.0f / samples;
          // Sample positions offset by 0.5 so that truncation rounds (they stay positive after
          // clamping).
          float sx = i + 0.5f + dx * (0.5f * inv - 0.5f), sy = j + 0.5f + dy * (0.5f * inv - 0.5f);
          const float step_x = dx * inv, step_y = dy * inv;
          float sum = 0;
          for (int s = 0; s < samples; ++s, sx += step_x, sy += step_y) {
            const int si = std::min(w - 1, static_cast<int>(std::max(0.f, sx)));
            const int sj = std::min(h - 1, static_cast<int>(std::max(0.f, sy)));
            sum += radiance_[(static_cast<size_t>(sj) * w + si) * channels + c];
          }
          signal[i * out_channels + oc] = sum * inv;
        }
      }
    }
    // Shot noise (variance: the electrons) and read noise at once: independent and normal, their
    // sum is normal with the summed variance. The standard deviations through Eigen, whose square
    // root (to float precision) vectorizes where std::sqrt's errno keeps the compiler from it;
    // then four samples from the upper 48 of 64 random bits, 12-bit indices into the table.
    Eigen::Map<Eigen::ArrayXf>(noise, padded) =
        (Eigen::Map<const Eigen::ArrayXf>(signal, padded) + read_variance).sqrt();
    for (size_t k = 0; k < padded; k += 4) {
      const uint64_t r = random.Next();
      noise[k] *= table[r >> 52];
      noise[k + 1] *= table[(r >> 40) & 0xfff];
      noise[k + 2] *= table[(r >> 28) & 0xfff];
      noise[k + 3] *= table[(r >> 16) & 0xfff];
    }
    // Full well, gain, 8 bits.
    uint8_t* row = out + static_cast<size_t>(j) * row_samples;
    for (int k = 0; k < row_samples; ++k) {
      const float e = std::min(std::max(signal[k] + noise[k], 0.f), full_well);
      row[k] = static_cast<uint8_t>(static_cast<int>(std::min(e * dn_per_e + 0.5f, 255.f)));
    }
  }
  return "";
}

}  // namespace kestrel::agent::sim
