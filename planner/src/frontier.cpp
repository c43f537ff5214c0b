#include "tape/planner/frontier.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tape::planner {

namespace {

Vec3 lateral_axis(const Vec3& forward, const Vec3& up) { return up.cross(forward).normalized(); }

}  // namespace

bool EntranceFrustum::contains(const Vec3& p) const {
  if (!enabled) return false;
  const Vec3 d = p - center;
  const double behind = -d.dot(forward);  // distance behind the near plane
  if (behind < 0.0) return false;
  const double grow = (apex_distance + behind) / apex_distance;
  const Vec3 side = lateral_axis(forward, up);
  return std::abs(d.dot(side)) <= half_width * grow && std::abs(d.dot(up)) <= half_height * grow;
}

EntranceFrustum EntranceFrustum::from_map(const PlannerMap& map, const Vec3& entrance,
                                          const Vec3& forward_in, double reach) {
  EntranceFrustum f;
  const GridGeometry& g = map.grid();
  const Vec3 forward = forward_in.normalized();
  Vec3 up = Vec3::UnitZ() - Vec3::UnitZ().dot(forward) * forward;
  if (up.norm() < 1e-6) up = Vec3::UnitX() - Vec3::UnitX().dot(forward) * forward;
  up.normalize();
  const Vec3 side = lateral_axis(forward, up);
  // 1. The slice: occupied voxels within half a voxel of the plane through `entrance`.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double lo_s = kInf, hi_s = -kInf, lo_u = kInf, hi_u = -kInf;
  const int r = static_cast<int>(std::ceil(reach / g.resolution));
  int cx, cy, cz;
  g.voxel_of(entrance, &cx, &cy, &cz);
  auto for_each_occupied = [&](auto&& fn) {
    for (int z = std::max(0, cz - r); z < std::min(g.nz, cz + r + 1); ++z)
      for (int y = std::max(0, cy - r); y < std::min(g.ny, cy + r + 1); ++y)
        for (int x = std::max(0, cx - r); x < std::min(g.nx, cx + r + 1); ++x)
          if (map.state(g.index(x, y, z)) == Occupancy::kOccupied) fn(g.center(x, y, z));
  };
  for_each_occupied([&](const Vec3& c) {
    const Vec3 d = c - entrance;
    if (std::abs(d.dot(forward)) > 0.5 * g.resolution) return;
    lo_s = std::min(lo_s, d.dot(side));
    hi_s = std::max(hi_s, d.dot(side));
    lo_u = std::min(lo_u, d.dot(up));
    hi_u = std::max(hi_u, d.dot(up));
  });
  if (!(hi_s > lo_s) || !(hi_u > lo_u)) return f;
  f.enabled = true;
  f.forward = forward;
  f.up = up;
  f.center = entrance + 0.5 * (lo_s + hi_s) * side + 0.5 * (lo_u + hi_u) * up;
  f.half_width = 0.5 * (hi_s - lo_s);
  f.half_height = 0.5 * (hi_u - lo_u);
  // 2. The apex distance: as large as possible (the narrowest frustum) while every occupied voxel
  // behind the slice stays inside: |lateral| <= half * (d + behind) / d  <=>  d <= behind * half /
  // (|lateral| - half) when |lateral| > half.
  double d = reach;
  for_each_occupied([&](const Vec3& c) {
    const Vec3 v = c - f.center;
    const double behind = -v.dot(forward);
    if (behind <= 0.5 * g.resolution) return;
    const double ls = std::abs(v.dot(side)), lu = std::abs(v.dot(up));
    if (ls > f.half_width) d = std::min(d, behind * f.half_width / (ls - f.half_width));
    if (lu > f.half_height) d = std::min(d, behind * f.half_height / (lu - f.half_height));
  });
  f.apex_distance = std::max(d, g.resolution);
  return f;
}

bool FrontierFilters::filtered(const Vec3& p) const {
  if (entrance.contains(p)) return true;
  for (const Aabb& b : no_go)
    if (b.contains(p)) return true;
  return false;
}

