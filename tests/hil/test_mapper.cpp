// LiDAR and OctoMap mapping: a box room scanned is mapped right; the change-detected ingest gives
// the same planner map as a whole-tree load; the explored fraction; the tree's inner nodes.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "sim/lidar.h"
#include "sim/mapper.h"
#include "sim/world.h"
#include "sim_fixture.h"
#include "tape/fi/octomap_ingest.h"

using namespace tape;
using namespace tape::hil;
using tape::test::PlannerMapFor;

namespace {

std::unique_ptr<World> room() {
  // 8 × 6 × 3 m with a pillar; home near a corner.
  return tape::test::box_world(Vec3(8, 6, 3), 0.25, Vec3(1.5, 1.5, 1.5), {{Vec3(3.5, 2.5, 0), Vec3(4.5, 3.5, 3)}});
}

const Vec3 kScans[] = {Vec3(1.5, 1.5, 1.5), Vec3(6.5, 4.5, 1.5), Vec3(6.5, 1.5, 1.5), Vec3(1.5, 4.5, 1.5), Vec3(4, 1, 2.2)};

}  // namespace

TEST(Lidar, RaysAndChecks) {
  Lidar l;
  EXPECT_EQ(l.ray_count(), 180u * 89u + 2u);
  for (const Vec3& d : l.directions()) ASSERT_NEAR(d.norm(), 1.0, 1e-12);
  LidarConfig c;
  EXPECT_EQ(Lidar::check(c), "");
  c.range = 0;
  EXPECT_NE(Lidar::check(c).find("lidar.range"), std::string::npos);
  c = LidarConfig{};
  c.h_res_deg = 0;
  EXPECT_NE(Lidar::check(c).find("lidar.h_res_deg"), std::string::npos);
  c = LidarConfig{};
  c.v_min_deg = 10;
  c.v_max_deg = -10;
  EXPECT_NE(Lidar::check(c).find("lidar.v_min_deg"), std::string::npos);
  c = LidarConfig{};
  c.v_min_deg = -15;
  c.v_max_deg = 15;
  c.v_res_deg = 1;
  EXPECT_EQ(Lidar(c).ray_count(), 180u * 31u);
}

TEST(Lidar, HitsLieOnTheWalls) {
  auto w = room();
  ASSERT_TRUE(w);
  Lidar l;
  std::vector<Vec3> hits, ends;
  l.points(*w, Vec3(1.5, 1.5, 1.5), &hits, &ends);
  EXPECT_EQ(hits.size(), l.ray_count());  // a closed room within range: every ray hits
  EXPECT_TRUE(ends.empty());
  for (const Vec3& h : hits) ASSERT_TRUE(w->solid_at(h)) << h.transpose();
  LidarConfig shortr;
  shortr.range = 1.0;
  hits.clear();
  Lidar(shortr).points(*w, Vec3(4, 1.5, 1.5), &hits, &ends);
  EXPECT_FALSE(ends.empty());
  for (const Vec3& e : ends) EXPECT_NEAR((e - Vec3(4, 1.5, 1.5)).norm(), 1.0, 1e-9);
}

TEST(Mapper, ARoomScannedIsMappedRight) {
  auto w = room();
  ASSERT_TRUE(w);
  Mapper m(*w);
  const ScanStats& s = m.scan(kScans[0]);
  EXPECT_EQ(s.rays, m.lidar().ray_count());
  EXPECT_GT(s.new_free, 1000u);
  EXPECT_GT(s.new_occupied, 500u);
  EXPECT_GE(s.voxels_visited, s.updates());
  const std::size_t after_one = m.known_voxels();
  // The same scan again adds nothing: every voxel it sees is known.
  const ScanStats& again = m.scan(kScans[0]);
  EXPECT_EQ(again.updates(), 0u);
  EXPECT_EQ(m.known_voxels(), after_one);
  for (const Vec3& p : kScans) m.scan(p);
  const auto& g = w->grid();
  const octomap::OcTree& t = m.tree();
  EXPECT_DOUBLE_EQ(t.getResolution(), 0.25);
  std::size_t walls = 0, walls_known = 0, free = 0, free_known = 0, wrong = 0;
  for (std::uint32_t i = 0; i < g.voxel_count(); ++i) {
    const std::uint8_t c = w->cell(i);
    const Vec3 p = g.center(i);
    const octomap::OcTreeNode* n = t.search(p.x(), p.y(), p.z());
    if (n) {
      // The tree's key for the voxel centre is the mapper's key: the node found is this voxel's.
      EXPECT_EQ(t.isNodeOccupied(n), (c & World::kSolid) != 0) << p.transpose();
      wrong += t.isNodeOccupied(n) != ((c & World::kSolid) != 0);
      EXPECT_TRUE(m.known(i));
    } else {
      EXPECT_FALSE(m.known(i));
    }
    if (c & World::kSurface) {
      ++walls;
      walls_known += n != nullptr;
    } else if (!(c & World::kSolid)) {
      ++free;
      free_known += n != nullptr;
    }
  }
  EXPECT_EQ(wrong, 0u);
  std::printf("room: walls %zu/%zu occupied, free %zu/%zu, explored %.4f\n", walls_known, walls, free_known, free,
              m.explored_fraction());
  EXPECT_GE(static_cast<double>(walls_known), 0.99 * static_cast<double>(walls));
  EXPECT_GE(static_cast<double>(free_known), 0.99 * static_cast<double>(free));
  EXPECT_GE(m.explored_fraction(), 0.99);
  // Nothing outside the room's walls is known.
  EXPECT_EQ(t.search(-0.9, 3, 1.5), nullptr);
  EXPECT_EQ(t.search(4, 3, 1.5), nullptr);  // the pillar's inside
  // A scan from a solid voxel or outside the grid does nothing.
  EXPECT_EQ(m.scan(Vec3(4, 3, 1.5)).rays, 0u);
  EXPECT_EQ(m.scan(Vec3(50, 0, 0)).rays, 0u);
}

