// BoxWorld: an exact CollisionSpace made of closed boxes (axis-aligned or oriented) inside
// bounds, for testing the tether model and the path planners without the voxel map.
//
//  - segments: slab test in each box's frame, so first_blocked() gives the exact entry parameter;
//  - triangles: separating-axis test of Akenine-Möller (box axes, triangle normal, the nine edge
//    cross products), exact for degenerate (collinear or point) triangles too;
//  - boxes are closed: touching is blocked. With solid_outside(true) everything outside the
//    (closed) bounds is blocked as well, which attaches boxes that reach the bounds to the walls
//    (pillars floor to ceiling, beams wall to wall);
//  - inflated(m) grows every box by m on each side of each axis (the Minkowski sum with a cube,
//    conservative against a robot ball of radius m), for a Ξ^E-style flight space.
// Every query is O(boxes) with an AABB pre-test. Query counters are mutable (tests only).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "tape/planner/collision.h"

namespace tape::test {

using planner::Aabb;
using planner::Vec3;

struct Box {
  Vec3 center = Vec3::Zero();
  Vec3 half = Vec3::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // columns: the box's unit axes
  bool aligned = true;
  Aabb aabb;  // world-space bounds of the box

  bool contains(const Vec3& p) const;
};

class BoxWorld final : public planner::CollisionSpace {
 public:
  BoxWorld(const Aabb& bounds, double resolution) : bounds_(bounds), resolution_(resolution) {}

  void add_box(const Vec3& lo, const Vec3& hi);
  void add_obb(const Vec3& center, const Vec3& half, const Eigen::Matrix3d& axes);
  void set_solid_outside(bool v) { solid_outside_ = v; }
  bool solid_outside() const { return solid_outside_; }
  BoxWorld inflated(double margin) const;
  const std::vector<Box>& boxes() const { return boxes_; }

  bool point_free(const Vec3& p) const override;
  bool segment_free(const Vec3& a, const Vec3& b) const override;
  bool first_blocked(const Vec3& a, const Vec3& b, Vec3* free_end, Vec3* blocked) const override;
  bool triangle_free(const Vec3& a, const Vec3& b, const Vec3& c) const override;
  Aabb bounds() const override { return bounds_; }
  double resolution() const override { return resolution_; }

  // The first blocked interval [t_in, t_out] of a + t(b − a), t in [0, 1]; false if none.
  bool blocked_interval(const Vec3& a, const Vec3& b, double* t_in, double* t_out) const;

  // Exact primitives, exposed for the tests of the world itself.
  static bool segment_box(const Box& box, const Vec3& a, const Vec3& b, double* t0, double* t1);
  static bool triangle_box(const Box& box, const Vec3& a, const Vec3& b, const Vec3& c);

  mutable std::uint64_t point_queries = 0;
  mutable std::uint64_t segment_queries = 0;
  mutable std::uint64_t triangle_queries = 0;

 private:
  bool inside_bounds(const Vec3& p) const { return bounds_.contains(p); }

  Aabb bounds_;
  double resolution_;
  bool solid_outside_ = false;
  std::vector<Box> boxes_;
};

}  // namespace tape::test
