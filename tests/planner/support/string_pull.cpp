#include "string_pull.h"

#include <algorithm>
#include <cmath>

#include "tape/planner/sweep.h"

namespace tape::test {

namespace {

double line_opt(const Vec3& a, const Vec3& b, const Vec3& x, const Vec3& d) {
  const Vec3 xa = a - x, xb = b - x;
  const double ta = xa.dot(d), tb = xb.dot(d);
  const double ra = (xa - ta * d).norm(), rb = (xb - tb * d).norm();
  if (ra + rb <= 0.0) return std::clamp(0.0, std::min(ta, tb), std::max(ta, tb));
  return (ta * rb + tb * ra) / (ra + rb);
}

double bend_len(const Vec3& a, const Vec3& x, const Vec3& b) {
  return (a - x).norm() + (x - b).norm();
}

struct Puller {
  const BoxWorld& w;
  const PullConfig& cfg;
  std::vector<Vec3> dirs;

  bool removal_pass(std::vector<Vec3>& p) const {
    bool changed = false;
    std::size_t i = 1;
    while (i + 1 < p.size()) {
      if ((p[i] - p[i - 1]).norm() < cfg.tol || (p[i + 1] - p[i]).norm() < cfg.tol ||
          (planner::sweep_free(w, p[i - 1], p[i], p[i + 1], cfg.tol, cfg.tol) &&
           clear(p[i - 1], p[i + 1]))) {
        p.erase(p.begin() + static_cast<std::ptrdiff_t>(i));
        changed = true;
        if (i > 1) --i;  // the previous vertex has a new neighbour
      } else {
        ++i;
      }
    }
    return changed;
  }

  // The segment p→q, less a ball of radius tol at each end, is free.
  bool clear(const Vec3& p, const Vec3& q) const {
    const Vec3 d = q - p;
    const double l = d.norm();
    if (l <= 2 * cfg.tol) return true;
    return w.segment_free(p + (cfg.tol / l) * d, q - (cfg.tol / l) * d);
  }

  // The swept fans exclude a band along x→y; the resulting segments are checked as well, or
  // repeated moves could each clip an obstacle inside the band left at their start and ratchet a
  // segment into it.
  bool move_ok(const Vec3& a, const Vec3& x, const Vec3& y, const Vec3& b) const {
    return w.segment_free(x, y) && planner::sweep_free(w, a, x, y, cfg.tol, cfg.tol) &&
           planner::sweep_free(w, b, x, y, cfg.tol, cfg.tol) && clear(a, y) && clear(y, b);
  }

  // Where the fan (pivot, x → yhi) touches: the last free point seen from the moving end,
  // carried over to the free segment ylo → pivot. False if that is at x itself (x rests on its
  // own obstacle) or at the pivot.
  bool touch(const Vec3& pivot, const Vec3& ylo, const Vec3& yhi, Vec3* q) const {
    Vec3 fe, bl;
    if (!w.first_blocked(yhi, pivot, &fe, &bl)) return false;
    const double f = (fe - yhi).norm() / (pivot - yhi).norm();
    *q = ylo + f * (pivot - ylo);
    return (*q - ylo).norm() > 10 * cfg.tol && (*q - pivot).norm() > 10 * cfg.tol &&
           w.point_free(*q);
  }

  struct Moved {
    bool changed = false;
    bool left = false;   // a vertex was inserted before i (i moved to i + 1)
    bool right = false;  // a vertex was inserted after i
  };

  // Moves vertex i along d towards the one-dimensional length optimum, as far as both swept fans
  // stay free (the swept area only grows with the move: bisection). Where a fan is blocked, its
  // segment has come to rest on an obstacle with no vertex there: one is inserted where it
  // touches, so the string can bend on it.
  Moved move(std::vector<Vec3>& p, std::size_t i, const Vec3& d) const {
    Moved out;
    const Vec3 a = p[i - 1], x = p[i], b = p[i + 1];
    const double t = line_opt(a, b, x, d);
    if (bend_len(a, x, b) - bend_len(a, x + t * d, b) < cfg.min_gain) return out;
    if (move_ok(a, x, x + t * d, b)) {
      p[i] = x + t * d;
      out.changed = true;
      return out;
    }
    double lo = 0.0, hi = t;
    for (int k = 0; k < 60 && std::abs(hi - lo) > 1e-13 * std::abs(t); ++k) {
      const double mid = 0.5 * (lo + hi);
      (move_ok(a, x, x + mid * d, b) ? lo : hi) = mid;
    }
    const Vec3 ylo = x + lo * d, yhi = x + hi * d;
    if (bend_len(a, x, b) - bend_len(a, ylo, b) >= cfg.min_gain) {
      p[i] = ylo;
      out.changed = true;
    }
    Vec3 q;
    if (!planner::sweep_free(w, b, x, yhi, cfg.tol, cfg.tol) && touch(b, p[i], yhi, &q)) {
      p.insert(p.begin() + static_cast<std::ptrdiff_t>(i + 1), q);
      out.changed = out.right = true;
    }
    if (!planner::sweep_free(w, a, x, yhi, cfg.tol, cfg.tol) && touch(a, p[i], yhi, &q)) {
      p.insert(p.begin() + static_cast<std::ptrdiff_t>(i), q);
      out.changed = out.left = true;
    }
    return out;
  }

