#include <gtest/gtest.h>

#include "map_fixture.h"
#include "tape/planner/roadmap.h"
#include "tape/rt/alloc_guard.h"

using namespace tape;
using namespace tape::planner;
using tape::test::MapFixture;

namespace {

struct Rm {
  rt::MemoryPlan plan;
  rt::MemoryBlock block;
  Roadmap rm;
  explicit Rm(const RoadmapLimits& l = {}) {
    Roadmap::plan(plan, l);
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver c(plan, block);
    EXPECT_TRUE(rm.init(c, l) && c.complete()) << c.error();
  }
};

// An L-shaped corridor, 3 m square bore: along x from (1,1.5) to (19,1.5), then along y up to
// (17.5, 19); everything else occupied.
struct LCorridor : MapFixture {
  LCorridor() : MapFixture(tape::test::box_limits(20, 20, 3, 0.25, 0.5)) {
  MapFixture& f = *this;
  f.fill(Vec3(0, 0, 0), Vec3(20, 20, 3), Occupancy::kOccupied);
  f.fill(Vec3(0.25, 0.25, 0.25), Vec3(19.75, 2.75, 2.75), Occupancy::kFree);
  f.fill(Vec3(16.25, 0.25, 0.25), Vec3(19.75, 19.75, 2.75), Occupancy::kFree);
  }
};

void fly(Roadmap& rm, const CollisionSpace& xi, const Vec3& a, const Vec3& b, double step = 0.2) {
  const int n = static_cast<int>(std::ceil((b - a).norm() / step));
  for (int k = 1; k <= n; ++k) rm.observe_drone(xi, a + (b - a) * (static_cast<double>(k) / n));
}

}  // namespace

TEST(Roadmap, GeodesicAroundTheCornerAndStraightWhenVisible) {
  LCorridor f;
  Rm r;
  const Vec3 home(1.5, 1.5, 1.5), corner(18, 1.5, 1.5), end(18, 15, 1.5);
  r.rm.reset(home);
  fly(r.rm, f.map.xi(), home, corner);
  fly(r.rm, f.map.xi(), corner, end);
  const Vec3 vps[] = {Vec3(3, 1.5, 1.5), Vec3(18, 18, 1.5), Vec3(10, 1.5, 1.5)};
  std::int32_t slot[3];
  for (int c = 0; c < 5; ++c) r.rm.update_targets(f.map.xi(), end, vps, slot);
  // vp0 -> vp1 must go round the corner: |vp0-corner| + |corner-vp1| with the corner cut by the
  // robot radius; never less than that minus the cut, never much more.
  const double legs = (vps[0] - corner).norm() + (corner - vps[1]).norm();
  const float c01 = r.rm.cost(slot[0], slot[1]);
  EXPECT_GT(c01, (vps[0] - vps[1]).norm() + 1.0) << "not the straight line through the rock";
  EXPECT_LT(c01, legs * 1.08);
  EXPECT_GT(c01, legs - 2.0);
  EXPECT_FLOAT_EQ(r.rm.cost(slot[0], slot[2]), static_cast<float>((vps[0] - vps[2]).norm())) << "visible pair";
  EXPECT_FLOAT_EQ(r.rm.cost(slot[1], slot[0]), c01) << "symmetric";
  EXPECT_NEAR(r.rm.cost(Roadmap::kDrone, slot[1]), 3.0, 1e-4) << "the drone sees vp1";
  EXPECT_NEAR(r.rm.cost(Roadmap::kHome, slot[0]), 1.5, 1e-4) << "home sees vp0";
  EXPECT_LT(r.rm.cost(Roadmap::kDrone, Roadmap::kHome), 16.5 + 13.5 + 0.5);
  Vec3 path[256];
  const std::size_t n = r.rm.path_to_home(path, 256);
  ASSERT_GT(n, 2u);
  EXPECT_EQ(path[n - 1], home);
  for (std::size_t k = 0; k + 1 < n; ++k) EXPECT_LE((path[k] - path[k + 1]).norm(), r.rm.limits().connect_radius + 1e-9);
}

