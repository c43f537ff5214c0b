#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "map_fixture.h"
#include "tape/planner/frontier.h"
#include "tape/rt/alloc_guard.h"
#include "tape/rt/prng.h"

using namespace tape;
using namespace tape::planner;
using tape::test::MapFixture;

namespace {

struct Frontiers {
  rt::MemoryPlan plan;
  rt::MemoryBlock block;
  FrontierProcessor fp;
  explicit Frontiers(const FrontierLimits& l = {}) {
    FrontierProcessor::plan(plan, l);
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver c(plan, block);
    EXPECT_TRUE(fp.init(c, l) && c.complete()) << c.error();
  }
};

// Scratch marks left set: the voxel mark bits and the per-block scratch masks clustering uses.
std::size_t marked_count(PlannerMap& m) {
  std::size_t n = 0;
  for (std::uint32_t i = 0; i < m.grid().voxel_count(); ++i) n += m.marked(i);
  const auto& g = m.grid();
  const std::size_t words = static_cast<std::size_t>(m.blocks_x()) * static_cast<std::size_t>(m.blocks_y()) *
                            static_cast<std::size_t>((g.nz + 7) >> 3) * 8;
  for (std::size_t w = 0; w < words; ++w) n += static_cast<std::size_t>(__builtin_popcountll(m.scratch_bits()[w]));
  return n;
}

}  // namespace

TEST(Frontier, FreeRoomGivesSplitClustersWithVisibleViewpoints) {
  MapFixture f(tape::test::box_limits(12, 10, 6, 0.25, 0.5));
  f.fill(Vec3(1, 1, 1), Vec3(11, 9, 5), Occupancy::kFree);
  Frontiers fr;
  FrontierFilters filters;
  const FrontierStats& s = fr.fp.process(f.map, filters);
  EXPECT_EQ(s.frontier_voxels, f.map.stats().frontier_voxels);
  EXPECT_EQ(s.components, 1u) << "the room's surface is one connected shell";
  EXPECT_GT(s.splits, 0u);
  EXPECT_EQ(s.without_viewpoint, 0u);
  ASSERT_GE(s.clusters, 8u) << "10 x 8 x 4 m cut to pieces of at most 4 m";
  std::size_t total = 0;
  for (const Cluster& c : fr.fp.clusters()) {
    total += c.count;
    EXPECT_LE(c.count, fr.fp.limits().max_cluster_voxels);
    EXPECT_LE((c.box.hi - c.box.lo).maxCoeff(), fr.fp.limits().max_cluster_extent + 1e-9);
    ASSERT_TRUE(c.has_viewpoint);
    EXPECT_TRUE(f.map.in_xi_at(c.viewpoint));
    EXPECT_TRUE(f.map.obstacles().segment_free(c.viewpoint, c.mc)) << "the viewpoint sees m_c";
    EXPECT_LE((c.viewpoint - c.mc).norm(), fr.fp.limits().viewpoint_search_radius);
    bool mc_in_cluster = false;
    for (const FrontierVoxel& v : fr.fp.voxels(c)) mc_in_cluster |= (f.map.grid().center(v.index) - c.mc).norm() < 1e-9;
    EXPECT_TRUE(mc_in_cluster) << "m_c is a cluster voxel";
  }
  EXPECT_EQ(total, s.frontier_voxels);
  EXPECT_EQ(marked_count(f.map), 0u) << "scratch marks are cleared";
}

TEST(Frontier, StillDroneStillHasTheSameClusters) {
  MapFixture f(tape::test::box_limits(8, 8, 4, 0.25, 0.5));
  f.fill(Vec3(1, 1, 1), Vec3(7, 7, 3), Occupancy::kFree);
  Frontiers fr;
  FrontierFilters filters;
  fr.fp.process(f.map, filters);
  std::vector<Vec3> first;
  for (const Cluster& c : fr.fp.clusters()) first.push_back(c.viewpoint);
  fr.fp.process(f.map, filters);
  ASSERT_EQ(fr.fp.clusters().size(), first.size());
  ASSERT_FALSE(first.empty());
  for (std::size_t k = 0; k < first.size(); ++k) EXPECT_EQ(fr.fp.clusters()[k].viewpoint, first[k]);
}

