#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <limits>
#include <string>
#include <utility>

#include "random_world.h"
#include "sim/grid_dda.h"
#include "sim/world.h"
#include "sim_fixture.h"
#include "tape/planner/grid_walk.h"
#include "tape/rt/prng.h"

using namespace tape;
using namespace tape::hil;
using tape::test::builtin;

namespace {

const char* kModest[] = {"stope-incline", "stope-narrow", "hall-cluttered"};

std::size_t count_if_cells(const World& w, std::uint8_t mask, std::uint8_t value) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < w.grid().voxel_count(); ++i) n += (w.cell(static_cast<std::uint32_t>(i)) & mask) == value;
  return n;
}

}  // namespace

TEST(World, BuiltinNamesAndDescriptions) {
  const auto names = builtin_world_names();
  ASSERT_EQ(names.size(), 5u);
  for (const auto& n : names) EXPECT_FALSE(builtin_world_description(n).empty()) << n;
  // The study's default: the paper's four environments, without the HIL rig's room.
  const std::vector<std::string> paper = {"stope-incline", "stope-narrow", "stope-large", "hall-cluttered"};
  EXPECT_EQ(paper_world_names(), paper);
}

TEST(World, SameSeedSameGridOtherSeedOtherDetails) {
  for (const char* name : {"stope-narrow"}) {  // all four: test_hil_world_large
    WorldOptions o;
    std::string err;
    auto a = make_builtin_world(name, o, &err);
    auto b = make_builtin_world(name, o, &err);
    o.seed = 2;
    auto c = make_builtin_world(name, o, &err);
    ASSERT_TRUE(a && b && c) << err;
    EXPECT_EQ(a->hash(), b->hash()) << name;
    EXPECT_NE(a->hash(), c->hash()) << name;
    // The character stays: similar free volume (within 25 %), same grid.
    EXPECT_EQ(a->grid().voxel_count(), c->grid().voxel_count());
    EXPECT_NEAR(static_cast<double>(c->free_voxels()) / static_cast<double>(a->free_voxels()), 1.0, 0.25) << name;
  }
  EXPECT_EQ(builtin("stope-incline").hash(), builtin("stope-incline").hash());
}

