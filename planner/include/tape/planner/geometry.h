// Geometry shared by the planner: points are Eigen 3-vectors of doubles in metres, in the map
// frame (z up). Plain helpers only; nothing here allocates.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace tape::planner {

using Vec3 = Eigen::Vector3d;

struct Aabb {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();

  bool contains(const Vec3& p) const {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
  Vec3 size() const { return hi - lo; }
  Vec3 center() const { return 0.5 * (lo + hi); }
  bool valid() const { return (hi.array() > lo.array()).all(); }
};

inline double distance(const Vec3& a, const Vec3& b) { return (a - b).norm(); }

// Closest point to p on the segment a-b.
inline Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 <= 0.0) return a;
  const double t = std::clamp((p - a).dot(ab) / l2, 0.0, 1.0);
  return a + t * ab;
}

}  // namespace tape::planner
