// The TSP solvers: trivial sizes and error codes, exactness against Held–Karp on small random
// instances (open path and closed tour; Euclidean, random symmetric, and tie-heavy integer
// matrices), validity on larger ones, determinism, no heap in solve, warm start, budgets and the
// deadline hook.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

#include "held_karp.h"  // tests/support
#include "tape/planner/tsp.h"
#include "tape/rt/alloc_guard.h"
#include "tape/rt/memory_plan.h"
#include "tape/rt/prng.h"

using namespace tape::planner;
using tape::rt::AllocGuard;
using tape::rt::Carver;
using tape::rt::MemoryBlock;
using tape::rt::MemoryPlan;
using tape::rt::Rng;

namespace {

// Both solvers carved from one memory plan, as the global cycle will do it.
struct Solvers {
  MemoryPlan plan;
  MemoryBlock block;
  TspSolver tsp;
  TspBaseline base;
  explicit Solvers(TspLimits limits = {}) {
    TspSolver::plan(plan, limits);
    TspBaseline::plan(plan, limits);
    block = MemoryBlock::allocate(plan.total_bytes());
    Carver carver(plan, block);
    EXPECT_TRUE(tsp.init(carver, limits));
    EXPECT_TRUE(base.init(carver, limits));
    EXPECT_TRUE(carver.complete()) << carver.error();
  }
};

enum class Kind { kEuclidean, kRandom, kTies };

std::vector<double> make_instance(Kind kind, int n, std::uint64_t seed,
                                  std::vector<double>* xy = nullptr) {
  Rng rng(seed, 17);
  std::vector<double> c(static_cast<std::size_t>(n) * n, 0.0);
  std::vector<double> pts(2 * static_cast<std::size_t>(n));
  for (auto& v : pts) v = rng.uniform(0.0, 1000.0);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      double d = 0.0;
      switch (kind) {
        case Kind::kEuclidean:
          d = std::hypot(pts[2 * i] - pts[2 * j], pts[2 * i + 1] - pts[2 * j + 1]);
          break;
        case Kind::kRandom: d = rng.uniform(1.0, 100.0); break;
        case Kind::kTies: d = 1.0 + rng.below(5); break;
      }
      c[static_cast<std::size_t>(i) * n + j] = c[static_cast<std::size_t>(j) * n + i] = d;
    }
  }
  if (xy) *xy = pts;
  return c;
}

double path_length(const std::vector<double>& c, int n, const std::vector<std::int32_t>& order,
                   bool closed) {
  double len = 0.0;
  for (int i = 0; i + 1 < n; ++i) len += c[static_cast<std::size_t>(order[i]) * n + order[i + 1]];
  if (closed && n >= 2) len += c[static_cast<std::size_t>(order[n - 1]) * n + order[0]];
  return len;
}

bool is_permutation(const std::vector<std::int32_t>& order, int n) {
  std::vector<int> seen(static_cast<std::size_t>(n), 0);
  for (int i = 0; i < n; ++i) {
    if (order[i] < 0 || order[i] >= n || seen[order[i]]++) return false;
  }
  return true;
}

// Checks a successful open-path result; returns its recomputed length.
double check_open(const TspResult& r, const std::vector<double>& c, int n, int s, int e,
                  const std::vector<std::int32_t>& order) {
  EXPECT_EQ(r.status, TspStatus::kOk) << to_string(r.status);
  EXPECT_TRUE(is_permutation(order, n));
  EXPECT_EQ(order[0], s);
  EXPECT_EQ(order[n - 1], e);
  const double len = path_length(c, n, order, false);
  EXPECT_NEAR(r.length, len, 1e-9 * (1.0 + len));
  return len;
}

bool same_length(double a, double b) { return std::fabs(a - b) <= 1e-9 * (1.0 + std::fabs(b)); }

const char* kind_name(Kind k) {
  return k == Kind::kEuclidean ? "euclidean" : k == Kind::kRandom ? "random" : "ties";
}

}  // namespace