TEST(Roadmap, SlotsPersistAcrossCyclesAndUnreachableIsReported) {
  LCorridor f;
  f.fill(Vec3(8, 12, 0.5), Vec3(12, 16, 2.5), Occupancy::kFree);  // a pocket no breadcrumb sees
  Rm r;
  const Vec3 home(1.5, 1.5, 1.5);
  r.rm.reset(home);
  fly(r.rm, f.map.xi(), home, Vec3(10, 1.5, 1.5));
  std::int32_t s1[2], s2[2];
  const Vec3 a[] = {Vec3(5, 1.5, 1.5), Vec3(10, 14, 1.5)};
  const Vec3 b[] = {Vec3(5.2, 1.6, 1.5), Vec3(10, 14.1, 1.5)};
  r.rm.update_targets(f.map.xi(), Vec3(10, 1.5, 1.5), a, s1);
  r.rm.update_targets(f.map.xi(), Vec3(10, 1.5, 1.5), b, s2);
  EXPECT_EQ(s1[0], s2[0]);
  EXPECT_EQ(r.rm.slot_id(s1[0]), r.rm.slot_id(s2[0]));
  EXPECT_EQ(r.rm.cost(Roadmap::kDrone, s2[1]), kUnreachable);
  EXPECT_EQ(r.rm.cost(s2[0], s2[1]), kUnreachable);
  EXPECT_LT(r.rm.cost(Roadmap::kDrone, s2[0]), 5.1f);
}

TEST(Roadmap, RowRefreshIsBudgetedAndCatchesUp) {
  MapFixture f(tape::test::box_limits(30, 30, 4, 0.25, 0.5));
  f.fill(Vec3(0.5, 0.5, 0.5), Vec3(29.5, 29.5, 3.5), Occupancy::kFree);
  RoadmapLimits l;
  l.rows_per_cycle = 3;
  Rm r(l);
  r.rm.reset(Vec3(2, 2, 2));
  fly(r.rm, f.map.xi(), Vec3(2, 2, 2), Vec3(28, 2, 2));
  std::vector<Vec3> vps;
  for (int k = 0; k < 20; ++k) vps.push_back(Vec3(2 + k * 1.3, 20, 2));
  std::vector<std::int32_t> slot(vps.size());
  r.rm.update_targets(f.map.xi(), Vec3(28, 2, 2), vps, slot.data());
  EXPECT_EQ(r.rm.stats().stale_rows, 17u);
  const auto d0 = r.rm.stats().dijkstras;
  for (int c = 0; c < 6; ++c) r.rm.update_targets(f.map.xi(), Vec3(28, 2, 2), vps, slot.data());
  EXPECT_EQ(r.rm.stats().stale_rows, 0u);
  EXPECT_LE(r.rm.stats().dijkstras - d0, 6u * (3u + 1u)) << "at most rows_per_cycle + the drone's per cycle";
  for (std::size_t a = 0; a < vps.size(); ++a)
    for (std::size_t b = 0; b < vps.size(); ++b)
      EXPECT_NEAR(r.rm.cost(slot[a], slot[b]), (vps[a] - vps[b]).norm(), 1e-3) << "open room: straight";
}

TEST(Roadmap, RevalidationRemovesEdgesThatLeftXi) {
  MapFixture f(tape::test::box_limits(20, 10, 4, 0.25, 0.5));
  f.fill(Vec3(0.5, 0.5, 0.5), Vec3(19.5, 9.5, 3.5), Occupancy::kFree);
  Rm r;
  r.rm.reset(Vec3(2, 2, 2));
  fly(r.rm, f.map.xi(), Vec3(2, 2, 2), Vec3(18, 2, 2));
  fly(r.rm, f.map.xi(), Vec3(18, 2, 2), Vec3(18, 8, 2));
  fly(r.rm, f.map.xi(), Vec3(18, 8, 2), Vec3(2, 8, 2));
  const auto edges = r.rm.stats().edges;
  f.fill(Vec3(9, 3, 0), Vec3(11, 7, 4), Occupancy::kOccupied);  // a pillar appears in the middle
  r.rm.revalidate(f.map.xi(), 100000);
  EXPECT_GT(r.rm.stats().edges_removed, 0u);
  EXPECT_EQ(r.rm.stats().edges, edges - r.rm.stats().edges_removed);
  for (std::size_t i = 0; i < r.rm.node_count(); ++i)
    for (int k = 0; k < r.rm.degree(i); ++k) {
      const auto j = r.rm.neighbour(i, k);
      if (j == i + 1 || j + 1 == i) continue;
      EXPECT_TRUE(f.map.xi().segment_free(r.rm.node(i), r.rm.node(j)));
    }
}

