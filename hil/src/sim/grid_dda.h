// 3D DDA (Amanatides & Woo) over a planner::GridGeometry, the same walk as the planner's
// map_query.cpp: the voxels a segment crosses, in order, each stepping to a face neighbour. Used by
// the truth's collision views, the LiDAR and the observability analysis. Header-only, no heap.
#pragma once

#include <cmath>
#include <cstdlib>
#include <limits>

#include "tape/planner/map.h"

namespace tape::hil::dda {

using planner::GridGeometry;
using planner::Vec3;

// Walks the voxels of segment a-b in order. visit(x, y, z, t_enter, t_exit) returns false to stop;
// t is the segment parameter in [0, 1]. Returns false if stopped. Voxel coordinates may be out of
// bounds (the visitor decides). Time: O(|b - a| / resolution).
template <typename Visit>
bool walk(const GridGeometry& g, const Vec3& a, const Vec3& b, Visit&& visit) {
  const Vec3 qa = (a - g.origin) / g.resolution;
  const Vec3 qb = (b - g.origin) / g.resolution;
  const Vec3 d = qb - qa;
  int v[3] = {static_cast<int>(std::floor(qa.x())), static_cast<int>(std::floor(qa.y())),
              static_cast<int>(std::floor(qa.z()))};
  const int end[3] = {static_cast<int>(std::floor(qb.x())), static_cast<int>(std::floor(qb.y())),
                      static_cast<int>(std::floor(qb.z()))};
  int step[3];
  double t_max[3], t_delta[3];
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
  const int max_steps = std::abs(end[0] - v[0]) + std::abs(end[1] - v[1]) + std::abs(end[2] - v[2]) + 1;
  double t = 0.0;
  for (int s = 0; s < max_steps; ++s) {
    const int k = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    const double t_exit = std::fmin(t_max[k], 1.0);
    if (!visit(v[0], v[1], v[2], t, t_exit)) return false;
    if (t_max[k] >= 1.0) break;
    t = t_max[k];
    v[k] += step[k];
    t_max[k] += t_delta[k];
  }
  return true;
}

// A ray from `o` (inside the grid) along the unit direction `u` up to `range` metres, over a dense
// byte grid whose outer layer is solid, so the walk needs no bounds checks: it must stop at a solid
// voxel before it could leave the grid. visit(index, solid) is called for each voxel entered at
// t <= range, and the walk stops at the first solid one. Time: O(range / resolution).
template <typename Visit>
inline void cast(const GridGeometry& g, const unsigned char* cells, unsigned char solid_mask, const Vec3& o,
                 const Vec3& u, double range, Visit&& visit) {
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
  for (;;) {
    const bool solid = (cells[idx] & solid_mask) != 0;
    visit(idx, solid);
    if (solid) return;
    const bool x_first = tx < ty;
    const double m = x_first ? tx : ty;
    const bool z_first = tz <= m;  // ties go to z, then y, as in walk()
    if ((z_first ? tz : m) > range) return;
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