void FrontierProcessor::plan(rt::MemoryPlan& plan, const FrontierLimits& l) {
  plan.add<FrontierVoxel>("frontier.collected", l.max_frontier_voxels);
  plan.add<FrontierVoxel>("frontier.order", l.max_frontier_voxels);
  plan.add<Cluster>("frontier.clusters", l.max_clusters);
  // Splitting can multiply candidates; bound them by the voxel capacity / the minimum size.
  plan.add<Cluster>("frontier.candidates", l.max_frontier_voxels / std::max<std::size_t>(1, l.min_cluster_voxels) + 1);
  plan.add<Range>("frontier.split_stack", 64);
}

bool FrontierProcessor::init(rt::Carver& carver, const FrontierLimits& l) {
  limits_ = l;
  const std::size_t ncand = l.max_frontier_voxels / std::max<std::size_t>(1, l.min_cluster_voxels) + 1;
  auto* col = carver.take<FrontierVoxel>("frontier.collected", l.max_frontier_voxels);
  auto* ord = carver.take<FrontierVoxel>("frontier.order", l.max_frontier_voxels);
  auto* cl = carver.take<Cluster>("frontier.clusters", l.max_clusters);
  auto* ca = carver.take<Cluster>("frontier.candidates", ncand);
  auto* st = carver.take<Range>("frontier.split_stack", 64);
  if (!carver.ok()) return false;
  collected_.init(col, l.max_frontier_voxels);
  order_.init(ord, l.max_frontier_voxels);
  clusters_.init(cl, l.max_clusters);
  candidates_.init(ca, ncand);
  stack_.init(st, 64);
  return true;
}

void FrontierProcessor::finish_cluster(PlannerMap& map, Cluster& c) {
  const GridGeometry& g = map.grid();
  Vec3 sum = Vec3::Zero();
  c.box.lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  c.box.hi = Vec3::Constant(-std::numeric_limits<double>::infinity());
  for (std::uint32_t k = 0; k < c.count; ++k) {
    const FrontierVoxel& v = order_[c.first + k];
    const Vec3 p = g.center(v.x, v.y, v.z);
    sum += p;
    c.box.lo = c.box.lo.cwiseMin(p);
    c.box.hi = c.box.hi.cwiseMax(p);
  }
  c.centroid = sum / static_cast<double>(c.count);
  double best = std::numeric_limits<double>::infinity();
  for (std::uint32_t k = 0; k < c.count; ++k) {
    const FrontierVoxel& v = order_[c.first + k];
    const Vec3 p = g.center(v.x, v.y, v.z);
    const double d = (p - c.centroid).squaredNorm();
    if (d < best) {
      best = d;
      c.mc = p;
    }
  }
  c.has_viewpoint = map.nearest_xi(c.mc, limits_.viewpoint_search_radius, true, &c.viewpoint);
}

namespace {

struct RangeStats {
  int lo[3] = {INT16_MAX, INT16_MAX, INT16_MAX};
  int hi[3] = {INT16_MIN, INT16_MIN, INT16_MIN};
  std::int64_t sum[3] = {0, 0, 0};
  void add(const FrontierVoxel& v) {
    const int c[3] = {v.x, v.y, v.z};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], c[a]);
      hi[a] = std::max(hi[a], c[a]);
      sum[a] += c[a];
    }
  }
};

}  // namespace

