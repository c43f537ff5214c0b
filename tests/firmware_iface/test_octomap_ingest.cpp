#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cstdio>
#include <fstream>
#include <memory>

#include "../planner/map_fixture.h"
#include "shared_data.h"
#include "tape/fi/octomap_ingest.h"

using namespace tape;
using namespace tape::planner;
using tape::test::MapFixture;

namespace {

MapLimits limits_for(const octomap::OcTree& t, double res) {
  double x0, y0, z0, x1, y1, z1;
  t.getMetricMin(x0, y0, z0);
  t.getMetricMax(x1, y1, z1);
  MapLimits l;
  l.volume = {Vec3(x0, y0, z0), Vec3(x1, y1, z1)};
  l.resolution = res;
  l.robot_radius = 2 * res;
  return l;
}

std::string temp_path(const char* name) { return std::string(::testing::TempDir()) + name; }

}  // namespace

TEST(OctomapIngest, WholeTreeAtTheTreesResolution) {
  std::string err;
  auto tree = fi::load_octree(tape::test::shared_path("worlds/geb079.bt"), &err);
  ASSERT_TRUE(tree) << err;
  EXPECT_NEAR(tree->getResolution(), 0.08, 1e-9) << "as worlds/README.md says";
  MapFixture f(limits_for(*tree, tree->getResolution()));
  fi::OctomapIngest ingest(f.map.grid());
  ASSERT_EQ(ingest.check(*tree), "");
  ingest.add_tree(*tree);
  ingest.apply_all(f.map);
  // Reference: leaf volumes in voxels, counted straight from the tree.
  std::uint64_t occ = 0, fre = 0;
  for (auto it = tree->begin_leafs(); it != tree->end_leafs(); ++it) {
    const auto n = static_cast<std::uint64_t>(std::llround(std::pow(it.getSize() / tree->getResolution(), 3)));
    (tree->isNodeOccupied(*it) ? occ : fre) += n;
  }
  EXPECT_EQ(f.map.stats().occupied_voxels, occ);
  EXPECT_EQ(f.map.stats().free_voxels, fre);
  EXPECT_GT(f.map.stats().xi_voxels, 0u);
  EXPECT_GT(f.map.stats().frontier_voxels, 0u);
  EXPECT_EQ(ingest.stats().outside, 0u);
}

TEST(OctomapIngest, CoarserPlannerGridClassifiesWholeCubes) {
  octomap::OcTree tree(0.1);
  // A 2 m free box with an occupied slab, built from point updates.
  for (double x = 0.05; x < 2; x += 0.1)
    for (double y = 0.05; y < 2; y += 0.1)
      for (double z = 0.05; z < 1; z += 0.1) tree.updateNode(x, y, z, x > 1.0 && x < 1.15);
  tree.updateNode(0.05, 0.05, 1.05, false);  // one known voxel above: its 0.2 m cube is partly unknown
  tree.updateInnerOccupancy();
  MapLimits l;
  l.volume = {Vec3(0, 0, 0), Vec3(2, 2, 1.2)};
  l.resolution = 0.2;
  l.robot_radius = 0.2;
  MapFixture f(l);
  fi::OctomapIngest ingest(f.map.grid());
  ASSERT_EQ(ingest.check(tree), "");
  ingest.add_tree(tree);
  ingest.apply_all(f.map);
  const auto& g = f.map.grid();
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        // Brute force over the eight 0.1 m sub-voxels.
        bool any_occ = false, all_known = true;
        for (int s = 0; s < 8; ++s) {
          const Vec3 c = g.center(x, y, z) + 0.05 * Vec3(s & 1 ? 1 : -1, s & 2 ? 1 : -1, s & 4 ? 1 : -1);
          const auto* n = tree.search(c.x(), c.y(), c.z());
          if (!n) all_known = false;
          else if (tree.isNodeOccupied(n)) any_occ = true;
        }
        const Occupancy want = any_occ ? Occupancy::kOccupied : all_known ? Occupancy::kFree : Occupancy::kUnknown;
        ASSERT_EQ(f.map.state(g.index(x, y, z)), want) << x << " " << y << " " << z;
      }
  EXPECT_NE(ingest.check(octomap::OcTree(0.15)), "");
}

