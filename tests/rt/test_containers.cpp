#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "tape/rt/alloc_guard.h"
#include "tape/rt/arena.h"
#include "tape/rt/binary_heap.h"
#include "tape/rt/fixed_vector.h"
#include "tape/rt/pool.h"
#include "tape/rt/ring_buffer.h"
#include "tape/rt/spsc_queue.h"
#include "tape/rt/triple_buffer.h"

using namespace tape::rt;

namespace {
struct Counted {
  static inline int live = 0;
  int v;
  explicit Counted(int x = 0) : v(x) { ++live; }
  Counted(const Counted& o) : v(o.v) { ++live; }
  Counted& operator=(const Counted&) = default;
  ~Counted() { --live; }
};
}  // namespace

TEST(FixedVector, PushRefusedWhenFullAndCounted) {
  FixedVector<int, 3> v;
  EXPECT_TRUE(v.push_back(1));
  EXPECT_TRUE(v.push_back(2));
  EXPECT_TRUE(v.push_back(3));
  EXPECT_TRUE(v.full());
  EXPECT_FALSE(v.push_back(4));
  EXPECT_EQ(v.size(), 3u);
  EXPECT_EQ(v.overflows(), 1u);
  EXPECT_EQ(v[2], 3);
}

TEST(FixedVector, RemovalsAndInsertion) {
  FixedVector<int, 8> v;
  for (int i = 0; i < 5; ++i) v.push_back(i);
  v.erase_at(1);  // 0 2 3 4
  EXPECT_EQ(v[1], 2);
  v.swap_remove(0);  // 4 2 3
  EXPECT_EQ(v[0], 4);
  EXPECT_EQ(v.size(), 3u);
  EXPECT_TRUE(v.insert_at(1, 9));  // 4 9 2 3
  EXPECT_EQ(v[1], 9);
  EXPECT_EQ(v[3], 3);
  EXPECT_TRUE(v.resize(6));
  EXPECT_EQ(v[5], 0);
  EXPECT_FALSE(v.resize(9));
}

TEST(FixedVector, RunsConstructorsAndDestructors) {
  {
    FixedVector<Counted, 4> v;
    v.emplace_back(1);
    v.emplace_back(2);
    FixedVector<Counted, 4> w = v;
    EXPECT_EQ(Counted::live, 4);
    w.pop_back();
    EXPECT_EQ(Counted::live, 3);
  }
  EXPECT_EQ(Counted::live, 0);
}

TEST(BoundedVector, UsesHandedInStorage) {
  int storage[4];
  BoundedVector<int> v;
  v.init(storage, 4);
  for (int i = 0; i < 6; ++i) v.push_back(i);
  EXPECT_EQ(v.size(), 4u);
  EXPECT_EQ(v.overflows(), 2u);
  EXPECT_EQ(storage[3], 3);
  const int src[] = {7, 8, 9, 10, 11};
  v.assign(src);
  EXPECT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0], 7);
  EXPECT_EQ(v.overflows(), 3u);
}

TEST(RingBuffer, RefuseOrOverwriteOldest) {
  RingBuffer<int, 3> r;
  EXPECT_TRUE(r.push(1));
  EXPECT_TRUE(r.push(2));
  EXPECT_TRUE(r.push(3));
  EXPECT_FALSE(r.push(4));
  r.push_overwrite(5);  // 2 3 5
  EXPECT_EQ(r[0], 2);
  EXPECT_EQ(r.newest(), 5);
  int out = 0;
  EXPECT_TRUE(r.pop(out));
  EXPECT_EQ(out, 2);
  EXPECT_EQ(r.size(), 2u);
  EXPECT_EQ(r.overflows(), 2u);
}

TEST(SpscQueue, SingleThreadOrderAndFull) {
  SpscQueue<int, 4> q;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.try_push(i));
  EXPECT_FALSE(q.try_push(99));
  EXPECT_EQ(q.drops(), 1u);
  int v;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.try_pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.try_pop(v));
}

TEST(SpscQueue, TwoThreadsDeliverEveryItemInOrder) {
  static SpscQueue<std::uint64_t, 1024> q;
  constexpr std::uint64_t kItems = 2'000'000;
  std::thread producer([] {
    for (std::uint64_t i = 0; i < kItems;) {
      if (q.try_push(i)) ++i;
    }
  });
  std::uint64_t expect = 0;
  bool in_order = true;
  while (expect < kItems) {
    std::uint64_t v;
    if (q.try_pop(v)) {
      in_order = in_order && v == expect;
      ++expect;
    }
  }
  producer.join();
  EXPECT_TRUE(in_order);
  EXPECT_TRUE(q.empty_approx());
}

