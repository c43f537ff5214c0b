// Collision queries on the planner map: a two-level 3D DDA (Amanatides & Woo) — over 8³ blocks,
// skipping blocks that are wholly free in the view, and over voxels inside the others — and
// triangles as a fan of such segments.
#include <cmath>

#include "tape/planner/grid_walk.h"
#include "tape/planner/map.h"

namespace tape::planner {

bool PlannerMap::View::free_block(int bx, int by, int bz) const {
  if (bx < 0 || by < 0 || bz < 0 || bx >= m_.bnx_ || by >= m_.bny_ || bz >= m_.bnz_) return false;
  const auto b = static_cast<std::size_t>(bx + m_.bnx_ * (by + m_.bny_ * bz));
  return m_.block_count_[counter_][b] == m_.block_size_[b];
}

template <typename Visit>
bool PlannerMap::View::walk(const Vec3& a, const Vec3& b, Visit&& visit) const {
  const GridGeometry& g = m_.grid_;
  return grid_walk::two_level(
      g.origin, g.resolution, kBlockShift, a, b, [&](int bx, int by, int bz) { return free_block(bx, by, bz); },
      visit);
}

bool PlannerMap::View::point_free(const Vec3& p) const {
  int x, y, z;
  m_.grid_.voxel_of(p, &x, &y, &z);
  if (!m_.grid_.in_bounds(x, y, z)) return false;
  // The block's count answers for a block with no free voxel or no other (most of a cavity's
  // bounds is rock or unknown): 2 bytes in a table of 1/256 the voxels' size, where the voxel's
  // byte is mostly a cache miss (the RRT's samples are uniform over the bounds).
  const std::uint32_t b = m_.block_of(x, y, z);
  const std::uint16_t n = m_.block_count_[counter_][b];
  if (n == 0) return false;
  if (n == m_.block_size_[b]) return true;
  return (m_.cell_[m_.grid_.index(x, y, z)] & mask_) == value_;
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
