// LiDAR and OctoMap mapping: the cast passing over bricks known and free is the voxel walk, and
// the voxel walk crosses what the ray crosses; a box room scanned is mapped right, and the mapper
// with its brick counts marks what a voxel walk marks; the change-detected ingest gives the same
// planner map as a whole-tree load; the explored fraction; the tree's inner nodes.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "sim/grid_dda.h"
#include "sim/lidar.h"
#include "sim/mapper.h"
#include "sim/world.h"
#include "sim_fixture.h"
#include "tape/fi/octomap_ingest.h"
#include "tape/rt/prng.h"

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

namespace {
// A 75 × 70 × 66 grid (not whole bricks or super bricks: those on the far edges are partly
// outside), its outer layer solid, random solid boxes inside, and every free voxel "known" (bit 2)
// but in a few random boxes and a scatter of single voxels: many bricks and some super bricks are
// known and free, as in a mission's explored space.
struct CastGrid {
  planner::GridGeometry g;
  std::vector<unsigned char> cells;
  std::vector<std::uint8_t> count, super_count;
  dda::Bricks bricks;
  std::size_t clear_bricks = 0, clear_supers = 0;
  explicit CastGrid(unsigned seed) {
    g.origin = Vec3(-1.0, 2.0, 0.5);
    g.resolution = 0.25;
    g.nx = 75, g.ny = 70, g.nz = 66;
    cells.assign(g.voxel_count(), 2);
    rt::Rng rng(seed);
    auto box = [&](unsigned char value, int max_edge) {
      const int x0 = static_cast<int>(rng.uniform(0, g.nx)), y0 = static_cast<int>(rng.uniform(0, g.ny)),
                z0 = static_cast<int>(rng.uniform(0, g.nz));
      const int e = 1 + static_cast<int>(rng.uniform(0, max_edge));
      for (int z = z0; z < std::min(g.nz, z0 + e); ++z)
        for (int y = y0; y < std::min(g.ny, y0 + e); ++y)
          for (int x = x0; x < std::min(g.nx, x0 + e); ++x) cells[g.index(x, y, z)] = value;
    };
    for (int b = 0; b < 10; ++b) box(0, 8);  // unknown
    for (int b = 0; b < 20; ++b) box(1, 6);  // solid
    for (int i = 0; i < 40; ++i)
      cells[g.index(static_cast<int>(rng.uniform(0, g.nx)), static_cast<int>(rng.uniform(0, g.ny)),
                    static_cast<int>(rng.uniform(0, g.nz)))] &= 1;
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x)
          if (x == 0 || y == 0 || z == 0 || x == g.nx - 1 || y == g.ny - 1 || z == g.nz - 1) cells[g.index(x, y, z)] = 1;
    bricks.nx = dda::Bricks::over(g.nx), bricks.ny = dda::Bricks::over(g.ny), bricks.nz = dda::Bricks::over(g.nz);
    bricks.snx = dda::Bricks::over(bricks.nx), bricks.sny = dda::Bricks::over(bricks.ny),
    bricks.snz = dda::Bricks::over(bricks.nz);
    count.assign(static_cast<std::size_t>(bricks.nx) * bricks.ny * bricks.nz, 64);
    super_count.assign(static_cast<std::size_t>(bricks.snx) * bricks.sny * bricks.snz, 64);
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x)
          if (cells[g.index(x, y, z)] == 2 && --count[bricks.brick_of(x, y, z)] == 0) {
            --super_count[bricks.super_of(x >> 2, y >> 2, z >> 2)];
            ++clear_bricks;
          }
    for (std::uint8_t c : super_count) clear_supers += c == 0;
    bricks.count = count.data();
    bricks.super_count = super_count.data();
  }
};
}  // namespace