TEST(Frontier, SpeckleIgnoredAndThinPassagesKeptAsideNotDropped) {
  MapFixture f(tape::test::box_limits(10, 6, 4, 0.25, 0.5));
  f.map.set(4, 4, 4, Occupancy::kFree);  // a lone free voxel: a 1-voxel component
  // A one-voxel-wide tube: free, frontier all along, but too thin for Ξ^E anywhere.
  for (int x = 8; x < 30; ++x) f.map.set(x, 12, 8, Occupancy::kFree);
  Frontiers fr;
  FrontierFilters filters;
  const FrontierStats& s = fr.fp.process(f.map, filters);
  EXPECT_EQ(s.small_ignored, 1u);
  EXPECT_GE(s.clusters, 1u);
  EXPECT_EQ(s.without_viewpoint, s.clusters) << "kept, flagged, and counted";
  for (const Cluster& c : fr.fp.clusters()) EXPECT_FALSE(c.has_viewpoint);
}

TEST(Frontier, CapacityLimitsDegradeInACountedWay) {
  MapFixture f(tape::test::box_limits(12, 10, 6, 0.25, 0.5));
  f.fill(Vec3(1, 1, 1), Vec3(11, 9, 5), Occupancy::kFree);
  FrontierLimits l;
  l.max_frontier_voxels = 1000;
  l.max_clusters = 3;
  Frontiers fr(l);
  FrontierFilters filters;
  const FrontierStats& s = fr.fp.process(f.map, filters);
  EXPECT_EQ(s.frontier_voxels, 1000u);
  EXPECT_EQ(s.overflowed, f.map.stats().frontier_voxels - 1000u);
  EXPECT_EQ(s.clusters, 3u);
  EXPECT_GT(s.dropped, 0u);
  for (std::size_t k = 1; k < fr.fp.clusters().size(); ++k)
    EXPECT_GE(fr.fp.clusters()[k - 1].count, fr.fp.clusters()[k].count) << "the largest are kept";
  EXPECT_EQ(marked_count(f.map), 0u);
}

TEST(Frontier, EntranceFrustumFiltersTheTunnelBehindOnly) {
  // An access tunnel along x (2 m square, walls occupied) opening into a cavity at x = 10; the
  // tunnel continues behind the entrance (x = 3) into unknown space.
  MapFixture f(tape::test::box_limits(20, 12, 8, 0.25, 0.5));
  f.fill(Vec3(0, 4.75, 2.75), Vec3(10, 7.25, 5.25), Occupancy::kOccupied);
  f.fill(Vec3(0, 5, 3), Vec3(10.2, 7, 5), Occupancy::kFree);        // tunnel bore
  f.fill(Vec3(0, 5, 3), Vec3(1.9, 7, 5), Occupancy::kUnknown);      // not yet seen far behind
  f.fill(Vec3(10, 1, 1), Vec3(19, 11, 7), Occupancy::kFree);        // cavity (its far side unknown)
  const EntranceFrustum ef = EntranceFrustum::from_map(f.map, Vec3(3, 6, 4), Vec3::UnitX(), 6.0);
  ASSERT_TRUE(ef.enabled);
  EXPECT_NEAR(ef.center.y(), 6.0, 0.01);
  EXPECT_NEAR(ef.center.z(), 4.0, 0.01);
  EXPECT_NEAR(ef.half_width, 1.125, 0.01) << "the walls' voxel centres";
  EXPECT_TRUE(ef.contains(Vec3(2, 6, 4)));
  EXPECT_TRUE(ef.contains(Vec3(0.5, 6.9, 4.9)));
  EXPECT_FALSE(ef.contains(Vec3(4, 6, 4))) << "in front of the entrance";
  EXPECT_FALSE(ef.contains(Vec3(15, 6, 4)));
  Frontiers fr;
  FrontierFilters filters;
  filters.entrance = ef;
  const FrontierStats& s = fr.fp.process(f.map, filters);
  EXPECT_GT(s.filtered, 0u);
  for (const Cluster& c : fr.fp.clusters()) EXPECT_GT(c.centroid.x(), 3.0) << "no cluster behind the entrance";
  FrontierFilters none;
  fr.fp.process(f.map, none);
  bool behind = false;
  for (const Cluster& c : fr.fp.clusters()) behind |= c.centroid.x() < 3.0;
  EXPECT_TRUE(behind) << "without the filter the tunnel behind has frontiers";
}

