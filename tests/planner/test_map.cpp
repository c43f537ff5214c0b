#include <gtest/gtest.h>

#include <cstring>
#include <set>
#include <vector>

#include "random_world.h"
#include "map_fixture.h"
#include "tape/rt/alloc_guard.h"
#include "tape/rt/prng.h"

using namespace tape;
using namespace tape::planner;
using tape::test::MapFixture;

namespace {

// Ξ^E and frontier flags recomputed from scratch from the states: the reference the incremental
// updates must match.
struct Reference {
  std::vector<bool> xi, frontier;
};
Reference recompute(const PlannerMap& m) {
  const auto& g = m.grid();
  const int r = static_cast<int>(std::floor(m.limits().robot_radius / g.resolution + 1e-9));
  Reference ref;
  ref.xi.assign(g.voxel_count(), false);
  ref.frontier.assign(g.voxel_count(), false);
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const auto i = g.index(x, y, z);
        bool all_free = true;
        for (int dz = -r; dz <= r && all_free; ++dz)
          for (int dy = -r; dy <= r && all_free; ++dy)
            for (int dx = -r; dx <= r && all_free; ++dx) {
              if (dx * dx + dy * dy + dz * dz > r * r) continue;
              if (!g.in_bounds(x + dx, y + dy, z + dz) ||
                  m.state(g.index(x + dx, y + dy, z + dz)) != Occupancy::kFree)
                all_free = false;
            }
        ref.xi[i] = all_free;
        if (m.state(i) == Occupancy::kFree) {
          const int f[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
          for (auto& d : f)
            if (g.in_bounds(x + d[0], y + d[1], z + d[2]) &&
                m.state(g.index(x + d[0], y + d[1], z + d[2])) == Occupancy::kUnknown)
              ref.frontier[i] = true;
        }
      }
  return ref;
}

void expect_matches_reference(const PlannerMap& m) {
  const Reference ref = recompute(m);
  std::size_t xi = 0, fr = 0, bad_xi = 0, bad_fr = 0;
  for (std::uint32_t i = 0; i < m.grid().voxel_count(); ++i) {
    bad_xi += ref.xi[i] != m.in_xi(i);
    bad_fr += ref.frontier[i] != m.is_frontier(i);
    xi += ref.xi[i];
    fr += ref.frontier[i];
  }
  EXPECT_EQ(bad_xi, 0u);
  EXPECT_EQ(bad_fr, 0u);
  EXPECT_EQ(m.stats().xi_voxels, xi);
  EXPECT_EQ(m.stats().frontier_voxels, fr);
  // The frontier block index lists exactly the blocks that hold frontiers.
  std::set<std::uint32_t> from_blocks;
  for (std::size_t k = 0; k < m.frontier_block_count(); ++k) {
    int lo[3], hi[3];
    m.block_bounds(m.frontier_block(k), lo, hi);
    for (int z = lo[2]; z < hi[2]; ++z)
      for (int y = lo[1]; y < hi[1]; ++y)
        for (int x = lo[0]; x < hi[0]; ++x)
          if (m.is_frontier(m.grid().index(x, y, z))) from_blocks.insert(m.grid().index(x, y, z));
  }
  EXPECT_EQ(from_blocks.size(), fr) << "every frontier voxel is in a listed block";
  // The per-block frontier masks hold the same flags.
  std::size_t bad_bits = 0;
  const auto& g = m.grid();
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const std::uint64_t w = m.frontier_bits()[m.block_of(x, y, z) * 8 + static_cast<std::uint32_t>(z & 7)];
        const bool bit = (w >> ((y & 7) * 8 + (x & 7))) & 1;
        bad_bits += bit != m.is_frontier(g.index(x, y, z));
      }
  EXPECT_EQ(bad_bits, 0u);
}

}  // namespace

TEST(PlannerMap, LimitsAreCheckedWithTheFieldNamed) {
  MapLimits l = tape::test::box_limits(10, 10, 10, 0.25, 0.5);
  EXPECT_TRUE(check_limits(l).ok);
  l.resolution = 0;
  EXPECT_NE(std::strstr(check_limits(l).message, "map.resolution"), nullptr);
  l = tape::test::box_limits(10, 10, 10, 0.25, 5.0);
  EXPECT_NE(std::strstr(check_limits(l).message, "map.robot_radius"), nullptr);
  l = tape::test::box_limits(10, 10, 10, 0.25, 0.5);
  l.volume.hi.x() = -1;
  EXPECT_NE(std::strstr(check_limits(l).message, "map.volume"), nullptr);
  l = tape::test::box_limits(1000, 1000, 1000, 0.05, 0.2);
  EXPECT_NE(std::strstr(check_limits(l).message, "map.max_voxels"), nullptr);
}