TEST(OctomapIngest, LiveChangesThroughTheQueueEqualAWholeLoad) {
  octomap::OcTree tree(0.1);
  tree.enableChangeDetection(true);
  MapLimits l;
  l.volume = {Vec3(-5, -5, -2), Vec3(5, 5, 2)};
  l.resolution = 0.1;
  l.robot_radius = 0.2;
  MapFixture live(l), whole(l);
  fi::OctomapIngest ingest(live.map.grid());
  static fi::MapChangeQueue queue;
  for (int scan = 0; scan < 4; ++scan) {
    octomap::Pointcloud pc;
    for (int k = 0; k < 360; k += 2) {
      const double a = k * M_PI / 180.0;
      pc.push_back(static_cast<float>((3.0 + 0.3 * scan) * std::cos(a)), static_cast<float>(3.5 * std::sin(a)),
                   static_cast<float>(0.2 * scan - 0.3));
    }
    tree.insertPointCloud(pc, octomap::point3d(0.1f * static_cast<float>(scan), 0, 0));
    ingest.add_changes(tree);
    // The planner side drains the queue with bounded work per cycle.
    while (ingest.pump(queue) > 0 || !queue.empty_approx()) {
      VoxelChange buf[256];
      std::size_t n = 0;
      while (n < 256 && queue.try_pop(buf[n])) ++n;
      live.map.apply(buf, n, 256);
    }
  }
  fi::OctomapIngest full(whole.map.grid());
  full.add_tree(tree);
  full.apply_all(whole.map);
  EXPECT_GT(ingest.stats().changes, 1000u);
  EXPECT_EQ(live.map.stats().free_voxels, whole.map.stats().free_voxels);
  EXPECT_EQ(live.map.stats().occupied_voxels, whole.map.stats().occupied_voxels);
  std::size_t diff = 0;
  for (std::uint32_t i = 0; i < live.map.grid().voxel_count(); ++i) diff += live.map.state(i) != whole.map.state(i);
  EXPECT_EQ(diff, 0u);
}

TEST(OctomapIngest, BadFilesGiveOneLineNamingTheFile) {
  std::string err;
  EXPECT_FALSE(fi::load_octree("/nonexistent/x.bt", &err));
  EXPECT_NE(err.find("/nonexistent/x.bt: cannot open"), std::string::npos) << err;

  const std::string garbage = temp_path("garbage.bt");
  std::ofstream(garbage) << "hello\nworld\n";
  EXPECT_FALSE(fi::load_octree(garbage, &err));
  EXPECT_NE(err.find("line 1: not an OctoMap file"), std::string::npos) << err;

  const std::string badres = temp_path("badres.bt");
  std::ofstream(badres) << "# Octomap OcTree binary file\nres -1\ndata\n";
  EXPECT_FALSE(fi::load_octree(badres, &err));
  EXPECT_NE(err.find("line 2: field 'res'"), std::string::npos) << err;

  // A tree of another type (OctoMap's own CountingOcTree header does not compile as C++20, so the
  // file is written by hand; the loader refuses it from the header).
  const std::string counting = temp_path("counting.ot");
  std::ofstream(counting) << "# Octomap OcTree file\nid CountingOcTree\nsize 1\nres 0.1\ndata\n";
  EXPECT_FALSE(fi::load_octree(counting, &err));
  EXPECT_NE(err.find("field 'id': tree of type 'CountingOcTree'"), std::string::npos) << err;

  // A real tree cut short.
  std::ifstream in(tape::test::shared_path("worlds/geb079.bt"), std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string cut = temp_path("cut.bt");
  std::ofstream(cut, std::ios::binary) << all.substr(0, all.size() / 3);
  EXPECT_FALSE(fi::load_octree(cut, &err));
  EXPECT_NE(err.find(cut + ": the tree data is truncated or malformed"), std::string::npos) << err;

  // A crafted body: every child an inner node, nesting past OctoMap's 16 levels (its reader would
  // recurse until the stack overflows).
  const std::string deep = temp_path("deep.bt");
  std::ofstream(deep, std::ios::binary) << "# Octomap OcTree binary file\nid OcTree\nsize 99\nres 0.1\ndata\n"
                                        << std::string(64, '\xff');
  EXPECT_FALSE(fi::load_octree(deep, &err));
  EXPECT_NE(err.find("truncated or malformed"), std::string::npos) << err;
  // Trailing garbage after a valid body.
  const std::string trailing = temp_path("trailing.bt");
  std::ofstream(trailing, std::ios::binary) << all << "junk";
  EXPECT_FALSE(fi::load_octree(trailing, &err));
  // The size field must match the body.
  std::string wrong_size = all;
  const auto at = wrong_size.find("\nsize ");
  ASSERT_NE(at, std::string::npos);
  wrong_size.insert(at + 6, "1");
  const std::string ws = temp_path("wrong_size.bt");
  std::ofstream(ws, std::ios::binary) << wrong_size;
  EXPECT_FALSE(fi::load_octree(ws, &err));
  EXPECT_NE(err.find("field 'size'"), std::string::npos) << err;

  octomap::OcTree ok(0.1);
  ok.updateNode(0.05, 0.05, 0.05, true);
  const std::string ot = temp_path("good.ot");
  ASSERT_TRUE(ok.write(ot));
  auto t = fi::load_octree(ot, &err);
  ASSERT_TRUE(t) << err;
  EXPECT_EQ(t->getNumLeafNodes(), 1u);
}