TEST(Tsp, TrivialSizes) {
  Solvers sv;
  const TspBudget budget;
  std::vector<std::int32_t> out(8, -7);
  // n = 0: fine, nothing written.
  TspResult r = sv.tsp.solve_closed(static_cast<const double*>(nullptr), 0, {}, budget, out.data());
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(out[0], -7);
  r = sv.tsp.solve_open(static_cast<const double*>(nullptr), 0, 0, 0, {}, budget, nullptr);
  EXPECT_TRUE(r.ok());

  const std::vector<double> one{0.0};
  r = sv.tsp.solve_closed(one.data(), 1, {}, budget, out.data());
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(out[0], 0);
  EXPECT_EQ(r.length, 0.0);
  r = sv.tsp.solve_open(one.data(), 1, 0, 0, {}, budget, out.data());
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(out[0], 0);

  // n = 2: drone and home, no viewpoint left.
  const std::vector<double> two{0.0, 3.0, 3.0, 0.0};
  r = sv.tsp.solve_open(two.data(), 2, 1, 0, {}, budget, out.data());
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(out[0], 1);
  EXPECT_EQ(out[1], 0);
  EXPECT_EQ(r.length, 3.0);
  r = sv.tsp.solve_closed(two.data(), 2, {}, budget, out.data());
  EXPECT_EQ(r.length, 6.0);

  // n = 3 (one viewpoint: the FUEL crash) and n = 4, every start/end pair, both solvers.
  for (int n = 3; n <= 5; ++n) {
    const auto c = make_instance(Kind::kEuclidean, n, 100 + n);
    for (int s = 0; s < n; ++s) {
      for (int e = 0; e < n; ++e) {
        std::vector<std::int32_t> o(n, -1);
        r = sv.tsp.solve_open(c.data(), n, s, e, {}, budget, o.data());
        ASSERT_TRUE(r.ok());
        EXPECT_TRUE(is_permutation(o, n));
        EXPECT_EQ(o[0], s);
        if (s != e) {
          EXPECT_EQ(o[n - 1], e);
          EXPECT_TRUE(same_length(r.length, tape::test::held_karp_open(c, n, s, e)));
        } else {  // start == end: the closed tour from start
          EXPECT_TRUE(same_length(r.length, tape::test::held_karp_closed(c, n)));
        }
        r = sv.base.solve_open(c.data(), n, s, e, {}, budget, o.data());
        ASSERT_TRUE(r.ok());
        EXPECT_TRUE(is_permutation(o, n));
        EXPECT_EQ(o[0], s);
        if (s != e) {
          EXPECT_EQ(o[n - 1], e);
        }
      }
    }
    std::vector<std::int32_t> o(n, -1);
    r = sv.tsp.solve_closed(c.data(), n, {}, budget, o.data());
    EXPECT_TRUE(is_permutation(o, n));
    EXPECT_EQ(o[0], 0);
    EXPECT_TRUE(same_length(r.length, tape::test::held_karp_closed(c, n)));
  }
}

