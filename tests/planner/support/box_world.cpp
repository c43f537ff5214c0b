#include "box_world.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace tape::test {

namespace {

// The closed interval of a + t·d, t in [0, 1], inside the closed slab box [−h, h] (box frame).
bool slab(const Vec3& a, const Vec3& d, const Vec3& h, double* t0, double* t1) {
  double lo = 0.0;
  double hi = 1.0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-300) {
      if (a[k] < -h[k] || a[k] > h[k]) return false;
      continue;
    }
    const double inv = 1.0 / d[k];
    double tn = (-h[k] - a[k]) * inv;
    double tf = (h[k] - a[k]) * inv;
    if (tn > tf) std::swap(tn, tf);
    lo = std::max(lo, tn);
    hi = std::min(hi, tf);
    if (lo > hi) return false;
  }
  *t0 = lo;
  *t1 = hi;
  return true;
}

Aabb segment_aabb(const Vec3& a, const Vec3& b) { return Aabb{a.cwiseMin(b), a.cwiseMax(b)}; }

bool overlaps(const Aabb& x, const Aabb& y) {
  return (x.lo.array() <= y.hi.array()).all() && (y.lo.array() <= x.hi.array()).all();
}

Aabb make_aabb(const Vec3& c, const Vec3& h, const Eigen::Matrix3d& axes) {
  const Vec3 e = axes.cwiseAbs() * h;
  return Aabb{c - e, c + e};
}

}  // namespace

bool Box::contains(const Vec3& p) const {
  const Vec3 q = aligned ? Vec3(p - center) : Vec3(axes.transpose() * (p - center));
  return (q.array().abs() <= half.array()).all();
}

void BoxWorld::add_box(const Vec3& lo, const Vec3& hi) {
  Box b;
  b.center = 0.5 * (lo + hi);
  b.half = 0.5 * (hi - lo).cwiseAbs();
  b.aligned = true;
  b.aabb = Aabb{lo.cwiseMin(hi), lo.cwiseMax(hi)};
  boxes_.push_back(b);
}

void BoxWorld::add_obb(const Vec3& center, const Vec3& half, const Eigen::Matrix3d& axes) {
  Box b;
  b.center = center;
  b.half = half.cwiseAbs();
  b.axes = axes;
  b.aligned = axes.isIdentity(0.0);
  b.aabb = make_aabb(center, b.half, axes);
  boxes_.push_back(b);
}

BoxWorld BoxWorld::inflated(double margin) const {
  BoxWorld w(bounds_, resolution_);
  w.solid_outside_ = solid_outside_;
  for (Box b : boxes_) {
    b.half.array() += margin;
    b.aabb = make_aabb(b.center, b.half, b.axes);
    w.boxes_.push_back(b);
  }
  return w;
}

bool BoxWorld::segment_box(const Box& box, const Vec3& a, const Vec3& b, double* t0, double* t1) {
  if (box.aligned) return slab(a - box.center, b - a, box.half, t0, t1);
  const Eigen::Matrix3d rt = box.axes.transpose();
  return slab(rt * (a - box.center), rt * (b - a), box.half, t0, t1);
}

// Akenine-Möller, "Fast 3D triangle-box overlap testing" (2001), in the box's frame: the triangle
// and the box are disjoint iff one of 13 axes separates them. Closed sets: touching overlaps.
bool BoxWorld::triangle_box(const Box& box, const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 v[3];
  if (box.aligned) {
    v[0] = a - box.center;
    v[1] = b - box.center;
    v[2] = c - box.center;
  } else {
    const Eigen::Matrix3d rt = box.axes.transpose();
    v[0] = rt * (a - box.center);
    v[1] = rt * (b - box.center);
    v[2] = rt * (c - box.center);
  }
  const Vec3& h = box.half;
  auto separated = [&](const Vec3& axis) {
    const double p0 = axis.dot(v[0]);
    const double p1 = axis.dot(v[1]);
    const double p2 = axis.dot(v[2]);
    const double r = h.dot(axis.cwiseAbs());
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  // Box face normals: the triangle's bounding box against the box.
  for (int k = 0; k < 3; ++k) {
    if (std::min({v[0][k], v[1][k], v[2][k]}) > h[k]) return false;
    if (std::max({v[0][k], v[1][k], v[2][k]}) < -h[k]) return false;
  }
  const Vec3 f[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
  // Triangle normal.
  if (separated(f[0].cross(f[1]))) return false;
  // Edge cross products.
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      Vec3 e = Vec3::Zero();
      e[i] = 1.0;
      if (separated(e.cross(f[j]))) return false;
    }
  }
  return true;
}

