// The local cycle's latency (issue 4's figure): LocalPlanner::plan — the five options of Alg. 3,
// RRT-Rope pieces, rope and tether shortcuts, five tether predictions — with ten or more contact
// points, on a stope-sized map, p50/p99/max over many queries; and the local cycle that does not
// replan (a tether update by one 15 Hz step of flight) beside it, as the same-run baseline.
//
//   build/release/tests/bench/bench_local [--world stope-incline] [--queries 300] [--contacts 10]
//                                         [--seed 1] [--json]
//
// The map is the world's truth, fully known (every voxel free or occupied, as after a complete
// exploration: the largest Ξ^E the planner can search); the tether is wound by flying planned
// paths between random Ξ^E points until it holds --contacts contacts (home included). Then every
// query plans from the drone's position to a fresh random Ξ^E goal. One thread; each cycle timed
// on the real clock (wall) and on the thread's CPU clock (CPU: leaves out the time other processes
// on a shared machine held the core). The goal is judged on CPU; both are printed.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "random_world.h"
#include "sim/world.h"
#include "tape/planner/local_planner.h"
#include "tape/planner/map.h"
#include "tape/planner/path.h"
#include "tape/planner/tether.h"
#include "tape/rt/memory_plan.h"
#include "tape/rt/prng.h"

using namespace tape;
using planner::Vec3;

namespace {

double now_us() {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

struct Figures {
  double p50, p99, max;
};

Figures figures(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))]; };
  return {at(0.5), at(0.99), v.back()};
}

}  // namespace