  // Every vertex along every direction (world axes, the boxes' axes, towards its chord). After
  // an insertion the same vertex goes again at once, so it bends on the new vertex before a
  // removal pass could drop that one as collinear.
  bool move_pass(std::vector<Vec3>& p) const {
    bool changed = false;
    for (std::size_t i = 1; i + 1 < p.size(); ++i) {
      for (int k = 0; k < 8; ++k) {
        bool inserted = false;
        for (std::size_t j = 0; j <= dirs.size() && !inserted; ++j) {
          Vec3 d;
          if (j < dirs.size()) {
            d = dirs[j];
          } else {
            const Vec3 g = (p[i] - p[i - 1]).normalized() + (p[i] - p[i + 1]).normalized();
            if (g.norm() < 1e-9) break;
            d = -g.normalized();
          }
          const Moved r = move(p, i, d);
          changed |= r.changed;
          if (r.left) ++i;
          inserted = r.left || r.right;
        }
        if (!inserted) break;
      }
    }
    return changed;
  }
};

}  // namespace

double polyline_length(const std::vector<Vec3>& p) {
  double s = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) s += (p[i] - p[i - 1]).norm();
  return s;
}

PullResult string_pull(const BoxWorld& world, const std::vector<Vec3>& flown,
                       const PullConfig& config) {
  Puller pl{world, config, {}};
  for (int k = 0; k < 3; ++k) pl.dirs.push_back(Vec3::Unit(k));
  for (const Box& b : world.boxes())
    if (!b.aligned)
      for (int k = 0; k < 3; ++k) pl.dirs.push_back(b.axes.col(k));

  PullResult r;
  std::vector<Vec3>& p = r.path;
  for (const Vec3& v : flown)
    if (p.empty() || (v - p.back()).norm() > config.tol) p.push_back(v);
  if (p.size() == 1) p.push_back(p.back());

  // Rounds of removal, sliding and tightening until one changes nothing.
  bool quiet = false;
  for (int round = 0; round < config.max_rounds; ++round) {
    ++r.rounds;
    bool changed = pl.move_pass(p);
    changed |= pl.removal_pass(p);
    if (!changed) {
      quiet = true;
      break;
    }
  }
  r.converged = quiet;
  r.length = polyline_length(p);
  return r;
}

int count_bends(const std::vector<Vec3>& path, double min_angle, double merge) {
  std::vector<Vec3> p;
  for (std::size_t i = 0; i < path.size(); ++i) {
    // Merge interior runs of close vertices (the endpoints stay).
    if (!p.empty() && i + 1 < path.size() && p.size() > 1 && (path[i] - p.back()).norm() < merge) {
      p.back() = 0.5 * (p.back() + path[i]);
      continue;
    }
    p.push_back(path[i]);
  }
  int n = 0;
  for (std::size_t i = 1; i + 1 < p.size(); ++i) {
    const Vec3 u = (p[i] - p[i - 1]).normalized();
    const Vec3 v = (p[i + 1] - p[i]).normalized();
    const double ang = std::acos(std::clamp(u.dot(v), -1.0, 1.0));
    if (ang > min_angle) ++n;
  }
  return n;
}

}  // namespace tape::test

