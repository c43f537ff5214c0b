// Shared helpers for the simulator's tests: small box worlds from a WorldBuilder, cached built-in
// worlds (each built once per test binary), a planner map carved from its own block.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <string>

#include "sim/world.h"
#include "tape/planner/map.h"
#include "tape/rt/memory_plan.h"

namespace tape::test {

using hil::Vec3;

// A closed box room [0, size] with optional solid boxes inside; home given.
inline std::unique_ptr<hil::World> box_world(const Vec3& size, double res, const Vec3& home,
                                             const std::vector<hil::Aabb>& solids = {}, double radius = 0.5) {
  hil::WorldOptions o;
  o.resolution = res;
  o.robot_radius = radius;
  hil::WorldBuilder b("box", {Vec3::Constant(-1.0), size + Vec3::Constant(1.0)}, o);
  EXPECT_TRUE(b.ok()) << b.error();
  b.carve(hil::Shape::box({Vec3::Zero(), size}));
  for (const hil::Aabb& s : solids) b.fill(hil::Shape::box(s));
  std::string err;
  auto w = b.build(home, std::nullopt, hil::Entrance{}, -std::numeric_limits<double>::infinity(), &err);
  EXPECT_TRUE(w) << err;
  return w;
}

// Built-in worlds at the default options, built once per binary.
inline const hil::World& builtin(const std::string& name, std::uint64_t seed = 1) {
  static std::map<std::pair<std::string, std::uint64_t>, std::unique_ptr<hil::World>> cache;
  auto& slot = cache[{name, seed}];
  if (!slot) {
    hil::WorldOptions o;
    o.seed = seed;
    std::string err;
    slot = hil::make_builtin_world(name, o, &err);
    EXPECT_TRUE(slot) << err;
  }
  return *slot;
}

struct PlannerMapFor {
  rt::MemoryPlan plan;
  rt::MemoryBlock block;
  planner::PlannerMap map;
  explicit PlannerMapFor(const planner::MapLimits& l) {
    planner::PlannerMap::plan(plan, l);
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver c(plan, block);
    const bool ok = map.init(c, l);
    EXPECT_TRUE(ok && c.complete()) << c.error();
  }
};

}  // namespace tape::test