TEST(Tsp, ErrorsAreCodesAndLeaveTheOutputAlone) {
  const TspBudget budget;
  std::vector<std::int32_t> out(300, -7);
  const auto c = make_instance(Kind::kEuclidean, 20, 1);
  auto untouched = [&] { return std::all_of(out.begin(), out.end(), [](int v) { return v == -7; }); };

  TspSolver fresh;  // never initialised
  EXPECT_EQ(fresh.solve_closed(c.data(), 20, {}, budget, out.data()).status,
            TspStatus::kNotInitialised);
  {
    MemoryPlan plan;
    const TspLimits bad{0, 10};
    TspSolver::plan(plan, bad);
    EXPECT_EQ(plan.entry_count(), 0u);
    MemoryBlock block = MemoryBlock::allocate(64);
    Carver carver(plan, block);
    EXPECT_FALSE(fresh.init(carver, bad));
    EXPECT_FALSE(TspSolver::valid(TspLimits{256, 0}));
    EXPECT_FALSE(TspSolver::valid(TspLimits{256, 65}));
  }

  Solvers sv(TspLimits{16, 10});
  EXPECT_EQ(sv.tsp.capacity(), 16);
  EXPECT_EQ(sv.tsp.solve_closed(c.data(), 20, {}, budget, out.data()).status,
            TspStatus::kTooManyNodes);
  EXPECT_EQ(sv.base.solve_open(c.data(), 17, 0, 1, {}, budget, out.data()).status,
            TspStatus::kTooManyNodes);
  EXPECT_EQ(sv.tsp.solve_closed(c.data(), -1, {}, budget, out.data()).status,
            TspStatus::kBadArgument);
  EXPECT_EQ(sv.tsp.solve_open(c.data(), 10, 10, 0, {}, budget, out.data()).status,
            TspStatus::kBadArgument);
  EXPECT_EQ(sv.tsp.solve_open(c.data(), 10, 0, -1, {}, budget, out.data()).status,
            TspStatus::kBadArgument);
  EXPECT_EQ(sv.tsp.solve_open(static_cast<const double*>(nullptr), 10, 0, 1, {}, budget, out.data()).status,
            TspStatus::kBadArgument);
  EXPECT_EQ(sv.tsp.solve_open(c.data(), 10, 0, 1, {}, budget, nullptr).status,
            TspStatus::kBadArgument);
  EXPECT_EQ(sv.tsp.solve_open(c.data(), 10, 0, 1, TspWarmStart{nullptr, nullptr, 3}, budget, out.data()).status,
            TspStatus::kBadArgument);

  for (int n : {2, 3, 12}) {
    auto bad = make_instance(Kind::kRandom, n, 5);
    bad[static_cast<std::size_t>(n) * (n - 1) + 0] = std::nan("");
    EXPECT_EQ(sv.tsp.solve_closed(bad.data(), n, {}, budget, out.data()).status, TspStatus::kBadCost) << n;
    bad[static_cast<std::size_t>(n) * (n - 1) + 0] = std::numeric_limits<double>::infinity();
    EXPECT_EQ(sv.base.solve_open(bad.data(), n, 0, 1, {}, budget, out.data()).status, TspStatus::kBadCost) << n;
  }

  for (int n : {3, 12}) {
    auto asym = make_instance(Kind::kEuclidean, n, 6);
    asym[1] += 1.0;  // cost[0][1] != cost[1][0]
    EXPECT_EQ(sv.tsp.solve_open(asym.data(), n, 0, 2, {}, budget, out.data()).status, TspStatus::kBadCost) << n;
  }

  const std::int32_t ids[10] = {5, 6, 7, 8, 9, 10, 11, 12, 13, 5};  // 5 twice
  const std::int32_t prev[3] = {5, 6, 7};
  const auto c10 = make_instance(Kind::kEuclidean, 10, 1);
  EXPECT_EQ(sv.tsp.solve_open(c10.data(), 10, 0, 1, TspWarmStart{ids, prev, 3}, budget, out.data()).status,
            TspStatus::kDuplicateId);
  EXPECT_TRUE(untouched());
}

// The open path must be exactly optimal on small instances: the figure the global cycle relies
// on when only a handful of viewpoints are left.
TEST(Tsp, OpenPathIsOptimalAgainstHeldKarp) {
  Solvers sv;
  TspBudget budget;
  int instances = 0;
  for (Kind kind : {Kind::kEuclidean, Kind::kRandom, Kind::kTies}) {
    for (int n = 4; n <= 12; ++n) {
      for (int rep = 0; rep < 40; ++rep) {
        const std::uint64_t seed = 1000u * n + rep + 7919u * static_cast<unsigned>(kind);
        const auto c = make_instance(kind, n, seed);
        Rng pick(seed, 3);
        const int s = static_cast<int>(pick.below(n));
        int e = static_cast<int>(pick.below(n - 1));
        if (e >= s) ++e;
        budget.seed = seed;
        std::vector<std::int32_t> order(n);
        const TspResult r = sv.tsp.solve_open(c.data(), n, s, e, {}, budget, order.data());
        const double len = check_open(r, c, n, s, e, order);
        const double opt = tape::test::held_karp_open(c, n, s, e);
        EXPECT_TRUE(same_length(len, opt))
            << kind_name(kind) << " n " << n << " seed " << seed << ": " << len << " vs optimum " << opt;
        ++instances;
      }
    }
  }
  EXPECT_EQ(instances, 3 * 9 * 40);
}

