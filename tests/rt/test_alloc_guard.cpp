#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tape/rt/alloc_guard.h"
#include "tape/rt/fixed_vector.h"

using tape::rt::AllocGuard;

namespace {
// Planted allocations the optimiser cannot remove.
__attribute__((noinline)) void plant_new() {
  auto p = std::make_unique<int[]>(16);
  p[3] = 1;
  asm volatile("" : : "r"(p.get()) : "memory");
}
[[maybe_unused]] __attribute__((noinline)) void plant_malloc() {
  void* p = std::malloc(40);
  asm volatile("" : : "r"(p) : "memory");
  std::free(p);
}
__attribute__((noinline)) void plant_vector_growth() {
  std::vector<int> v;
  for (int i = 0; i < 100; ++i) v.push_back(i);
  asm volatile("" : : "r"(v.data()) : "memory");
}
}  // namespace

TEST(AllocGuard, HooksAreLinked) { EXPECT_TRUE(tape::rt::alloc_hooks_linked()); }

TEST(AllocGuard, CatchesPlantedNew) {
  AllocGuard g;
  plant_new();
  EXPECT_EQ(g.allocations(), 1u) << g.describe();
  EXPECT_EQ(g.first_size(), 16 * sizeof(int));
}

TEST(AllocGuard, CatchesPlantedMalloc) {
#if TAPE_HAS_ASAN
  GTEST_SKIP() << "under ASan the malloc family belongs to ASan; operator new is still counted";
#else
  AllocGuard g;
  plant_malloc();
  EXPECT_EQ(g.allocations(), 1u) << g.describe();
  EXPECT_EQ(g.bytes(), 40u);
#endif
}

TEST(AllocGuard, CatchesContainerGrowthAndStrings) {
  AllocGuard g;
  plant_vector_growth();
  std::string s(100, 'x');
  asm volatile("" : : "r"(s.data()) : "memory");
  EXPECT_GE(g.allocations(), 2u) << g.describe();
}

TEST(AllocGuard, QuietScopeCountsZero) {
  AllocGuard g;
  tape::rt::FixedVector<int, 64> v;
  for (int i = 0; i < 64; ++i) v.push_back(i * i);
  int sum = 0;
  for (int x : v) sum += x;
  asm volatile("" : : "r"(sum) : "memory");
  EXPECT_EQ(g.allocations(), 0u) << g.describe();
}

TEST(AllocGuard, CountsOnlyItsOwnThread) {
  AllocGuard g;
  std::thread t([] { plant_new(); });  // the thread's own start-up allocates on this thread
  const auto after_spawn = g.allocations();
  t.join();
  EXPECT_EQ(g.allocations(), after_spawn) << "the other thread's allocation is not ours";
  const auto before = tape::rt::process_alloc_counts().allocations;
  std::thread t2([] { plant_new(); });
  t2.join();
  EXPECT_GT(tape::rt::process_alloc_counts().allocations, before);
}

TEST(AllocGuard, AbortModeStopsAtTheFirstAllocation) {
  EXPECT_DEATH(
      {
        setenv("TAPE_ALLOC_ABORT", "1", 1);
        AllocGuard g;
        plant_new();
      },
      "heap allocation inside an AllocGuard");
}
