// Test fixtures that own the memory of planner components (the flight code carves it from one
// MemoryPlan block; tests just want one object).
#pragma once

#include "tape/planner/rrt.h"
#include "tape/planner/tether.h"
#include "tape/rt/assert.h"
#include "tape/rt/memory_plan.h"

namespace tape::test {

// Sample sizes for tests that fly many seeded worlds: the unoptimised sanitizer build runs a few,
// optimised builds (host release, aarch64 under qemu) the full sample.
#ifdef NDEBUG
inline constexpr int kSampleScale = 4;
#else
inline constexpr int kSampleScale = 1;
#endif

// A TetherModel with its own memory block.
struct OwnedTether {
  rt::MemoryBlock block;
  planner::TetherModel model;

  explicit OwnedTether(const planner::TetherLimits& limits = {},
                       const planner::TetherConfig& config = {}) {
    rt::MemoryPlan plan;
    planner::TetherModel::plan(plan, limits);
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver carver(plan, block);
    TAPE_ASSERT(model.init(carver, limits, config));
    TAPE_ASSERT(carver.complete());
  }
  planner::TetherModel* operator->() { return &model; }
  const planner::TetherModel* operator->() const { return &model; }
};

// An RrtRope with its own memory block.
struct OwnedRrt {
  rt::MemoryBlock block;
  planner::RrtRope rrt;

  explicit OwnedRrt(const planner::RrtLimits& limits = {}) {
    rt::MemoryPlan plan;
    planner::RrtRope::plan(plan, limits);
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver carver(plan, block);
    TAPE_ASSERT(rrt.init(carver, limits));
    TAPE_ASSERT(carver.complete());
  }
  planner::RrtRope* operator->() { return &rrt; }
};

}  // namespace tape::test
