// The large stope (Env. 3: 3.2 M voxels at its own 0.5 m, 25 M at 0.25 m): its size, its yardsticks
// and what they cost. Host release only (label slow).
#include <gtest/gtest.h>

#include <cstdio>

#include "sim/mapper.h"
#include "shared_data.h"
#include "sim/world.h"

using namespace tape;
using namespace tape::hil;

namespace {

// What stope-large is at any resolution: V at least 100 x 60 x 40 m, home and the six pockets in
// Ξ, L_MAX of about 100 m.
void expect_stope_large(const World& w) {
  const Vec3 v = w.volume().size();
  EXPECT_GE(v.x(), 100.0);
  EXPECT_GE(v.y(), 60.0);
  EXPECT_GE(v.z(), 40.0);
  EXPECT_TRUE(w.in_xi_at(w.home()));
  int pockets = 0;
  for (const auto& [what, p] : w.landmarks()) {
    if (what != "pocket") continue;
    ++pockets;
    EXPECT_TRUE(w.in_xi_at(p)) << "pocket at " << p.transpose();
  }
  EXPECT_EQ(pockets, 6);
  EXPECT_GT(w.l_max(), 90.0);
  EXPECT_LT(w.l_max(), 160.0);
}

}  // namespace

// At its own 0.5 m voxels, what `tape sim` flies.
TEST(WorldLarge, StopeLargeAtItsOwnResolution) {
  WorldOptions o;
  o.resolution = 0;
  std::string err;
  auto w = make_builtin_world("stope-large", o, &err);
  ASSERT_TRUE(w) << err;
  EXPECT_DOUBLE_EQ(w->grid().resolution, 0.5);
  expect_stope_large(*w);
  std::printf("stope-large at 0.5 m: grid %.1f M voxels, L_MAX %.1f m, built in %.2f s\n",
              static_cast<double>(w->grid().voxel_count()) / 1e6, w->l_max(), w->timings().total);
}

// At 0.25 m (25 M voxels): the grid's size limits and the scans' cost.
TEST(WorldLarge, StopeLarge) {
  WorldOptions o;
  o.resolution = 0.25;
  std::string err;
  auto w = make_builtin_world("stope-large", o, &err);
  ASSERT_TRUE(w) << err;
  expect_stope_large(*w);
  const auto& t = w->timings();
  std::printf("stope-large: grid %.1f M voxels, free %.2f M, L_MAX %.1f m; build %.2f s (generate %.2f, connect %.2f, "
              "erode %.2f, L_MAX %.3f, observable %.2f)\n",
              static_cast<double>(w->grid().voxel_count()) / 1e6, static_cast<double>(w->free_voxels()) / 1e6, w->l_max(),
              t.total, t.generate, t.connect, t.erode, t.l_max, t.observable);
  auto again = make_builtin_world("stope-large", o, &err);
  ASSERT_TRUE(again);
  EXPECT_EQ(w->hash(), again->hash());
  // A few scans from the chamber.
  Mapper m(*w);
  for (int k = 0; k < 5; ++k) m.scan(Vec3(35 + 10 * k, 0, 12));
  std::printf("stope-large: 5 scans, %.1f ms CPU per scan (cast %.1f, tree %.1f), %.0f updates per scan\n",
              (m.total().cast_ms + m.total().tree_ms) / 5, m.total().cast_ms / 5, m.total().tree_ms / 5,
              static_cast<double>(m.total().updates()) / 5);
  EXPECT_GT(m.explored_fraction(), 0.2);
}

TEST(WorldLarge, EveryBuiltinIsDeterministic) {
  for (const std::string& name : builtin_world_names()) {
    if (name == "stope-large") continue;  // above
    WorldOptions o;
    std::string err;
    auto a = make_builtin_world(name, o, &err);
    auto b = make_builtin_world(name, o, &err);
    o.seed = 7;
    auto c = make_builtin_world(name, o, &err);
    ASSERT_TRUE(a && b && c) << err;
    EXPECT_EQ(a->hash(), b->hash()) << name;
    EXPECT_NE(a->hash(), c->hash()) << name;
    for (const auto& [what, p] : c->landmarks()) EXPECT_TRUE(c->in_xi_at(p)) << name << " seed 7: " << what;
    EXPECT_TRUE(c->in_xi_at(c->home()));
  }
}

TEST(WorldLarge, OctoMapAtItsOwnResolution) {
  WorldOptions o;
  o.resolution = 0;  // the tree's own
  o.home = Vec3(-5.44, -0.64, 1.2);
  o.robot_radius = 0.3;
  std::string err;
  auto w = make_world(tape::test::shared_path("worlds/geb079.bt"), o, &err);
  ASSERT_TRUE(w) << err;
  EXPECT_DOUBLE_EQ(w->grid().resolution, 0.08);
  EXPECT_GT(w->l_max(), 25.0);
  std::printf("geb079.bt at 0.08 m: grid %.1f M voxels, free %zu, L_MAX %.1f m, built in %.2f s\n",
              static_cast<double>(w->grid().voxel_count()) / 1e6, w->free_voxels(), w->l_max(), w->timings().total);
}