void FrontierProcessor::split_and_emit(PlannerMap& map, std::uint32_t first, std::uint32_t count) {
  // In voxel units: integer bounds and sums, no index arithmetic. Each range's bounds and sums
  // come with it: the root's from one pass, every half's from the partition that made it, so a
  // level of splitting costs one pass over its voxels.
  const double max_extent = limits_.max_cluster_extent / map.grid().resolution;
  auto make = [](std::uint32_t f, std::uint32_t n, const RangeStats& st) {
    Range r{f, n, {}, {}, {}};
    for (int a = 0; a < 3; ++a) {
      r.lo[a] = st.lo[a];
      r.hi[a] = st.hi[a];
      r.sum[a] = st.sum[a];
    }
    return r;
  };
  {
    RangeStats root;
    for (std::uint32_t k = 0; k < count; ++k) root.add(order_[first + k]);
    stack_.clear();
    stack_.push_back(make(first, count, root));
  }
  while (!stack_.empty()) {
    const Range r = stack_.back();
    stack_.pop_back();
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (r.hi[a] - r.lo[a] > r.hi[axis] - r.lo[axis]) axis = a;
    const int longest = r.hi[axis] - r.lo[axis];
    const bool too_big = r.count > limits_.max_cluster_voxels || longest > max_extent;
    if (too_big && r.count >= 2 && stack_.size() + 2 <= stack_.capacity()) {
      // Cut at the mean along the longest axis; both halves are non-empty because the extent > 0.
      // The partition is std::partition's (bidirectional: from both ends, swapping misplaced
      // pairs), written out so that it also accumulates each half's bounds and sums.
      const double cut = static_cast<double>(r.sum[axis]) / static_cast<double>(r.count);
      auto left_of = [&](const FrontierVoxel& v) {
        const int c = axis == 0 ? v.x : axis == 1 ? v.y : v.z;
        return c < cut;
      };
      RangeStats ls, rs;
      FrontierVoxel* b = order_.data() + r.first;
      FrontierVoxel* f = b;
      FrontierVoxel* l = b + r.count;
      for (;;) {
        while (f != l && left_of(*f)) ls.add(*f++);
        if (f == l) break;
        // *f belongs right; find a left one from the back.
        --l;
        while (f != l && !left_of(*l)) rs.add(*l--);
        if (f == l) {
          rs.add(*f);
          break;
        }
        std::swap(*f, *l);
        ls.add(*f++);
        rs.add(*l);
      }
      const auto left = static_cast<std::uint32_t>(f - b);
      if (left > 0 && left < r.count) {
        ++stats_.splits;
        stack_.push_back(make(r.first + left, r.count - left, rs));
        stack_.push_back(make(r.first, left, ls));
        continue;
      }
    }
    if (r.count < limits_.min_cluster_voxels) {
      ++stats_.small_ignored;
      continue;
    }
    Cluster c;
    c.first = r.first;
    c.count = r.count;
    if (!candidates_.push_back(c)) ++stats_.dropped;
  }
}

