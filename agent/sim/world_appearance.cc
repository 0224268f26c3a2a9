// How the world's surfaces look to the camera: a procedural texture on a repeating tile, the tube
// walls' streaks and fins, and the inspection targets painted onto them.

#include <cmath>
#include <cstdint>

#include "agent/sim/internal/world_internal.h"
#include "agent/sim/world.h"

namespace kestrel::agent::sim {
namespace {

// Value noise in [0, 1] on a unit lattice: cheap, deterministic surface texture.
float Hash(int x, int y) {
  uint32_t h = static_cast<uint32_t>(x) * 374761393u + static_cast<uint32_t>(y) * 668265263u;
  h = (h ^ (h >> 13)) * 1274126177u;
  return static_cast<float>((h ^ (h >> 16)) & 0xFFFF) / 65535.0f;
}

// floor() without a libm call: this runs for every pixel.
inline double FastFloor(double x) {
  const double t = static_cast<double>(static_cast<int64_t>(x));
  return t > x ? t - 1 : t;
}

float ValueNoise(double x, double y) {
  const double fx = FastFloor(x), fy = FastFloor(y);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  const float tx = static_cast<float>(x - fx), ty = static_cast<float>(y - fy);
  const float sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
  const float a = Hash(ix, iy), b = Hash(ix + 1, iy), c = Hash(ix, iy + 1),
              d = Hash(ix + 1, iy + 1);
  return (a + (b - a) * sx) + ((c + (d - c) * sx) - (a + (b - a) * sx)) * sy;
}

// Two octaves, coarse stains and fine grain, precomputed on a 2 m tile that repeats: one bilinear
// lookup per hit keeps camera rendering within its budget. The tile is stored with its first row
// and column repeated after its last, so a lookup's four texels need no wrapping.
constexpr int kTileTexels = 256;
constexpr int kTileStride = kTileTexels + 1;
constexpr double kTileMetres = 2.0;

struct TextureTile {
  float texel[kTileStride * kTileStride];
  TextureTile() {
    const double k = kTileMetres / kTileTexels;
    for (int y = 0; y < kTileStride; ++y) {
      for (int x = 0; x < kTileStride; ++x) {
        // Periodic: octave frequencies are whole cycles per tile (3/m → 6, 23/m → 46 per 2 m).
        const double u = (x % kTileTexels) * k, v = (y % kTileTexels) * k;
        texel[y * kTileStride + x] =
            0.65f * ValueNoise(std::fmod(u * 3.0, 6.0), std::fmod(v * 3.0, 6.0)) +
            0.35f * ValueNoise(std::fmod(u * 23.0, 46.0), std::fmod(v * 23.0, 46.0));
      }
    }
  }
};

// Built before main; read-only afterwards, so any thread may sample it.
const TextureTile kTile;

// Inlined into WallAlbedo, which samples it up to four times per hit.
inline float TileTexture(double x, double y) {
  // Shifted by whole tiles to be positive (for coordinates above -2 km): truncation floors.
  constexpr double kShift = kTileTexels * 1024.0;
  const double fx = x * (kTileTexels / kTileMetres) + kShift;
  const double fy = y * (kTileTexels / kTileMetres) + kShift;
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const float tx = static_cast<float>(fx - static_cast<double>(ix));
  const float ty = static_cast<float>(fy - static_cast<double>(iy));
  const float* t = &kTile.texel[(iy & (kTileTexels - 1)) * kTileStride + (ix & (kTileTexels - 1))];
  const float a = t[0], b = t[1], c = t[kTileStride], d = t[kTileStride + 1];
  const float top = a + (b - a) * tx, bottom = c + (d - c) * tx;
  return top + (bottom - top) * ty;
}

}  // namespace

namespace internal {

float Texture(double x, double y) { return TileTexture(x, y); }

}  // namespace internal

Eigen::Vector3f World::WallAlbedo(Wall w, double u, double z, bool on_tube, int* target_id) const {
  // The wall's own texture, sampled only when no target paints over it.
  auto wall_albedo = [&]() -> Eigen::Vector3f {
    Eigen::Vector3f base = shell.albedo_rgb;
    float grain = TileTexture(u, z);
    if (shell.lining && shell.lining->walls[static_cast<int>(w)] && z >= shell.lining->z_min_m &&
        z <= shell.lining->z_max_m) {
      base = shell.lining->albedo_rgb;
      if (!on_tube) base *= 0.45f;  // the fins between tubes lie in shadow
      grain = 0.5f * grain + 0.5f * TileTexture(u * 5.0, z * 0.2);  // streaks along the tubes
    }
    return base * (0.75f + 0.5f * grain);
  };
  Eigen::Vector3f albedo;
  bool painted = false;  // albedo set (by a target, or the wall's when a bulge tints it)
  for (const int ti : wall_index_[static_cast<int>(w)].targets) {
    const Target& t = targets[static_cast<size_t>(ti)];
    if (std::abs(u - t.u_m) > t.width_m / 2 || std::abs(z - t.z_m) > t.height_m / 2) continue;
    const double du = (u - t.u_m) / (t.width_m / 2), dz = (z - t.z_m) / (t.height_m / 2);
    switch (t.kind) {
      case TargetKind::kCorrosion: {
        // Rust: reddish brown, densest at the centre, ragged at the edge (tile lookups: a target
        // can fill a detail frame, every pixel of it shaded).
        const float edge = static_cast<float>(1.0 - std::sqrt(du * du + dz * dz)) +
                           0.3f * (TileTexture(u * 10, z * 10) - 0.5f);
        if (edge > 0) {
          albedo =
              Eigen::Vector3f(0.55f, 0.25f, 0.10f) * (0.6f + 0.6f * TileTexture(u * 20, z * 20));
          painted = true;
        }
        break;
      }
      case TargetKind::kCrack: {
        // A dark jagged line along the target's width.
        const double line = 0.08 * std::sin(du * 9.0) + 0.05 * (TileTexture(u * 7, 0.37) - 0.5);
        if (std::abs(dz - line) < 0.06) {
          albedo = Eigen::Vector3f(0.03f, 0.03f, 0.03f);
          painted = true;
        }
        break;
      }
      case TargetKind::kBulge:
        if (!painted) albedo = wall_albedo();
        painted = true;
        albedo = albedo.cwiseProduct(Eigen::Vector3f(1.1f, 0.95f, 0.8f));
        break;
    }
    *target_id = static_cast<int>(&t - targets.data());
  }
  if (!painted) albedo = wall_albedo();
  return albedo.cwiseMin(1.0f);
}

}  // namespace kestrel::agent::sim
