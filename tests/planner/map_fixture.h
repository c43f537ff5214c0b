// A planner map carved from its own block, for tests.
#pragma once

#include <gtest/gtest.h>

#include "tape/planner/map.h"
#include "tape/rt/memory_plan.h"

namespace tape::test {

// Sets every voxel of `map` whose centre is inside [lo, hi].
inline void fill(planner::PlannerMap& map, const planner::Vec3& lo, const planner::Vec3& hi, planner::Occupancy s) {
  const auto& g = map.grid();
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const planner::Vec3 c = g.center(x, y, z);
        if ((c.array() >= lo.array()).all() && (c.array() <= hi.array()).all()) map.set(x, y, z, s);
      }
}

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
  void fill(const planner::Vec3& lo, const planner::Vec3& hi, planner::Occupancy s) { test::fill(map, lo, hi, s); }
};

inline planner::MapLimits box_limits(double sx, double sy, double sz, double res, double radius) {
  planner::MapLimits l;
  l.volume = {planner::Vec3(0, 0, 0), planner::Vec3(sx, sy, sz)};
  l.resolution = res;
  l.robot_radius = radius;
  return l;
}

// 20 × 12 × 4 m of known free space inside rock, with a square pillar (floor to ceiling) at
// x 9–11, y 5–7; 0.25 m voxels, robot radius 0.5 m.
struct PillarHall : MapFixture {
  PillarHall() : MapFixture(box_limits(20, 12, 4, 0.25, 0.5)) {
    fill(planner::Vec3(0, 0, 0), planner::Vec3(20, 12, 4), planner::Occupancy::kOccupied);
    fill(planner::Vec3(0.3, 0.3, 0.3), planner::Vec3(19.7, 11.7, 3.7), planner::Occupancy::kFree);
    fill(planner::Vec3(9, 5, 0), planner::Vec3(11, 7, 4), planner::Occupancy::kOccupied);
  }
};

}  // namespace tape::test