TEST(Roadmap, CapacityAndAllocationFree) {
  MapFixture f(tape::test::box_limits(30, 30, 4, 0.25, 0.5));
  f.fill(Vec3(0.5, 0.5, 0.5), Vec3(29.5, 29.5, 3.5), Occupancy::kFree);
  RoadmapLimits l;
  l.max_nodes = 20;
  Rm r(l);
  r.rm.reset(Vec3(2, 2, 2));
  const Vec3 vps[] = {Vec3(10, 10, 2), Vec3(20, 20, 2)};
  std::int32_t slot[2];
  rt::AllocGuard g;
  fly(r.rm, f.map.xi(), Vec3(2, 2, 2), Vec3(28, 2, 2));
  fly(r.rm, f.map.xi(), Vec3(28, 2, 2), Vec3(28, 28, 2));
  for (int c = 0; c < 10; ++c) r.rm.update_targets(f.map.xi(), Vec3(28, 28, 2), vps, slot);
  EXPECT_EQ(g.allocations(), 0u) << g.describe();
  EXPECT_EQ(r.rm.node_count(), 20u);
  EXPECT_GT(r.rm.stats().nodes_refused, 0u);
  EXPECT_LT(r.rm.cost(slot[0], slot[1]), 15.0f);
}

TEST(Roadmap, AttachmentSearchEndsAtTheLastBreadcrumbInReach) {
  // The search walks outwards batch by batch; it once compared a squared distance against the
  // square of its square root, which for |d|² = 3 is a hair smaller than 3, so the last attached
  // breadcrumb came back in every batch and the search never ended.
  MapFixture f(tape::test::box_limits(20, 20, 6, 0.25, 0.5));
  f.fill(Vec3(0.5, 0.5, 0.5), Vec3(19.5, 19.5, 5.5), Occupancy::kFree);
  RoadmapLimits l;
  l.connect_radius = 2.0;
  Rm r(l);
  const Vec3 vp(10, 10, 3);
  r.rm.reset(Vec3(3, 3, 3));
  r.rm.observe_drone(f.map.xi(), vp + Vec3(1, 1, 1));  // |d|² = 3, the only breadcrumb in reach
  const Vec3 vps[] = {vp};
  std::int32_t slot[1];
  r.rm.update_targets(f.map.xi(), vp + Vec3(1, 1, 1), vps, slot);
  EXPECT_NEAR(r.rm.cost(Roadmap::kDrone, slot[0]), std::sqrt(3.0), 1e-4);
}

// The drone circles a pillar without ever getting a breadcrumb spacing from the last breadcrumb:
// by distance alone the chain would be home → back beside home, a chord through nothing that
// unwinds nothing. With homotopic_chain a breadcrumb is left where the chord from the last one
// would cut across the pillar, so every chord is in Ξ^E and the chain goes round it too.
TEST(Roadmap, TheChainGoesRoundWhatTheDroneFlewRound) {
  tape::test::PillarHall f;  // pillar (9..11, 5..7), eroded by 0.5 m
  for (bool homotopic : {false, true}) {
    RoadmapLimits l;
    l.breadcrumb_spacing = 50.0;  // no breadcrumb by distance in this flight
    l.homotopic_chain = homotopic;
    Rm r(l);
    const Vec3 start(7, 6, 2);
    r.rm.reset(start);
    const Vec3 loop[] = {start, Vec3(7, 3.5, 2), Vec3(13, 3.5, 2), Vec3(13, 8.5, 2), Vec3(7, 8.5, 2), Vec3(7, 6.2, 2)};
    for (std::size_t i = 1; i < std::size(loop); ++i) fly(r.rm, f.map.xi(), loop[i - 1], loop[i], 0.07);
    const auto chain = r.rm.nodes();
    bool through_pillar = false;
    for (std::size_t i = 1; i < chain.size(); ++i)
      if (!f.map.xi().segment_free(chain[i - 1], chain[i])) through_pillar = true;
    // The last chord, to the drone, counts too.
    if (!f.map.xi().segment_free(chain[chain.size() - 1], loop[std::size(loop) - 1])) through_pillar = true;
    if (homotopic) {
      EXPECT_GE(r.rm.stats().homotopy_breadcrumbs, 3u);
      EXPECT_FALSE(through_pillar);
      // Round the pillar: the chain's length is about the loop's, not the 0.2 m between its ends.
      double length = 0.0;
      for (std::size_t i = 1; i < chain.size(); ++i) length += (chain[i] - chain[i - 1]).norm();
      length += (loop[std::size(loop) - 1] - chain[chain.size() - 1]).norm();
      EXPECT_GT(length, 14.0);
    } else {
      EXPECT_EQ(r.rm.stats().homotopy_breadcrumbs, 0u);
      EXPECT_EQ(chain.size(), 1u) << "by distance alone: only the start";
    }
  }
}
