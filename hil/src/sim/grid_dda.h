// 3D DDA (Amanatides & Woo) over a planner::GridGeometry, the planner's own walk
// (planner/grid_walk.h): the voxels a segment crosses, in order, each stepping to a face
// neighbour; and a ray cast over a dense byte grid. Used by the truth's collision views, the LiDAR
// and the observability analysis. Header-only, no heap.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <limits>

#include "tape/planner/grid_walk.h"
#include "tape/planner/map.h"

namespace tape::hil::dda {

using planner::GridGeometry;
using planner::Vec3;

// Walks the voxels of segment a-b in order (planner/grid_walk.h: cells). visit(x, y, z, t_enter,
// t_exit) returns false to stop; t is the segment parameter in [0, 1]. Returns false if stopped.
// Voxel coordinates may be out of bounds (the visitor decides). Time: O(|b - a| / resolution).
template <typename Visit>
bool walk(const GridGeometry& g, const Vec3& a, const Vec3& b, Visit&& visit) {
  return planner::grid_walk::cells(g.origin, g.resolution, a, b, visit);
}

// Whether every voxel of segment a-b has (cells[i] & mask) == value: walk()'s voxels in walk()'s
// order, by the same arithmetic (so the same answer to the bit), on the linear index and with the
// crossings in scalars (the truth's checks on the default mission: 5.1 → 2.2 G instructions,
// with cells() in scalars too). It reads no bounds: when a's or b's voxel
// is on or outside the grid's outer layer it falls back to walk() with a bounds check (a voxel
// outside the grid does not match). Time: O(|b - a| / resolution).
inline bool segment_matches(const GridGeometry& g, const unsigned char* cells, unsigned char mask, unsigned char value,
                            const Vec3& a, const Vec3& b) {
  const Vec3 qa = planner::grid_walk::in_cells(a - g.origin, g.resolution);
  const Vec3 qb = planner::grid_walk::in_cells(b - g.origin, g.resolution);
  const int v[3] = {static_cast<int>(std::floor(qa.x())), static_cast<int>(std::floor(qa.y())),
                    static_cast<int>(std::floor(qa.z()))};
  const int end[3] = {static_cast<int>(std::floor(qb.x())), static_cast<int>(std::floor(qb.y())),
                      static_cast<int>(std::floor(qb.z()))};
  const int n[3] = {g.nx, g.ny, g.nz};
  bool inner = true;  // both ends off the outer layer: a walk that overshoots an end by one stays inside
  for (int k = 0; k < 3; ++k) inner = inner && v[k] >= 1 && end[k] >= 1 && v[k] <= n[k] - 2 && end[k] <= n[k] - 2;
  if (!inner || !qa.allFinite() || !qb.allFinite())
    return walk(g, a, b, [&](int x, int y, int z, double, double) {
      return g.in_bounds(x, y, z) && (cells[g.index(x, y, z)] & mask) == value;
    });
  const Vec3 d = qb - qa;
  const long stride[3] = {1, g.nx, static_cast<long>(g.nx) * g.ny};
  long idx = v[0] + stride[1] * v[1] + stride[2] * v[2];
  int dir[3];
  double t_max[3], t_delta[3];
  planner::grid_walk::crossings(qa, d, dir, t_max, t_delta);  // as cells() does
  const long step[3] = {dir[0] * stride[0], dir[1] * stride[1], dir[2] * stride[2]};
  const int max_steps = std::abs(end[0] - v[0]) + std::abs(end[1] - v[1]) + std::abs(end[2] - v[2]) + 1;
  double tx = t_max[0], ty = t_max[1], tz = t_max[2];
  for (int s = 0; s < max_steps; ++s) {
    if ((cells[idx] & mask) != value) return false;
    // The axis of the next crossing, ties as in cells(): x only if strictly first, else y only if
    // strictly before z, else z.
    if (tx < ty && tx < tz) {
      if (tx >= 1.0) break;
      idx += step[0];
      tx += t_delta[0];
    } else if (!(tx < ty) && ty < tz) {
      if (ty >= 1.0) break;
      idx += step[1];
      ty += t_delta[1];
    } else {
      if (tz >= 1.0) break;
      idx += step[2];
      tz += t_delta[2];
    }
  }
  return true;
}

// A ray from `o` (inside the grid) along the unit direction `u` up to `range` metres, over a dense
// byte grid whose outer layer is solid, so the walk needs no bounds checks: it must stop at a solid
// voxel before it could leave the grid. The walk enters voxels at t <= range and stops at the first
// solid one; visit(index, solid) is called for each voxel entered whose byte has no bit of
// `quiet_mask` (0: every one; the mapper passes its "known" bit, so a ray through known space
// costs a byte test per voxel). Returns the voxels entered. Time: O(range / resolution).
template <typename Visit>
inline std::size_t cast(const GridGeometry& g, const unsigned char* cells, unsigned char solid_mask, const Vec3& o,
                        const Vec3& u, double range, Visit&& visit, unsigned char quiet_mask = 0) {
  const Vec3 q = (o - g.origin) / g.resolution;
  const long stride[3] = {1, g.nx, static_cast<long>(g.nx) * g.ny};
  long idx = 0;
  long step[3];
  double t_max[3], t_delta[3];
  for (int k = 0; k < 3; ++k) {
    const double f = std::floor(q[k]);
    idx += static_cast<long>(f) * stride[k];
    if (u[k] > 0) {
      step[k] = stride[k];
      t_delta[k] = g.resolution / u[k];
      t_max[k] = (f + 1.0 - q[k]) * t_delta[k];
    } else if (u[k] < 0) {
      step[k] = -stride[k];
      t_delta[k] = -g.resolution / u[k];
      t_max[k] = (q[k] - f) * t_delta[k];
    } else {
      step[k] = 0;
      t_delta[k] = std::numeric_limits<double>::infinity();
      t_max[k] = std::numeric_limits<double>::infinity();
    }
  }
  // The three crossings in scalars (not an array indexed by the axis): half the time per step.
  double tx = t_max[0], ty = t_max[1], tz = t_max[2];
  for (std::size_t n = 1;; ++n) {
    const unsigned char c = cells[idx];
    const bool solid = (c & solid_mask) != 0;
    if (!(c & quiet_mask)) visit(idx, solid);
    if (solid) return n;
    const bool x_first = tx < ty;
    const double m = x_first ? tx : ty;
    const bool z_first = tz <= m;  // ties go to z, then y, as in walk()
    if ((z_first ? tz : m) > range) return n;
    if (z_first) {
      idx += step[2];
      tz += t_delta[2];
    } else if (x_first) {
      idx += step[0];
      tx += t_delta[0];
    } else {
      idx += step[1];
      ty += t_delta[1];
    }
  }
}

}  // namespace tape::hil::dda