TEST(PlannerMap, StartsUnknownWithNothingInXiOrFrontier) {
  MapFixture f(tape::test::box_limits(4, 3, 2, 0.25, 0.5));
  EXPECT_EQ(f.map.grid().nx, 16);
  EXPECT_EQ(f.map.grid().ny, 12);
  EXPECT_EQ(f.map.grid().nz, 8);
  EXPECT_EQ(f.map.stats().xi_voxels, 0u);
  EXPECT_EQ(f.map.frontier_block_count(), 0u);
  EXPECT_EQ(f.map.ball_size(), 33);  // radius 2 voxels
}

TEST(PlannerMap, FreeBoxErodesAndHasFrontierShell) {
  MapFixture f(tape::test::box_limits(6, 6, 6, 0.25, 0.5));
  f.fill(Vec3(1, 1, 1), Vec3(5, 5, 5), Occupancy::kFree);  // 16³ free voxels in unknown
  expect_matches_reference(f.map);
  EXPECT_EQ(f.map.stats().free_voxels, 4096u);
  EXPECT_EQ(f.map.stats().frontier_voxels, 4096u - 14u * 14u * 14u) << "the outer shell";
  EXPECT_EQ(f.map.stats().xi_voxels, 12u * 12u * 12u) << "two voxels eroded on every side";
  EXPECT_TRUE(f.map.in_xi_at(Vec3(3, 3, 3)));
  EXPECT_FALSE(f.map.in_xi_at(Vec3(1.3, 3, 3)));
  // Walls replace the unknown around it: no frontier left, Ξ^E unchanged.
  f.fill(Vec3(0.8, 0.8, 0.8), Vec3(5.2, 5.2, 5.2), Occupancy::kOccupied);
  f.fill(Vec3(1, 1, 1), Vec3(5, 5, 5), Occupancy::kFree);
  expect_matches_reference(f.map);
  EXPECT_EQ(f.map.stats().frontier_voxels, 0u);
}

TEST(PlannerMap, RandomIncrementalUpdatesMatchFromScratch) {
  MapFixture f(tape::test::box_limits(5, 4, 3, 0.25, 0.5));
  rt::Rng rng(5);
  const auto& g = f.map.grid();
  for (int round = 0; round < 6; ++round) {
    std::vector<VoxelChange> changes;
    for (int k = 0; k < 3000; ++k) {
      // Mostly free blobs around random centres, some occupied, some back to unknown.
      const int x = static_cast<int>(rng.below(static_cast<std::uint32_t>(g.nx)));
      const int y = static_cast<int>(rng.below(static_cast<std::uint32_t>(g.ny)));
      const int z = static_cast<int>(rng.below(static_cast<std::uint32_t>(g.nz)));
      const auto r = rng.below(10);
      changes.push_back({x, y, z, r < 7 ? Occupancy::kFree : r < 9 ? Occupancy::kOccupied : Occupancy::kUnknown});
    }
    std::size_t done = 0;
    while (done < changes.size()) done += f.map.apply(changes.data() + done, changes.size() - done, 500);
    expect_matches_reference(f.map);
  }
}

TEST(PlannerMap, ApplyIsBoundedAndAllocationFree) {
  MapFixture f(tape::test::box_limits(8, 8, 4, 0.25, 0.5));
  std::vector<VoxelChange> changes;
  for (int x = 0; x < 32; ++x)
    for (int y = 0; y < 32; ++y) changes.push_back({x, y, 5, Occupancy::kFree});
  changes.push_back({-1, 0, 0, Occupancy::kFree});  // outside V: ignored
  rt::AllocGuard g;
  const std::size_t n1 = f.map.apply(changes.data(), changes.size(), 100);
  std::size_t done = n1;
  while (done < changes.size()) done += f.map.apply(changes.data() + done, changes.size() - done, 100);
  EXPECT_EQ(g.allocations(), 0u) << g.describe();
  EXPECT_EQ(n1, 100u);
  EXPECT_EQ(f.map.stats().changes_applied, 1024u);
  EXPECT_EQ(f.map.stats().changes_ignored, 1u);
}

namespace {
// Dense sampling: does the segment pass through a blocked voxel's interior (margin from faces)?
bool sampled_blocked(const PlannerMap& m, const CollisionSpace& view, const Vec3& a, const Vec3& b,
                     double margin) {
  const int n = 4000;
  const double res = m.grid().resolution;
  for (int k = 0; k <= n; ++k) {
    const Vec3 p = a + (b - a) * (static_cast<double>(k) / n);
    if (view.point_free(p)) continue;
    // Inside a blocked voxel: count it only if deeper than `margin` from the voxel faces.
    const Vec3 q = (p - m.grid().origin) / res;
    const Vec3 frac = q - q.array().floor().matrix();
    const double depth = std::min(frac.minCoeff(), (Vec3::Ones() - frac).minCoeff()) * res;
    if (depth > margin) return true;
  }
  return false;
}
}  // namespace