// The cast's brick skipping is exact: passing over the bricks that are known and free gives the
// visits (in order) and the voxel count of the voxel-by-voxel walk, on rays of every kind (random,
// along axes and diagonals, which tie, from voxel faces and corners, and ending in open space).
TEST(Lidar, CastOverBricksIsTheVoxelWalk) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const CastGrid w(seed);
    ASSERT_GT(w.clear_bricks, static_cast<std::size_t>(w.bricks.nx * w.bricks.ny * w.bricks.nz) / 3) << seed;
    ASSERT_GE(w.clear_supers, 4u) << seed;
    rt::Rng rng(100 + seed);
    std::vector<Vec3> dirs;
    for (int i = 0; i < 3; ++i)
      for (double s : {1.0, -1.0}) {
        Vec3 a = Vec3::Zero();
        a[i] = s;
        dirs.push_back(a);
        for (int j = 0; j < 3; ++j)
          if (j != i) dirs.push_back((a + Vec3::Unit(j)).normalized()), dirs.push_back((a - Vec3::Unit(j)).normalized());
      }
    for (double sx : {1.0, -1.0})
      for (double sy : {1.0, -1.0})
        for (double sz : {1.0, -1.0}) dirs.push_back(Vec3(sx, sy, sz).normalized());
    for (int i = 0; i < 400; ++i) {
      const Vec3 u(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
      if (u.norm() > 0.1) dirs.push_back(u.normalized());
    }
    std::size_t rays = 0, long_rays = 0, visits = 0;
    for (int o = 0; o < 60; ++o) {
      int x, y, z;
      do {
        x = static_cast<int>(rng.uniform(1, w.g.nx - 1)), y = static_cast<int>(rng.uniform(1, w.g.ny - 1)),
        z = static_cast<int>(rng.uniform(1, w.g.nz - 1));
      } while (w.cells[w.g.index(x, y, z)] & 1);
      // Every fourth origin on a voxel corner, the others inside.
      const Vec3 f = o % 4 == 0 ? Vec3::Zero() : Vec3(rng.uniform01(), rng.uniform01(), rng.uniform01());
      const Vec3 origin = w.g.origin + (Vec3(x, y, z) + f) * w.g.resolution;
      for (double range : {20.0, 2.1}) {
        for (const Vec3& u : dirs) {
          std::vector<long> plain, skipped;
          const std::size_t n_plain = dda::cast(
              w.g, w.cells.data(), 1, origin, u, range, [&](long i, bool) { plain.push_back(i); }, 2);
          const std::size_t n_skip = dda::cast(
              w.g, w.cells.data(), 1, origin, u, range, [&](long i, bool) { skipped.push_back(i); }, 2, &w.bricks);
          ASSERT_EQ(n_plain, n_skip) << seed << " " << origin.transpose() << " / " << u.transpose();
          ASSERT_EQ(plain, skipped) << seed << " " << origin.transpose() << " / " << u.transpose();
          ++rays;
          long_rays += n_plain > 24;
          visits += plain.size();
        }
      }
    }
    EXPECT_GT(long_rays, rays / 6);
    EXPECT_GT(visits, 0u);
  }
}