TEST(World, HomeIsFreeConnectedAndInXi) {
  for (const char* name : kModest) {
    const World& w = builtin(name);
    EXPECT_FALSE(w.solid_at(w.home())) << name;
    EXPECT_TRUE(w.in_xi_at(w.home())) << name;
    EXPECT_TRUE(w.notes().empty()) << name;
    EXPECT_GT(w.free_voxels(), 100'000u) << name;
    EXPECT_GT(w.xi_voxels(), w.free_voxels() / 2) << name;
    // Every free voxel is connected to home: the flood found them all (a second count agrees).
    EXPECT_EQ(count_if_cells(w, World::kSolid, 0), w.free_voxels()) << name;
    EXPECT_EQ(count_if_cells(w, World::kXi, World::kXi), w.xi_voxels()) << name;
    // The grid's outer layer is closed.
    const auto& g = w.grid();
    EXPECT_TRUE(w.solid(0, g.ny / 2, g.nz / 2) && w.solid(g.nx - 1, g.ny / 2, g.nz / 2));
    EXPECT_TRUE(w.solid(-1, 0, 0));
  }
}

TEST(World, VolumeHoldsTheCavityAndTheTunnelLeavesIt) {
  for (const char* name : kModest) {
    const World& w = builtin(name);
    const auto& g = w.grid();
    const Aabb& v = w.volume();
    ASSERT_TRUE(v.valid());
    ASSERT_TRUE(w.entrance().enabled) << name;
    EXPECT_TRUE(v.contains(w.home())) << name;
    EXPECT_FALSE(w.entrance().behind(w.home())) << name;
    std::size_t outside_front = 0, tunnel_out = 0, tunnel_in_v_behind = 0;
    for (std::uint32_t i = 0; i < g.voxel_count(); ++i) {
      if (w.cell(i) & World::kSolid) continue;
      const Vec3 c = g.center(i);
      if (!w.entrance().behind(c) && !v.contains(c)) ++outside_front;
      if (c.x() < v.lo.x()) ++tunnel_out;
      if (v.contains(c) && w.entrance().behind(c)) ++tunnel_in_v_behind;
    }
    EXPECT_EQ(outside_front, 0u) << name << ": a free voxel in front of the entrance is outside V";
    EXPECT_GT(tunnel_out, 1000u) << name << ": the tunnel continues out of V";
    EXPECT_GT(tunnel_in_v_behind, 1000u) << name << ": V holds some tunnel behind the entrance (the frustum's job)";
    // V's corners are voxel corners of the grid.
    for (int k = 0; k < 3; ++k) {
      const double q = (v.lo[k] - g.origin[k]) / g.resolution;
      EXPECT_NEAR(q, std::round(q), 1e-9);
    }
  }
}

TEST(World, PocketsBehindNarrowPassagesAreReachable) {
  for (const char* name : kModest) {
    const World& w = builtin(name);
    int pockets = 0;
    for (const auto& [what, p] : w.landmarks()) {
      if (what != "pocket") continue;
      ++pockets;
      EXPECT_TRUE(w.in_xi_at(p)) << name << ": pocket at " << p.transpose() << " is not in home's Ξ";
    }
    EXPECT_GE(pockets, 1) << name;
  }
}

TEST(World, LMaxIsAtLeastTheFarthestStraightDistance) {
  for (const char* name : kModest) {
    const World& w = builtin(name);
    const auto& g = w.grid();
    double straight = 0;
    for (std::uint32_t i = 0; i < g.voxel_count(); ++i)
      if (w.cell(i) & World::kXi) straight = std::max(straight, (g.center(i) - w.home()).norm());
    const auto& lm = w.l_max_info();
    std::printf("%s: L_MAX %.2f m (grid %.2f), farthest straight distance over Xi %.2f m, %.3f s\n", name, w.l_max(),
                lm.grid_max, straight, w.timings().l_max);
    EXPECT_TRUE(std::isfinite(w.l_max()));
    EXPECT_GE(w.l_max(), 0.98 * straight) << name;  // a geodesic is never shorter (grid slack: 2 %)
    EXPECT_LE(w.l_max(), 1.6 * straight) << name;
    EXPECT_LE(w.l_max(), lm.grid_max + 1e-9);
    // The reported path is a path in Ξ from home to the farthest point, as long as L_MAX.
    ASSERT_GE(lm.path.size(), 2u);
    double len = 0;
    for (std::size_t k = 1; k < lm.path.size(); ++k) len += (lm.path[k] - lm.path[k - 1]).norm();
    EXPECT_NEAR(len, w.l_max(), 1e-6 * len + 1e-9);
    EXPECT_NEAR((lm.path.front() - w.home()).norm(), 0.0, 1e-9);
    for (const Vec3& p : lm.path) EXPECT_TRUE(w.in_xi_at(p)) << name;
  }
}

TEST(World, ObservableVolumeIsFreeInVInFrontAndMostlyAll) {
  for (const char* name : kModest) {
    const World& w = builtin(name);
    const auto& g = w.grid();
    std::size_t xi_front = 0, front = 0;
    for (std::uint32_t i = 0; i < g.voxel_count(); ++i) {
      if (w.cell(i) & World::kSolid) continue;
      const Vec3 c = g.center(i);
      if (!w.volume().contains(c) || w.entrance().behind(c)) continue;
      ++front;
      xi_front += (w.cell(i) & World::kXi) != 0;
    }
    for (std::uint32_t i : w.observable()) {
      ASSERT_FALSE(w.cell(i) & World::kSolid);
      ASSERT_TRUE(w.cell(i) & World::kObservable);
      ASSERT_FALSE(w.entrance().behind(g.center(i)));
      ASSERT_TRUE(w.volume().contains(g.center(i)));
    }
    EXPECT_EQ(w.observable().size() + w.residual_voxels(), front) << name;
    EXPECT_GE(w.observable().size(), xi_front);
    // Only the cracks' bent ends are hidden: V_res is small.
    EXPECT_LT(static_cast<double>(w.residual_voxels()), 0.005 * static_cast<double>(front)) << name;
    std::printf("%s: observable %zu voxels, residual %zu, %.3f s\n", name, w.observable().size(), w.residual_voxels(),
                w.timings().observable);
  }
  // The stopes have cracks too narrow to enter whose bent ends cannot be seen.
  EXPECT_GT(builtin("stope-incline").residual_voxels(), 20u);
  EXPECT_GT(builtin("stope-narrow").residual_voxels(), 20u);
}

TEST(World, CollisionViewsOfTheTruth) {
  // A 10 × 8 × 4 room with a pillar in the middle.
  auto w = tape::test::box_world(Vec3(10, 8, 4), 0.25, Vec3(2, 4, 2), {{Vec3(4.5, 3.5, 0), Vec3(5.5, 4.5, 4)}});
  ASSERT_TRUE(w);
  const auto& t = w->truth();
  const auto& xi = w->xi();
  EXPECT_TRUE(t.point_free(Vec3(2, 2, 2)));
  EXPECT_FALSE(t.point_free(Vec3(5, 4, 2)));   // the pillar
  EXPECT_FALSE(t.point_free(Vec3(-0.5, 4, 2))); // the wall
  EXPECT_TRUE(t.segment_free(Vec3(1, 1, 1), Vec3(9, 1, 3)));
  EXPECT_FALSE(t.segment_free(Vec3(2, 4, 2), Vec3(8, 4, 2)));
  Vec3 free_end, blocked;
  ASSERT_TRUE(t.first_blocked(Vec3(2, 4, 2), Vec3(8, 4, 2), &free_end, &blocked));
  EXPECT_NEAR(free_end.x(), 4.5, 0.01);
  EXPECT_FALSE(t.point_free(blocked));
  EXPECT_FALSE(t.first_blocked(Vec3(1, 1, 1), Vec3(9, 1, 3), nullptr, nullptr));
  EXPECT_FALSE(t.triangle_free(Vec3(2, 4, 2), Vec3(8, 2, 2), Vec3(8, 6, 2)));  // sweeps over the pillar
  EXPECT_TRUE(t.triangle_free(Vec3(2, 1, 2), Vec3(8, 1, 2), Vec3(8, 3, 2)));
  // Ξ: 0.5 m from the walls and the pillar.
  EXPECT_TRUE(xi.point_free(Vec3(2, 2, 2)));
  EXPECT_FALSE(xi.point_free(Vec3(0.2, 2, 2)));
  EXPECT_FALSE(xi.point_free(Vec3(4.2, 4, 2)));
  EXPECT_TRUE(t.point_free(Vec3(4.2, 4, 2)));
  EXPECT_DOUBLE_EQ(t.resolution(), 0.25);
  EXPECT_TRUE(t.bounds().contains(Vec3(5, 4, 2)));
  // Ξ is the free space eroded by the planner's ball of radius r = 2 voxels.
  const auto& g = w->grid();
  std::size_t mismatches = 0;
  for (int z = 2; z < g.nz - 2; ++z)
    for (int y = 2; y < g.ny - 2; ++y)
      for (int x = 2; x < g.nx - 2; ++x) {
        if (w->solid(x, y, z)) continue;
        bool ball_free = true;
        for (int dz = -2; dz <= 2; ++dz)
          for (int dy = -2; dy <= 2; ++dy)
            for (int dx = -2; dx <= 2; ++dx)
              if (dx * dx + dy * dy + dz * dz <= 4 && w->solid(x + dx, y + dy, z + dz)) ball_free = false;
        const bool in_xi = (w->cell(g.index(x, y, z)) & World::kXi) != 0;
        mismatches += in_xi != ball_free;
      }
  EXPECT_EQ(mismatches, 0u);
  // L_MAX in the open room: to the far corner, around nothing.
  const double corner = (Vec3(9.5, 7.5, 3.5) - Vec3(2, 4, 2)).norm();
  EXPECT_NEAR(w->l_max(), corner, 0.05 * corner);
}

TEST(World, MapLimitsAreV) {
  const World& w = builtin("stope-narrow");
  const planner::MapLimits l = w.map_limits();
  EXPECT_TRUE(planner::check_limits(l).ok) << planner::check_limits(l).message;
  EXPECT_EQ(l.volume.lo, w.volume().lo);
  EXPECT_DOUBLE_EQ(l.resolution, 0.25);
  EXPECT_DOUBLE_EQ(l.robot_radius, 0.5);
  EXPECT_DOUBLE_EQ(w.map_limits(0.5).resolution, 0.5);
}

// Resolution 0 is the world's own: stope-large, 100 m across, is built at 0.5 m; the others at
// 0.25 m; a tree at its own (known once read), a mesh at 0.25 m.
TEST(World, ResolutionZeroIsTheWorldsOwn) {
  EXPECT_DOUBLE_EQ(default_resolution("stope-large"), 0.5);
  for (const char* n : {"stope-incline", "stope-narrow", "hall-cluttered", "room-small"})
    EXPECT_DOUBLE_EQ(default_resolution(n), 0.25) << n;
  EXPECT_DOUBLE_EQ(default_resolution("tank.STL"), 0.25);
  EXPECT_DOUBLE_EQ(default_resolution("floor.bt"), 0.0);
  EXPECT_DOUBLE_EQ(default_resolution("no-such-world"), 0.0);
  WorldOptions o;
  o.resolution = 0;
  std::string err;
  auto w = make_world("stope-narrow", o, &err);
  ASSERT_TRUE(w) << err;
  EXPECT_DOUBLE_EQ(w->grid().resolution, 0.25);
}

TEST(World, BadInputsGiveOneLineErrors) {
  auto expect_error = [](const std::string& name, const WorldOptions& o, const std::string& needle) {
    std::string err;
    auto w = make_world(name, o, &err);
    EXPECT_FALSE(w) << name;
    EXPECT_NE(err.find(needle), std::string::npos) << "error for " << name << ": " << err;
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  };
  WorldOptions o;
  expect_error("stope-wide", o, "unknown world 'stope-wide'");
  expect_error("stope-wide", o, "stope-incline");
  o.resolution = -1;
  expect_error("stope-narrow", o, "field 'resolution'");
  o.resolution = std::numeric_limits<double>::quiet_NaN();
  expect_error("stope-narrow", o, "field 'resolution'");
  o.resolution = 0.02;  // 2600 x 1300 x 1250 voxels
  expect_error("stope-narrow", o, "max_voxels");
  o = WorldOptions{};
  o.max_voxels = 1000;
  expect_error("hall-cluttered", o, "max_voxels");
  o = WorldOptions{};
  o.robot_radius = -0.1;
  expect_error("stope-narrow", o, "robot_radius");
  o.robot_radius = 5.0;
  expect_error("stope-narrow", o, "robot_radius");
  o = WorldOptions{};
  o.sensor_range = 0;
  expect_error("stope-narrow", o, "sensor_range");
  o = WorldOptions{};
  o.home = Vec3(0, 0, -0.5);  // under the tunnel floor
  expect_error("stope-narrow", o, "not in free space");
  o.home = Vec3(500, 0, 0);
  expect_error("stope-narrow", o, "outside the world's grid");
  o.home = Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0);
  expect_error("stope-narrow", o, "outside the world's grid");
  // A degenerate builder box.
  WorldBuilder b("flat", {Vec3(0, 0, 0), Vec3(10, 10, 0)}, WorldOptions{});
  EXPECT_FALSE(b.ok());
  EXPECT_NE(b.error().find("degenerate"), std::string::npos) << b.error();
  std::string err;
  EXPECT_FALSE(b.build(Vec3(1, 1, 0), std::nullopt, Entrance{}, 0, &err));
  EXPECT_EQ(err, b.error());
  // Home with no collision-free space around it: a 0.6 m slot.
  WorldOptions so;
  WorldBuilder slot("slot", {Vec3(-1, -1, -1), Vec3(5, 1.6, 3)}, so);
  slot.carve(Shape::box({Vec3(0, 0, 0), Vec3(4, 0.6, 2)}));
  EXPECT_FALSE(slot.build(Vec3(2, 0.3, 1), std::nullopt, Entrance{}, -std::numeric_limits<double>::infinity(), &err));
  EXPECT_NE(err.find("no collision-free configuration"), std::string::npos) << err;
}

