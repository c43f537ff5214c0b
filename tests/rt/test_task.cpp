#include <gtest/gtest.h>

#include <atomic>
#include <vector>

#include "tape/rt/alloc_guard.h"
#include "tape/rt/task.h"

using namespace tape::rt;

namespace {
struct Log {
  FixedVector<std::pair<int, Nanos>, 256> calls;
};
void task_a(void* u, const Tick& t) { static_cast<Log*>(u)->calls.push_back({1, t.release}); }
void task_b(void* u, const Tick& t) { static_cast<Log*>(u)->calls.push_back({2, t.release}); }
}  // namespace

TEST(LockstepRunner, ReleasesInTimeThenTableOrder) {
  Log log;
  LockstepRunner r;
  ASSERT_TRUE(r.add({"global", period_from_hz(10), 0, 10, -1, 0, 0}, task_a, &log));
  ASSERT_TRUE(r.add({"local", period_from_hz(15), 0, 20, -1, 0, 0}, task_b, &log));
  r.run_until(kSecond);
  // 10 Hz: 0..1000 ms inclusive = 11 releases. 15 Hz: the period rounds to 66 666 667 ns, so the
  // 16th release falls at 1.000000005 s, after the end: 15 releases.
  int a = 0, b = 0;
  Nanos last = -1;
  for (auto& [id, t] : log.calls) {
    (id == 1 ? a : b)++;
    EXPECT_GE(t, last);
    last = t;
  }
  EXPECT_EQ(a, 11);
  EXPECT_EQ(b, 15);
  EXPECT_EQ(log.calls[0].first, 1) << "same instant: table order";
  EXPECT_EQ(log.calls[1].first, 2);
  EXPECT_EQ(r.now(), kSecond);
  EXPECT_EQ(r.stats(0).cycles(), 11u);
}

TEST(LockstepRunner, DeterministicAndAllocationFree) {
  Log l1, l2;
  LockstepRunner r1, r2;
  r1.add({"a", 7'000'000, 1'000'000, 1, -1, 0, 0}, task_a, &l1);
  r1.add({"b", 5'000'000, 0, 1, -1, 0, 0}, task_b, &l1);
  r2.add({"a", 7'000'000, 1'000'000, 1, -1, 0, 0}, task_a, &l2);
  r2.add({"b", 5'000'000, 0, 1, -1, 0, 0}, task_b, &l2);
  AllocGuard g;
  r1.run_until(500'000'000);
  r2.run_until(500'000'000);
  EXPECT_EQ(g.allocations(), 0u) << g.describe();
  ASSERT_EQ(l1.calls.size(), l2.calls.size());
  for (std::size_t i = 0; i < l1.calls.size(); ++i) EXPECT_EQ(l1.calls[i], l2.calls[i]);
}

TEST(LockstepRunner, RejectsInvalidSpecs) {
  LockstepRunner r;
  Log log;
  EXPECT_FALSE(r.add({"bad", 0, 0, 1, -1, 0, 0}, task_a, &log));
  EXPECT_FALSE(r.add({"bad", 10, 0, 120, -1, 0, 0}, task_a, &log));
  EXPECT_FALSE(r.add({"ok", 10, 0, 1, -1, 0, 0}, nullptr, &log));
}

namespace {
struct Counter {
  std::atomic<int> n{0};
  Nanos busy = 0;
};
void count_task(void* u, const Tick&) {
  auto* c = static_cast<Counter*>(u);
  if (c->busy > 0) {
    const Nanos until = monotonic_now() + c->busy;
    while (monotonic_now() < until) {
    }
  }
  c->n.fetch_add(1);
}
}  // namespace

TEST(ThreadRunner, RunsPeriodicallyAndRecordsLateness) {
  Counter c;
  ThreadRunner r;
  ASSERT_TRUE(r.add({"t200", 5'000'000, 0, 0, -1, 5'000'000, 64 * 1024}, count_task, &c));
  ASSERT_TRUE(r.start());
  const Nanos t0 = monotonic_now();
  while (c.n.load() < 40 && monotonic_now() - t0 < 5 * kSecond) {
    timespec ts{0, 1'000'000};
    nanosleep(&ts, nullptr);
  }
  r.stop();
  EXPECT_GE(c.n.load(), 40);
  EXPECT_GE(r.stats(0).cycles(), 40u);
  EXPECT_GE(r.stats(0).lateness().min(), 0);
  // About 200 ms for 40 cycles at 5 ms: the absolute-time schedule does not drift.
  EXPECT_LT(r.stats(0).lateness().percentile(0.5), 5'000'000);
}

TEST(ThreadRunner, OverrunSkipsReleasesAndCountsMisses) {
  Counter c;
  c.busy = 12'000'000;  // 12 ms of work in a 5 ms period
  ThreadRunner r;
  ASSERT_TRUE(r.add({"slow", 5'000'000, 0, 0, -1, 5'000'000, 0}, count_task, &c));
  ASSERT_TRUE(r.start());
  while (c.n.load() < 5) {
    timespec ts{0, 2'000'000};
    nanosleep(&ts, nullptr);
  }
  r.stop();
  EXPECT_GE(r.stats(0).deadline_misses(), 5u);
  EXPECT_GE(r.stats(0).skipped_releases(), 10u);
  EXPECT_LT(r.stats(0).lateness().percentile(0.5), 5'000'000) << "no burst of late cycles";
}

TEST(ThreadRunner, FifoBestEffort) {
  Counter c;
  ThreadRunner r;
  ASSERT_TRUE(r.add({"fifo", 2'000'000, 0, 10, 0, 2'000'000, 0}, count_task, &c));
  ASSERT_TRUE(r.start()) << "FIFO refused must fall back, not fail";
  while (c.n.load() < 5) {
    timespec ts{0, 1'000'000};
    nanosleep(&ts, nullptr);
  }
  r.stop();
  EXPECT_GE(c.n.load(), 5);
}
