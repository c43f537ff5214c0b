// A planner map carved from its own block, for tests.
#pragma once

#include <gtest/gtest.h>

#include "tape/planner/map.h"
#include "tape/rt/memory_plan.h"

namespace tape::test {

struct MapFixture {
  rt::MemoryPlan plan;
  rt::MemoryBlock block;
  planner::PlannerMap map;

  explicit MapFixture(const planner::MapLimits& l) {
    planner::PlannerMap::plan(plan, l);
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver c(plan, block);
    const bool ok = map.init(c, l);
    EXPECT_TRUE(ok && c.complete()) << c.error();
  }
  // Sets every voxel whose centre is inside [lo, hi].
  void fill(const planner::Vec3& lo, const planner::Vec3& hi, planner::Occupancy s) {
    const auto& g = map.grid();
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x) {
          const planner::Vec3 c = g.center(x, y, z);
          if ((c.array() >= lo.array()).all() && (c.array() <= hi.array()).all()) map.set(x, y, z, s);
        }
  }
};

inline planner::MapLimits box_limits(double sx, double sy, double sz, double res, double radius) {
  planner::MapLimits l;
  l.volume = {planner::Vec3(0, 0, 0), planner::Vec3(sx, sy, sz)};
  l.resolution = res;
  l.robot_radius = radius;
  return l;
}

}  // namespace tape::test