TEST(World, HomeNearAWallStartsGeodesicsFromXi) {
  auto w = tape::test::box_world(Vec3(10, 8, 4), 0.25, Vec3(0.2, 4, 2));
  ASSERT_TRUE(w);
  ASSERT_EQ(w->notes().size(), 1u);
  EXPECT_NE(w->notes()[0].find("from the collision-free space"), std::string::npos);
  EXPECT_GT(w->l_max(), 9.0);
}

// The truth's segment test on the linear index (dda::segment_matches) answers as the checked walk
// it replaces, on segments between random points of a world with holes, with ends inside, on the
// grid's outer layer and outside it; and the walks' power-of-two scaling is the division's double.
// (Random segments almost never meet an exact tie between two crossings: that the tie rules agree
// to the bit is checked by flying the same missions with both, hil/STUDY_LOG.md stop 24.)
TEST(World, FastSegmentTestAnswersAsTheCheckedWalk) {
  const World& w = builtin("stope-narrow");
  const auto& g = w.grid();
  auto checked = [&](std::uint8_t mask, std::uint8_t value, const Vec3& a, const Vec3& b) {
    return dda::walk(g, a, b, [&](int x, int y, int z, double, double) {
      return g.in_bounds(x, y, z) && (w.cell(g.index(x, y, z)) & mask) == value;
    });
  };
  rt::Rng rng(7, 3);
  const planner::Aabb box = g.bounds();
  const Vec3 pad = Vec3::Constant(2 * g.resolution);
  int free_hits = 0, blocked_hits = 0, outside = 0;
  for (int k = 0; k < 20000; ++k) {
    auto point = [&] {
      Vec3 p;
      for (int a = 0; a < 3; ++a) p[a] = rng.uniform(box.lo[a] - pad[a], box.hi[a] + pad[a]);
      return p;
    };
    const Vec3 a = point();
    // Short segments too, so that free ones are common.
    const Vec3 b = k % 2 ? point() : Vec3(a + test::uniform_in(rng, Vec3::Constant(-3), Vec3::Constant(3)));
    outside += !box.contains(a) || !box.contains(b);
    for (const auto& [mask, value] : {std::pair<std::uint8_t, std::uint8_t>{World::kSolid, 0}, {World::kXi, World::kXi}}) {
      const bool fast = dda::segment_matches(g, w.cells(), mask, value, a, b);
      ASSERT_EQ(fast, checked(mask, value, a, b)) << k << " mask " << int(mask);
      (fast ? free_hits : blocked_hits) += 1;
    }
  }
  EXPECT_GT(free_hits, 500);
  EXPECT_GT(blocked_hits, 1000);
  EXPECT_GT(outside, 100);
  // x · (1 / 2^k) is x / 2^k; a cell that is not a power of two is divided.
  for (double cell : {0.25, 2.0, 0.125, 0.3}) {
    for (int k = 0; k < 1000; ++k) {
      const Vec3 x = test::uniform_in(rng, Vec3(-500, -1, -1e-3), Vec3(500, 1, 1e-3));
      const Vec3 q = planner::grid_walk::in_cells(x, cell), r = x / cell;
      ASSERT_TRUE(q.x() == r.x() && q.y() == r.y() && q.z() == r.z()) << cell;
    }
  }
}