TEST(Tsp, ClosedTourIsOptimalAgainstHeldKarp) {
  Solvers sv;
  TspBudget budget;
  for (Kind kind : {Kind::kEuclidean, Kind::kRandom, Kind::kTies}) {
    for (int n = 4; n <= 11; ++n) {
      for (int rep = 0; rep < 15; ++rep) {
        const std::uint64_t seed = 50000u + 1000u * n + rep + 7919u * static_cast<unsigned>(kind);
        const auto c = make_instance(kind, n, seed);
        budget.seed = seed;
        std::vector<std::int32_t> order(n);
        const TspResult r = sv.tsp.solve_closed(c.data(), n, {}, budget, order.data());
        ASSERT_TRUE(r.ok());
        ASSERT_TRUE(is_permutation(order, n));
        EXPECT_EQ(order[0], 0);
        const double len = path_length(c, n, order, true);
        EXPECT_NEAR(r.length, len, 1e-9 * len);
        EXPECT_TRUE(same_length(len, tape::test::held_karp_closed(c, n)))
            << kind_name(kind) << " n " << n << " seed " << seed;
      }
    }
  }
}

TEST(Tsp, LargerInstancesAreValidAndBeatTheBaseline) {
  Solvers sv;
  TspBudget budget;
  double ours_sum = 0.0, base_sum = 0.0;
  for (int n : {20, 64, 100, 180, 256}) {
    for (Kind kind : {Kind::kEuclidean, Kind::kRandom}) {
      const auto c = make_instance(kind, n, 77u + n);
      for (bool open : {true, false}) {
        std::vector<std::int32_t> a(n), b(n);
        const int s = n / 3, e = n - 1;
        budget.seed = 9u + n;
        TspResult ra, rb;
        if (open) {
          ra = sv.tsp.solve_open(c.data(), n, s, e, {}, budget, a.data());
          rb = sv.base.solve_open(c.data(), n, s, e, {}, budget, b.data());
          check_open(ra, c, n, s, e, a);
          check_open(rb, c, n, s, e, b);
        } else {
          ra = sv.tsp.solve_closed(c.data(), n, {}, budget, a.data());
          rb = sv.base.solve_closed(c.data(), n, {}, budget, b.data());
          ASSERT_TRUE(ra.ok() && rb.ok());
          EXPECT_TRUE(is_permutation(a, n) && is_permutation(b, n));
          EXPECT_NEAR(ra.length, path_length(c, n, a, true), 1e-9 * ra.length);
          EXPECT_NEAR(rb.length, path_length(c, n, b, true), 1e-9 * rb.length);
        }
        EXPECT_EQ(ra.stopped_by, TspStop::kBudget);
        EXPECT_EQ(ra.kicks, budget.max_kicks);
        EXPECT_EQ(rb.stopped_by, TspStop::kConverged);
        EXPECT_LE(ra.length, ra.initial_length);
        EXPECT_LE(ra.length, rb.length * (1.0 + 1e-12)) << n << " " << kind_name(kind) << " open " << open;
        ours_sum += ra.length;
        base_sum += rb.length;
      }
    }
  }
  // Or-3opt with kicks must do clearly better than 2-opt on the whole set.
  EXPECT_LT(ours_sum, 0.97 * base_sum) << ours_sum << " vs baseline " << base_sum;
}

TEST(Tsp, SameSeedSameTourBitForBit) {
  Solvers sv;
  Solvers other;
  const int n = 150;
  const auto c = make_instance(Kind::kEuclidean, n, 4242);
  std::vector<float> cf(c.begin(), c.end());
  TspBudget budget;
  budget.seed = 99;
  std::vector<std::int32_t> a(n), b(n), d(n);
  const TspResult ra = sv.tsp.solve_open(c.data(), n, 3, 7, {}, budget, a.data());
  sv.tsp.solve_closed(c.data(), n, {}, budget, d.data());  // something else in between
  const TspResult rb = sv.tsp.solve_open(c.data(), n, 3, 7, {}, budget, b.data());
  const TspResult rc = other.tsp.solve_open(c.data(), n, 3, 7, {}, budget, d.data());
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, d);
  EXPECT_EQ(ra.length, rb.length);  // exactly
  EXPECT_EQ(ra.length, rc.length);
  EXPECT_EQ(ra.evaluations, rb.evaluations);
  EXPECT_EQ(ra.moves, rc.moves);
  EXPECT_EQ(ra.improvements, rc.improvements);

  std::vector<std::int32_t> f1(n), f2(n);
  const TspResult rf1 = sv.tsp.solve_closed(cf.data(), n, {}, budget, f1.data());
  const TspResult rf2 = other.tsp.solve_closed(cf.data(), n, {}, budget, f2.data());
  EXPECT_EQ(f1, f2);
  EXPECT_EQ(rf1.length, rf2.length);

  // The seed drives the kicks: different seeds explore differently (at least one of several
  // differs in its work).
  bool any_differs = false;
  for (std::uint64_t seed = 100; seed < 104 && !any_differs; ++seed) {
    budget.seed = seed;
    const TspResult rs = sv.tsp.solve_open(c.data(), n, 3, 7, {}, budget, b.data());
    any_differs = rs.evaluations != ra.evaluations || b != a;
  }
  EXPECT_TRUE(any_differs);
}

