#include <gtest/gtest.h>

#include <cstring>

#include "tape/rt/memory_plan.h"

using namespace tape::rt;

namespace {
struct Limits {
  std::size_t points;
  std::size_t edges;
};
struct Component {
  double* points = nullptr;
  int* edges = nullptr;
  static void plan(MemoryPlan& p, const Limits& l) {
    p.add<double>("comp.points", l.points);
    p.add<int>("comp.edges", l.edges);
  }
  void init(Carver& c, const Limits& l) {
    points = c.take<double>("comp.points", l.points);
    edges = c.take<int>("comp.edges", l.edges);
  }
};
}  // namespace

TEST(MemoryPlan, SizesCarvesAndAligns) {
  MemoryPlan plan;
  const Limits lim{100, 7};
  Component::plan(plan, lim);
  plan.add_bytes("other.block", 10);
  EXPECT_EQ(plan.entry_count(), 3u);
  // 800 bytes at 0, 28 at 832 (the next cache line), 10 at 896.
  EXPECT_EQ(plan.total_bytes(), 906u);
  EXPECT_EQ(plan.entry(1).offset, 832u);
  EXPECT_EQ(plan.bytes_with_prefix("comp."), 828u);
  MemoryBlock block = MemoryBlock::allocate(plan.total_bytes());
  ASSERT_NE(block.data(), nullptr);
  Carver carver(plan, block);
  Component c;
  c.init(carver, lim);
  EXPECT_NE(carver.take_bytes("other.block", 10), nullptr);
  ASSERT_TRUE(carver.ok()) << carver.error();
  EXPECT_TRUE(carver.complete());
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(c.edges) % 64, 0u);
  c.points[99] = 1.0;  // inside the block
  EXPECT_EQ(c.edges[0], 0) << "carved memory is value-initialised";
}

TEST(MemoryPlan, CarverCatchesDriftBetweenPlanAndInit) {
  MemoryPlan plan;
  Component::plan(plan, Limits{10, 10});
  MemoryBlock block = MemoryBlock::allocate(plan.total_bytes());
  Carver carver(plan, block);
  Component c;
  c.init(carver, Limits{10, 11});  // init asks for more edges than declared
  EXPECT_FALSE(carver.ok());
  EXPECT_NE(std::strstr(carver.error(), "comp.edges"), nullptr) << carver.error();
  EXPECT_EQ(c.edges, nullptr);
}

TEST(MemoryPlan, CarverRefusesSmallBlockAndUndeclaredPieces) {
  MemoryPlan plan;
  Component::plan(plan, Limits{10, 10});
  alignas(64) static unsigned char small[64];
  Carver c1(plan, MemoryBlock::wrap(small, sizeof small));
  EXPECT_FALSE(c1.ok());
  MemoryBlock block = MemoryBlock::allocate(plan.total_bytes());
  Carver c2(plan, block);
  Component c;
  c.init(c2, Limits{10, 10});
  EXPECT_TRUE(c2.complete());
  EXPECT_EQ(c2.take_bytes("extra", 1), nullptr);
  EXPECT_FALSE(c2.ok());
}

TEST(MemoryPlan, WrapRejectsMisalignedMemory) {
  alignas(64) static unsigned char mem[256];
  EXPECT_EQ(MemoryBlock::wrap(mem + 1, 128).data(), nullptr);
  EXPECT_EQ(MemoryBlock::wrap(mem, 128).data(), mem);
}
