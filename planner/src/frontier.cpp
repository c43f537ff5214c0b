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

namespace {

std::size_t memo_slots(std::size_t clusters) {
  std::size_t n = 16;
  while (n < 2 * clusters) n <<= 1;
  return n;
}

std::uint32_t memo_hash(std::uint32_t key) { return static_cast<std::uint32_t>((key * 0x9E3779B97F4A7C15ull) >> 32); }

}  // namespace

const FrontierProcessor::Memo* FrontierProcessor::memo_find(std::uint32_t key) const {
  const Memo* t = memo_[(pass_ - 1) & 1];
  for (std::uint32_t h = memo_hash(key) & memo_mask_;; h = (h + 1) & memo_mask_) {
    if (t[h].pass != pass_ - 1) return nullptr;
    if (t[h].key == key) return &t[h];
  }
}

void FrontierProcessor::memo_put(std::uint32_t key, bool has, const Vec3& vp) {
  // At most max_clusters keys per pass in twice as many slots: a free slot is always found.
  Memo* t = memo_[pass_ & 1];
  std::uint32_t h = memo_hash(key) & memo_mask_;
  while (t[h].pass == pass_ && t[h].key != key) h = (h + 1) & memo_mask_;
  t[h] = Memo{pass_, key, has, vp};
}

void FrontierProcessor::plan(rt::MemoryPlan& plan, const FrontierLimits& l) {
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
  plan.add<Flood>("frontier.flood", l.max_frontier_voxels);
  plan.add<FrontierVoxel>("frontier.split_tmp", l.max_frontier_voxels);
  plan.add<Memo>("frontier.memo", 2 * memo_slots(l.max_clusters));
}

bool FrontierProcessor::init(rt::Carver& carver, const FrontierLimits& l) {
  limits_ = l;
  const std::size_t ncand = l.max_frontier_voxels / std::max<std::size_t>(1, l.min_cluster_voxels) + 1;
  auto* ord = carver.take<FrontierVoxel>("frontier.order", l.max_frontier_voxels);
  auto* rst = carver.take<FrontierVoxel>("frontier.rest", l.max_frontier_voxels);
  auto* cl = carver.take<Cluster>("frontier.clusters", l.max_clusters);
  auto* ca = carver.take<Candidate>("frontier.candidates", ncand);
  auto* pk = carver.take<std::uint32_t>("frontier.pick", ncand);
  cell_marks_ = carver.take<std::uint64_t>("frontier.cell_marks", kCellMarkBits / 64);
  search_marks_ = carver.take<std::uint64_t>("frontier.search_marks", kSearchMarkBits / 64);
  auto* st = carver.take<Range>("frontier.split_stack", 64);
  auto* fl = carver.take<Flood>("frontier.flood", l.max_frontier_voxels);
  split_tmp_ = carver.take<FrontierVoxel>("frontier.split_tmp", l.max_frontier_voxels);
  const std::size_t slots = memo_slots(l.max_clusters);
  Memo* memo = carver.take<Memo>("frontier.memo", 2 * slots);
  if (!carver.ok()) return false;
  for (std::size_t i = 0; i < 2 * slots; ++i) memo[i] = Memo{UINT64_MAX, 0, false, Vec3::Zero()};  // in no table
  memo_[0] = memo;
  memo_[1] = memo + slots;
  memo_mask_ = static_cast<std::uint32_t>(slots - 1);
  order_.init(ord, l.max_frontier_voxels);
  rest_.init(rst, l.max_frontier_voxels);
  clusters_.init(cl, l.max_clusters);
  candidates_.init(ca, ncand);
  pick_.init(pk, ncand);
  stack_.init(st, 64);
  flood_.init(fl, l.max_frontier_voxels);
  valid_ = false;
  return true;
}

namespace {

// Ties for m_c (a symmetric cluster has several voxels equally close to its centroid) go by a
// hash of the voxel index: by the index itself they would always go to the lowest voxel.
std::uint32_t tie_key(std::uint32_t i) {
  std::uint64_t x = i * 0x9E3779B97F4A7C15ull;
  x ^= x >> 31;
  return static_cast<std::uint32_t>(x >> 16);
}

}  // namespace

