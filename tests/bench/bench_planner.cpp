// Benchmarks of the tether model and RRT-Rope on exact box worlds:
//   build/release/tests/bench/bench_planner [--benchmark_min_time=0.2s] [--queries=100]
//   [--astar=10]
//
// Part 1 (Google Benchmark): the tether model's cost per waypoint with 1, 5, 11 and 21 contacts
// (a slalom through 0, 2, 5, 10 pillars, then the drone jittering 2 cm per waypoint), per
// waypoint over whole random flights, and the RRT's nearest-neighbour grid against brute force.
// Part 2 (table): RRT-Rope queries on stope-scale halls, 100 × 60 × 40 m, of increasing clutter,
// Ξ^E = the hall inflated by a 0.5 m robot radius: query time p50/p99/max, length against the
// straight-line lower bound |start − goal| and against a reference: grid A* (0.5 m cells,
// 26-connected, cells free with a half-diagonal margin so its moves are collision-free) followed
// by the same rope shortcut with tight tolerance. Absolute times on this shared machine are noise;
// the ratios and percentiles are the figures.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <queue>
#include <string>
#include <vector>

#include "box_world.h"
#include "random_world.h"
#include "tape/planner/path.h"
#include "tape/planner/rrt.h"
#include "tape/planner/tether.h"
#include "tape/rt/memory_plan.h"

