// The world's yardsticks: L_MAX (the largest geodesic distance from home over Ξ) and the
// observable free volume (V minus the residual volume V_res of paper §II-B).
#include <algorithm>
#include <cmath>

#include "sim/world.h"

namespace tape::hil {

namespace {

constexpr std::uint32_t kNone = UINT32_MAX;

// Greedy line-of-sight shortcut of a polyline in a collision space: from each kept vertex, go to
// the farthest following vertex that is still visible in a row. The result is a valid path (its
// segments are free, except where the input's own segments were not), never longer than the input.
std::vector<Vec3> shortcut(const std::vector<Vec3>& p, const planner::CollisionSpace& space) {
  std::vector<Vec3> out;
  if (p.empty()) return out;
  out.push_back(p[0]);
  std::size_t i = 0;
  while (i + 1 < p.size()) {
    std::size_t j = i + 1;
    while (j + 1 < p.size() && space.segment_free(p[i], p[j + 1])) ++j;
    out.push_back(p[j]);
    i = j;
  }
  return out;
}

// Tightens a path in place (its length only: any free path will do, homotopy is not kept): each
// interior vertex slides, by bisection, towards the nearest point of its neighbours' chord and
// along each of its two segments, as far as both new segments stay free, and is dropped when the
// chord itself is free. `passes` sweeps. Work: passes × vertices × 3 × (bisections + 1) × 2
// segment checks.
void tighten(std::vector<Vec3>& p, const planner::CollisionSpace& space, int passes) {
  constexpr int kBisect = 8;
  for (int pass = 0; pass < passes; ++pass) {
    for (std::size_t i = 1; i + 1 < p.size();) {
      const Vec3 a = p[i - 1], b = p[i + 1];
      if (space.segment_free(a, b)) {
        p.erase(p.begin() + static_cast<long>(i));
        continue;
      }
      const Vec3 targets[3] = {planner::closest_on_segment(p[i], a, b), a, b};
      for (const Vec3& t : targets) {
        const Vec3 x = p[i];
        auto ok = [&](double u) {
          const Vec3 y = x + u * (t - x);
          return space.segment_free(a, y) && space.segment_free(y, b);
        };
        double lo = 0, hi = 1;
        if (ok(1.0)) {
          lo = 1.0;
        } else {
          for (int k = 0; k < kBisect; ++k) {
            const double mid = 0.5 * (lo + hi);
            (ok(mid) ? lo : hi) = mid;
          }
        }
        if (lo > 0) p[i] = x + lo * (t - x);
      }
      ++i;
    }
  }
}

double polyline_length(const std::vector<Vec3>& p) {
  double l = 0;
  for (std::size_t k = 1; k < p.size(); ++k) l += (p[k] - p[k - 1]).norm();
  return l;
}

}  // namespace

// Dijkstra on a 26-connected grid of Ξ (weights 1, √2, √3 cells), on cells of 2 × 2 × 2 voxels when
// the robot ball is at least one voxel (a cell is passable if any of its voxels is in Ξ; two Ξ
// regions are then at least 2r + 1 ≥ 3 voxels apart, so no cell pair bridges a wall; 8× fewer
// cells and less memory to touch). The grid metric overestimates straight distances by up to ~8 %
// off the lattice directions, so the farthest cells (within 15 % of the maximum, at least 3 m
// apart, at most 8) have their Dijkstra paths shortcut by line of sight in Ξ and tightened, and
// L_MAX is the largest of their min(grid, tightened) lengths: an upper bound on each one's
// geodesic. Measured against uncoarsened cells on the four built-in worlds: within 2.2 %.
void World::compute_l_max() {
  const int f = ball_r_ >= 1 ? 2 : 1;
  // The cell grid has a blocked border layer, so neighbours need no bounds checks. dist < 0 marks
  // a blocked cell: one array is both the passability and the distances.
  const int cnx = (grid_.nx + f - 1) / f + 2, cny = (grid_.ny + f - 1) / f + 2, cnz = (grid_.nz + f - 1) / f + 2;
  const std::size_t cn = static_cast<std::size_t>(cnx) * cny * cnz;
  const int sh = f == 2 ? 1 : 0;
  auto cidx = [&](int x, int y, int z) {  // of a fine voxel
    return static_cast<std::uint32_t>(((x >> sh) + 1) + cnx * (((y >> sh) + 1) + cny * ((z >> sh) + 1)));
  };
  BigBuffer<float> dist(cn, -1.0f);
  for (int z = 0; z < grid_.nz; ++z)
    for (int y = 0; y < grid_.ny; ++y) {
      const std::uint8_t* row = &cells_[grid_.index(0, y, z)];
      for (int x = 0; x < grid_.nx; ++x)
        if (row[x] & kXi) dist[cidx(x, y, z)] = INFINITY;
    }
  // A fine Ξ voxel of a cell (for the path's vertices).
  auto rep = [&](std::uint32_t c) {
    const int cx = static_cast<int>(c % static_cast<std::uint32_t>(cnx)) - 1;
    const int cy = static_cast<int>((c / static_cast<std::uint32_t>(cnx)) % static_cast<std::uint32_t>(cny)) - 1;
    const int cz = static_cast<int>(c / static_cast<std::uint32_t>(cnx * cny)) - 1;
    for (int z = cz * f; z < std::min(cz * f + f, grid_.nz); ++z)
      for (int y = cy * f; y < std::min(cy * f + f, grid_.ny); ++y)
        for (int x = cx * f; x < std::min(cx * f + f, grid_.nx); ++x)
          if (cells_[grid_.index(x, y, z)] & kXi) return grid_.center(x, y, z);
    return grid_.center(cx * f, cy * f, cz * f);
  };
  int hx, hy, hz;
  grid_.voxel_of(home_xi_, &hx, &hy, &hz);
  const std::uint32_t start = cidx(hx, hy, hz);

  long delta[26];
  float wt[26];
  int nk = 0;
  const double cell = f * grid_.resolution;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy && !dz) continue;
        delta[nk] = dx + static_cast<long>(cnx) * (dy + static_cast<long>(cny) * dz);
        wt[nk] = static_cast<float>(cell * std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz)));
        ++nk;
      }
  constexpr std::uint8_t kNoParent = 0x7f, kSettled = 0x80;
  BigBuffer<std::uint8_t> parent(cn, kNoParent);
  // A bucket queue with buckets one cell wide: the lightest edge is one cell, so a cell never
  // relaxes one in its own bucket and processing bucket by bucket is exact Dijkstra in O(1) per
  // operation. Edges are at most √3 cells, so three buckets ahead suffice (a ring of four).
  const float inv = static_cast<float>(1.0 / cell);
  std::vector<std::uint32_t> bucket[4];
  dist[start] = 0;
  bucket[0].push_back(start);
  std::size_t settled = 0, pending = 1;
  float dmax = 0;
  std::vector<std::uint32_t> work;
  for (long b = 0; pending > 0; ++b) {
    std::vector<std::uint32_t>& cur = bucket[b & 3];
    while (!cur.empty()) {
      work.swap(cur);
      pending -= work.size();
      for (std::uint32_t c : work) {
        const float d = dist[c];
        if (parent[c] & kSettled) continue;  // a duplicate entry
        parent[c] |= kSettled;
        ++settled;
        dmax = std::max(dmax, d);
        for (int k = 0; k < nk; ++k) {
          const auto j = static_cast<std::uint32_t>(static_cast<long>(c) + delta[k]);
          const float nd = d + wt[k];
          if (nd < dist[j] && !(parent[j] & kSettled)) {  // false for blocked cells (dist < 0)
            dist[j] = nd;
            parent[j] = static_cast<std::uint8_t>(k);
            bucket[static_cast<long>(nd * inv) & 3].push_back(j);
            ++pending;
          }
        }
      }
      work.clear();
    }
  }
  LMaxInfo info;
  info.cell = cell;
  info.cells = settled;
  info.grid_max = static_cast<double>(dmax);

  // Candidates: the farthest cells, spread out.
  std::vector<std::uint32_t> far;
  for (std::uint32_t c = 0; c < cn; ++c)
    if (dist[c] >= 0.85f * dmax && std::isfinite(dist[c])) far.push_back(c);
  std::sort(far.begin(), far.end(), [&](std::uint32_t a, std::uint32_t b) {
    return dist[a] != dist[b] ? dist[a] > dist[b] : a < b;
  });
  std::vector<std::pair<std::uint32_t, Vec3>> picked;
  for (std::uint32_t c : far) {
    if (picked.size() >= 8) break;
    const Vec3 p = rep(c);
    bool near = false;
    for (const auto& q : picked) near = near || (q.second - p).norm() < 3.0;
    if (!near) picked.emplace_back(c, p);
  }
  const double home_gap = (home_ - home_xi_).norm();
  info.l_max = -1;
  for (const auto& [c, end] : picked) {
    std::vector<Vec3> path;
    for (std::uint32_t k = c; k != start; k = static_cast<std::uint32_t>(static_cast<long>(k) - delta[parent[k] & 0x7f]))
      path.push_back(rep(k));
    path.push_back(home_xi_);
    std::reverse(path.begin(), path.end());
    std::vector<Vec3> cut = shortcut(path, xi());
    tighten(cut, xi(), 4);
    const double refined = polyline_length(cut);
    const double value = std::min(static_cast<double>(dist[c]), refined) + home_gap;
    ++info.candidates;
    if (value > info.l_max) {
      info.l_max = value;
      info.farthest = end;
      if (home_gap > 0) cut.insert(cut.begin(), home_);
      info.path = std::move(cut);
    }
  }
  if (info.l_max < 0) {  // Ξ is home's voxel alone
    info.l_max = home_gap;
    info.farthest = home_xi_;
    info.path = {home_, home_xi_};
  }
  l_max_ = std::move(info);
}

