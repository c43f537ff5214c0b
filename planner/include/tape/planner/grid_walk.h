// Segment walks over a voxel grid: a 3D DDA (Amanatides & Woo) and its two-level form, over 2^s
// blocks first, skipping the blocks the caller says need no look, and over voxels inside the
// others. Header-only, no heap, no clock. The planner map's collision queries (map_query.cpp) and
// the simulator's truth views and LiDAR (hil/src/sim) walk with these, so both see a segment cross
// the same voxels.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "tape/planner/geometry.h"

namespace tape::planner::grid_walk {

// x / cell, without a division when cell is a power of two (0.25 m voxels, 2 m blocks): then
// x · (1 / cell) is exact, so it is the same double as the correctly rounded quotient.
inline Vec3 in_cells(const Vec3& x, double cell) {
  std::uint64_t bits;
  std::memcpy(&bits, &cell, sizeof bits);
  const bool pow2 = (bits & ((std::uint64_t{1} << 52) - 1)) == 0 && (bits >> 52 & 0x7FF) - 1 < 0x7FE;  // normal
  if (pow2) return x * (1.0 / cell);
  return x / cell;
}

// The DDA's start along each axis, for a segment from qa (in cells) by d (in cells): the step
// (+1, -1 or 0), the segment parameter of the first cell face crossed, and between faces.
inline void crossings(const Vec3& qa, const Vec3& d, int step[3], double t_max[3], double t_delta[3]) {
  for (int k = 0; k < 3; ++k) {
    if (d[k] > 0) {
      step[k] = 1;
      t_delta[k] = 1.0 / d[k];
      t_max[k] = (std::floor(qa[k]) + 1.0 - qa[k]) / d[k];
    } else if (d[k] < 0) {
      step[k] = -1;
      t_delta[k] = -1.0 / d[k];
      t_max[k] = (qa[k] - std::floor(qa[k])) / -d[k];
    } else {
      step[k] = 0;
      t_delta[k] = std::numeric_limits<double>::infinity();
      t_max[k] = std::numeric_limits<double>::infinity();
    }
  }
}

// Walks the cells (edge `cell`, grid corner `origin`) crossed by segment a-b, in order, calling
// visit(ix, iy, iz, t_enter, t_exit) with t in [0, 1] along a-b; visit returns false to stop.
// Returns false if stopped. Cell coordinates may be out of any grid's bounds (the visitor decides).
// Time: at most |Δix| + |Δiy| + |Δiz| + 1 visits.
template <typename Visit>
bool cells(const Vec3& origin, double cell, const Vec3& a, const Vec3& b, Visit&& visit) {
  const Vec3 qa = in_cells(a - origin, cell);
  const Vec3 qb = in_cells(b - origin, cell);
  const Vec3 d = qb - qa;
  int v[3] = {static_cast<int>(std::floor(qa.x())), static_cast<int>(std::floor(qa.y())),
              static_cast<int>(std::floor(qa.z()))};
  const int end[3] = {static_cast<int>(std::floor(qb.x())), static_cast<int>(std::floor(qb.y())),
                      static_cast<int>(std::floor(qb.z()))};
  int step[3];
  double t_max[3], t_delta[3];
  crossings(qa, d, step, t_max, t_delta);
  const int max_steps = std::abs(end[0] - v[0]) + std::abs(end[1] - v[1]) + std::abs(end[2] - v[2]) + 1;
  // In scalars, not arrays indexed by the axis (which the compiler keeps in memory, a load and a
  // store per step). Ties go to z, then y.
  int x = v[0], y = v[1], z = v[2];
  double tx = t_max[0], ty = t_max[1], tz = t_max[2];
  double t = 0.0;
  for (int s = 0; s < max_steps; ++s) {
    if (tx < ty && tx < tz) {
      if (!visit(x, y, z, t, tx < 1.0 ? tx : 1.0)) return false;  // not std::fmin: a libm call
      if (tx >= 1.0) break;
      t = tx;
      x += step[0];
      tx += t_delta[0];
    } else if (!(tx < ty) && ty < tz) {
      if (!visit(x, y, z, t, ty < 1.0 ? ty : 1.0)) return false;
      if (ty >= 1.0) break;
      t = ty;
      y += step[1];
      ty += t_delta[1];
    } else {
      if (!visit(x, y, z, t, tz < 1.0 ? tz : 1.0)) return false;
      if (tz >= 1.0) break;
      t = tz;
      z += step[2];
      tz += t_delta[2];
    }
  }
  return true;
}

// The voxels (edge `res`) of segment a-b, in order, as cells() would give them, but block by block
// (edge res·2^shift): a block for which skip(bx, by, bz) is true is passed over without visiting
// its voxels (a block wholly free, for a free-space test). A segment shorter than a millionth of a
// voxel visits the voxel of a. Time: the blocks crossed, plus the voxels of the blocks not skipped.
template <typename Skip, typename Visit>
bool two_level(const Vec3& origin, double res, int shift, const Vec3& a, const Vec3& b, Skip&& skip,
               Visit&& visit) {
  const Vec3 d = b - a;
  if (d.squaredNorm() < 1e-12 * res * res) {  // a point: its voxel
    const Vec3 q = (a - origin) / res;
    return visit(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                 static_cast<int>(std::floor(q.z())), 0.0, 1.0);
  }
  const double block = res * (1 << shift);
  // Voxels of a block's stretch [t0, t1], with t mapped back onto a-b. Rounding can put the
  // stretch's end a hair into the next block's first voxel, which then gets a t-range of almost
  // nothing: skip stretches shorter than a millionth of a voxel (the next block's own walk visits
  // that voxel; a real crossing that short only grazes an edge).
  const double sliver = 1e-6 * res / d.norm();
  return cells(origin, block, a, b, [&](int bx, int by, int bz, double t0, double t1) {
    if (skip(bx, by, bz)) return true;
    const double span = t1 - t0;
    return cells(origin, res, a + t0 * d, a + t1 * d, [&](int x, int y, int z, double s0, double s1) {
      if ((s1 - s0) * span < sliver && span > 0.0) return true;
      return visit(x, y, z, t0 + s0 * span, t0 + s1 * span);
    });
  });
}

}  // namespace tape::planner::grid_walk