// The worlds are the same on every architecture the tests run on (x86-64 here, aarch64 under
// qemu in CI), so a mission on a built-in world flies the same there. These hashes were taken on
// x86-64, where the worlds were calibrated; aarch64 built other worlds until every random draw
// of the generators had its own statement (C++ leaves the order of evaluation of a call's
// arguments to the compiler, and GCC's differs between the two). A generator change that moves
// a draw changes them too: then every figure flown in the worlds changes, and these with it.
TEST(World, BuiltinWorldsAreTheSameOnEveryArchitecture) {
  struct Golden {
    const char* name;
    std::uint64_t seed;
    std::uint64_t hash;
  };
  const Golden golden[] = {
      {"stope-incline", 1, 0x9dc2da38f502603dull},  {"stope-incline", 2, 0xac02f47fe5c4250bull},
      {"stope-narrow", 1, 0x76109ef3b8360950ull},   {"stope-narrow", 2, 0x3ee9b23cbabd3f67ull},
      {"stope-large", 1, 0x3b7bcb769bb59fd2ull},    {"hall-cluttered", 1, 0x34e863c9c5946e15ull},
      {"hall-cluttered", 2, 0xdde4fb1abc8ce81full}, {"room-small", 1, 0xf0be16ed57726c67ull},
      {"room-small", 2, 0x61f43959010098eeull},
  };
  for (const Golden& g : golden) {
    WorldOptions o;
    o.seed = g.seed;
    std::string err;
    auto w = make_builtin_world(g.name, o, &err);
    ASSERT_TRUE(w) << g.name << ": " << err;
    EXPECT_EQ(w->hash(), g.hash) << g.name << " seed " << g.seed << std::hex << ": got 0x" << w->hash();
  }
}