TEST(Tsp, NoHeapInSolveAfterInit) {
  Solvers sv;
  const int n = 256;
  std::vector<std::vector<double>> cd;
  std::vector<std::vector<float>> cf;
  for (int round = 0; round < 5; ++round) {  // shrinking problems, as frontiers get explored
    cd.push_back(make_instance(Kind::kEuclidean, n - 40 * round, 31337u + round));
    cf.emplace_back(cd.back().begin(), cd.back().end());
  }
  std::vector<std::int32_t> ids(n), out(n), prev(n);
  for (int i = 0; i < n; ++i) ids[i] = 1000 + 3 * i;
  TspBudget budget;
  budget.max_kicks = 200;
  {
    AllocGuard guard;
    for (int round = 0; round < 5; ++round) {
      budget.seed = static_cast<std::uint64_t>(round);
      const int m = n - 40 * round;
      const double* c = cd[round].data();
      const float* f = cf[round].data();
      TspResult r = sv.tsp.solve_open(c, m, 0, m - 1, {}, budget, out.data());
      EXPECT_TRUE(r.ok());
      for (int i = 0; i < m; ++i) prev[i] = ids[out[i]];
      r = sv.tsp.solve_open(c, m, 0, m - 1, TspWarmStart{ids.data(), prev.data(), m}, budget, out.data());
      EXPECT_TRUE(r.ok());
      EXPECT_EQ(r.warm_kept, m - 2);
      r = sv.tsp.solve_closed(f, m, {}, budget, out.data());
      EXPECT_TRUE(r.ok());
      r = sv.base.solve_open(f, m, 1, 2, {}, budget, out.data());
      EXPECT_TRUE(r.ok());
      r = sv.base.solve_closed(c, m, TspWarmStart{ids.data(), prev.data(), m}, budget, out.data());
      EXPECT_TRUE(r.ok());
      r = sv.tsp.solve_closed(c, n + 1, {}, budget, out.data());  // refused: also heap-free
      EXPECT_EQ(r.status, TspStatus::kTooManyNodes);
    }
    EXPECT_EQ(guard.allocations(), 0u) << guard.describe();
  }
  EXPECT_TRUE(tape::rt::alloc_hooks_linked());
}

