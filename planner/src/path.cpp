#include "tape/planner/path.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "tape/planner/tether.h"

namespace tape::planner {

double path_length(std::span<const Vec3> p) {
  double s = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) s += distance(p[i - 1], p[i]);
  return s;
}

bool path_free(const CollisionSpace& space, std::span<const Vec3> p) {
  for (std::size_t i = 1; i < p.size(); ++i)
    if (!space.segment_free(p[i - 1], p[i])) return false;
  return true;
}

namespace {

// Points needed to densify `in` at spacing `delta`.
std::size_t densified_count(std::span<const Vec3> in, double delta) {
  std::size_t n = 1;
  for (std::size_t i = 1; i < in.size(); ++i)
    n += std::max<std::size_t>(
        1, static_cast<std::size_t>(std::ceil(distance(in[i - 1], in[i]) / delta)));
  return n;
}

}  // namespace

double densify(std::span<const Vec3> in, double delta, Path& out) {
  out.clear();
  if (in.empty() || out.capacity() < std::min<std::size_t>(in.size(), 2)) return 0.0;
  if (in.size() == 1) {
    out.push_back(in[0]);
    return delta;
  }
  // Widen the spacing until the densified path fits; the segment count can never go below the
  // input's, so an input longer than the capacity is refused.
  if (in.size() > out.capacity()) return 0.0;
  double d = std::max(delta, 1e-9);
  for (int k = 0; k < 64 && densified_count(in, d) > out.capacity(); ++k) d *= 1.25;
  if (densified_count(in, d) > out.capacity()) return 0.0;
  out.push_back(in[0]);
  for (std::size_t i = 1; i < in.size(); ++i) {
    const std::size_t n = std::max<std::size_t>(
        1, static_cast<std::size_t>(std::ceil(distance(in[i - 1], in[i]) / d)));
    for (std::size_t k = 1; k < n; ++k)
      out.push_back(in[i - 1] +
                    (static_cast<double>(k) / static_cast<double>(n)) * (in[i] - in[i - 1]));
    out.push_back(in[i]);
  }
  return d;
}

RopeStats rope_shortcut(const CollisionSpace& xi_e, std::span<const Vec3> in, Path& out,
                        Path& scratch, const RopeConfig& config) {
  RopeStats st;
  st.length_in = path_length(in);
  if (in.size() < 2 || !out.assign(in)) {
    st.length_out = path_length(out.span());
    return st;
  }
  st.ok = true;
  double length = st.length_in;
  for (std::uint32_t pass = 0; pass < config.max_passes && !st.check_limit; ++pass) {
    const double d = densify(out.span(), config.delta, scratch);
    if (d == 0.0) break;  // cannot densify into the scratch: keep what we have
    st.delta_used = std::max(st.delta_used, d);
    ++st.passes;
    // Greedy: from point i the farthest point j (tried from the far end back) with a free chord.
    // Odd passes run from the goal back to the start: a path whose vertices are visibility-tight
    // seen from one end (every chord past a vertex clips the obstacle) is a fixed point of the
    // one-way greedy, while the other direction anchors at other points near the corners.
    const bool backward = (pass % 2) == 1;
    const std::size_t n = scratch.size();
    auto at = [&](std::size_t k) -> const Vec3& {
      return backward ? scratch[n - 1 - k] : scratch[k];
    };
    out.clear();
    out.push_back(at(0));
    std::size_t i = 0;
    while (i + 1 < n) {
      std::size_t next = i + 1;
      for (std::size_t j = n - 1; j >= i + 2; --j) {
        if (st.checks >= config.max_checks) {
          st.check_limit = true;
          break;
        }
        ++st.checks;
        if (xi_e.segment_free(at(i), at(j))) {
          next = j;
          break;
        }
      }
      if (st.check_limit) {
        // Out of budget: the rest of the densified path as it is (its segments are the input's).
        for (std::size_t k = i + 1; k < n; ++k) out.push_back(at(k));
        break;
      }
      out.push_back(at(next));
      i = next;
    }
    if (backward) {
      for (std::size_t a = 0, b = out.size() - 1; a < b; ++a, --b) std::swap(out[a], out[b]);
    }
    const double shorter = path_length(out.span());
    const double gain = length - shorter;
    length = shorter;
    // A pass in each direction before judging: the first backward pass may gain after a forward
    // one that gained nothing.
    if (gain < config.tolerance && pass >= 1) break;
  }
  // Densification leaves collinear points on chords that were never shortcut; drop them.
  std::size_t w = 1;
  for (std::size_t k = 1; k + 1 < out.size(); ++k) {
    const Vec3 u = out[k] - out[w - 1], v = out[k + 1] - out[k];
    if (u.cross(v).squaredNorm() <= 1e-24 * u.squaredNorm() * v.squaredNorm() && u.dot(v) > 0.0)
      continue;
    out[w++] = out[k];
  }
  if (out.size() > 1) out[w++] = out.back();
  out.truncate(w);
  st.length_out = path_length(out.span());
  return st;
}

TetherShortcutStats tether_shortcut(const CollisionSpace& xi_e, std::span<const Vec3> in,
                                    TetherModel& scratch, Path& out) {
  TetherShortcutStats st;
  st.length_in = path_length(in);
  auto fallback = [&]() {
    out.assign(in);
    st.ok = false;
    st.length_out = path_length(out.span());
    return st;
  };
  if (in.size() < 2 || !scratch.initialised()) return fallback();
  scratch.reset(in[0]);
  for (std::size_t i = 1; i < in.size(); ++i) scratch.update(xi_e, in[i]);
  if (!scratch.config().slide) scratch.settle(xi_e, 4);  // pull the contacts onto the corners once
  st.contacts = static_cast<std::uint32_t>(scratch.contact_count());
  if (scratch.degraded()) {
    st.degraded = true;
    return fallback();
  }
  if (scratch.contact_count() + 1 > out.capacity()) return fallback();
  out.clear();
  for (const Contact& c : scratch.contacts()) out.push_back(c.p);
  out.push_back(scratch.drone());
  st.verified = path_free(xi_e, out.span());
  if (!st.verified) return fallback();
  st.ok = true;
  st.length_out = path_length(out.span());
  return st;
}

}  // namespace tape::planner