TEST(ObjectPool, AllocateFreeStatsAndExhaustion) {
  ObjectPool<Counted, 3> pool;
  Counted* a = pool.allocate(1);
  Counted* b = pool.allocate(2);
  Counted* c = pool.allocate(3);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(pool.allocate(4), nullptr);
  EXPECT_EQ(pool.stats().failures, 1u);
  EXPECT_EQ(pool.stats().peak, 3u);
  EXPECT_TRUE(pool.free(b));
  EXPECT_FALSE(pool.free(b)) << "double free refused";
  Counted outside;
  EXPECT_FALSE(pool.free(&outside)) << "foreign pointer refused";
  EXPECT_EQ(pool.stats().bad_frees, 2u);
  Counted* d = pool.allocate(5);
  EXPECT_EQ(d, b) << "LIFO reuse of the freed slot";
  EXPECT_EQ(pool.in_use(), 3u);
  EXPECT_EQ(Counted::live, 4);  // three in the pool + `outside`
}

TEST(ObjectPool, NoHeapAllocation) {
  static ObjectPool<std::uint64_t, 64> pool;
  AllocGuard g;
  for (int r = 0; r < 100; ++r) {
    std::uint64_t* p[64];
    for (auto& x : p) x = pool.allocate(1u);
    for (auto* x : p) pool.free(x);
  }
  EXPECT_EQ(g.allocations(), 0u) << g.describe();
}

TEST(ScratchArena, BumpAlignRewindAndFailure) {
  alignas(64) unsigned char mem[256];
  ScratchArena a;
  a.init(mem, sizeof mem);
  void* p = a.allocate(3, 1);
  void* q = a.allocate(8, 16);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(q) % 16, 0u);
  EXPECT_GT(q, p);
  {
    ArenaScope s(a);
    EXPECT_NE(a.allocate_array<double>(20), nullptr);
    EXPECT_EQ(a.allocate(200), nullptr);
    EXPECT_EQ(a.failures(), 1u);
  }
  EXPECT_EQ(a.used(), 24u);
  EXPECT_GE(a.high_water(), 24u + 160u);
  a.reset();
  EXPECT_EQ(a.used(), 0u);
}

TEST(BinaryHeap, PopsInOrderAndRefusesWhenFull) {
  FixedBinaryHeap<int, 16> h;
  const int in[] = {5, 3, 9, 1, 7, 1, 8, 2};
  for (int v : in) EXPECT_TRUE(h.push(v));
  std::vector<int> out;
  while (!h.empty()) out.push_back(h.pop());
  EXPECT_EQ(out, (std::vector<int>{1, 1, 2, 3, 5, 7, 8, 9}));
  for (int i = 0; i < 16; ++i) h.push(i);
  EXPECT_FALSE(h.push(100));
  EXPECT_EQ(h.overflows(), 1u);
}

TEST(BinaryHeap, CustomOrderMaxHeap) {
  struct Greater {
    bool operator()(double a, double b) const { return a > b; }
  };
  FixedBinaryHeap<double, 8, Greater> h;
  for (double v : {0.5, 2.5, 1.5}) h.push(v);
  EXPECT_EQ(h.pop(), 2.5);
}

TEST(TripleBuffer, ReaderSeesNewestCompleteValue) {
  struct Pose {
    std::uint64_t seq;
    std::uint64_t check;  // seq * 3: a torn read would break it
  };
  static TripleBuffer<Pose> tb;
  Pose p{};
  EXPECT_FALSE(tb.read(p));
  tb.write({1, 3});
  tb.write({2, 6});
  EXPECT_TRUE(tb.read(p));
  EXPECT_EQ(p.seq, 2u);
  EXPECT_FALSE(tb.read(p));
  EXPECT_EQ(p.seq, 2u);

  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t i = 3; i < 500000; ++i) tb.write({i, i * 3});
    done = true;
  });
  std::uint64_t last = 2;
  bool monotonic = true, consistent = true;
  while (!done) {
    if (tb.read(p)) {
      monotonic = monotonic && p.seq > last;
      consistent = consistent && p.check == p.seq * 3;
      last = p.seq;
    }
  }
  writer.join();
  tb.read(p);
  EXPECT_TRUE(monotonic);
  EXPECT_TRUE(consistent);
  EXPECT_EQ(p.seq, 499999u);
}