TEST(Mapper, InnerNodesAreWhatUpdateInnerOccupancyWouldMake) {
  auto w = room();
  ASSERT_TRUE(w);
  Mapper m(*w);
  for (const Vec3& p : kScans) m.scan(p);
  octomap::OcTree& t = m.tree();
  std::vector<float> before;
  for (auto it = t.begin_tree(), end = t.end_tree(); it != end; ++it) before.push_back(it->getLogOdds());
  t.updateInnerOccupancy();
  std::size_t k = 0, diff = 0;
  for (auto it = t.begin_tree(), end = t.end_tree(); it != end; ++it, ++k) diff += it->getLogOdds() != before[k];
  EXPECT_EQ(k, before.size());
  EXPECT_EQ(diff, 0u);
}

TEST(Mapper, ChangeDetectionFeedsTheIngestLikeAWholeLoad) {
  auto w = room();
  ASSERT_TRUE(w);
  Mapper m(*w);
  PlannerMapFor live(w->map_limits());
  fi::OctomapIngest ingest(live.map.grid());
  ASSERT_EQ(ingest.check(m.tree()), "");
  EXPECT_DOUBLE_EQ(explored_fraction(*w, live.map), 0.0) << "an unscanned map knows nothing";
  for (const Vec3& p : kScans) {
    m.scan(p);
    ingest.add_changes(m.tree());
    ingest.apply_all(live.map);
    EXPECT_EQ(m.tree().numChangesDetected(), 0u);
  }
  PlannerMapFor whole(w->map_limits());
  fi::OctomapIngest loader(whole.map.grid());
  loader.add_tree(m.tree());
  loader.apply_all(whole.map);
  const auto& g = live.map.grid();
  std::size_t differ = 0;
  for (std::uint32_t i = 0; i < g.voxel_count(); ++i) differ += live.map.state(i) != whole.map.state(i);
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(live.map.stats().free_voxels, 1000u);
  EXPECT_GT(live.map.stats().occupied_voxels, 500u);
  const double f = explored_fraction(*w, live.map);
  EXPECT_GE(f, 0.99);
  EXPECT_NEAR(f, m.explored_fraction(), 1e-12);
  // A planner map at twice the resolution is read by sampling voxel centres.
  PlannerMapFor coarse(w->map_limits(0.5));
  fi::OctomapIngest coarse_ingest(coarse.map.grid());
  ASSERT_EQ(coarse_ingest.check(m.tree()), "");
  coarse_ingest.add_tree(m.tree());
  coarse_ingest.apply_all(coarse.map);
  EXPECT_GE(explored_fraction(*w, coarse.map), 0.95);
}

TEST(Mapper, ScanCostOnABuiltinWorld) {
  const World& w = tape::test::builtin("stope-narrow");
  Mapper m(w);
  const auto& path = w.l_max_info().path;
  std::vector<double> ms;
  std::size_t updates = 0;
  for (std::size_t k = 0; k + 1 < path.size(); ++k)
    for (int s = 0; s < 4; ++s) {
      const ScanStats& st = m.scan(path[k] + (path[k + 1] - path[k]) * (s / 4.0));
      ms.push_back(st.cast_ms + st.tree_ms);
      updates += st.updates();
    }
  double sum = 0;
  for (double x : ms) sum += x;
  std::printf("stope-narrow: %zu scans, %.2f ms CPU per scan, %.0f updates per scan, explored %.3f\n", ms.size(),
              sum / static_cast<double>(ms.size()), static_cast<double>(updates) / static_cast<double>(ms.size()),
              m.explored_fraction());
  EXPECT_GT(m.explored_fraction(), 0.5);
  EXPECT_EQ(m.known_voxels(), m.total().updates());
}
