// Geometry shared by the planner: points are Eigen 3-vectors of doubles in metres, in the map
// frame (z up). Plain helpers only; nothing here allocates.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cstddef>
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

// Calls visit(k) for k = 1 … n − 1 in the order of a bisection (n/2 first, then the quarters,
// the eighths, …), each k once, and stops at the first false; returns false if it stopped.
// A fan test's rays in this order hit a blocked stretch after about n / its width rays wherever it
// lies, not after its distance from one end; the result is the same in any order. O(n), no heap.
template <typename Visit>
bool coarse_to_fine(int n, Visit&& visit) {
  if (n <= 1) return true;
  int top = 1;
  while (top <= (n - 1) / 2) top *= 2;  // the largest power of two below n (no overflow)
  for (int s = top; s >= 1; s /= 2)
    for (int k = s; k < n; k += 2 * s)  // the odd multiples of s
      if (!visit(k)) return false;
  return true;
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

// A fold spread over a short run of vertices: the string comes round a corner on `n` vertices
// run[0..n) that each turn by less than 150° and together by more (measured: stope-incline seeds
// 15 and 39 of the study, three contacts within 0.35 m round the tunnel mouth's upper edge, both
// legs back down the tunnel; hall-cluttered seed 39, three contacts on the three edges of a
// shelf's corner). The run is taken as one vertex at its centroid c, if every vertex is within
// `max_extent` of c, and must make a fold there (fold_probe(a, c, b)). The string a → run → b may
// then become the chord a → b if the loop a → run → b → a bounds a free disk: a fan from a free
// apex X over the loop, each run vertex moved `inset` towards X so that a contact resting on its
// obstacle does not block its own triangles (what is not checked are slivers of that width along
// the run). An obstacle that the loop goes round (a thin pillar inside the run) pierces every such
// disk, whatever X, so the choice of X decides only how often a fold that holds nothing is found:
// X is tried at fold_probe's probe (the reach lengthened by the extent, beyond the run), then at
// the same distance from c along the 26 directions of the voxel grid (a string round a rock's
// edge or corner comes off round it, on the far side from its legs). Work: at most 27 apexes ×
// (n + 2) triangle checks (`tri`, which may refuse when out of budget: false), O(n) else, nothing
// when a, run, b make no fold.
template <typename PointFree, typename TriFree>
bool fold_run_holds_nothing(const Vec3& a, const Vec3* run, int n, const Vec3& b, double reach, double max_extent,
                            double inset, PointFree&& point_free, TriFree&& tri) {
  if (n < 1) return false;
  Vec3 c = Vec3::Zero();
  for (int k = 0; k < n; ++k) c += run[k];
  c /= static_cast<double>(n);
  double extent = 0.0;
  for (int k = 0; k < n; ++k) extent = std::max(extent, (run[k] - c).norm());
  Vec3 q;
  if (extent > max_extent || !fold_probe(a, c, b, reach + extent, &q)) return false;
  const double r = (q - c).norm();
  if (r <= 0.0) return false;
  auto disk_free = [&](const Vec3& x) {
    if (!point_free(x) || !tri(a, x, b)) return false;
    auto in = [&](const Vec3& p) -> Vec3 {
      const Vec3 d = x - p;
      const double l = d.norm();
      return l > 2.0 * inset ? Vec3(p + (inset / l) * d) : Vec3(0.5 * (p + x));
    };
    Vec3 prev = a;
    for (int k = 0; k <= n; ++k) {
      const Vec3 next = k < n ? in(run[k]) : b;
      if (!tri(x, prev, next)) return false;
      prev = next;
    }
    return true;
  };
  if (disk_free(q)) return true;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        const int nz = (dx != 0) + (dy != 0) + (dz != 0);
        if (nz == 0) continue;
        if (disk_free(c + (r / std::sqrt(static_cast<double>(nz))) * Vec3(dx, dy, dz))) return true;
      }
  return false;
}

// The run rule's size, one for the planner's model and the simulator's truth (measured as a
// pair, hil/STUDY_LOG.md): runs of up to kFoldRunMax vertices within kFoldRunExtent voxels of their
// centroid. Probe reach ½ voxel (as the one-vertex rule), inset ¼ voxel.
constexpr std::size_t kFoldRunMax = 6;
constexpr double kFoldRunExtent = 4.0;

// Tries the runs of 2…kFoldRunMax consecutive vertices lo … lo + len − 1 that contain vertex i,
// within the interior vertices [1, last], shortest first; vertex(k) gives vertex k, 0 … last + 1
// (home … the drone). Returns the length of the first whose fold comes off
// (fold_run_holds_nothing at resolution res) and sets *lo; 0 if none does, or as soon as spent()
// says the caller's check budget is gone. At most 20 runs, O(len) each besides `tri`.
template <typename VertexAt, typename Spent, typename PointFree, typename TriFree>
std::size_t find_fold_run(std::size_t i, std::size_t last, double res, VertexAt&& vertex, Spent&& spent,
                          PointFree&& point_free, TriFree&& tri, std::size_t* lo) {
  for (std::size_t len = 2; len <= kFoldRunMax && len <= last; ++len) {
    const std::size_t lo_min = i + 1 > len ? i + 1 - len : 1;
    for (std::size_t l = std::max<std::size_t>(lo_min, 1); l <= i && l + len - 1 <= last; ++l) {
      if (spent()) return 0;
      Vec3 run[kFoldRunMax];
      for (std::size_t k = 0; k < len; ++k) run[k] = vertex(l + k);
      if (fold_run_holds_nothing(vertex(l - 1), run, static_cast<int>(len), vertex(l + len), 0.5 * res,
                                 kFoldRunExtent * res, 0.25 * res, point_free, tri)) {
        *lo = l;
        return len;
      }
    }
  }
  return 0;
}

}  // namespace tape::planner
