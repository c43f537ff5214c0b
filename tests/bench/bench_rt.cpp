// Benchmarks of the rt containers against the heap and lock-based baselines, in the same run:
//   build/release/tests/bench/bench_rt [--benchmark_min_time=0.5]
// At the end it prints the ratios (ours / baseline, in operations per second).
#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdio>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tape/rt/binary_heap.h"
#include "tape/rt/pool.h"
#include "tape/rt/spsc_queue.h"

namespace {

struct Obj {
  std::uint64_t a[8];
};
constexpr int kBatch = 64;

void BM_Pool_AllocFree(benchmark::State& s) {
  static tape::rt::ObjectPool<Obj, 1024> pool;
  Obj* p[kBatch];
  for (auto _ : s) {
    for (auto& x : p) x = pool.allocate();
    benchmark::DoNotOptimize(p);
    for (auto* x : p) pool.free(x);
  }
  s.SetItemsProcessed(s.iterations() * kBatch);
}
BENCHMARK(BM_Pool_AllocFree);

void BM_NewDelete_AllocFree(benchmark::State& s) {
  Obj* p[kBatch];
  for (auto _ : s) {
    for (auto& x : p) x = new Obj();
    benchmark::DoNotOptimize(p);
    for (auto* x : p) delete x;
  }
  s.SetItemsProcessed(s.iterations() * kBatch);
}
BENCHMARK(BM_NewDelete_AllocFree);

// Producer on a second thread, consumer in the benchmark loop: items moved per second.
constexpr std::int64_t kItems = 1 << 20;

void BM_Spsc_TwoThreads(benchmark::State& s) {
  static tape::rt::SpscQueue<std::uint64_t, 4096> q;
  for (auto _ : s) {
    std::thread prod([] {
      for (std::int64_t i = 0; i < kItems;)
        if (q.try_push(static_cast<std::uint64_t>(i))) ++i;
    });
    std::uint64_t v, sum = 0;
    for (std::int64_t n = 0; n < kItems;)
      if (q.try_pop(v)) {
        sum += v;
        ++n;
      }
    prod.join();
    benchmark::DoNotOptimize(sum);
  }
  s.SetItemsProcessed(s.iterations() * kItems);
}
BENCHMARK(BM_Spsc_TwoThreads)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_MutexDeque_TwoThreads(benchmark::State& s) {
  static std::mutex m;
  static std::deque<std::uint64_t> q;
  for (auto _ : s) {
    std::thread prod([] {
      for (std::int64_t i = 0; i < kItems; ++i) {
        std::lock_guard<std::mutex> l(m);
        q.push_back(static_cast<std::uint64_t>(i));
      }
    });
    std::uint64_t sum = 0;
    for (std::int64_t n = 0; n < kItems;) {
      std::lock_guard<std::mutex> l(m);
      if (!q.empty()) {
        sum += q.front();
        q.pop_front();
        ++n;
      }
    }
    prod.join();
    benchmark::DoNotOptimize(sum);
  }
  s.SetItemsProcessed(s.iterations() * kItems);
}
BENCHMARK(BM_MutexDeque_TwoThreads)->UseRealTime()->Unit(benchmark::kMillisecond);

// The same queues on one thread (push then pop): the cost without contention.
void BM_Spsc_OneThread(benchmark::State& s) {
  static tape::rt::SpscQueue<std::uint64_t, 1024> q;
  std::uint64_t v = 0;
  for (auto _ : s) {
    for (int i = 0; i < kBatch; ++i) q.try_push(static_cast<std::uint64_t>(i));
    for (int i = 0; i < kBatch; ++i) q.try_pop(v);
    benchmark::DoNotOptimize(v);
  }
  s.SetItemsProcessed(s.iterations() * kBatch);
}
BENCHMARK(BM_Spsc_OneThread);

void BM_MutexDeque_OneThread(benchmark::State& s) {
  std::mutex m;
  std::deque<std::uint64_t> q;
  std::uint64_t v = 0;
  for (auto _ : s) {
    for (int i = 0; i < kBatch; ++i) {
      std::lock_guard<std::mutex> l(m);
      q.push_back(static_cast<std::uint64_t>(i));
    }
    for (int i = 0; i < kBatch; ++i) {
      std::lock_guard<std::mutex> l(m);
      v = q.front();
      q.pop_front();
    }
    benchmark::DoNotOptimize(v);
  }
  s.SetItemsProcessed(s.iterations() * kBatch);
}
BENCHMARK(BM_MutexDeque_OneThread);

void BM_FixedHeap_PushPop(benchmark::State& s) {
  static tape::rt::FixedBinaryHeap<std::uint32_t, 4096> h;
  std::uint32_t x = 12345;
  for (auto _ : s) {
    for (int i = 0; i < 1024; ++i) {
      x = x * 1664525u + 1013904223u;
      h.push(x >> 8);
    }
    while (!h.empty()) benchmark::DoNotOptimize(h.pop());
  }
  s.SetItemsProcessed(s.iterations() * 1024);
}
BENCHMARK(BM_FixedHeap_PushPop);

// Console output plus a record of items/s per benchmark for the ratio lines.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      auto it = r.counters.find("items_per_second");
      if (it != r.counters.end()) rate[r.benchmark_name()] = it->second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> rate;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  RatioReporter rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  auto ratio = [&](const char* ours, const char* base) {
    auto a = rep.rate.find(ours), b = rep.rate.find(base);
    if (a == rep.rate.end() || b == rep.rate.end() || b->second <= 0) return;
    std::printf("ratio %-28s / %-32s = %6.2fx  (%.3g vs %.3g ops/s)\n", ours, base,
                a->second / b->second, a->second, b->second);
  };
  ratio("BM_Pool_AllocFree", "BM_NewDelete_AllocFree");
  ratio("BM_Spsc_TwoThreads/real_time", "BM_MutexDeque_TwoThreads/real_time");
  ratio("BM_Spsc_OneThread", "BM_MutexDeque_OneThread");
  return 0;
}