namespace {

using tape::planner::Aabb;
using tape::planner::Vec3;
using tape::test::BoxWorld;
namespace planner = tape::planner;
namespace rt = tape::rt;

template <typename T, typename Limits>
struct Owned {
  rt::MemoryBlock block;
  T obj;
  explicit Owned(const Limits& l) {
    rt::MemoryPlan plan;
    T::plan(plan, l);
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver carver(plan, block);
    obj.init(carver, l);
  }
};

// A slalom through `pillars` pillars (2 contacts each), as in test_tether.cpp.
struct Slalom {
  BoxWorld world{Aabb{Vec3(-6, -6, 0), Vec3(4.0 * 10 + 6, 6, 5)}, 0.1};
  std::vector<Vec3> route;
  explicit Slalom(int pillars) {
    world.set_solid_outside(true);
    for (int i = 0; i < pillars; ++i)
      world.add_box(Vec3(4 * i - 0.5, -1, 0), Vec3(4 * i + 0.5, 1, 5));
    route.emplace_back(-4, 0, 1);
    for (int i = 0; i < pillars; ++i) {
      const double y = i % 2 == 0 ? 2.5 : -2.5;
      route.emplace_back(4 * i - 1, y, 1.5 + 0.1 * i);
      route.emplace_back(4 * i + 1, y, 1.5 + 0.1 * i);
    }
    route.emplace_back(4.0 * pillars, 0, 3.0);
  }
};

void fly(planner::TetherModel& m, const BoxWorld& w, const std::vector<Vec3>& route,
         double spacing) {
  Vec3 p = m.drone();
  for (const Vec3& q : route) {
    const int n = std::max(1, static_cast<int>(std::ceil((q - p).norm() / spacing)));
    for (int i = 1; i <= n; ++i) m.update(w, i == n ? q : Vec3(p + (double(i) / n) * (q - p)));
    p = q;
  }
}

void BM_TetherUpdate(benchmark::State& s) {
  const int pillars = static_cast<int>(s.range(0));
  const Slalom sl(pillars);
  Owned<planner::TetherModel, planner::TetherLimits> t{planner::TetherLimits{}};
  t.obj.reset(sl.route.front());
  fly(t.obj, sl.world, sl.route, 0.05);
  if (t.obj.contact_count() != static_cast<std::size_t>(1 + 2 * pillars)) {
    s.SkipWithError("slalom did not give the expected contacts");
    return;
  }
  const Vec3 end = sl.route.back();
  const std::uint64_t q0 = t.obj.stats().queries;
  std::int64_t k = 0;
  for (auto _ : s) {
    const double dz = (k++ % 2 == 0) ? 0.02 : -0.02;  // a real move each waypoint
    benchmark::DoNotOptimize(t.obj.update(sl.world, end + Vec3(0, 0.01, dz)));
  }
  s.counters["contacts"] = static_cast<double>(t.obj.contact_count());
  s.counters["queries/wp"] = static_cast<double>(t.obj.stats().queries - q0) /
                             static_cast<double>(std::max<std::int64_t>(k, 1));
  s.SetItemsProcessed(s.iterations());
}
BENCHMARK(BM_TetherUpdate)->Arg(0)->Arg(2)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

// Whole seeded flights (400 waypoints, 0.25 m apart) through pillar halls: cost per waypoint.
void BM_TetherFlight(benchmark::State& s) {
  std::vector<BoxWorld> worlds;
  std::vector<std::vector<Vec3>> flights;
  for (int seed = 1; seed <= 8; ++seed) {
    rt::Rng rng(static_cast<std::uint64_t>(seed), 7);
    tape::test::HallSpec hs;
    hs.beams = 0;
    hs.pillar_gap = 0.3;
    worlds.push_back(tape::test::make_hall(rng, hs));
    flights.push_back(
        tape::test::random_flight(worlds.back(), rng, hs.home, tape::test::FlightSpec{}));
  }
  Owned<planner::TetherModel, planner::TetherLimits> t{planner::TetherLimits{}};
  std::int64_t wps = 0;
  std::size_t f = 0;
  for (auto _ : s) {
    const auto& fl = flights[f];
    t.obj.reset(fl.front());
    for (std::size_t i = 1; i < fl.size(); ++i) t.obj.update(worlds[f], fl[i]);
    wps += static_cast<std::int64_t>(fl.size() - 1);
    f = (f + 1) % flights.size();
  }
  s.SetItemsProcessed(wps);
  s.counters["us/wp"] = benchmark::Counter(
      static_cast<double>(wps) * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_TetherFlight)->Unit(benchmark::kMillisecond);

// --- stope-scale halls ---------------------------------------------------------------------------

struct Stope {
  BoxWorld xi;  // Ξ^E: obstacles inflated by the robot radius
  int boxes;
};

Stope make_stope(int clutter, std::uint64_t seed) {
  rt::Rng rng(seed, 5);
  tape::test::HallSpec hs;
  hs.size = Vec3(100, 60, 40);
  hs.pillars = clutter / 3;
  hs.beams = 0;
  hs.floating = clutter - clutter / 3;
  hs.min_side = 2.0;
  hs.max_side = 10.0;
  hs.home = Vec3(3, 3, 3);
  hs.home_clearance = 4.0;
  const BoxWorld w = tape::test::make_hall(rng, hs);
  return Stope{w.inflated(0.5), static_cast<int>(w.boxes().size())};
}

Vec3 free_point(const BoxWorld& w, rt::Rng& rng) {
  const Aabb b = w.bounds();
  for (;;) {
    const Vec3 p = tape::test::uniform_in(rng, b.lo + Vec3::Constant(1), b.hi - Vec3::Constant(1));
    if (w.point_free(p)) return p;
  }
}

// Grid A* (26-connected) over cells whose centres are free with a margin of half a cell diagonal,
// so every move between neighbouring free cells is collision-free; start and goal join the
// nearest free cells by checked segments. Returns the path (empty if none).
class GridAstar {
 public:
  GridAstar(const BoxWorld& w, double cell) : w_(w), cell_(cell) {
    const Vec3 size = w.bounds().size();
    for (int a = 0; a < 3; ++a) n_[a] = static_cast<int>(std::floor(size[a] / cell));
    free_.assign(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2], 0);
    const BoxWorld fat = w.inflated(0.5 * std::sqrt(3.0) * cell);
    for (int z = 0; z < n_[2]; ++z)
      for (int y = 0; y < n_[1]; ++y)
        for (int x = 0; x < n_[0]; ++x) free_[idx(x, y, z)] = fat.point_free(center(x, y, z));
  }
  std::vector<Vec3> plan(const Vec3& s, const Vec3& g) const {
    const int si = nearest_free(s), gi = nearest_free(g);
    if (si < 0 || gi < 0) return {};
    std::vector<float> cost(free_.size(), 1e30f);
    std::vector<int> parent(free_.size(), -1);
    std::vector<char> closed(free_.size(), 0);
    using Item = std::pair<float, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
    const Vec3 gc = center_of(gi);
    cost[static_cast<std::size_t>(si)] = 0;
    open.emplace(static_cast<float>((center_of(si) - gc).norm()), si);
    while (!open.empty()) {
      const int c = open.top().second;
      open.pop();
      if (closed[static_cast<std::size_t>(c)]) continue;
      closed[static_cast<std::size_t>(c)] = 1;
      if (c == gi) break;
      const int cx = c % n_[0], cy = (c / n_[0]) % n_[1], cz = c / (n_[0] * n_[1]);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            if (!dx && !dy && !dz) continue;
            const int x = cx + dx, y = cy + dy, z = cz + dz;
            if (x < 0 || y < 0 || z < 0 || x >= n_[0] || y >= n_[1] || z >= n_[2]) continue;
            const int nb = idx(x, y, z);
            if (!free_[static_cast<std::size_t>(nb)] || closed[static_cast<std::size_t>(nb)])
              continue;
            const float nc =
                cost[static_cast<std::size_t>(c)] +
                static_cast<float>(cell_ * std::sqrt(double(dx * dx + dy * dy + dz * dz)));
            if (nc < cost[static_cast<std::size_t>(nb)]) {
              cost[static_cast<std::size_t>(nb)] = nc;
              parent[static_cast<std::size_t>(nb)] = c;
              open.emplace(nc + static_cast<float>((center_of(nb) - gc).norm()), nb);
            }
          }
    }
    if (!closed[static_cast<std::size_t>(gi)]) return {};
    std::vector<Vec3> p{g};
    for (int c = gi; c >= 0; c = parent[static_cast<std::size_t>(c)]) p.push_back(center_of(c));
    p.push_back(s);
    std::reverse(p.begin(), p.end());
    return p;
  }

