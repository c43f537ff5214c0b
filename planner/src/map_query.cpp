// Collision queries on the planner map: a two-level 3D DDA (Amanatides & Woo) — over 8³ blocks,
// skipping blocks that are wholly free in the view, and over voxels inside the others — and
// triangles as a fan of such segments.
#include <cmath>
#include <limits>

#include "tape/planner/map.h"

namespace tape::planner {

namespace {

// Walks the cells (edge `cell`, grid corner `origin`) crossed by segment a-b, in order, calling
// visit(ix, iy, iz, t_enter, t_exit) with t in [0, 1] along a-b; visit returns false to stop.
// Returns false if stopped. At most |Δix| + |Δiy| + |Δiz| + 1 cells.
template <typename Visit>
bool walk_cells(const Vec3& origin, double cell, const Vec3& a, const Vec3& b, Visit&& visit) {
  const Vec3 qa = (a - origin) / cell;
  const Vec3 qb = (b - origin) / cell;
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

}  // namespace

bool PlannerMap::View::free_block(int bx, int by, int bz) const {
  if (bx < 0 || by < 0 || bz < 0 || bx >= m_.bnx_ || by >= m_.bny_ || bz >= m_.bnz_) return false;
  const auto b = static_cast<std::size_t>(bx + m_.bnx_ * (by + m_.bny_ * bz));
  return m_.block_count_[counter_][b] == m_.block_size_[b];
}

template <typename Visit>
bool PlannerMap::View::walk(const Vec3& a, const Vec3& b, Visit&& visit) const {
  const GridGeometry& g = m_.grid_;
  const double block = g.resolution * (1 << kBlockShift);
  const Vec3 d = b - a;
  if (d.squaredNorm() < 1e-12 * g.resolution * g.resolution) {  // a point: its voxel
    int x, y, z;
    g.voxel_of(a, &x, &y, &z);
    return visit(x, y, z, 0.0, 1.0);
  }
  return walk_cells(g.origin, block, a, b, [&](int bx, int by, int bz, double t0, double t1) {
    if (free_block(bx, by, bz)) return true;
    // Voxels of this block's stretch [t0, t1], with t mapped back onto a-b. Rounding can put the
    // stretch's end a hair into the next block's first voxel, which then gets a t-range of almost
    // nothing: skip stretches shorter than a millionth of a voxel (the next block's own walk
    // visits that voxel; a real crossing that short only grazes an edge).
    const double span = t1 - t0;
    const double sliver = 1e-6 * g.resolution / d.norm();
    return walk_cells(g.origin, g.resolution, a + t0 * d, a + t1 * d,
                      [&](int x, int y, int z, double s0, double s1) {
                        if ((s1 - s0) * span < sliver && span > 0.0) return true;
                        return visit(x, y, z, t0 + s0 * span, t0 + s1 * span);
                      });
  });
}

bool PlannerMap::View::point_free(const Vec3& p) const {
  int x, y, z;
  m_.grid_.voxel_of(p, &x, &y, &z);
  return free_cell(x, y, z);
}

bool PlannerMap::View::segment_free(const Vec3& a, const Vec3& b) const {
  return walk(a, b, [&](int x, int y, int z, double, double) { return free_cell(x, y, z); });
}

bool PlannerMap::View::first_blocked(const Vec3& a, const Vec3& b, Vec3* free_end, Vec3* blocked) const {
  double t_in = 0.0, t_out = 0.0;
  const bool all_free = walk(a, b, [&](int x, int y, int z, double t0, double t1) {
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
  // A fan of segments from the vertex opposite the shortest edge to points at most half a voxel
  // apart along that edge: the rays are farthest apart there, so an obstacle has to be thinner
  // than half a voxel to slip between them; and a thin sliver (a tether sweeping a short step)
  // costs a couple of rays, not its length over the resolution.
  const double lab = (b - a).squaredNorm(), lbc = (c - b).squaredNorm(), lca = (a - c).squaredNorm();
  const Vec3 *apex, *u, *v;
  if (lab <= lbc && lab <= lca) {
    apex = &c; u = &a; v = &b;
  } else if (lbc <= lca) {
    apex = &a; u = &b; v = &c;
  } else {
    apex = &b; u = &c; v = &a;
  }
  const double edge = std::sqrt(std::fmin(lab, std::fmin(lbc, lca)));
  const int n = static_cast<int>(std::ceil(edge / (0.5 * m_.grid_.resolution)));
  if (!segment_free(*apex, *u) || !segment_free(*apex, *v)) return false;
  const bool fan = coarse_to_fine(n, [&](int k) {
    return segment_free(*apex, *u + (*v - *u) * (static_cast<double>(k) / n));
  });
  return fan && segment_free(*u, *v);
}

}  // namespace tape::planner
