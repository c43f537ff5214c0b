#include "tape/planner/frontier.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "tape/rt/assert.h"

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
  plan.add<FrontierVoxel>("frontier.rest", l.max_frontier_voxels);
  plan.add<Cluster>("frontier.clusters", l.max_clusters);
  // Splitting can multiply candidates; bound them by the voxel capacity / the minimum size.
  const std::size_t ncand = l.max_frontier_voxels / std::max<std::size_t>(1, l.min_cluster_voxels) + 1;
  plan.add<Candidate>("frontier.candidates", ncand);
  plan.add<std::uint32_t>("frontier.pick", ncand);
  plan.add<std::uint64_t>("frontier.cell_marks", kCellMarkBits / 64);
  plan.add<std::uint64_t>("frontier.search_marks", kSearchMarkBits / 64);
  plan.add<Range>("frontier.split_stack", 64);
}

bool FrontierProcessor::init(rt::Carver& carver, const FrontierLimits& l) {
  limits_ = l;
  const std::size_t ncand = l.max_frontier_voxels / std::max<std::size_t>(1, l.min_cluster_voxels) + 1;
  auto* col = carver.take<FrontierVoxel>("frontier.collected", l.max_frontier_voxels);
  auto* ord = carver.take<FrontierVoxel>("frontier.order", l.max_frontier_voxels);
  auto* rst = carver.take<FrontierVoxel>("frontier.rest", l.max_frontier_voxels);
  auto* cl = carver.take<Cluster>("frontier.clusters", l.max_clusters);
  auto* ca = carver.take<Candidate>("frontier.candidates", ncand);
  auto* pk = carver.take<std::uint32_t>("frontier.pick", ncand);
  cell_marks_ = carver.take<std::uint64_t>("frontier.cell_marks", kCellMarkBits / 64);
  search_marks_ = carver.take<std::uint64_t>("frontier.search_marks", kSearchMarkBits / 64);
  auto* st = carver.take<Range>("frontier.split_stack", 64);
  if (!carver.ok()) return false;
  collected_.init(col, l.max_frontier_voxels);
  order_.init(ord, l.max_frontier_voxels);
  rest_.init(rst, l.max_frontier_voxels);
  clusters_.init(cl, l.max_clusters);
  candidates_.init(ca, ncand);
  pick_.init(pk, ncand);
  stack_.init(st, 64);
  valid_ = false;
  return true;
}

void FrontierProcessor::shape(PlannerMap& map, Candidate& k) {
  const GridGeometry& g = map.grid();
  Cluster& c = k.c;
  Vec3 sum = Vec3::Zero();
  c.box.lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  c.box.hi = Vec3::Constant(-std::numeric_limits<double>::infinity());
  for (std::uint32_t i = 0; i < c.count; ++i) {
    const FrontierVoxel& v = order_[c.first + i];
    const Vec3 p = g.center(v.x, v.y, v.z);
    sum += p;
    c.box.lo = c.box.lo.cwiseMin(p);
    c.box.hi = c.box.hi.cwiseMax(p);
  }
  c.centroid = sum / static_cast<double>(c.count);
  double best = std::numeric_limits<double>::infinity();
  for (std::uint32_t i = 0; i < c.count; ++i) {
    const FrontierVoxel& v = order_[c.first + i];
    const Vec3 p = g.center(v.x, v.y, v.z);
    const double d = (p - c.centroid).squaredNorm();
    if (d < best) {
      best = d;
      c.mc = p;
    }
  }
  k.shaped = true;
}

bool FrontierProcessor::stale(const PlannerMap& map, const Candidate& k) const {
  // Any changed cell within one voxel of the cluster: a voxel that left it, or one that may join
  // it. (Testing the cells of its voxels instead of its box keeps 1 % more voxels: not worth it.)
  const GridGeometry& g = map.grid();
  const int lo[3] = {std::max(0, k.lo[0] - 1) >> 2, std::max(0, k.lo[1] - 1) >> 2, std::max(0, k.lo[2] - 1) >> 2};
  const int hi[3] = {std::min(g.nx - 1, k.hi[0] + 1) >> 2, std::min(g.ny - 1, k.hi[1] + 1) >> 2,
                     std::min(g.nz - 1, k.hi[2] + 1) >> 2};
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x) {
        const std::uint32_t key = static_cast<std::uint32_t>(x + cnx_ * (y + cny_ * z)) & (kCellMarkBits - 1);
        if (cell_marks_[key >> 6] >> (key & 63) & 1) return true;
      }
  return false;
}