TEST(Frontier, NoGoBoxFilters) {
  MapFixture f(tape::test::box_limits(12, 10, 6, 0.25, 0.5));
  f.fill(Vec3(1, 1, 1), Vec3(11, 9, 5), Occupancy::kFree);
  Frontiers fr;
  FrontierFilters filters;
  filters.no_go.push_back({Vec3(0, 0, 0), Vec3(6, 10, 6)});
  fr.fp.process(f.map, filters);
  for (const Cluster& c : fr.fp.clusters())
    for (const FrontierVoxel& v : fr.fp.voxels(c)) EXPECT_GE(f.map.grid().center(v.index).x(), 6.0);
}

TEST(Frontier, ProcessIsAllocationFree) {
  MapFixture f(tape::test::box_limits(12, 10, 6, 0.25, 0.5));
  f.fill(Vec3(1, 1, 1), Vec3(11, 9, 5), Occupancy::kFree);
  Frontiers fr;
  FrontierFilters filters;
  rt::AllocGuard g;
  for (int i = 0; i < 5; ++i) fr.fp.process(f.map, filters);
  EXPECT_EQ(g.allocations(), 0u) << g.describe();
}

namespace {

// A cavity (an ellipsoid in rock, two pillars) revealed step by step around a moving drone: every
// voxel within `range` of it becomes known. Returns the changes of one step.
struct Reveal {
  const GridGeometry& g;
  std::vector<std::uint8_t> seen;
  explicit Reveal(const GridGeometry& grid) : g(grid), seen(grid.voxel_count(), 0) {}
  static bool rock(const Vec3& p) {
    const double e = std::pow((p.x() - 12) / 11.5, 2) + std::pow((p.y() - 6) / 5.5, 2) + std::pow((p.z() - 3) / 2.8, 2);
    return e >= 1.0 || std::hypot(p.x() - 7, p.y() - 5) < 0.6 || std::hypot(p.x() - 15, p.y() - 7) < 0.6;
  }
  std::vector<VoxelChange> step(const Vec3& drone, double range) {
    std::vector<VoxelChange> out;
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x) {
          const std::uint32_t i = g.index(x, y, z);
          if (seen[i] || (g.center(x, y, z) - drone).norm() > range) continue;
          seen[i] = 1;
          out.push_back({x, y, z, rock(g.center(x, y, z)) ? Occupancy::kOccupied : Occupancy::kFree});
        }
    return out;
  }
};

// What every pass must give, kept clusters or not: disjoint clusters of frontier voxels within
// the size bounds, m_c the voxel nearest the centroid, and the viewpoint a search now would find.
void expect_valid_clusters(const FrontierProcessor& fp, const PlannerMap& map) {
  const GridGeometry& g = map.grid();
  std::vector<std::uint8_t> used(g.voxel_count(), 0);
  for (const Cluster& c : fp.clusters()) {
    ASSERT_GE(c.count, fp.limits().min_cluster_voxels);
    ASSERT_LE(c.count, fp.limits().max_cluster_voxels);
    EXPECT_LE((c.box.hi - c.box.lo).maxCoeff(), fp.limits().max_cluster_extent + 1e-9);
    Vec3 sum = Vec3::Zero();
    double nearest = 1e300;
    for (const FrontierVoxel& v : fp.voxels(c)) {
      ASSERT_TRUE(map.is_frontier(v.index)) << "a cluster voxel is a frontier voxel now";
      ASSERT_EQ(used[v.index], 0) << "clusters are disjoint";
      used[v.index] = 1;
      sum += g.center(v.index);
    }
    const Vec3 centroid = sum / static_cast<double>(c.count);
    EXPECT_LT((centroid - c.centroid).norm(), 1e-9);
    for (const FrontierVoxel& v : fp.voxels(c)) nearest = std::min(nearest, (g.center(v.index) - centroid).squaredNorm());
    EXPECT_LT((c.mc - centroid).squaredNorm(), nearest + 1e-9);
    Vec3 vp;
    const bool has = map.nearest_xi(c.mc, fp.limits().viewpoint_search_radius, true, &vp);
    ASSERT_EQ(c.has_viewpoint, has) << "the viewpoint is what a search now finds";
    if (has) {
      EXPECT_EQ(c.viewpoint, vp);
    }
  }
}