bool BoxWorld::point_free(const Vec3& p) const {
  ++point_queries;
  if (solid_outside_ && !inside_bounds(p)) return false;
  for (const Box& b : boxes_)
    if ((p.array() >= b.aabb.lo.array()).all() && (p.array() <= b.aabb.hi.array()).all() &&
        b.contains(p))
      return false;
  return true;
}

bool BoxWorld::segment_free(const Vec3& a, const Vec3& b) const {
  ++segment_queries;
  if (solid_outside_ && (!inside_bounds(a) || !inside_bounds(b))) return false;
  const Aabb s = segment_aabb(a, b);
  double t0, t1;
  for (const Box& box : boxes_)
    if (overlaps(s, box.aabb) && segment_box(box, a, b, &t0, &t1)) return false;
  return true;
}

bool BoxWorld::blocked_interval(const Vec3& a, const Vec3& b, double* t_in, double* t_out) const {
  double best_in = std::numeric_limits<double>::infinity();
  double best_out = 0.0;
  if (solid_outside_) {
    // The part of the segment inside the closed bounds is [s0, s1]; the rest is blocked.
    double s0, s1;
    const Box bounds_box{bounds_.center(), 0.5 * bounds_.size(), Eigen::Matrix3d::Identity(), true,
                         bounds_};
    if (!segment_box(bounds_box, a, b, &s0, &s1)) {
      best_in = 0.0;
      best_out = 1.0;
    } else if (s0 > 0.0) {
      best_in = 0.0;
      best_out = s0;
    } else if (s1 < 1.0) {
      best_in = s1;
      best_out = 1.0;
    }
  }
  const Aabb s = segment_aabb(a, b);
  double t0, t1;
  for (const Box& box : boxes_) {
    if (!overlaps(s, box.aabb) || !segment_box(box, a, b, &t0, &t1)) continue;
    if (t0 < best_in) {
      best_in = t0;
      best_out = t1;
    }
  }
  if (!std::isfinite(best_in)) return false;
  *t_in = best_in;
  *t_out = best_out;
  return true;
}

bool BoxWorld::first_blocked(const Vec3& a, const Vec3& b, Vec3* free_end, Vec3* blocked) const {
  ++segment_queries;
  double t_in, t_out;
  if (!blocked_interval(a, b, &t_in, &t_out)) return false;
  const double len = (b - a).norm();
  // The entry point is on the closed box: the last free point is just before it.
  const double eta = len > 0.0 ? 1e-10 / len : 0.0;
  const double tf = t_in > eta ? t_in - eta : 0.0;
  if (free_end) *free_end = tf > 0.0 ? Vec3(a + tf * (b - a)) : a;
  if (blocked) *blocked = a + (0.5 * (t_in + t_out)) * (b - a);
  return true;
}

bool BoxWorld::triangle_free(const Vec3& a, const Vec3& b, const Vec3& c) const {
  ++triangle_queries;
  if (solid_outside_ && (!inside_bounds(a) || !inside_bounds(b) || !inside_bounds(c))) return false;
  const Aabb t{a.cwiseMin(b).cwiseMin(c), a.cwiseMax(b).cwiseMax(c)};
  for (const Box& box : boxes_)
    if (overlaps(t, box.aabb) && triangle_box(box, a, b, c)) return false;
  return true;
}

}  // namespace tape::test