TEST(Tsp, WarmStartKeepsOrderDropsGoneInsertsNew) {
  Solvers sv;
  const int n = 60;
  const auto c = make_instance(Kind::kEuclidean, n, 8);
  std::vector<std::int32_t> ids(n), out(n);
  for (int i = 0; i < n; ++i) ids[i] = 500 + i;
  const TspBudget budget;
  TspResult r = sv.tsp.solve_open(c.data(), n, 0, 1, {}, budget, out.data());
  ASSERT_TRUE(r.ok());
  std::vector<std::int32_t> prev(n);
  for (int i = 0; i < n; ++i) prev[i] = ids[out[i]];

  // Next cycle: nodes 10..19 explored (gone), 8 new ones, and the indices shuffled.
  std::vector<int> keep;  // old node index for each new index, -1: new node
  for (int i = 0; i < n; ++i)
    if (i < 10 || i >= 20) keep.push_back(i);
  for (int i = 0; i < 8; ++i) keep.push_back(-1);
  Rng rng(5);
  for (std::size_t i = keep.size() - 1; i > 1; --i) std::swap(keep[i], keep[1 + rng.below(static_cast<std::uint32_t>(i))]);
  const int m = static_cast<int>(keep.size());
  std::vector<double> xy;
  make_instance(Kind::kEuclidean, n, 8, &xy);
  std::vector<double> nxy(2 * static_cast<std::size_t>(m));
  std::vector<std::int32_t> nids(m);
  int fresh = 0;
  for (int i = 0; i < m; ++i) {
    if (keep[i] >= 0) {
      nxy[2 * i] = xy[2 * keep[i]];
      nxy[2 * i + 1] = xy[2 * keep[i] + 1];
      nids[i] = ids[keep[i]];
    } else {
      nxy[2 * i] = 37.0 * fresh + 100.0;
      nxy[2 * i + 1] = 500.0 + 11.0 * fresh;
      nids[i] = 9000 + fresh++;
    }
  }
  std::vector<double> nc(static_cast<std::size_t>(m) * m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      nc[static_cast<std::size_t>(i) * m + j] = std::hypot(nxy[2 * i] - nxy[2 * j], nxy[2 * i + 1] - nxy[2 * j + 1]);
  // The drone (old ID 500) is still new index 0 and home (old ID 501) moved to index `home`.
  const int home = static_cast<int>(std::find(nids.begin(), nids.end(), 501) - nids.begin());
  ASSERT_EQ(keep[0], 0);
  std::vector<std::int32_t> o(m);
  TspBudget none;
  none.max_kicks = 0;
  r = sv.tsp.solve_open(nc.data(), m, 0, home, TspWarmStart{nids.data(), prev.data(), n}, none, o.data());
  check_open(r, nc, m, 0, home, o);
  EXPECT_EQ(r.warm_kept, n - 2 - 10);
  EXPECT_EQ(r.warm_inserted, 8);
  EXPECT_EQ(r.kicks, 0);
  EXPECT_LE(r.length, r.initial_length);

  // A cold start reports no warm placement.
  const auto cold = sv.tsp.solve_open(nc.data(), m, 0, home, {}, none, o.data());
  EXPECT_EQ(cold.warm_kept, 0);
  EXPECT_EQ(cold.warm_inserted, 0);
}

// Warm start pays off: after a small change (the drone moved, 5 of 100 viewpoints replaced), the
// previous tour with a quarter of the kicks is as good as a cold solve with all of them, and at
// the same small budget (or none) it is clearly better than a cold start. Averaged over 20
// instances so the test is about the method, not one draw. Measured when written (40 instances,
// relative to cold with the full default budget of 500 kicks): warm with ¼ of it +0.05 %, with ½
// −0.03 %; at ⅛: warm +0.25 %, cold +0.43 %; no kicks: warm +0.7 %, cold +2.3 %. Ignoring the
// previous order (the warm start broken) fails every comparison below.
TEST(Tsp, WarmStartReachesColdQualityWithLessWork) {
  Solvers sv;
  const int n = 100;
  const TspBudget full;  // the default budget
  double warm_q = 0, cold_full = 0, warm_e = 0, cold_e = 0, warm_0 = 0, cold_0 = 0, warm_w = 0;
  std::int64_t warm_q_work = 0, cold_full_work = 0;
  auto matrix = [](const std::vector<double>& p, int m) {
    std::vector<double> c(static_cast<std::size_t>(m) * m);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j)
        c[static_cast<std::size_t>(i) * m + j] = std::hypot(p[2 * i] - p[2 * j], p[2 * i + 1] - p[2 * j + 1]);
    return c;
  };
  for (int inst = 0; inst < 20; ++inst) {
    std::vector<double> xy;
    make_instance(Kind::kEuclidean, n, 300u + inst, &xy);
    std::vector<std::int32_t> ids(n), out(n);
    std::iota(ids.begin(), ids.end(), 0);
    const auto c0 = matrix(xy, n);
    TspBudget b = full;
    b.seed = 1u + inst;
    ASSERT_TRUE(sv.tsp.solve_open(c0.data(), n, 0, 1, {}, b, out.data()).ok());
    const std::vector<std::int32_t> prev(out.begin(), out.end());
    // The drone (node 0) moved a little; 5 viewpoints were explored and 5 new ones appeared (their
    // slots get new IDs 1000+ and new positions).
    std::vector<double> xy2 = xy;
    xy2[0] += 15.0;
    xy2[1] -= 10.0;
    Rng rng(700u + inst);
    std::vector<std::int32_t> ids2 = ids;
    for (int k = 0; k < 5; ++k) {
      const int v = 2 + static_cast<int>(rng.below(n - 2));
      ids2[v] = 1000 + k;
      xy2[2 * v] = rng.uniform(0.0, 1000.0);
      xy2[2 * v + 1] = rng.uniform(0.0, 1000.0);
    }
    const auto c1 = matrix(xy2, n);
    const TspWarmStart warm{ids2.data(), prev.data(), n};
    std::vector<std::int32_t> o(n);
    auto solve = [&](const TspWarmStart& w, int kicks) {
      TspBudget bb = b;
      bb.max_kicks = kicks;
      const TspResult r = sv.tsp.solve_open(c1.data(), n, 0, 1, w, bb, o.data());
      check_open(r, c1, n, 0, 1, o);
      return r;
    };
    const TspResult wq = solve(warm, full.max_kicks / 4);
    EXPECT_GE(wq.warm_inserted, 1);
    EXPECT_EQ(wq.warm_kept + wq.warm_inserted, n - 2);
    const TspResult cf = solve({}, full.max_kicks);
    warm_q += wq.length;
    cold_full += cf.length;
    warm_q_work += wq.evaluations;
    cold_full_work += cf.evaluations;
    warm_e += solve(warm, full.max_kicks / 8).length;
    cold_e += solve({}, full.max_kicks / 8).length;
    warm_0 += solve(warm, 0).length;
    cold_0 += solve({}, 0).length;
    // The global cycle's budget (GlobalConfig::tsp_warm_kicks): warm_kicks plus the share of
    // max_kicks that the new nodes call for, rounded up; a cold solve gets max_kicks.
    {
      TspBudget wb = b;
      wb.warm_kicks = full.max_kicks / 5;
      const TspResult ws = sv.tsp.solve_open(c1.data(), n, 0, 1, warm, wb, o.data());
      check_open(ws, c1, n, 0, 1, o);
      const int placed = ws.warm_kept + ws.warm_inserted;
      const int expect = wb.warm_kicks + ((full.max_kicks - wb.warm_kicks) * ws.warm_inserted + placed - 1) / placed;
      EXPECT_EQ(ws.kick_budget, std::min(expect, full.max_kicks));
      EXPECT_EQ(ws.kicks, ws.kick_budget);
      warm_w += ws.length;
      const TspResult cs = sv.tsp.solve_open(c1.data(), n, 0, 1, {}, wb, o.data());
      EXPECT_EQ(cs.kick_budget, full.max_kicks);
    }
  }
  EXPECT_LE(warm_w, cold_full * 1.0015) << "warm, warm_kicks budget " << warm_w << " vs cold, full budget " << cold_full;
  EXPECT_LE(warm_q, cold_full * 1.0015) << "warm, 1/4 budget " << warm_q << " vs cold, full budget " << cold_full;
  EXPECT_LT(warm_q_work * 3, cold_full_work) << warm_q_work << " vs " << cold_full_work << " evaluations";
  EXPECT_LT(warm_e, cold_e) << "at 1/8 budget: warm " << warm_e << " vs cold " << cold_e;
  EXPECT_LT(warm_0, cold_0 * 0.995) << "descent only: warm " << warm_0 << " vs cold " << cold_0;
}