std::size_t clustered_voxels(const FrontierProcessor& fp) {
  std::size_t n = 0;
  for (const Cluster& c : fp.clusters()) n += c.count;
  return n;
}

}  // namespace

TEST(Frontier, IncrementalPassesKeepValidClustersCloseToClusteringAfresh) {
  const MapLimits l = tape::test::box_limits(24, 12, 6, 0.25, 0.5);
  MapFixture a(l), b(l);
  Frontiers inc, twin, fresh;
  FrontierFilters filters;
  Reveal ra(a.map.grid()), rb(b.map.grid());
  std::size_t kept = 0, passes = 0;
  for (int s = 0; s <= 60; ++s) {
    const Vec3 drone(2.5 + 0.3 * s, 6 + 2.0 * std::sin(0.2 * s), 3);
    const std::vector<VoxelChange> ca = ra.step(drone, 3.5), cb = rb.step(drone, 3.5);
    a.map.apply(ca.data(), ca.size(), ca.size());
    b.map.apply(cb.data(), cb.size(), cb.size());
    const FrontierStats& si = inc.fp.process(a.map, filters, ca);
    twin.fp.process(b.map, filters, cb);
    fresh.fp.invalidate();
    const FrontierStats& sf = fresh.fp.process(a.map, filters);
    SCOPED_TRACE(s);
    expect_valid_clusters(inc.fp, a.map);
    EXPECT_EQ(marked_count(a.map), 0u);
    EXPECT_EQ(si.frontier_voxels, sf.frontier_voxels);
    // Close to clustering afresh: as much of the frontier in clusters, not many more of them.
    EXPECT_GE(clustered_voxels(inc.fp), clustered_voxels(fresh.fp) * 9 / 10);
    EXPECT_LE(si.clusters, sf.clusters * 3 / 2 + 2);
    // Deterministic: the same changes in the same order give the same clusters.
    ASSERT_EQ(inc.fp.clusters().size(), twin.fp.clusters().size());
    for (std::size_t k = 0; k < inc.fp.clusters().size(); ++k) {
      const Cluster &x = inc.fp.clusters()[k], &y = twin.fp.clusters()[k];
      EXPECT_TRUE(x.first == y.first && x.count == y.count && x.mc == y.mc && x.viewpoint == y.viewpoint);
    }
    EXPECT_EQ(si.full, s == 0);
    kept += si.kept;
    ++passes;
  }
  EXPECT_GT(kept, passes * 2) << "clusters are carried over";
}