void FrontierProcessor::shape(const GridGeometry& g, Candidate& k, const std::int64_t (&sum)[3]) {
  // In voxel units with the exact integer sums of the range that made the cluster, and ties broken
  // by tie_key(): the result depends on the cluster's voxels, not on the order clustering found
  // them in. One pass over the voxels (for m_c), right after splitting read them.
  Cluster& c = k.c;
  const double n = static_cast<double>(c.count);
  const double m[3] = {static_cast<double>(sum[0]) / n, static_cast<double>(sum[1]) / n,
                       static_cast<double>(sum[2]) / n};
  c.centroid = g.origin + g.resolution * Vec3(m[0] + 0.5, m[1] + 0.5, m[2] + 0.5);
  c.box.lo = g.center(k.lo[0], k.lo[1], k.lo[2]);
  c.box.hi = g.center(k.hi[0], k.hi[1], k.hi[2]);
  double best = std::numeric_limits<double>::infinity();
  std::uint32_t best_key = 0;
  const FrontierVoxel* mc = nullptr;
  for (std::uint32_t i = 0; i < c.count; ++i) {
    const FrontierVoxel& v = order_[c.first + i];
    const double dx = v.x - m[0], dy = v.y - m[1], dz = v.z - m[2];
    const double d = dx * dx + dy * dy + dz * dz;
    const std::uint32_t key = tie_key(v.index);
    if (d < best || (d == best && key < best_key)) {
      best = d;
      best_key = key;
      mc = &v;
    }
  }
  c.mc = g.center(mc->x, mc->y, mc->z);
  k.mc_index = mc->index;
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
  // Adds voxels [v, v + n): the three coordinates in the lanes of one vector (GCC's vector
  // extensions: SSE2 on x86-64, NEON on aarch64), bounds in 16-bit lanes, sums in 32-bit lanes
  // moved to 64 bits every 2^15 voxels (2^15 · 2^15 fits). Splitting calls this for every half.
  void add(const FrontierVoxel* v, std::uint32_t n) {
    using H = std::int16_t __attribute__((vector_size(8)));
    using W = std::int32_t __attribute__((vector_size(16)));
    H l = {static_cast<std::int16_t>(lo[0]), static_cast<std::int16_t>(lo[1]), static_cast<std::int16_t>(lo[2]), 0};
    H h = {static_cast<std::int16_t>(hi[0]), static_cast<std::int16_t>(hi[1]), static_cast<std::int16_t>(hi[2]), 0};
    for (std::uint32_t done = 0; done < n;) {
      const std::uint32_t end = std::min(n, done + (1u << 15));
      W s = {0, 0, 0, 0};
      for (std::uint32_t i = done; i < end; ++i) {
        const H c = {v[i].x, v[i].y, v[i].z, 0};
        l = c < l ? c : l;
        h = c > h ? c : h;
        s += __builtin_convertvector(c, W);
      }
      for (int a = 0; a < 3; ++a) sum[a] += s[a];
      done = end;
    }
    for (int a = 0; a < 3; ++a) {
      lo[a] = l[a];
      hi[a] = h[a];
    }
  }
};

