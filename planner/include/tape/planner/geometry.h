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

// A fold: a string through a, p, b turns back at p by more than 150° (its legs p→a and p→b
// less than 30° apart). A taut string rests in a fold only on an obstacle inside that narrow
// angle, and an obstacle of at least one voxel that holds the fold at p reaches into the angle
// along its bisector. fold_probe() gives the point `reach` along the bisector from p (the caller
// tests it, and the triangle (a, probe, b), for obstacles: both free, the fold holds nothing
// and the string comes off p). False if a, p, b make no fold (or a leg is degenerate).
inline bool fold_probe(const Vec3& a, const Vec3& p, const Vec3& b, double reach, Vec3* probe) {
  const Vec3 u = a - p, v = b - p;
  const double lu = u.norm(), lv = v.norm();
  if (lu < 1e-12 || lv < 1e-12) return false;
  const Vec3 w = u / lu + v / lv;
  const double lw = w.norm();
  // |u/lu + v/lv| = 2 cos(angle / 2); angle < 30° ⇔ lw > 2 cos 15°.
  if (lw < 1.9318516525781366) return false;
  *probe = p + (std::min({reach, 0.5 * lu, 0.5 * lv}) / lw) * w;
  return true;
}

}  // namespace tape::planner
