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

double bend_len(const Vec3& a, const Vec3& x, const Vec3& b) { return (a - x).norm() + (x - b).norm(); }

struct Puller {
  const BoxWorld& w;
  const PullConfig& cfg;
  std::vector<Vec3> dirs;

  bool removal_pass(std::vector<Vec3>& p) const {
    bool changed = false;
    std::size_t i = 1;
    while (i + 1 < p.size()) {
      if ((p[i] - p[i - 1]).norm() < cfg.tol || (p[i + 1] - p[i]).norm() < cfg.tol ||
          planner::sweep_free(w, p[i - 1], p[i], p[i + 1], cfg.tol, cfg.tol)) {
        p.erase(p.begin() + static_cast<std::ptrdiff_t>(i));
        changed = true;
        if (i > 1) --i;  // the previous vertex has a new neighbour
      } else {
        ++i;
      }
    }
    return changed;
  }

  bool move_ok(const Vec3& a, const Vec3& x, const Vec3& y, const Vec3& b) const {
    return w.segment_free(x, y) && planner::sweep_free(w, a, x, y, cfg.tol, cfg.tol) &&
           planner::sweep_free(w, b, x, y, cfg.tol, cfg.tol);
  }

  bool slide(const Vec3& a, Vec3& x, const Vec3& b) const {
    bool moved = false;
    double f0 = bend_len(a, x, b);
    for (std::size_t k = 0; k <= dirs.size(); ++k) {
      Vec3 d;
      if (k < dirs.size()) {
        d = dirs[k];
      } else {
        const Vec3 g = (x - a).normalized() + (x - b).normalized();
        if (g.norm() < 1e-12) break;
        d = -g.normalized();
      }
      double t = line_opt(a, b, x, d);
      for (int h = 0; h < 40; ++h, t *= 0.5) {
        const Vec3 y = x + t * d;
        const double f1 = bend_len(a, y, b);
        if (f0 - f1 < cfg.min_gain) break;
        if (move_ok(a, x, y, b)) {
          x = y;
          f0 = f1;
          moved = true;
          break;
        }
      }
    }
    return moved;
  }

  bool slide_pass(std::vector<Vec3>& p) const {
    bool changed = false;
    for (std::size_t i = 1; i + 1 < p.size(); ++i) changed |= slide(p[i - 1], p[i], p[i + 1]);
    return changed;
  }

  // Points at distance h from every interior vertex on both of its segments.
  void refine(std::vector<Vec3>& p, double h) const {
    std::vector<Vec3> q;
    q.reserve(p.size() * 3);
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (i > 0 && i + 1 < p.size()) {
        const Vec3 back = p[i - 1] - p[i];
        if (back.norm() > 3.0 * h) q.push_back(p[i] + h * back.normalized());
        q.push_back(p[i]);
        const Vec3 fwd = p[i + 1] - p[i];
        if (fwd.norm() > 3.0 * h) q.push_back(p[i] + h * fwd.normalized());
      } else {
        q.push_back(p[i]);
      }
    }
    p.swap(q);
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

  bool quiet = false;
  for (double h = config.h0;; h *= 0.5) {
    quiet = false;
    for (int round = 0; round < config.max_rounds; ++round) {
      ++r.rounds;
      bool changed = pl.removal_pass(p);
      changed |= pl.slide_pass(p);
      if (!changed) {
        quiet = true;
        break;
      }
    }
    if (h < config.h_min) break;
    pl.refine(p, h);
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