const FrontierStats& FrontierProcessor::process(PlannerMap& map, const FrontierFilters& filters) {
  const GridGeometry& g = map.grid();
  stats_ = FrontierStats{};
  collected_.clear();
  order_.clear();
  clusters_.clear();
  candidates_.clear();

  // 1-2. Extract and filter: only the blocks that hold frontier voxels are visited, and in them
  // only the set bits of the map's frontier masks (same order as a z, y, x scan of the block).
  // Collected voxels are marked pending in the scratch bits.
  const std::uint64_t* fbits = map.frontier_bits();
  std::uint64_t* pend = map.scratch_bits();
  for (std::size_t k = 0; k < map.frontier_block_count(); ++k) {
    const std::uint32_t b = map.frontier_block(k);
    int lo[3], hi[3];
    map.block_bounds(b, lo, hi);
    for (int lz = 0; lz < 8; ++lz) {
      std::uint64_t w = fbits[b * 8 + static_cast<std::uint32_t>(lz)];
      while (w) {
        const int bit = __builtin_ctzll(w);
        w &= w - 1;
        const int x = lo[0] + (bit & 7), y = lo[1] + (bit >> 3), z = lo[2] + lz;
        if (filters.filtered(g.center(x, y, z))) {
          ++stats_.filtered;
          continue;
        }
        if (!collected_.push_back({g.index(x, y, z), static_cast<std::int16_t>(x), static_cast<std::int16_t>(y),
                                   static_cast<std::int16_t>(z)})) {
          ++stats_.overflowed;
          continue;
        }
        pend[b * 8 + static_cast<std::uint32_t>(lz)] |= std::uint64_t{1} << bit;
      }
    }
  }
  stats_.frontier_voxels = static_cast<std::uint32_t>(collected_.size());

  // 6. Cluster: 26-connected components among the collected (pending) voxels, breadth first; the
  // BFS queue is the output array itself. Pending bits are cleared as voxels join a component.
  // Neighbours are visited in (dz, dy, dx) order; the three x-neighbours of a row come from one
  // mask row (and the adjacent block's edge bit at a block boundary).
  const int bnx = map.blocks_x(), bny = map.blocks_y();
  auto word = [&](int x, int y, int z) -> std::uint64_t& {
    return pend[(static_cast<std::uint32_t>((x >> 3) + bnx * ((y >> 3) + bny * (z >> 3))) << 3) +
                static_cast<std::uint32_t>(z & 7)];
  };
  auto bit_of = [](int x, int y) { return std::uint64_t{1} << ((y & 7) << 3 | (x & 7)); };
  for (const FrontierVoxel& seed : collected_) {
    std::uint64_t& sw = word(seed.x, seed.y, seed.z);
    if (!(sw & bit_of(seed.x, seed.y))) continue;
    const auto first = static_cast<std::uint32_t>(order_.size());
    sw &= ~bit_of(seed.x, seed.y);
    order_.push_back(seed);
    for (std::size_t head = first; head < order_.size(); ++head) {
      const int x = order_[head].x, y = order_[head].y, z = order_[head].z;
      const int xl = x & 7;
      for (int dz = -1; dz <= 1; ++dz) {
        const int zz = z + dz;
        if (zz < 0 || zz >= g.nz) continue;
        for (int dy = -1; dy <= 1; ++dy) {
          const int yy = y + dy;
          if (yy < 0 || yy >= g.ny) continue;
          // win bit j is voxel x' = (x & ~7) + j - 1, j = 0..9.
          const int shift = (yy & 7) << 3;
          std::uint64_t& w = word(x, yy, zz);
          std::uint32_t win = static_cast<std::uint32_t>((w >> shift) & 0xFF) << 1;
          if (xl == 0 && x > 0) win |= static_cast<std::uint32_t>((word(x - 1, yy, zz) >> (shift + 7)) & 1);
          if (xl == 7 && x + 1 < g.nx) win |= static_cast<std::uint32_t>(word(x + 1, yy, zz) >> shift & 1) << 9;
          std::uint32_t m = (win >> xl) & 7;
          while (m) {
            const int t = __builtin_ctz(m);
            m &= m - 1;
            const int xx = x - 1 + t;
            word(xx, yy, zz) &= ~bit_of(xx, yy);
            // Cannot overflow: order_ and collected_ have the same capacity.
            order_.push_back({g.index(xx, yy, zz), static_cast<std::int16_t>(xx), static_cast<std::int16_t>(yy),
                              static_cast<std::int16_t>(zz)});
          }
        }
      }
    }
    ++stats_.components;
    split_and_emit(map, first, static_cast<std::uint32_t>(order_.size()) - first);
  }

  // Capacity: keep the largest clusters (ties by position in the voxel order, deterministic).
  if (candidates_.size() > clusters_.capacity()) {
    // std::sort, not stable_sort: stable_sort may take a heap buffer. `first` breaks ties.
    std::sort(candidates_.begin(), candidates_.end(), [](const Cluster& a, const Cluster& b) {
      return a.count != b.count ? a.count > b.count : a.first < b.first;
    });
    stats_.dropped += static_cast<std::uint32_t>(candidates_.size() - clusters_.capacity());
    candidates_.resize(clusters_.capacity());
  }
  // 7. Represent.
  for (Cluster& c : candidates_) {
    finish_cluster(map, c);
    if (!c.has_viewpoint) ++stats_.without_viewpoint;
    clusters_.push_back(c);
  }
  stats_.clusters = static_cast<std::uint32_t>(clusters_.size());
  return stats_;
}

}  // namespace tape::planner