TEST(PlannerMap, SegmentQueriesAgreeWithDenseSampling) {
  MapFixture f(tape::test::box_limits(8, 8, 8, 0.25, 0.25));
  f.fill(Vec3(0.2, 0.2, 0.2), Vec3(7.8, 7.8, 7.8), Occupancy::kFree);
  rt::Rng rng(11);
  for (int k = 0; k < 40; ++k) {  // random occupied boxes
    const Vec3 c = test::uniform_in(rng, Vec3::Constant(1), Vec3::Constant(7));
    const Vec3 h = test::uniform_in(rng, Vec3::Constant(0.1), Vec3::Constant(0.6));
    f.fill(c - h, c + h, Occupancy::kOccupied);
  }
  int blocked = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 a = test::uniform_in(rng, Vec3::Constant(0.5), Vec3::Constant(7.5));
    const Vec3 b = test::uniform_in(rng, Vec3::Constant(0.5), Vec3::Constant(7.5));
    for (const CollisionSpace* view : {&f.map.obstacles(), &f.map.xi()}) {
      const bool free = view->segment_free(a, b);
      if (sampled_blocked(f.map, *view, a, b, 1e-6)) {
        EXPECT_FALSE(free) << "DDA missed a blocked voxel";
      }
      if (!free) {
        ++blocked;
        Vec3 fe, bl;
        ASSERT_TRUE(view->first_blocked(a, b, &fe, &bl));
        EXPECT_FALSE(view->point_free(bl));
        if (view->point_free(a)) {
          EXPECT_TRUE(view->point_free(fe));
          EXPECT_TRUE(view->segment_free(a, fe)) << "the stretch before the first blocked voxel is free";
        }
      } else {
        EXPECT_FALSE(view->first_blocked(a, b, nullptr, nullptr));
        EXPECT_FALSE(sampled_blocked(f.map, *view, a, b, 1e-9));
      }
    }
  }
  EXPECT_GT(blocked, 500) << "the test world must block a good share of the segments";
  // Degenerate segments are point checks.
  const Vec3 in_box(4, 4, 4);
  f.fill(in_box - Vec3::Constant(0.2), in_box + Vec3::Constant(0.2), Occupancy::kOccupied);
  EXPECT_FALSE(f.map.obstacles().segment_free(in_box, in_box));
  EXPECT_FALSE(f.map.obstacles().segment_free(in_box, in_box + Vec3::Constant(1e-9)));
  EXPECT_TRUE(f.map.obstacles().segment_free(Vec3(1, 1, 1), Vec3(1, 1, 1)));
}

TEST(PlannerMap, TrianglesAreBlockedByObstaclesThickerThanHalfAVoxel) {
  MapFixture f(tape::test::box_limits(10, 10, 4, 0.25, 0.25));
  f.fill(Vec3(0, 0, 0), Vec3(10, 10, 4), Occupancy::kFree);
  // A bar crossing the middle of the triangle but not its edges.
  f.fill(Vec3(4.9, 2.9, 1.9), Vec3(5.3, 3.3, 2.3), Occupancy::kOccupied);
  const Vec3 a(1, 1, 2), b(9, 1, 2), c(5, 9, 2);
  const auto& obs = f.map.obstacles();
  EXPECT_TRUE(obs.segment_free(a, b));
  EXPECT_TRUE(obs.segment_free(b, c));
  EXPECT_TRUE(obs.segment_free(c, a));
  EXPECT_FALSE(obs.triangle_free(a, b, c));
  EXPECT_TRUE(obs.triangle_free(a, b, Vec3(5, 2.2, 2)));
}

TEST(PlannerMap, NearestXiWithLineOfSight) {
  MapFixture f(tape::test::box_limits(8, 4, 4, 0.25, 0.5));
  f.fill(Vec3(0.5, 0.5, 0.5), Vec3(7.5, 3.5, 3.5), Occupancy::kFree);
  Vec3 out;
  ASSERT_TRUE(f.map.nearest_xi(Vec3(0.6, 2, 2), 3.0, true, &out));
  EXPECT_TRUE(f.map.in_xi_at(out));
  EXPECT_NEAR(out.x(), 1.125, 1e-9) << "two voxels in from the unknown face at x = 0.5";
  EXPECT_FALSE(f.map.nearest_xi(Vec3(0.6, 2, 2), 0.3, true, &out));
}