namespace {
struct DeadlineCounter {
  int calls = 0;
  int stop_at = 0;
};
bool count_deadline(void* ctx) {
  auto* d = static_cast<DeadlineCounter*>(ctx);
  return ++d->calls >= d->stop_at;
}
}  // namespace

TEST(Tsp, BudgetsStallWorkCapAndDeadline) {
  Solvers sv;
  const int n = 120;
  const auto c = make_instance(Kind::kEuclidean, n, 12);
  std::vector<std::int32_t> o(n);
  TspBudget b;
  b.max_kicks = 0;
  TspResult r = sv.tsp.solve_open(c.data(), n, 0, 1, {}, b, o.data());
  check_open(r, c, n, 0, 1, o);
  EXPECT_EQ(r.kicks, 0);
  EXPECT_EQ(r.stopped_by, TspStop::kBudget);
  const double descent_only = r.length;

  b.max_kicks = 300;
  r = sv.tsp.solve_open(c.data(), n, 0, 1, {}, b, o.data());
  EXPECT_EQ(r.kicks, 300);
  EXPECT_EQ(r.stopped_by, TspStop::kBudget);
  EXPECT_LT(r.length, descent_only);
  EXPECT_GT(r.improvements, 0);
  EXPECT_LE(r.improvements, r.kicks);

  b.max_kicks = 100000;
  b.stall_kicks = 50;
  r = sv.tsp.solve_open(c.data(), n, 0, 1, {}, b, o.data());
  check_open(r, c, n, 0, 1, o);
  EXPECT_EQ(r.stopped_by, TspStop::kConverged);
  EXPECT_LT(r.kicks, 100000);

  b.stall_kicks = 0;
  b.max_evaluations = 2000;  // less than the first descent needs
  r = sv.tsp.solve_open(c.data(), n, 0, 1, {}, b, o.data());
  check_open(r, c, n, 0, 1, o);
  EXPECT_EQ(r.stopped_by, TspStop::kWorkCap);
  EXPECT_LE(r.evaluations, 2000 + 2 * 10 * 21);  // at most one node's search past the cap
  b.max_evaluations = 100;  // 2-opt's descent is cheaper
  r = sv.base.solve_open(c.data(), n, 0, 1, {}, b, o.data());
  check_open(r, c, n, 0, 1, o);
  EXPECT_EQ(r.stopped_by, TspStop::kWorkCap);

  // The deadline check: called after the first descent and every deadline_every kicks.
  b = TspBudget{};
  b.max_kicks = 100000;
  b.deadline_every = 8;
  DeadlineCounter dl;
  dl.stop_at = 4;
  b.deadline = count_deadline;
  b.deadline_ctx = &dl;
  r = sv.tsp.solve_open(c.data(), n, 0, 1, {}, b, o.data());
  check_open(r, c, n, 0, 1, o);
  EXPECT_EQ(r.stopped_by, TspStop::kDeadline);
  EXPECT_EQ(dl.calls, 4);
  EXPECT_EQ(r.kicks, 3 * 8);
}