TEST(Frontier, KeptClustersSearchAgainWhenTheMapChangesNearTheirViewpoint) {
  MapFixture f(tape::test::box_limits(12, 10, 6, 0.25, 0.5));
  f.fill(Vec3(1, 1, 1), Vec3(11, 9, 5), Occupancy::kFree);
  Frontiers fr;
  FrontierFilters filters;
  fr.fp.process(f.map, filters);
  const std::size_t n = fr.fp.clusters().size();
  ASSERT_GT(n, 0u);
  // Rock where the first cluster's viewpoint is: Ξ^E shrinks there, no frontier voxel changes.
  const Vec3 vp = fr.fp.clusters()[0].viewpoint;
  int x, y, z;
  f.map.grid().voxel_of(vp, &x, &y, &z);
  ASSERT_FALSE(f.map.is_frontier(f.map.grid().index(x, y, z)));
  const std::vector<VoxelChange> change = {{x, y, z, Occupancy::kOccupied}};
  f.map.apply(change.data(), 1, 1);
  const FrontierStats& s = fr.fp.process(f.map, filters, change);
  EXPECT_FALSE(s.full);
  EXPECT_EQ(s.kept, n) << "the frontier did not change";
  EXPECT_EQ(s.reclustered, 0u);
  EXPECT_GT(s.viewpoint_searches, 0u);
  EXPECT_LT(s.viewpoint_searches, n) << "only near the change";
  expect_valid_clusters(fr.fp, f.map);
  EXPECT_NE(fr.fp.clusters()[0].viewpoint, vp);
  // A change the pass is not told about (the map's counters show it): every viewpoint is searched.
  f.map.set(x, y, z, Occupancy::kFree);
  const FrontierStats& t = fr.fp.process(f.map, filters, {});
  EXPECT_EQ(t.viewpoint_searches, n);
  expect_valid_clusters(fr.fp, f.map);
  // Nothing changed: nothing is searched or clustered again.
  const FrontierStats& u = fr.fp.process(f.map, filters, {});
  EXPECT_EQ(u.viewpoint_searches, 0u);
  EXPECT_EQ(u.reclustered, 0u);
  EXPECT_EQ(marked_count(f.map), 0u);
}

TEST(Frontier, IncrementalPassesAreAllocationFree) {
  const MapLimits l = tape::test::box_limits(16, 12, 6, 0.25, 0.5);
  MapFixture f(l);
  Frontiers fr;
  FrontierFilters filters;
  Reveal r(f.map.grid());
  std::vector<std::vector<VoxelChange>> steps;
  for (int s = 0; s < 6; ++s) steps.push_back(r.step(Vec3(3 + 0.5 * s, 6, 3), 3.5));
  rt::AllocGuard g;
  for (const auto& c : steps) {
    f.map.apply(c.data(), c.size(), c.size());
    fr.fp.process(f.map, filters, c);
  }
  EXPECT_EQ(g.allocations(), 0u) << g.describe();
}

// Clustering floods whole mask words (8 × 8 voxels) across block boundaries; a reference labels
// the same frontier voxel by voxel (union-find over the 26 neighbours). Random free voxels in
// unknown space, each a frontier voxel, at densities around the percolation threshold, in a
// volume whose edges cut its blocks (10.25 × 9.25 × 5.25 m at 0.25 m: 41 × 37 × 21 voxels).
TEST(Frontier, ClustersAreExactlyThe26ConnectedComponents) {
  FrontierLimits l;
  l.min_cluster_voxels = 1;
  l.max_cluster_voxels = 1u << 20;
  l.max_cluster_extent = 1e6;  // no splits: clusters are the components
  l.max_clusters = 1u << 15;
  for (const double density : {0.05, 0.12, 0.2}) {
    MapFixture f(tape::test::box_limits(10.25, 9.25, 5.25, 0.25, 0.25));
    const auto& g = f.map.grid();
    rt::Rng rng(static_cast<std::uint64_t>(density * 1000));
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x)
          if (rng.uniform01() < density) f.map.set(x, y, z, Occupancy::kFree);
    // Reference: union-find over the frontier voxels.
    const std::uint32_t n = g.voxel_count();
    std::vector<std::uint32_t> parent(n);
    for (std::uint32_t i = 0; i < n; ++i) parent[i] = i;
    auto find = [&](std::uint32_t i) {
      while (parent[i] != i) i = parent[i] = parent[parent[i]];
      return i;
    };
    std::size_t frontier = 0;
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x) {
          const std::uint32_t i = g.index(x, y, z);
          if (!f.map.is_frontier(i)) continue;
          ++frontier;
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx)
                if (g.in_bounds(x + dx, y + dy, z + dz) && f.map.is_frontier(g.index(x + dx, y + dy, z + dz)))
                  parent[find(i)] = find(g.index(x + dx, y + dy, z + dz));
        }
    std::size_t components = 0;
    for (std::uint32_t i = 0; i < n; ++i) components += f.map.is_frontier(i) && find(i) == i;
    ASSERT_GT(frontier, 100u);

    Frontiers fr(l);
    const FrontierStats& s = fr.fp.process(f.map, FrontierFilters{});
    ASSERT_EQ(s.frontier_voxels, frontier);
    EXPECT_EQ(s.components, components) << "density " << density;
    ASSERT_EQ(s.clusters, components);
    // Each cluster is one whole reference component: one root, and as many voxels.
    std::vector<std::uint32_t> size_of_root(n, 0);
    for (std::uint32_t i = 0; i < n; ++i)
      if (f.map.is_frontier(i)) ++size_of_root[find(i)];
    std::vector<char> root_used(n, 0);
    for (const Cluster& c : fr.fp.clusters()) {
      const std::uint32_t root = find(fr.fp.voxels(c)[0].index);
      EXPECT_FALSE(root_used[root]) << "two clusters of one component";
      root_used[root] = 1;
      EXPECT_EQ(c.count, size_of_root[root]);
      for (const FrontierVoxel& v : fr.fp.voxels(c)) {
        EXPECT_EQ(find(v.index), root);
        EXPECT_EQ(g.index(v.x, v.y, v.z), v.index);
      }
    }
    EXPECT_EQ(marked_count(f.map), 0u);
  }
}

