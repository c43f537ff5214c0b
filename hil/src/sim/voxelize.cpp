#include "sim/voxelize.h"

#include <algorithm>
#include <cmath>

namespace tape::hil {

using planner::Vec3;

namespace {

// Projections of the triangle's vertices and the box onto one axis; separated if disjoint.
bool separated(const Vec3& axis, const Vec3& v0, const Vec3& v1, const Vec3& v2, const Vec3& h) {
  const double p0 = axis.dot(v0), p1 = axis.dot(v1), p2 = axis.dot(v2);
  const double r = h.x() * std::abs(axis.x()) + h.y() * std::abs(axis.y()) + h.z() * std::abs(axis.z());
  const double lo = std::min({p0, p1, p2}), hi = std::max({p0, p1, p2});
  return lo > r || hi < -r;
}

}  // namespace

bool triangle_box_overlap(const Vec3& c0, const Vec3& h, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 v0 = a - c0, v1 = b - c0, v2 = c - c0;
  // The triangle's plane first: the cheapest rejection for voxels of a large triangle's box.
  const Vec3 e0 = v1 - v0, e1 = v2 - v1, e2 = v0 - v2;
  const Vec3 n = e0.cross(e1);
  if (n.squaredNorm() > 0) {
    const double r = h.x() * std::abs(n.x()) + h.y() * std::abs(n.y()) + h.z() * std::abs(n.z());
    if (std::abs(n.dot(v0)) > r) return false;
  }
  // The box's face normals (the triangle's bounding box against the box).
  for (int k = 0; k < 3; ++k) {
    const double lo = std::min({v0[k], v1[k], v2[k]}), hi = std::max({v0[k], v1[k], v2[k]});
    if (lo > h[k] || hi < -h[k]) return false;
  }
  // The nine cross products of box axes and triangle edges.
  const Vec3 edges[3] = {e0, e1, e2};
  for (const Vec3& e : edges)
    for (int k = 0; k < 3; ++k) {
      const Vec3 axis = Vec3::Unit(k).cross(e);
      if (axis.squaredNorm() < 1e-300) continue;
      if (separated(axis, v0, v1, v2, h)) return false;
    }
  return true;
}

std::size_t voxelize_triangles(const planner::GridGeometry& g, const std::vector<Vec3>& tris,
                               std::uint8_t* cells, std::uint8_t value) {
  const Vec3 h = Vec3::Constant(0.5 * g.resolution * (1.0 + 1e-6));
  const int n[3] = {g.nx, g.ny, g.nz};
  std::size_t tests = 0;
  for (std::size_t t = 0; t + 2 < tris.size(); t += 3) {
    const Vec3 &a = tris[t], &b = tris[t + 1], &c = tris[t + 2];
    const Vec3 lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
    int l[3], u[3];
    g.voxel_of(lo - h, &l[0], &l[1], &l[2]);
    g.voxel_of(hi + h, &u[0], &u[1], &u[2]);
    bool empty = false;
    for (int k = 0; k < 3; ++k) {
      l[k] = std::max(l[k], 0);
      u[k] = std::min(u[k], n[k] - 1);
      empty = empty || l[k] > u[k];
    }
    if (empty) continue;
    for (int z = l[2]; z <= u[2]; ++z)
      for (int y = l[1]; y <= u[1]; ++y)
        for (int x = l[0]; x <= u[0]; ++x) {
          ++tests;
          const std::uint32_t i = g.index(x, y, z);
          if (cells[i] == value) continue;
          if (triangle_box_overlap(g.center(x, y, z), h, a, b, c)) cells[i] = value;
        }
  }
  return tests;
}

}  // namespace tape::hil