// World::write / World::read, and make_world_cached (tape study's folder of built worlds): the
// world read back is the one built, field for field, and a damaged file is built again.
TEST(World, WrittenAndReadBackIsTheSameWorld) {
  const std::string dir = ::testing::TempDir() + "tape-world-cache-" + std::to_string(getpid());
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  WorldOptions o;
  o.resolution = 0;  // the world's own, as tape sim asks
  o.seed = 4;
  std::string err;
  const auto built = make_world_cached("stope-narrow", o, dir, &err);
  ASSERT_TRUE(built) << err;
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u) << "the built world is left in the folder, nothing else";
  const auto read = make_world_cached("stope-narrow", o, dir, &err);
  ASSERT_TRUE(read) << err;
  const World& a = *built;
  const World& b = *read;
  EXPECT_EQ(b.timings().total, a.timings().total) << "read back, not built again";
  EXPECT_EQ(b.name(), a.name());
  EXPECT_EQ(b.seed(), a.seed());
  EXPECT_EQ(b.grid().origin, a.grid().origin);
  EXPECT_EQ(b.grid().resolution, a.grid().resolution);
  EXPECT_EQ(b.grid().voxel_count(), a.grid().voxel_count());
  ASSERT_EQ(std::memcmp(a.cells(), b.cells(), a.grid().voxel_count()), 0);
  EXPECT_EQ(b.hash(), a.hash());
  EXPECT_EQ(b.home(), a.home());
  EXPECT_EQ(b.volume().lo, a.volume().lo);
  EXPECT_EQ(b.volume().hi, a.volume().hi);
  EXPECT_EQ(b.entrance().enabled, a.entrance().enabled);
  EXPECT_EQ(b.entrance().center, a.entrance().center);
  EXPECT_EQ(b.entrance().forward, a.entrance().forward);
  EXPECT_EQ(b.robot_radius(), a.robot_radius());
  EXPECT_EQ(b.sensor_range(), a.sensor_range());
  EXPECT_EQ(b.l_max(), a.l_max());
  EXPECT_EQ(b.l_max_info().grid_max, a.l_max_info().grid_max);
  EXPECT_EQ(b.l_max_info().cells, a.l_max_info().cells);
  EXPECT_EQ(b.l_max_info().candidates, a.l_max_info().candidates);
  EXPECT_EQ(b.l_max_info().farthest, a.l_max_info().farthest);
  EXPECT_EQ(b.l_max_info().path, a.l_max_info().path);
  EXPECT_EQ(b.free_voxels(), a.free_voxels());
  EXPECT_EQ(b.xi_voxels(), a.xi_voxels());
  EXPECT_EQ(b.residual_voxels(), a.residual_voxels());
  EXPECT_EQ(b.observable(), a.observable());
  EXPECT_EQ(b.notes(), a.notes());
  EXPECT_EQ(b.landmarks(), a.landmarks());
  // The private fields (Ξ's home voxel, the ball's radius) too: the bytes written again are the same.
  std::ostringstream wa, wb;
  ASSERT_TRUE(a.write(wa) && b.write(wb));
  EXPECT_EQ(wa.str(), wb.str());
  // The views are rebuilt over the cells read: the same answers.
  const Vec3 p = a.home(), q = a.l_max_info().farthest;
  EXPECT_EQ(b.truth().segment_free(p, q), a.truth().segment_free(p, q));
  EXPECT_EQ(b.xi().segment_free(p, q), a.xi().segment_free(p, q));

  // A file cut short is not taken: the world is built again and the file written whole.
  std::filesystem::resize_file(files[0], std::filesystem::file_size(files[0]) / 2);
  const auto again = make_world_cached("stope-narrow", o, dir, &err);
  ASSERT_TRUE(again) << err;
  EXPECT_EQ(again->hash(), a.hash());
  EXPECT_EQ(std::filesystem::file_size(files[0]), wa.str().size());
  std::istringstream cut(wa.str().substr(0, wa.str().size() - 1));
  EXPECT_FALSE(World::read(cut, &err));
  EXPECT_EQ(err, "the world is damaged or cut short");
  std::string flipped = wa.str();
  flipped[200] ^= World::kSolid;  // a voxel of the grid, its solid bit: the hash tells
  std::istringstream bad(flipped);
  EXPECT_FALSE(World::read(bad, &err));
  EXPECT_EQ(err, "the world is damaged or cut short");
  std::istringstream junk("not a world at all");
  EXPECT_FALSE(World::read(junk, &err));
  EXPECT_EQ(err, "not a world written by this build of tape");

  // Other options are another world, in another file.
  o.robot_radius = 0.4;
  ASSERT_TRUE(make_world_cached("stope-narrow", o, dir, &err)) << err;
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) n += e.is_regular_file();
  EXPECT_EQ(n, 2u);
  std::filesystem::remove_all(dir, ec);
}