int main(int argc, char** argv) {
  std::string world_name = "stope-incline";
  int queries = 300, want_contacts = 10;
  std::uint64_t seed = 1;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    auto val = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_local: %s needs a value\n", argv[i]);
        std::exit(2);
      }
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--world")) world_name = val();
    else if (!std::strcmp(argv[i], "--queries")) queries = std::atoi(val());
    else if (!std::strcmp(argv[i], "--contacts")) want_contacts = std::atoi(val());
    else if (!std::strcmp(argv[i], "--seed")) seed = std::strtoull(val(), nullptr, 10);
    else if (!std::strcmp(argv[i], "--json")) json = true;
    else {
      std::fprintf(stderr, "bench_local: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  if (queries < 10 || want_contacts < 1 || want_contacts > 60) {
    std::fprintf(stderr, "bench_local: --queries must be >= 10 and --contacts in 1..60\n");
    return 2;
  }

  std::string err;
  hil::WorldOptions wo;
  wo.seed = seed;
  auto world = hil::make_world(world_name, wo, &err);
  if (!world) {
    std::fprintf(stderr, "bench_local: %s\n", err.c_str());
    return 1;
  }
  const planner::MapLimits ml = world->map_limits();
  rt::MemoryPlan plan;
  planner::PlannerMap::plan(plan, ml);
  planner::LocalLimits ll;
  planner::LocalPlanner::plan(plan, ll);
  planner::TetherModel::plan(plan, ll.tether);
  rt::MemoryBlock block = rt::MemoryBlock::allocate(plan.total_bytes());
  rt::Carver carver(plan, block);
  planner::PlannerMap map;
  planner::LocalPlanner local;
  planner::TetherModel tether;
  if (!map.init(carver, ml) || !local.init(carver, ll) || !tether.init(carver, ll.tether) || !carver.complete()) {
    std::fprintf(stderr, "bench_local: cannot carve the planner (%s)\n", carver.error());
    return 1;
  }
  // The truth, fully known.
  const auto& g = map.grid();
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x)
        map.set(x, y, z, world->solid_at(g.center(x, y, z)) ? planner::Occupancy::kOccupied : planner::Occupancy::kFree);

  rt::Rng rng(seed, 77);
  const planner::Aabb v = g.bounds();
  auto random_xi = [&]() {
    for (int k = 0; k < 100000; ++k) {
      const Vec3 p = test::uniform_in(rng, v.lo, v.hi);
      if (map.in_xi_at(p)) return p;
    }
    return world->home();
  };
  // Wind the tether: fly planned legs between random goals until it holds enough contacts.
  tether.reset(world->home());
  Vec3 drone = world->home();
  planner::Path dense;
  std::vector<Vec3> dense_mem(8192);
  dense.init(dense_mem.data(), dense_mem.size());
  int legs = 0;
  double flown = 0;
  while (static_cast<int>(tether.contact_count()) < want_contacts && legs < 400) {
    const Vec3 goal = random_xi();
    const planner::LocalPlan& lp = local.plan(map, tether, drone, goal, false, seed + static_cast<std::uint64_t>(legs));
    ++legs;
    if (!lp.ok) continue;
    // Fly the shortest option (T_G): the planner's choice would unwind the tether.
    const auto path = local.option_path(planner::PathOption::kG);
    if (path.size() < 2) continue;
    dense.clear();
    planner::densify(path, 0.25, dense);
    for (const Vec3& p : dense.span()) {
      tether.update(map.obstacles(), p);
      flown += (p - drone).norm();
      drone = p;
      if (static_cast<int>(tether.contact_count()) >= want_contacts) break;
    }
  }
  const std::size_t contacts = tether.contact_count();
  if (static_cast<int>(contacts) < want_contacts) {
    std::fprintf(stderr, "bench_local: only %zu contacts after %d legs\n", contacts, legs);
    return 1;
  }

  // The replanning local cycle.
  std::vector<double> plan_us, follow_us, plan_cpu, follow_cpu;
  int ok = 0, options_built = 0;
  for (int q = 0; q < queries; ++q) {
    const Vec3 goal = random_xi();
    const double t0 = now_us(), c0 = cpu_us();
    const planner::LocalPlan& lp = local.plan(map, tether, drone, goal, false, seed + 1000 + static_cast<std::uint64_t>(q));
    plan_cpu.push_back(cpu_us() - c0);
    plan_us.push_back(now_us() - t0);
    ok += lp.ok;
    for (const auto& o : lp.options) options_built += o.built;
  }
  // The cycle that only follows: the tether model updated by one 15 Hz step (1 m/s: 6.7 cm).
  planner::TetherModel copy;
  std::vector<planner::Contact> cmem(ll.tether.max_contacts), smem(ll.tether.max_contacts * ll.tether.max_relax_depth);
  copy.init(cmem.data(), smem.data(), ll.tether);
  copy.copy_state_from(tether);
  Vec3 p = drone;
  for (int q = 0; q < queries * 10; ++q) {
    const Vec3 step(0.0667 * std::cos(q * 0.05), 0.0667 * std::sin(q * 0.05), 0.0);
    const Vec3 next = map.in_xi_at(p + step) ? Vec3(p + step) : Vec3(p - step);
    const double t0 = now_us(), c0 = cpu_us();
    copy.update(map.obstacles(), next);
    follow_cpu.push_back(cpu_us() - c0);
    follow_us.push_back(now_us() - t0);
    p = next;
  }
  const Figures fp = figures(plan_us), ff = figures(follow_us), cp = figures(plan_cpu), cf = figures(follow_cpu);
  std::printf("world %s (%d x %d x %d voxels at %.2f m), tether %.1f m with %zu contacts after %.0f m of flight\n",
              world_name.c_str(), g.nx, g.ny, g.nz, g.resolution, tether.length(), contacts, flown);
  std::printf("%-40s %8s %10s %10s %10s\n", "local cycle", "count", "p50 us", "p99 us", "max us");
  std::printf("%-40s %8d %10.0f %10.0f %10.0f\n", "replan (5 options, Alg. 3), CPU", queries, cp.p50, cp.p99, cp.max);
  std::printf("%-40s %8d %10.0f %10.0f %10.0f\n", "replan (5 options, Alg. 3), wall", queries, fp.p50, fp.p99, fp.max);
  std::printf("%-40s %8d %10.1f %10.1f %10.1f\n", "follow (tether update, 6.7 cm), CPU", queries * 10, cf.p50, cf.p99, cf.max);
  std::printf("%-40s %8d %10.1f %10.1f %10.1f\n", "follow (tether update, 6.7 cm), wall", queries * 10, ff.p50, ff.p99, ff.max);
  std::printf("plans found %d/%d, options built %.1f per plan; goal CPU p99 <= 6700 us: %s; max within 3x p99: %s\n", ok,
              queries, static_cast<double>(options_built) / queries, cp.p99 <= 6700 ? "met" : "NOT met",
              cp.max <= 3 * cp.p99 ? "yes" : "no");
  if (json)
    std::printf("{\"world\":\"%s\",\"contacts\":%zu,\"queries\":%d,\"plan_p50_us\":%.0f,\"plan_p99_us\":%.0f,\"plan_max_us\":%.0f,"
                "\"plan_cpu_p50_us\":%.0f,\"plan_cpu_p99_us\":%.0f,\"plan_cpu_max_us\":%.0f,"
                "\"follow_p50_us\":%.1f,\"follow_p99_us\":%.1f,\"follow_max_us\":%.1f}\n",
                world_name.c_str(), contacts, queries, fp.p50, fp.p99, fp.max, cp.p50, cp.p99, cp.max, ff.p50, ff.p99, ff.max);
  return 0;
}