bool FrontierProcessor::search_due(const PlannerMap& map, const Candidate& k) const {
  // The search reads Ξ^E within rmax voxels (Chebyshev) of m_c, each Ξ^E flag the states within the
  // robot ball of it, and the sight lines the states inside that cube.
  const GridGeometry& g = map.grid();
  const int reach = static_cast<int>(std::ceil(limits_.viewpoint_search_radius / g.resolution)) +
                    static_cast<int>(std::ceil(map.limits().robot_radius / g.resolution)) + 1;
  int c[3];
  g.voxel_of(k.c.mc, &c[0], &c[1], &c[2]);
  const int n[3] = {g.nx, g.ny, g.nz};
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(0, c[a] - reach) >> PlannerMap::kBlockShift;
    hi[a] = std::min(n[a] - 1, c[a] + reach) >> PlannerMap::kBlockShift;
  }
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x) {
        const std::uint32_t key = map.block_of(x << PlannerMap::kBlockShift, y << PlannerMap::kBlockShift,
                                               z << PlannerMap::kBlockShift) & (kSearchMarkBits - 1);
        if (search_marks_[key >> 6] >> (key & 63) & 1) return true;
      }
  return false;
}

void FrontierProcessor::keep_aside(std::uint32_t first, std::uint32_t count) {
  // Voxels in no cluster are remembered so that the next pass does not take them for new ones
  // (when rest_ is full they are, counted as overflowed: their cells are clustered again).
  for (std::uint32_t i = 0; i < count; ++i)
    if (!rest_.push_back(order_[first + i])) ++stats_.overflowed;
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
      keep_aside(r.first, r.count);
      continue;
    }
    Candidate k{};
    k.c.first = r.first;
    k.c.count = r.count;
    for (int a = 0; a < 3; ++a) {
      k.lo[a] = static_cast<std::int16_t>(r.lo[a]);
      k.hi[a] = static_cast<std::int16_t>(r.hi[a]);
    }
    if (!candidates_.push_back(k)) {
      ++stats_.dropped;
      keep_aside(r.first, r.count);
    }
  }
}

const FrontierStats& FrontierProcessor::process(PlannerMap& map, const FrontierFilters& filters) {
  return run(map, filters, nullptr, 0, false);
}

const FrontierStats& FrontierProcessor::process(PlannerMap& map, const FrontierFilters& filters,
                                                std::span<const VoxelChange> changes) {
  return run(map, filters, changes.data(), changes.size(), true);
}

namespace {

bool same_filters(const FrontierFilters& a, const FrontierFilters& b) {
  const EntranceFrustum &e = a.entrance, &f = b.entrance;
  if (e.enabled != f.enabled || a.no_go.size() != b.no_go.size()) return false;
  if (e.enabled && !(e.center == f.center && e.forward == f.forward && e.up == f.up && e.half_width == f.half_width &&
                     e.half_height == f.half_height && e.apex_distance == f.apex_distance))
    return false;
  for (std::size_t i = 0; i < a.no_go.size(); ++i)
    if (!(a.no_go[i].lo == b.no_go[i].lo && a.no_go[i].hi == b.no_go[i].hi)) return false;
  return true;
}

}  // namespace