 private:
  int idx(int x, int y, int z) const { return (z * n_[1] + y) * n_[0] + x; }
  Vec3 center(int x, int y, int z) const {
    return w_.bounds().lo + cell_ * Vec3(x + 0.5, y + 0.5, z + 0.5);
  }
  Vec3 center_of(int i) const {
    return center(i % n_[0], (i / n_[0]) % n_[1], i / (n_[0] * n_[1]));
  }
  int nearest_free(const Vec3& p) const {
    const Vec3 f = (p - w_.bounds().lo) / cell_;
    const int x0 = static_cast<int>(f.x()), y0 = static_cast<int>(f.y()),
              z0 = static_cast<int>(f.z());
    int best = -1;
    double bd = 1e30;
    for (int dz = -2; dz <= 2; ++dz)
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const int x = x0 + dx, y = y0 + dy, z = z0 + dz;
          if (x < 0 || y < 0 || z < 0 || x >= n_[0] || y >= n_[1] || z >= n_[2]) continue;
          const int i = idx(x, y, z);
          if (!free_[static_cast<std::size_t>(i)] || !w_.segment_free(p, center_of(i))) continue;
          const double d = (center_of(i) - p).norm();
          if (d < bd) {
            bd = d;
            best = i;
          }
        }
    return best;
  }
  const BoxWorld& w_;
  double cell_;
  int n_[3];
  std::vector<char> free_;
};

void BM_Nearest(benchmark::State& s) {
  const bool brute = s.range(0) != 0;
  Stope st = make_stope(100, 1);
  // A goal sealed in a hollow box: the query cannot succeed, so the trees grow to the limit.
  rt::Rng rng(3);
  const Vec3 g = free_point(st.xi, rng);
  const Vec3 lo = g - Vec3::Constant(1.0), hi = g + Vec3::Constant(1.0);
  for (int a = 0; a < 3; ++a) {
    Vec3 l1 = lo, h1 = hi, l2 = lo, h2 = hi;
    h1[a] = lo[a] + 0.2;
    l2[a] = hi[a] - 0.2;
    st.xi.add_box(l1, h1);
    st.xi.add_box(l2, h2);
  }
  planner::RrtLimits lim;
  Owned<planner::RrtRope, planner::RrtLimits> r{lim};
  planner::InlinePath<1024> out;
  planner::RrtConfig cfg;
  cfg.straight_first = false;
  cfg.max_iterations = 100000;
  Vec3 start;
  do start = free_point(st.xi, rng);
  while ((start - g).norm() < 30.0);
  r.obj.plan_path(st.xi, start, g, rng, out, cfg);
  rt::Rng q(4);
  std::vector<Vec3> pts;
  for (int k = 0; k < 1024; ++k)
    pts.push_back(tape::test::uniform_in(q, Vec3::Zero(), Vec3(100, 60, 40)));
  std::size_t k = 0;
  for (auto _ : s) benchmark::DoNotOptimize(r.obj.nearest(0, pts[k++ % pts.size()], brute));
  s.counters["tree"] = r.obj.tree_size(0);
  s.SetItemsProcessed(s.iterations());
}
BENCHMARK(BM_Nearest)->Arg(0)->Arg(1)->ArgNames({"brute"});

double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1,
                    static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5))];
}