TEST(Frontier, ClusteringAfreshReusesTheLastPassViewpointsWithTheSameResult) {
  // What the global planner does every cycle (invalidate, then a pass told the changes): clusters
  // found again with the same m_c away from the changes take their viewpoint from the last pass.
  // A twin that forgets everything (reset) and searches every viewpoint must return the same.
  const MapLimits l = tape::test::box_limits(24, 12, 6, 0.25, 0.5);
  MapFixture a(l);
  Frontiers memo, plain;
  FrontierFilters filters;
  Reveal ra(a.map.grid());
  std::size_t reused = 0, searched = 0;
  for (int s = 0; s <= 60; ++s) {
    const Vec3 drone(2.5 + 0.3 * s, 6 + 2.0 * std::sin(0.2 * s), 3);
    const std::vector<VoxelChange> ca = ra.step(drone, 3.5);
    a.map.apply(ca.data(), ca.size(), ca.size());
    memo.fp.invalidate();
    const FrontierStats& sm = memo.fp.process(a.map, filters, ca);
    plain.fp.reset();
    const FrontierStats& sp = plain.fp.process(a.map, filters, ca);
    SCOPED_TRACE(s);
    EXPECT_EQ(sp.viewpoints_reused, 0u);
    EXPECT_EQ(sm.viewpoint_searches + sm.viewpoints_reused, sp.viewpoint_searches);
    reused += sm.viewpoints_reused;
    searched += sm.viewpoint_searches;
    ASSERT_EQ(memo.fp.clusters().size(), plain.fp.clusters().size());
    for (std::size_t k = 0; k < memo.fp.clusters().size(); ++k) {
      const Cluster &x = memo.fp.clusters()[k], &y = plain.fp.clusters()[k];
      ASSERT_TRUE(x.first == y.first && x.count == y.count && x.mc == y.mc);
      EXPECT_EQ(x.has_viewpoint, y.has_viewpoint);
      EXPECT_EQ(x.viewpoint, y.viewpoint) << "cluster " << k;
    }
    expect_valid_clusters(memo.fp, a.map);
  }
  EXPECT_GT(reused, searched / 4) << "most clusters away from the scan are found again";
  // Changes the pass is not told about: nothing is reused.
  a.map.set(1, 1, 1, Occupancy::kOccupied);
  memo.fp.invalidate();
  EXPECT_EQ(memo.fp.process(a.map, filters, {}).viewpoints_reused, 0u);
}
