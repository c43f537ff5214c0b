// The large stope (Env. 3, 25 M voxels): its size, its yardsticks and what they cost. Host release
// only (label slow).
#include <gtest/gtest.h>

#include <cstdio>

#include "sim/mapper.h"
#include "sim/world.h"

using namespace tape;
using namespace tape::hil;

TEST(WorldLarge, StopeLarge) {
  WorldOptions o;
  std::string err;
  auto w = make_builtin_world("stope-large", o, &err);
  ASSERT_TRUE(w) << err;
  const Vec3 v = w->volume().size();
  EXPECT_GE(v.x(), 100.0);
  EXPECT_GE(v.y(), 60.0);
  EXPECT_GE(v.z(), 40.0);
  EXPECT_TRUE(w->in_xi_at(w->home()));
  int pockets = 0;
  for (const auto& [what, p] : w->landmarks()) {
    if (what != "pocket") continue;
    ++pockets;
    EXPECT_TRUE(w->in_xi_at(p)) << "pocket at " << p.transpose();
  }
  EXPECT_EQ(pockets, 6);
  EXPECT_GT(w->l_max(), 90.0);
  EXPECT_LT(w->l_max(), 160.0);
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
