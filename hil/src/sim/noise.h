// Cheap seeded value noise for rough rock walls: a seeded random lattice (a periodic 64³ table),
// trilinear with smoothstep weights, two octaves. Deterministic for a seed (integer hashing fills
// the table; the interpolation is plain arithmetic).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "tape/planner/geometry.h"

namespace tape::hil {

class ValueNoise {
 public:
  static constexpr int kBits = 6;  // a 64³ lattice table (1 MiB), periodic: 160 m at 2.5 m spacing
  static constexpr int kSize = 1 << kBits;

  explicit ValueNoise(std::uint64_t seed = 1) : table_(std::make_unique<float[]>(kSize * kSize * kSize)) {
    std::uint64_t h = mix(seed + 0x632BE59BD9B4E019ull);
    for (int i = 0; i < kSize * kSize * kSize; ++i) {
      h = mix(h + 0x9E3779B97F4A7C15ull);
      table_[i] = static_cast<float>(static_cast<double>(h >> 11) * (2.0 / 9007199254740992.0) - 1.0);
    }
  }

  // One octave in [-1, 1]: lattice spacing 1 in the units of p.
  double octave(const planner::Vec3& p) const {
    const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
    const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy),
               iz = static_cast<std::int64_t>(fz);
    const double tx = smooth(p.x() - fx), ty = smooth(p.y() - fy), tz = smooth(p.z() - fz);
    double c[2][2][2];
    for (int dz = 0; dz < 2; ++dz)
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) c[dz][dy][dx] = lattice(ix + dx, iy + dy, iz + dz);
    const double x00 = c[0][0][0] + tx * (c[0][0][1] - c[0][0][0]);
    const double x10 = c[0][1][0] + tx * (c[0][1][1] - c[0][1][0]);
    const double x01 = c[1][0][0] + tx * (c[1][0][1] - c[1][0][0]);
    const double x11 = c[1][1][0] + tx * (c[1][1][1] - c[1][1][0]);
    const double y0 = x00 + ty * (x10 - x00), y1 = x01 + ty * (x11 - x01);
    return y0 + tz * (y1 - y0);
  }
  // Two octaves: lattice spacing `scale` metres and scale / 2.7 (shifted in the table), weights
  // 0.7 and 0.3.
  double rock(const planner::Vec3& p, double scale) const {
    return 0.7 * octave(p / scale) + 0.3 * octave(p * (2.7 / scale) + planner::Vec3(17.0, 29.0, 41.0));
  }

  static std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

 private:
  static double smooth(double t) { return t * t * (3.0 - 2.0 * t); }
  double lattice(std::int64_t x, std::int64_t y, std::int64_t z) const {
    const auto m = static_cast<std::int64_t>(kSize - 1);
    return static_cast<double>(table_[static_cast<std::size_t>((x & m) | ((y & m) << kBits) | ((z & m) << (2 * kBits)))]);
  }
  std::unique_ptr<float[]> table_;
};

}  // namespace tape::hil