// The observable free voxels: candidates are the free voxels of V in front of the entrance. Those
// in Ξ are observable (the sensor sits there). Stage 1: a non-Ξ free voxel is observable if a Ξ
// voxel of V lies within r + 3 steps along one of the 26 lattice directions with a free line of
// sight (the erosion band along the walls: nearly all of them). Stage 2, for the rest (pockets,
// cracks, crevices): a breadth-first search from the observable voxels, each voxel inheriting the
// viewing configuration of an observable face neighbour (up to four distinct ones tried) if that
// Ξ voxel sees it within the sensor range, at most three tries per voxel. So pockets visible
// through their mouths count, while the far ends of narrow bent pockets and cracks do not: V_res.
// Work: O(voxels) plus at most 26 + 12 line-of-sight checks per non-Ξ free voxel; memory: the
// stage-2 voxels' pages of one index array (untouched pages cost nothing).
void World::compute_observable() {
  constexpr std::uint8_t kSeen = 0x80;  // has a viewing configuration (temporary)
  constexpr std::uint8_t kRest = 0x40;  // left for the second stage (temporary)
  // V in voxel coordinates (V's corners are voxel corners): [vlo, vhi).
  int vlo[3], vhi[3];
  const int gn[3] = {grid_.nx, grid_.ny, grid_.nz};
  for (int k = 0; k < 3; ++k) {
    vlo[k] = std::clamp(static_cast<int>(std::lround((volume_.lo[k] - grid_.origin[k]) / grid_.resolution)), 0, gn[k]);
    vhi[k] = std::clamp(static_cast<int>(std::lround((volume_.hi[k] - grid_.origin[k]) / grid_.resolution)), 0, gn[k]);
  }
  auto in_v = [&](std::uint32_t i) {
    int x, y, z;
    grid_.coords(i, &x, &y, &z);
    return x >= vlo[0] && x < vhi[0] && y >= vlo[1] && y < vhi[1] && z >= vlo[2] && z < vhi[2];
  };
  const double range2 = sensor_range_ * sensor_range_;
  auto sees = [&](std::uint32_t s, std::uint32_t w) {
    const Vec3 a = grid_.center(s), b = grid_.center(w);
    return (a - b).squaredNorm() <= range2 && truth().segment_free(a, b);
  };
  // The 26 lattice directions, faces first.
  long dir[26];
  bool axis[26];
  int nd = 0;
  for (int order = 1; order <= 3; ++order)
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (std::abs(dx) + std::abs(dy) + std::abs(dz) != order) continue;
          dir[nd] = dx + static_cast<long>(grid_.nx) * (dy + static_cast<long>(grid_.ny) * dz);
          axis[nd] = order == 1;
          ++nd;
        }
  // Stage 1: a Ξ voxel of V within r + 3 steps along a lattice direction, through free voxels
  // (a face direction's walk is the line of sight; a diagonal one is checked by DDA).
  const int reach = ball_r_ + 3;
  auto probe = [&](std::uint32_t w) -> std::uint32_t {
    for (int k = 0; k < nd; ++k) {
      long j = w;
      for (int s = 0; s < reach; ++s) {
        j += dir[k];
        const std::uint8_t c = cells_[static_cast<std::size_t>(j)];
        if (c & kSolid) break;
        if (c & kXi) {
          const auto js = static_cast<std::uint32_t>(j);
          if (in_v(js) && (axis[k] || sees(js, w))) return js;
          break;
        }
      }
    }
    return kNone;
  };
  std::vector<std::uint32_t> rest;
  for (int z = 0; z < grid_.nz; ++z)
    for (int y = 0; y < grid_.ny; ++y) {
      const std::uint32_t row = grid_.index(0, y, z);
      const bool row_in_v = y >= vlo[1] && y < vhi[1] && z >= vlo[2] && z < vhi[2];
      for (int x = 0; x < grid_.nx; ++x) {
        const std::uint32_t i = row + static_cast<std::uint32_t>(x);
        const std::uint8_t c = cells_[i];
        if (c & kSolid) continue;
        if (c & kXi) {
          if (row_in_v && x >= vlo[0] && x < vhi[0]) cells_[i] |= kSeen;
          continue;
        }
        if (probe(i) != kNone) {
          cells_[i] |= kSeen;
        } else {
          cells_[i] |= kRest;
          rest.push_back(i);
        }
      }
    }
  // Stage 2: breadth-first from the seen voxels into the rest (pockets, cracks, crevices), each
  // voxel inheriting a viewing configuration from a seen face neighbour (up to four distinct
  // ones), at most three tries per voxel.
  // src: the viewing Ξ voxel of each seen stage-2 voxel, written before the voxel is flagged seen
  // (so never read uninitialised; only the pages of stage-2 voxels are ever touched). Failed tries
  // count in two spare bits of the cell.
  constexpr std::uint8_t kTries = 0x30, kTry = 0x10;
  BigBuffer<std::uint32_t> src(rest.empty() ? 0 : cells_.size());
  auto source_of = [&](std::uint32_t u) -> std::uint32_t {
    std::uint8_t& c = cells_[u];
    if (!(c & kSeen)) return kNone;
    if (c & kXi) return u;
    if (c & kRest) return src[u];
    // A stage-1 voxel: probe once, then cached (the tries bits, unused on these, mark it).
    if ((c & kTries) == kTries) return src[u];
    src[u] = probe(u);
    c |= kTries;
    return src[u];
  };
  const long face[6] = {dir[0], dir[1], dir[2], dir[3], dir[4], dir[5]};
  auto attempt = [&](std::uint32_t w, int* sources) {
    std::uint32_t tried[4];
    int nt = 0;
    for (long e : face) {
      if (nt >= 4) break;
      const std::uint32_t s = source_of(static_cast<std::uint32_t>(static_cast<long>(w) + e));
      if (s == kNone) continue;
      bool dup = false;
      for (int k = 0; k < nt; ++k) dup = dup || tried[k] == s;
      if (dup) continue;
      tried[nt++] = s;
      *sources = nt;
      if (sees(s, w)) return s;
    }
    return kNone;
  };
  std::vector<std::uint32_t> queue;
  auto visit = [&](std::uint32_t w) {
    std::uint8_t& c = cells_[w];
    if ((c & (kRest | kSeen)) != kRest) return;
    if ((c & kTries) == kTries) return;  // tried three times
    int sources = 0;
    const std::uint32_t s = attempt(w, &sources);
    if (s == kNone) {
      if (sources > 0) c = static_cast<std::uint8_t>(c + kTry);  // no seen neighbour yet is not a try
      return;
    }
    src[w] = s;
    c |= kSeen;
    queue.push_back(w);
  };
  for (std::uint32_t w : rest) visit(w);
  for (std::size_t head = 0; head < queue.size(); ++head)
    for (long e : face) visit(static_cast<std::uint32_t>(static_cast<long>(queue[head]) + e));

  observable_.clear();
  std::size_t candidates = 0;
  for (int z = 0; z < grid_.nz; ++z)
    for (int y = 0; y < grid_.ny; ++y) {
      const std::uint32_t row = grid_.index(0, y, z);
      const bool row_in_v = y >= vlo[1] && y < vhi[1] && z >= vlo[2] && z < vhi[2];
      for (int x = 0; x < grid_.nx; ++x) {
        std::uint8_t& c = cells_[row + static_cast<std::uint32_t>(x)];
        if (c & kSolid) continue;
        const bool seen = (c & kSeen) != 0;
        c = static_cast<std::uint8_t>(c & ~(kSeen | kRest | 0x30));
        if (!row_in_v || x < vlo[0] || x >= vhi[0] || entrance_.behind(grid_.center(x, y, z))) continue;
        ++candidates;
        if (seen) {
          c |= kObservable;
          observable_.push_back(row + static_cast<std::uint32_t>(x));
        }
      }
    }
  residual_voxels_ = candidates - observable_.size();
}

}  // namespace tape::hil