const FrontierStats& FrontierProcessor::run(PlannerMap& map, const FrontierFilters& filters,
                                            const VoxelChange* changes, std::size_t n_changes, bool changes_known) {
  const GridGeometry& g = map.grid();
  stats_ = FrontierStats{};
  ++pass_;
  clusters_.clear();
  collected_.clear();

  // 0. What the kept state may be reused for. The map's counters say whether `changes` are all of
  // them (every set() counts one applied or ignored change).
  const std::uint64_t counter = map.stats().changes_applied + map.stats().changes_ignored;
  const bool fresh = !valid_ || map_ != &map || g.nx != grid_.nx || g.ny != grid_.ny || g.nz != grid_.nz ||
                     !(g.origin == grid_.origin) || g.resolution != grid_.resolution || !same_filters(filters, filters_);
  const bool search_all = fresh || !changes_known || counter - map_counter_ != n_changes;
  valid_ = true;
  map_ = &map;
  grid_ = g;
  filters_ = filters;
  map_counter_ = counter;
  cnx_ = (g.nx + 3) >> 2;
  cny_ = (g.ny + 3) >> 2;
  if (fresh) {
    candidates_.clear();
    order_.clear();
    rest_.clear();
    stats_.full = true;
  }
  std::memset(search_marks_, 0, kSearchMarkBits / 8);
  if (!search_all)
    for (std::size_t i = 0; i < n_changes; ++i) {
      const VoxelChange& c = changes[i];
      if (!g.in_bounds(c.x, c.y, c.z)) continue;
      const std::uint32_t key = map.block_of(c.x, c.y, c.z) & (kSearchMarkBits - 1);
      search_marks_[key >> 6] |= std::uint64_t{1} << (key & 63);
    }

  const std::uint64_t* fbits = map.frontier_bits();
  std::uint64_t* pend = map.scratch_bits();
  const int bnx = map.blocks_x(), bny = map.blocks_y();
  auto word_at = [&](int x, int y, int z) -> std::size_t {
    return (static_cast<std::size_t>((x >> 3) + bnx * ((y >> 3) + bny * (z >> 3))) << 3) +
           static_cast<std::size_t>(z & 7);
  };
  auto bit_of = [](int x, int y) { return std::uint64_t{1} << ((y & 7) << 3 | (x & 7)); };
  auto mark_cell = [&](int x, int y, int z) {
    const std::uint32_t key = cell_key(x, y, z);
    cell_marks_[key >> 6] |= std::uint64_t{1} << (key & 63);
  };

  // 1. Which cells changed: pend = the frontier now; every voxel the last pass knew clears its bit
  // (or, gone from the frontier, marks its cell); what is left is new and marks its cell.
  std::memset(cell_marks_, 0, kCellMarkBits / 8);
  for (std::size_t k = 0; k < map.frontier_block_count(); ++k) {
    const std::uint32_t b = map.frontier_block(k);
    for (std::uint32_t w = 0; w < 8; ++w) pend[b * 8 + w] = fbits[b * 8 + w];
  }
  auto settle = [&](const FrontierVoxel& v) {
    std::uint64_t& w = pend[word_at(v.x, v.y, v.z)];
    const std::uint64_t bit = bit_of(v.x, v.y);
    if (w & bit)
      w &= ~bit;
    else
      mark_cell(v.x, v.y, v.z);
  };
  for (const Candidate& k : candidates_)
    for (std::uint32_t i = 0; i < k.c.count; ++i) settle(order_[k.c.first + i]);
  for (const FrontierVoxel& v : rest_) settle(v);
  for (std::size_t k = 0; k < map.frontier_block_count(); ++k) {
    const std::uint32_t b = map.frontier_block(k);
    int lo[3], hi[3];
    map.block_bounds(b, lo, hi);
    for (int lz = 0; lz < 8; ++lz) {
      std::uint64_t w = pend[b * 8 + static_cast<std::uint32_t>(lz)];
      while (w) {
        const int bit = __builtin_ctzll(w);
        w &= w - 1;
        mark_cell(lo[0] + (bit & 7), lo[1] + (bit >> 3), lo[2] + lz);
      }
    }
  }

  // 2. The clusters near a change give their voxels (those still frontier) back to the pending
  // set, as does the last pass's rest; the others keep theirs, moved to the front of order_
  // (candidates are in `first` order, so every move is downwards onto voxels already read).
  auto repend = [&](const FrontierVoxel& v) {
    const std::size_t w = word_at(v.x, v.y, v.z);
    if (fbits[w] & bit_of(v.x, v.y)) pend[w] |= bit_of(v.x, v.y);
  };
  for (Candidate& k : candidates_) k.stale = stale(map, k);
  // The clusters next to those (one ring, not transitively) join them: otherwise the slivers
  // left between kept clusters and a change never merge again (measured: 40 % more clusters than
  // clustering afresh, with the ring 15 %).
  for (const Candidate& k : candidates_)
    if (k.stale)
      for (std::uint32_t j = 0; j < k.c.count; ++j) {
        const FrontierVoxel& v = order_[k.c.first + j];
        mark_cell(v.x, v.y, v.z);
      }
  for (Candidate& k : candidates_)
    if (!k.stale) k.stale = stale(map, k);
  std::size_t kept = 0;
  std::uint32_t kept_voxels = 0;
  for (std::size_t i = 0; i < candidates_.size(); ++i) {
    Candidate k = candidates_[i];
    if (k.stale) {
      for (std::uint32_t j = 0; j < k.c.count; ++j) repend(order_[k.c.first + j]);
      continue;
    }
    TAPE_DASSERT(k.c.first >= kept_voxels);
    std::memmove(order_.data() + kept_voxels, order_.data() + k.c.first, k.c.count * sizeof(FrontierVoxel));
    k.c.first = kept_voxels;
    kept_voxels += k.c.count;
    candidates_[kept++] = k;
  }
  candidates_.resize(kept);
  order_.resize(kept_voxels);
  for (const FrontierVoxel& v : rest_) repend(v);
  rest_.clear();
  stats_.kept = static_cast<std::uint32_t>(kept);

  // 3. Collect and filter the pending voxels: only the blocks that hold frontier voxels are
  // visited, and in them only the set bits (same order as a z, y, x scan of the block). Filtered
  // voxels and those beyond capacity leave the pending set (the filtered ones are remembered).
  const std::size_t room = order_.capacity() - kept_voxels;
  for (std::size_t k = 0; k < map.frontier_block_count(); ++k) {
    const std::uint32_t b = map.frontier_block(k);
    int lo[3], hi[3];
    map.block_bounds(b, lo, hi);
    for (int lz = 0; lz < 8; ++lz) {
      std::uint64_t& pw = pend[b * 8 + static_cast<std::uint32_t>(lz)];
      std::uint64_t w = pw;
      while (w) {
        const int bit = __builtin_ctzll(w);
        w &= w - 1;
        const int x = lo[0] + (bit & 7), y = lo[1] + (bit >> 3), z = lo[2] + lz;
        const FrontierVoxel v{g.index(x, y, z), static_cast<std::int16_t>(x), static_cast<std::int16_t>(y),
                              static_cast<std::int16_t>(z)};
        if (filters.filtered(g.center(x, y, z))) {
          ++stats_.filtered;
          if (!rest_.push_back(v)) ++stats_.overflowed;
          pw &= ~(std::uint64_t{1} << bit);
          continue;
        }
        if (collected_.size() >= room || !collected_.push_back(v)) {
          ++stats_.overflowed;
          pw &= ~(std::uint64_t{1} << bit);
        }
      }
    }
  }
  stats_.reclustered = static_cast<std::uint32_t>(collected_.size());
  stats_.frontier_voxels = kept_voxels + stats_.reclustered;

  // 4. Cluster: 26-connected components among the pending voxels, breadth first; the BFS queue is
  // order_ itself, after the kept voxels. Pending bits are cleared as voxels join a component.
  // Neighbours are visited in (dz, dy, dx) order; the three x-neighbours of a row come from one
  // mask row (and the adjacent block's edge bit at a block boundary).
  // Word and voxel indices of the neighbours by strides from the voxel's own (one block row in y is
  // 8 · blocks_x words, one block layer in z 8 · blocks_x · blocks_y).
  const std::ptrdiff_t sy = static_cast<std::ptrdiff_t>(bnx) * 8, sz = sy * bny;
  const std::ptrdiff_t vy = g.nx, vz = static_cast<std::ptrdiff_t>(g.nx) * g.ny;
  for (const FrontierVoxel& seed : collected_) {
    std::uint64_t& sw = pend[word_at(seed.x, seed.y, seed.z)];
    if (!(sw & bit_of(seed.x, seed.y))) continue;
    const auto first = static_cast<std::uint32_t>(order_.size());
    sw &= ~bit_of(seed.x, seed.y);
    order_.push_back(seed);
    for (std::size_t head = first; head < order_.size(); ++head) {
      const FrontierVoxel v = order_[head];
      const int x = v.x, y = v.y, z = v.z;
      const int xl = x & 7, yl = y & 7, zl = z & 7;
      const auto base = static_cast<std::ptrdiff_t>(word_at(x, y, z)) - zl;  // the block's first word
      for (int dz = -1; dz <= 1; ++dz) {
        const int zz = z + dz;
        if (zz < 0 || zz >= g.nz) continue;
        const std::ptrdiff_t wz = base + (zl + dz < 0 ? -sz : zl + dz > 7 ? sz : 0) + (zz & 7);
        for (int dy = -1; dy <= 1; ++dy) {
          const int yy = y + dy;
          if (yy < 0 || yy >= g.ny) continue;
          const std::ptrdiff_t wi = wz + (yl + dy < 0 ? -sy : yl + dy > 7 ? sy : 0);
          // win bit j is voxel x' = (x & ~7) + j - 1, j = 0..9 (the x-neighbour blocks are ±8 words).
          const int shift = (yy & 7) << 3;
          std::uint32_t win = static_cast<std::uint32_t>((pend[wi] >> shift) & 0xFF) << 1;
          if (xl == 0 && x > 0) win |= static_cast<std::uint32_t>((pend[wi - 8] >> (shift + 7)) & 1);
          if (xl == 7 && x + 1 < g.nx) win |= static_cast<std::uint32_t>(pend[wi + 8] >> shift & 1) << 9;
          std::uint32_t m = (win >> xl) & 7;
          const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(v.index) + dy * vy + dz * vz;
          while (m) {
            const int t = __builtin_ctz(m);
            m &= m - 1;
            const int xx = x - 1 + t;
            pend[xl + t - 1 < 0 ? wi - 8 : xl + t - 1 > 7 ? wi + 8 : wi] &= ~bit_of(xx, yy);
            // Cannot overflow: the pending voxels are all in collected_, which fits in what the
            // kept voxels leave of order_.
            order_.push_back({static_cast<std::uint32_t>(row + t - 1), static_cast<std::int16_t>(xx),
                              static_cast<std::int16_t>(yy), static_cast<std::int16_t>(zz)});
          }
        }
      }
    }
    ++stats_.components;
    split_and_emit(map, first, static_cast<std::uint32_t>(order_.size()) - first);
  }

  // 5. Capacity: return the largest clusters (ties by position in the voxel order, deterministic);
  // the others stay candidates for later passes.
  pick_.clear();
  for (std::uint32_t i = 0; i < candidates_.size(); ++i) pick_.push_back(i);
  if (pick_.size() > clusters_.capacity()) {
    // std::sort, not stable_sort: stable_sort may take a heap buffer. `first` breaks ties.
    std::sort(pick_.begin(), pick_.end(), [&](std::uint32_t a, std::uint32_t b) {
      const Cluster &ca = candidates_[a].c, &cb = candidates_[b].c;
      return ca.count != cb.count ? ca.count > cb.count : ca.first < cb.first;
    });
    stats_.dropped += static_cast<std::uint32_t>(pick_.size() - clusters_.capacity());
    pick_.resize(clusters_.capacity());
  }
  // 6. Represent: a viewpoint is searched for when the cluster is new, was not returned by the last
  // pass, or a map change may have moved it.
  for (const std::uint32_t i : pick_) {
    Candidate& k = candidates_[i];
    if (!k.shaped) shape(map, k);
    if (k.searched + 1 != pass_ || search_all || search_due(map, k)) {
      k.c.has_viewpoint = map.nearest_xi(k.c.mc, limits_.viewpoint_search_radius, true, &k.c.viewpoint);
      ++stats_.viewpoint_searches;
    }
    k.searched = pass_;
    if (!k.c.has_viewpoint) ++stats_.without_viewpoint;
    clusters_.push_back(k.c);
  }
  stats_.clusters = static_cast<std::uint32_t>(clusters_.size());
  return stats_;
}

}  // namespace tape::planner
