// Collision queries on the planner map: 3D DDA (Amanatides & Woo) over the voxels a segment
// crosses; triangles as a fan of DDA rays from the vertex opposite the longest edge.
#include <cmath>

#include "tape/planner/map.h"

namespace tape::planner {

namespace {

// Walks the voxels of segment a-b in order. visit(x, y, z, t_enter, t_exit) returns false to stop;
// t is the segment parameter in [0, 1]. Returns false if stopped.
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
      t_delta[k] = INFINITY;
      t_max[k] = INFINITY;
    }
  }
  // The number of voxels crossed is bounded by the Manhattan distance in voxels + 1.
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

}  // namespace

bool PlannerMap::View::point_free(const Vec3& p) const {
  int x, y, z;
  m_.grid_.voxel_of(p, &x, &y, &z);
  return free_cell(x, y, z);
}

bool PlannerMap::View::segment_free(const Vec3& a, const Vec3& b) const {
  return walk(m_.grid_, a, b, [&](int x, int y, int z, double, double) { return free_cell(x, y, z); });
}

bool PlannerMap::View::first_blocked(const Vec3& a, const Vec3& b, Vec3* free_end, Vec3* blocked) const {
  double t_in = 0.0, t_out = 0.0;
  const bool all_free = walk(m_.grid_, a, b, [&](int x, int y, int z, double t0, double t1) {
    if (free_cell(x, y, z)) return true;
    t_in = t0;
    t_out = t1;
    return false;
  });
  if (all_free) return false;
  const Vec3 d = b - a;
  const double len = d.norm();
  // Back off a hundredth of a voxel from the blocked voxel's face so free_end is inside a free one.
  const double back = len > 0 ? 0.01 * m_.grid_.resolution / len : 0.0;
  if (free_end) *free_end = a + std::fmax(0.0, t_in - back) * d;
  if (blocked) *blocked = a + 0.5 * (t_in + t_out) * d;
  return true;
}

bool PlannerMap::View::triangle_free(const Vec3& a, const Vec3& b, const Vec3& c) const {
  // Fan from the vertex opposite the longest edge; rays end at most half a voxel apart on that
  // edge, so an obstacle has to be thinner than that to slip between them.
  const double lab = (b - a).squaredNorm(), lbc = (c - b).squaredNorm(), lca = (a - c).squaredNorm();
  const Vec3 *apex, *u, *v;
  if (lab >= lbc && lab >= lca) {
    apex = &c; u = &a; v = &b;
  } else if (lbc >= lca) {
    apex = &a; u = &b; v = &c;
  } else {
    apex = &b; u = &c; v = &a;
  }
  const double edge = std::sqrt(std::fmax(lab, std::fmax(lbc, lca)));
  const int n = static_cast<int>(std::ceil(edge / (0.5 * m_.grid_.resolution)));
  if (!segment_free(*u, *v)) return false;
  for (int k = 0; k <= n; ++k) {
    const Vec3 p = *u + (*v - *u) * (n ? static_cast<double>(k) / n : 0.0);
    if (!segment_free(*apex, p)) return false;
  }
  return true;
}

}  // namespace tape::planner