namespace tape::test {

namespace {

using V2 = Eigen::Vector2d;
double cross2(const V2& a, const V2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Convex hull (counter-clockwise, Andrew's monotone chain) of pts; collinear points dropped.
std::vector<V2> hull(std::vector<V2> pts) {
  std::sort(pts.begin(), pts.end(), [](const V2& a, const V2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  std::vector<V2> h(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross2(h[k - 1] - h[k - 2], pts[i] - h[k - 2]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross2(h[k - 1] - h[k - 2], pts[i - 1] - h[k - 2]) <= 0) --k;
    h[k++] = pts[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// The open triangle (a, b, c) and the open rectangle [lo, hi] overlap (separating axes: x, y and
// the triangle's edge normals; touching does not count).
bool overlaps_open(const V2& a, const V2& b, const V2& c, const V2& lo, const V2& hi) {
  const double eps = 1e-12 * (1.0 + hi.cwiseAbs().maxCoeff());
  auto sep = [&](const V2& ax) {
    const double t0 = ax.dot(a), t1 = ax.dot(b), t2 = ax.dot(c);
    const double tmin = std::min({t0, t1, t2}), tmax = std::max({t0, t1, t2});
    const double r0 = ax.dot(lo), r1 = ax.dot(hi), r2 = ax.dot(V2(lo.x(), hi.y())),
                 r3 = ax.dot(V2(hi.x(), lo.y()));
    const double rmin = std::min({r0, r1, r2, r3}), rmax = std::max({r0, r1, r2, r3});
    const double n = ax.norm();
    return tmax <= rmin + eps * n || rmax <= tmin + eps * n;
  };
  if (sep(V2::UnitX()) || sep(V2::UnitY())) return false;
  const V2 e[3] = {b - a, c - b, a - c};
  for (const V2& d : e)
    if (sep(V2(-d.y(), d.x()))) return false;
  return true;
}

}  // namespace

Taut2D taut_pillars(const BoxWorld& world, const std::vector<Vec3>& flown) {
  Taut2D r;
  const Aabb b = world.bounds();
  struct Corner {
    V2 at;
    std::size_t box;
  };
  std::vector<Corner> corners;
  for (std::size_t i = 0; i < world.boxes().size(); ++i) {
    const Box& box = world.boxes()[i];
    if (!box.aligned || box.aabb.lo.z() > b.lo.z() || box.aabb.hi.z() < b.hi.z()) return r;
    const V2 lo = box.aabb.lo.head<2>(), hi = box.aabb.hi.head<2>();
    for (const V2& k : {lo, V2(hi.x(), lo.y()), hi, V2(lo.x(), hi.y())}) corners.push_back({k, i});
  }
  auto meets = [&](std::size_t box, const V2& a, const V2& c, const V2& e) {
    const Box& bx = world.boxes()[box];
    return overlaps_open(a, c, e, bx.aabb.lo.head<2>(), bx.aabb.hi.head<2>());
  };
  std::vector<V2>& p = r.path;
  for (const Vec3& v : flown)
    if (p.empty() || (v.head<2>() - p.back()).norm() > 1e-12) p.push_back(v.head<2>());
  const double eps = 1e-12;
  bool changed = true;
  for (int iter = 0; changed && iter < 1000000; ++iter) {
    changed = false;
    for (std::size_t i = 1; i + 1 < p.size(); ++i) {
      const V2 a = p[i - 1], c = p[i], e = p[i + 1];
      const double area = cross2(c - a, e - a);
      const double scale = (c - a).norm() * (e - a).norm() + 1e-300;
      // The obstacle corners that bound the obstacles' part of the triangle: strictly inside,
      // or on the path's own edges (the path may touch a corner, e.g. after a chord went
      // exactly through it) or at c — those only when their obstacle's interior meets the
      // triangle (a corner whose obstacle lies outside the bend does not hold the string).
      std::vector<V2> q;
      for (const Corner& ck : corners) {
        const V2& k = ck.at;
        if ((k - a).norm() < 1e-9 || (k - e).norm() < 1e-9) continue;
        if ((k - c).norm() < 1e-9) {
          if (meets(ck.box, a, c, e)) q.push_back(c);
          continue;
        }
        const double s1 = cross2(c - a, k - a), s2 = cross2(e - c, k - c),
                     s3 = cross2(a - e, k - e);
        const double sg = area > 0 ? 1.0 : -1.0;
        if (std::abs(area) <= eps * scale || sg * s3 <= eps * scale) continue;
        if (sg * s1 > eps * scale && sg * s2 > eps * scale)
          q.push_back(k);
        else if (sg * s1 >= -eps * scale && sg * s2 >= -eps * scale && meets(ck.box, a, c, e))
          q.push_back(k);
      }
      bool blocked = false;
      for (const Box& box : world.boxes())
        blocked = blocked || overlaps_open(a, c, e, box.aabb.lo.head<2>(), box.aabb.hi.head<2>());
      if (!blocked) {
        // Free triangle (or degenerate: a fold along one line, whose two sides are free).
        p.erase(p.begin() + static_cast<std::ptrdiff_t>(i));
        changed = true;
        if (i > 1) --i;
        continue;
      }
      q.push_back(a);
      q.push_back(e);
      const std::vector<V2> h = hull(q);
      // The hull walked from a to e the way that does not take the chord.
      std::size_t ia = h.size(), ie = h.size();
      for (std::size_t k = 0; k < h.size(); ++k) {
        if (h[k] == a) ia = k;
        if (h[k] == e) ie = k;
      }
      if (ia == h.size() || ie == h.size()) return r;  // degenerate: give up (ok stays false)
      std::vector<V2> chain;
      const std::size_t n = h.size();
      // area > 0: c lies right of a→e, and walking the counter-clockwise hull from a reaches e
      // along that side.
      const bool ccw = area > 0;
      for (std::size_t k = ccw ? (ia + 1) % n : (ia + n - 1) % n; k != ie;
           k = ccw ? (k + 1) % n : (k + n - 1) % n)
        chain.push_back(h[k]);
      if (chain.size() == 1 && (chain[0] - c).norm() < 1e-9) continue;  // already taut at c
      p.erase(p.begin() + static_cast<std::ptrdiff_t>(i));
      p.insert(p.begin() + static_cast<std::ptrdiff_t>(i), chain.begin(), chain.end());
      changed = true;
    }
  }
  if (changed) return r;
  for (std::size_t i = 1; i < p.size(); ++i) r.length_xy += (p[i] - p[i - 1]).norm();
  const double dz = flown.back().z() - flown.front().z();
  r.length = std::sqrt(r.length_xy * r.length_xy + dz * dz);
  r.bends = static_cast<int>(p.size()) - 2;
  r.ok = true;
  return r;
}

}  // namespace tape::test