// A ray the bricks call quiet visits nothing: the voxel walk over the same grid, with the walls
// known but in a few boxes, has no visit; and the jump over the clear cube around the origin
// agrees with the brick-by-brick answer (it may only miss a ray that stops in an all-solid brick
// inside the cube).
TEST(Lidar, AQuietRayVisitsNothing) {
  std::size_t rays = 0, quiet = 0, quiet_jumped = 0, cubes = 0;
  for (unsigned seed = 1; seed <= 4; ++seed) {
    CastGrid w(seed);
    rt::Rng rng(200 + seed);
    std::vector<unsigned char> cells = w.cells;
    for (unsigned char& c : cells)
      if (c == 1) c = 3;  // walls known…
    for (int b = 0; b < 6; ++b) {  // … but in a few boxes
      const int x0 = static_cast<int>(rng.uniform(0, w.g.nx)), y0 = static_cast<int>(rng.uniform(0, w.g.ny)),
                z0 = static_cast<int>(rng.uniform(0, w.g.nz));
      for (int z = z0; z < std::min(w.g.nz, z0 + 6); ++z)
        for (int y = y0; y < std::min(w.g.ny, y0 + 6); ++y)
          for (int x = x0; x < std::min(w.g.nx, x0 + 6); ++x) cells[w.g.index(x, y, z)] &= 1;
    }
    std::vector<std::uint8_t> unknown(static_cast<std::size_t>(w.bricks.nx) * w.bricks.ny * w.bricks.nz, 0),
        open(unknown.size(), 0);
    auto free_at = [&](int x, int y, int z) { return w.g.in_bounds(x, y, z) && !(cells[w.g.index(x, y, z)] & 1); };
    for (int z = 0; z < w.g.nz; ++z)
      for (int y = 0; y < w.g.ny; ++y)
        for (int x = 0; x < w.g.nx; ++x) {
          const unsigned char c = cells[w.g.index(x, y, z)];
          open[w.bricks.brick_of(x, y, z)] += !(c & 1);
          const bool wall = (c & 1) && (free_at(x - 1, y, z) || free_at(x + 1, y, z) || free_at(x, y - 1, z) ||
                                        free_at(x, y + 1, z) || free_at(x, y, z - 1) || free_at(x, y, z + 1));
          if ((!(c & 1) || wall) && !(c & 2)) ++unknown[w.bricks.brick_of(x, y, z)];
        }
    for (std::size_t b = 0; b < unknown.size(); ++b)
      if (open[b] == 0) unknown[b] |= dda::Caster::kAllSolid;
    for (int o = 0; o < 80; ++o) {
      int x, y, z;
      do {
        x = static_cast<int>(rng.uniform(1, w.g.nx - 1)), y = static_cast<int>(rng.uniform(1, w.g.ny - 1)),
        z = static_cast<int>(rng.uniform(1, w.g.nz - 1));
      } while (cells[w.g.index(x, y, z)] & 1);
      const Vec3 f = o % 4 == 0 ? Vec3::Zero() : Vec3(rng.uniform01(), rng.uniform01(), rng.uniform01());
      const Vec3 origin = w.g.origin + (Vec3(x, y, z) + f) * w.g.resolution;
      for (double range : {20.0, 3.1}) {
        const dda::Caster caster(w.g, cells.data(), 1, origin, range, 2, &w.bricks);
        const int radius = caster.clear_radius(unknown.data(), 8);
        cubes += radius > 0;
        for (int r = 0; r < 200; ++r) {
          Vec3 u(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
          if (r < 6) u = Vec3::Unit(r / 2) * (r % 2 ? -1.0 : 1.0);  // along the axes: ties, and zero components
          if (u.norm() < 0.1) continue;
          u.normalize();
          std::size_t visits = 0;
          dda::cast(w.g, cells.data(), 1, origin, u, range, [&](long, bool) { ++visits; }, 2);
          const bool q0 = caster.quiet(u, unknown.data(), 0);
          const bool q = radius > 0 ? caster.quiet(u, unknown.data(), radius) : q0;
          ASSERT_TRUE(!q0 || visits == 0) << seed << " " << origin.transpose() << " / " << u.transpose();
          ASSERT_TRUE(!q || q0) << seed << " " << origin.transpose() << " / " << u.transpose() << " r " << radius;
          ++rays;
          quiet += q0;
          quiet_jumped += q && radius > 0;
        }
      }
    }
  }
  std::printf("%zu rays: %zu quiet, %zu of them over a clear cube (%zu origins with one)\n", rays, quiet, quiet_jumped,
              cubes);
  EXPECT_GT(quiet, rays / 10);
  EXPECT_GT(quiet_jumped, quiet / 10);
}

// The voxel walk itself: face neighbours in turn, each voxel crossed by the ray, until the first
// solid voxel or the range.
TEST(Lidar, CastWalksTheVoxelsTheRayCrosses) {
  const CastGrid w(7);
  rt::Rng rng(7);
  const double res = w.g.resolution;
  for (int r = 0; r < 2000; ++r) {
    const Vec3 origin = w.g.origin + Vec3(rng.uniform(1, w.g.nx - 1), rng.uniform(1, w.g.ny - 1),
                                          rng.uniform(1, w.g.nz - 1)) * res;
    int ox, oy, oz;
    w.g.voxel_of(origin, &ox, &oy, &oz);
    if (w.cells[w.g.index(ox, oy, oz)] & 1) continue;
    Vec3 u(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    if (u.norm() < 0.1) continue;
    u.normalize();
    std::vector<long> seen;
    bool last_solid = false;
    const std::size_t n = dda::cast(w.g, w.cells.data(), 1, origin, u, 6.0, [&](long i, bool solid) {
      seen.push_back(i);
      last_solid = solid;
    });
    ASSERT_EQ(n, seen.size());
    ASSERT_EQ(seen.front(), static_cast<long>(w.g.index(ox, oy, oz)));
    for (std::size_t i = 0; i < seen.size(); ++i) {
      int x, y, z;
      w.g.coords(static_cast<std::uint32_t>(seen[i]), &x, &y, &z);
      // The ray passes within half a diagonal of the voxel's centre, ahead of the origin, in range.
      const Vec3 c = w.g.center(x, y, z) - origin;
      const double along = c.dot(u);
      ASSERT_LE((c - along * u).norm(), 0.5 * std::sqrt(3.0) * res + 1e-9);
      ASSERT_LE(along, 6.0 + res);
      ASSERT_EQ((w.cells[seen[i]] & 1) != 0, i + 1 == seen.size() && last_solid);
      if (i == 0) continue;
      int px, py, pz;
      w.g.coords(static_cast<std::uint32_t>(seen[i - 1]), &px, &py, &pz);
      ASSERT_EQ(std::abs(x - px) + std::abs(y - py) + std::abs(z - pz), 1);
    }
    if (!last_solid) {  // ended by the range: the last voxel is where the ray is at 6 m, or just before
      int x, y, z;
      w.g.coords(static_cast<std::uint32_t>(seen.back()), &x, &y, &z);
      EXPECT_LE((w.g.center(x, y, z) - (origin + 6.0 * u)).norm(), std::sqrt(3.0) * res + 1e-9);
    }
  }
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

// The mapper's brick counts let its rays pass over explored space, or not be cast at all: the
// voxels it knows after a few scans (turned, as in a mission) are those a voxel-by-voxel cast marks.
TEST(Mapper, PassingOverKnownBricksMapsWhatTheVoxelWalkMaps) {
  // The room with a plate one voxel thick, seen from both sides: a brick holding part of it is all
  // known, and must not be passed over.
  auto w = tape::test::box_world(Vec3(8, 6, 3), 0.25, Vec3(1.5, 1.5, 1.5),
                                 {{Vec3(3.5, 2.5, 0), Vec3(4.5, 3.5, 3)}, {Vec3(5.5, 0, 0.5), Vec3(5.75, 3.5, 2.5)}});
  ASSERT_TRUE(w);
  Mapper m(*w);
  const auto& g = w->grid();
  std::vector<unsigned char> ref(g.voxel_count());
  for (std::uint32_t i = 0; i < g.voxel_count(); ++i) ref[i] = w->cell(i) & World::kSolid;
  for (int turn = 0; turn < 3; ++turn)
    for (const Vec3& p : kScans) {
      const Eigen::Matrix3d att = Eigen::AngleAxisd(0.37 * turn, Vec3(0.2, 0.3, 1).normalized()).toRotationMatrix();
      m.scan(p, att);
      for (const Vec3& d : m.lidar().directions())
        dda::cast(g, ref.data(), World::kSolid, p, att * d, m.lidar().config().range,
                  [&](long i, bool) { ref[i] |= 2; }, 2);
    }
  std::size_t known = 0;
  for (std::uint32_t i = 0; i < g.voxel_count(); ++i) {
    ASSERT_EQ(m.known(i), (ref[i] & 2) != 0) << g.center(i).transpose();
    known += m.known(i);
  }
  EXPECT_EQ(known, m.known_voxels());
  EXPECT_GT(m.total().voxels_visited, 10 * known);  // the rays crossed known space many times
  EXPECT_GT(m.total().quiet_rays, m.total().rays / 4);  // and many were not walked at all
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