TEST(Tsp, MemoryIsWhatTheHeaderSays) {
  // 30 + 12k bytes per node plus at most a cache line of padding per piece (10 pieces).
  for (const TspLimits l : {TspLimits{}, TspLimits{64, 8}, TspLimits{1000, 12}}) {
    MemoryPlan plan;
    TspSolver::plan(plan, l);
    const std::size_t per_node = 30 + 12 * static_cast<std::size_t>(l.neighbours);
    EXPECT_GE(plan.total_bytes(), per_node * l.max_nodes);
    EXPECT_LE(plan.total_bytes(), per_node * l.max_nodes + 10 * 64);
    EXPECT_EQ(plan.bytes_with_prefix("tsp."), per_node * l.max_nodes);
  }
}

TEST(Tsp, CapacityAndNeighbourLimits) {
  // Exactly at capacity, and candidate lists longer than n - 1.
  Solvers sv(TspLimits{40, 64});
  const auto c = make_instance(Kind::kRandom, 40, 3);
  std::vector<std::int32_t> o(40);
  const TspResult r = sv.tsp.solve_open(c.data(), 40, 5, 6, {}, TspBudget{}, o.data());
  check_open(r, c, 40, 5, 6, o);
  const auto small = make_instance(Kind::kEuclidean, 7, 3);
  std::vector<std::int32_t> p(7);
  const TspResult rs = sv.tsp.solve_open(small.data(), 7, 2, 3, {}, TspBudget{}, p.data());
  check_open(rs, small, 7, 2, 3, p);
  EXPECT_TRUE(same_length(rs.length, tape::test::held_karp_open(small, 7, 2, 3)));
}

TEST(Tsp, FloatMatrixMatchesDouble) {
  Solvers sv;
  const int n = 90;
  const auto c = make_instance(Kind::kEuclidean, n, 21);
  std::vector<float> cf(c.begin(), c.end());
  std::vector<double> cd(cf.begin(), cf.end());  // the same values, as doubles
  std::vector<std::int32_t> a(n), b(n);
  const TspResult rf = sv.tsp.solve_open(cf.data(), n, 0, 1, {}, TspBudget{}, a.data());
  const TspResult rd = sv.tsp.solve_open(cd.data(), n, 0, 1, {}, TspBudget{}, b.data());
  EXPECT_EQ(a, b) << "the float path reads the same values as the double path";
  EXPECT_EQ(rf.length, rd.length);
}
