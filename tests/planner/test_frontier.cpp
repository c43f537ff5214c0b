#include <gtest/gtest.h>

#include "map_fixture.h"
#include "tape/planner/frontier.h"
#include "tape/rt/alloc_guard.h"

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