void rrt_table(int queries, int astar) {
  std::printf(
      "\nRRT-Rope on stope halls 100 x 60 x 40 m, robot radius 0.5 m, step 1 m, goal bias 0.05, "
      "rope delta 1 m / tol 0.1 m; %d queries per world (start, goal >= 20 m apart), A* "
      "reference on the first %d\n",
      queries, astar);
  std::printf("%7s %5s %4s %5s | %8s %8s %8s | %9s %9s %9s | %9s %8s %7s\n", "boxes", "ok", "fail",
              "strt", "p50 ms", "p99 ms", "max ms", "len/line", "max", "raw/line", "len/A*ref",
              "A*/line", "nodes50");
  Owned<planner::RrtRope, planner::RrtLimits> small{planner::RrtLimits{}};
  planner::RrtLimits big_limits;
  big_limits.max_nodes = 32768;
  Owned<planner::RrtRope, planner::RrtLimits> big{big_limits};
  for (int row = 0; row < 5; ++row) {
    const int clutter =
        row < 4 ? std::array<int, 4>{0, 30, 100, 250}[static_cast<std::size_t>(row)] : 250;
    const bool stress = row == 4;
    Owned<planner::RrtRope, planner::RrtLimits>& r = stress ? big : small;
    planner::RrtConfig cfg;
    if (stress) cfg.max_iterations = 60000;
    if (stress) std::printf("  (the same 250-box hall with 60000 iterations and 32768 nodes)\n");
    const Stope st = make_stope(clutter, 100 + static_cast<std::uint64_t>(clutter));
    rt::Rng pick(static_cast<std::uint64_t>(clutter) + 7);
    std::vector<double> ms, ratio, raw_ratio, ref_ratio, astar_ratio, nodes;
    int ok = 0, fail = 0, straight = 0, unreachable = 0;
    int why[8] = {0};
    std::unique_ptr<GridAstar> grid;
    if (astar > 0) grid = std::make_unique<GridAstar>(st.xi, 0.5);
    for (int q = 0; q < queries; ++q) {
      Vec3 a, b;
      do {
        a = free_point(st.xi, pick);
        b = free_point(st.xi, pick);
      } while ((a - b).norm() < 20.0);
      rt::Rng rng(2024, static_cast<std::uint64_t>(q));
      planner::InlinePath<1024> out;
      const auto t0 = std::chrono::steady_clock::now();
      const planner::RrtResult res = r.obj.plan_path(st.xi, a, b, rng, out, cfg);
      const auto t1 = std::chrono::steady_clock::now();
      ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      if (!res.ok()) {
        ++fail;
        ++why[static_cast<int>(res.status)];
        if (grid && q < astar && grid->plan(a, b).empty()) ++unreachable;
        continue;
      }
      ++ok;
      straight += res.straight;
      const double line = (a - b).norm();
      ratio.push_back(res.length / line);
      raw_ratio.push_back(res.raw_length / line);
      nodes.push_back(res.nodes);
      if (q < astar && grid) {
        const std::vector<Vec3> ap = grid->plan(a, b);
        if (!ap.empty()) {
          planner::InlinePath<4096> sc, scr;
          planner::RopeConfig tight;
          tight.delta = 0.25;
          tight.tolerance = 1e-3;
          tight.max_passes = 20;
          tight.max_checks = 2000000;
          const planner::RopeStats rs = planner::rope_shortcut(st.xi, ap, sc, scr, tight);
          ref_ratio.push_back(res.length / rs.length_out);
          astar_ratio.push_back(rs.length_out / line);
        }
      }
    }
    auto mean = [](const std::vector<double>& v) {
      double s = 0;
      for (double x : v) s += x;
      return v.empty() ? 0.0 : s / static_cast<double>(v.size());
    };
    std::printf("%7d %5d %4d %5d | %8.3f %8.3f %8.3f | %9.4f %9.4f %9.4f | %9.4f %8.4f %7.0f\n",
                st.boxes, ok, fail, straight, pct(ms, 0.5), pct(ms, 0.99), pct(ms, 1.0),
                mean(ratio), pct(ratio, 1.0), mean(raw_ratio), mean(ref_ratio), mean(astar_ratio),
                pct(nodes, 0.5));
    if (fail) {
      std::printf("        failures:");
      for (int k = 0; k < 8; ++k)
        if (why[k])
          std::printf(" %s %d", planner::to_string(static_cast<planner::RrtStatus>(k)), why[k]);
      std::printf("; of those tried by A*, %d have no grid path either\n", unreachable);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  int queries = 100, astar = 10;
  std::vector<char*> rest{argv[0]};
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--queries=", 10) == 0)
      queries = std::atoi(argv[i] + 10);
    else if (std::strncmp(argv[i], "--astar=", 8) == 0)
      astar = std::atoi(argv[i] + 8);
    else
      rest.push_back(argv[i]);
  }
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  rrt_table(queries, astar);
  return 0;
}