// Partitions [b, b + n) by coordinate A, the voxels below the mean (c · n < sum, exact) first, and
// gives both halves' bounds and sums; returns the size of the first half. Without
// branches (a cut at the mean is a coin toss per voxel for a branch predictor): each voxel is
// written to the front or the back of `tmp`, which is then copied back. The halves' orders differ
// from std::partition's, their sets do not.
template <int A>
std::uint32_t partition_at_mean(FrontierVoxel* b, std::uint32_t n, const std::int64_t (&sum)[3], FrontierVoxel* tmp,
                                RangeStats& ls, RangeStats& rs) {
  const std::int64_t nn = n, s_a = sum[A];
  std::uint32_t j = 0, back = n;
  for (std::uint32_t i = 0; i < n; ++i) {
    const FrontierVoxel v = b[i];
    const int c = A == 0 ? v.x : A == 1 ? v.y : v.z;
    const bool left = c * nn < s_a;
    tmp[left ? j : back - 1] = v;
    j += left;
    back -= !left;
  }
  std::memcpy(b, tmp, n * sizeof(FrontierVoxel));
  // The halves' bounds and sums: two plain passes (as fast as accumulating them in the loop above,
  // which runs out of registers).
  ls.add(b, j);
  rs.add(b + j, n - j);
  return j;
}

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
    root.add(order_.data() + first, count);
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
      RangeStats ls, rs;
      FrontierVoxel* b = order_.data() + r.first;
      const std::uint32_t left = axis == 0   ? partition_at_mean<0>(b, r.count, r.sum, split_tmp_, ls, rs)
                                 : axis == 1 ? partition_at_mean<1>(b, r.count, r.sum, split_tmp_, ls, rs)
                                             : partition_at_mean<2>(b, r.count, r.sum, split_tmp_, ls, rs);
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
    shape(map.grid(), k, r.sum);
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

  // 0. What the kept state may be reused for. The map's counters say whether `changes` are all of
  // them (every set() counts one applied or ignored change).
  const std::uint64_t counter = map.stats().changes_applied + map.stats().changes_ignored;
  const bool same_map = map_ == &map && g.nx == grid_.nx && g.ny == grid_.ny && g.nz == grid_.nz &&
                        g.origin == grid_.origin && g.resolution == grid_.resolution;
  const bool fresh = !valid_ || !same_map || !same_filters(filters, filters_);
  // `changes` are every change since the last pass on this map: the last pass's viewpoints hold
  // where none of them is near (search_due), whether or not its clusters are kept.
  const bool continuity = same_map && changes_known && counter - map_counter_ == n_changes;
  const bool search_all = fresh || !continuity;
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
  if (continuity)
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
  // (Afresh, nothing is kept, and only stale() reads the marks.)
  for (std::size_t k = 0; !fresh && k < map.frontier_block_count(); ++k) {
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
  std::size_t collected = 0;
  const bool filtering = filters.entrance.enabled || !filters.no_go.empty();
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
        if (filtering && filters.filtered(g.center(x, y, z))) {
          ++stats_.filtered;
          const FrontierVoxel v{g.index(x, y, z), static_cast<std::int16_t>(x), static_cast<std::int16_t>(y),
                                static_cast<std::int16_t>(z)};
          if (!rest_.push_back(v)) ++stats_.overflowed;
          pw &= ~(std::uint64_t{1} << bit);
          continue;
        }
        if (collected >= room) {
          ++stats_.overflowed;
          pw &= ~(std::uint64_t{1} << bit);
        } else {
          ++collected;
        }
      }
    }
  }
  stats_.reclustered = static_cast<std::uint32_t>(collected);
  stats_.frontier_voxels = kept_voxels + stats_.reclustered;

  // 4. Cluster: 26-connected components among the pending voxels, by flooding whole mask words:
  // a queue entry is one word (an 8 × 8 layer of a block) with the bits that joined the component
  // there. Its word is closed in the plane first (dilate, AND the pending bits, repeat); then its
  // dilation reaches the 26 words around it (the 8 beside it in its layer, the 9 in the layer
  // above and the 9 below; only those its bits touch). Pending bits are cleared as they join and
  // appended to order_ after the kept voxels. A frontier is a surface, a few voxels per word; on
  // bench_global the frontier phase took 15 % less time than visiting the voxels one by one.
  // Which voxels form a component does not depend on the order they are found in, nor does any
  // output (the splits cut sets; shape() breaks ties by a hash of the index).
  // Word strides: one block in y is 8 · blocks_x words, one block in z 8 · blocks_x · blocks_y.
  constexpr std::uint64_t kCol0 = 0x0101010101010101ull, kCol7 = 0x8080808080808080ull;
  const int bnz = (g.nz + 7) >> 3;
  const std::ptrdiff_t sy = static_cast<std::ptrdiff_t>(bnx) * 8, sz = sy * bny;
  auto xdil = [](std::uint64_t m) { return m | ((m << 1) & ~kCol0) | ((m >> 1) & ~kCol7); };
  auto ydil = [](std::uint64_t m) { return m | (m << 8) | (m >> 8); };
  // join(): the voxels of `bits` in word `wi` (block bx, by; voxel layer z) leave the pending set
  // and are appended to order_; take() also queues them. Neither can overflow: step 3 left at
  // most what the kept voxels leave of order_ pending, and every queue entry holds at least one.
  auto join = [&](std::ptrdiff_t wi, std::uint64_t bits, int bx, int by, int z) {
    pend[wi] &= ~bits;
    const int x0 = bx << 3, y0 = by << 3;
    while (bits) {
      const int t = __builtin_ctzll(bits);
      bits &= bits - 1;
      const int x = x0 + (t & 7), y = y0 + (t >> 3);
      order_.push_back({g.index(x, y, z), static_cast<std::int16_t>(x), static_cast<std::int16_t>(y),
                        static_cast<std::int16_t>(z)});
    }
  };
  auto take = [&](std::ptrdiff_t wi, std::uint64_t bits, int bx, int by, int z) {
    flood_.push_back({bits, static_cast<std::uint32_t>(wi), static_cast<std::uint32_t>(order_.size())});
    join(wi, bits, bx, by, z);
  };
  // flood(): the component of the pending voxel `bit` of word `sw` (block bx, by; voxel layer z),
  // appended to order_ as its voxels join.
  auto flood = [&](std::size_t sw, std::uint64_t bit, int bx0, int by0, int z0) {
    flood_.clear();
    take(static_cast<std::ptrdiff_t>(sw), bit, bx0, by0, z0);
    for (std::size_t head = 0; head < flood_.size(); ++head) {
      const Flood e = flood_[head];
      const FrontierVoxel& v0 = order_[e.voxel];  // its block's coordinates, without dividing
      const int lz = v0.z & 7, bx = v0.x >> 3, by = v0.y >> 3, bz = v0.z >> 3;
      std::uint64_t m = e.mask;
      for (std::uint64_t grown = m;;) {
        const std::uint64_t d = ydil(xdil(grown)) & pend[e.word];
        if (!d) break;
        join(e.word, d, bx, by, (bz << 3) + lz);  // not queued: its bits spread with m
        m |= d;
        grown = d;
      }
      // The in-plane dilation of m towards the blocks at dx, dy = -1, 0, +1 (x = 0 ↔ 7 and row
      // 0 ↔ 7 across a boundary): the same for the three layers, so it is listed once.
      struct Reach {
        std::ptrdiff_t offset;  // in words, within the layer
        std::uint64_t mask;
        int dx, dy;
      };
      Reach reach[9];
      int nreach = 0;
      const std::uint64_t xs[3] = {bx > 0 ? (m & kCol0) << 7 : 0, xdil(m), bx + 1 < bnx ? (m & kCol7) >> 7 : 0};
      for (int dx = -1; dx <= 1; ++dx) {
        const std::uint64_t xm = xs[dx + 1];
        if (!xm) continue;
        const std::uint64_t ys[3] = {by > 0 ? xm << 56 : 0, ydil(xm), by + 1 < bny ? xm >> 56 : 0};
        for (int dy = -1; dy <= 1; ++dy)
          if (ys[dy + 1]) reach[nreach++] = {dx * 8 + dy * sy, ys[dy + 1], dx, dy};
      }
      for (int dz = -1; dz <= 1; ++dz) {
        const int l2 = lz + dz, dbz = l2 < 0 ? -1 : l2 > 7 ? 1 : 0;
        if (bz + dbz < 0 || bz + dbz >= bnz) continue;
        const std::ptrdiff_t wz = static_cast<std::ptrdiff_t>(e.word) - lz + (l2 & 7) + dbz * sz;
        const int z2 = (bz << 3) + lz + dz;
        for (int k = 0; k < nreach; ++k) {
          const Reach& r = reach[k];
          if (dz == 0 && r.offset == 0) continue;  // its own word: closed above
          const std::uint64_t t = r.mask & pend[wz + r.offset];
          if (t) take(wz + r.offset, t, bx + r.dx, by + r.dy, z2);
        }
      }
    }
  };
  // Seeds: the lowest pending bit, block by block in the frontier block order, layer by layer
  // (the order step 3 counted them in); a flood clears the bits it joins.
  for (std::size_t sk = 0; sk < map.frontier_block_count(); ++sk) {
    const std::uint32_t sb = map.frontier_block(sk);
    int blo[3], bhi[3];
    map.block_bounds(sb, blo, bhi);
    for (std::uint32_t sl = 0; sl < 8; ++sl) {
      const std::size_t sw = static_cast<std::size_t>(sb) * 8 + sl;
      while (pend[sw]) {
        const auto first = static_cast<std::uint32_t>(order_.size());
        flood(sw, pend[sw] & (~pend[sw] + 1), blo[0] >> 3, blo[1] >> 3, blo[2] + static_cast<int>(sl));
        ++stats_.components;
        split_and_emit(map, first, static_cast<std::uint32_t>(order_.size()) - first);
      }
    }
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
    const bool moved = !continuity || search_due(map, k);
    if (k.searched + 1 != pass_ || search_all || moved) {
      const Memo* m = moved ? nullptr : memo_find(k.mc_index);
      if (m) {
        k.c.has_viewpoint = m->has_viewpoint;
        k.c.viewpoint = m->viewpoint;
        ++stats_.viewpoints_reused;
      } else {
        k.c.has_viewpoint = map.nearest_xi(k.c.mc, limits_.viewpoint_search_radius, true, &k.c.viewpoint);
        ++stats_.viewpoint_searches;
      }
    }
    memo_put(k.mc_index, k.c.has_viewpoint, k.c.viewpoint);
    k.searched = pass_;
    if (!k.c.has_viewpoint) ++stats_.without_viewpoint;
    clusters_.push_back(k.c);
  }
  stats_.clusters = static_cast<std::uint32_t>(clusters_.size());
  return stats_;
}

}  // namespace tape::planner
