// Global-cycle latency on a stope-sized volume (100 × 60 × 40 m at 0.25 m: 15.4 M voxels):
//   build/release/tests/bench/bench_global [cycles] [resolution] [--scans FILE] [--compare] [--incremental]
//     [--tsp-kicks N] [--warm-kicks N] [--stall-kicks N] [--hysteresis M] [--dump FILE]
// A cavity (an ellipsoid with pillars in rock) is revealed around a drone that flies a loop
// through it by an omnidirectional LiDAR (1° rays, 15 m, stopped by rock), one scan per cycle as
// if scans arrived at 10 Hz; every cycle applies that cycle's map changes and runs the whole
// global cycle (frontiers, clusters, viewpoints, path costs, TSP). Prints p50/p99/max per phase
// and for the cycle, in wall time and in the thread's CPU time (which leaves out the time other
// processes on a shared machine held the core), the cluster and TSP-node counts, and the planner
// memory for the volume.
//
// --scans FILE: the scans are the same in every run (the flight and the world are fixed), and
//   casting them costs ~7× the cycles themselves: they are written to FILE on the first run (for
//   these cycles and resolution) and read back from it afterwards.
// --incremental: the current defaults with GlobalConfig::incremental_clusters on.
// --tsp-kicks N, --warm-kicks N, --stall-kicks N: the current defaults with GlobalConfig::tsp_kicks /
//   tsp_warm_kicks / tsp_stall_kicks set (the TSP's work budget against the tour length, "tour mean").
// --hysteresis M: GlobalConfig::goal_hysteresis (0: off, no second TSP solve for the last goal).
// --dump FILE: one CSV row per cycle of the current defaults: changes, CPU µs of the cycle and of
//   each phase, clusters, TSP kicks (which cycles make the p99).
// --compare: a second map and planner with the previous defaults (GlobalConfig::legacy()) fly the
//   same scans in the same run, the two cycles alternating which goes first, so the ratio of the
//   two is measured under the same machine load. Prints both tables and the ratios.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <memory>
#include <vector>

#include "tape/planner/global_planner.h"
#include "tape/rt/histogram.h"
#include "tape/rt/memory_plan.h"

using namespace tape;
using namespace tape::planner;

namespace {

bool rock(const Vec3& p) {
  const double e = std::pow((p.x() - 50) / 47, 2) + std::pow((p.y() - 30) / 27, 2) + std::pow((p.z() - 20) / 17, 2);
  if (e >= 1.0) return true;
  // Pillars on a 12 m lattice.
  const double px = std::fmod(p.x() + 6.0, 12.0) - 6.0, py = std::fmod(p.y() + 6.0, 12.0) - 6.0;
  return std::hypot(px, py) < 1.6 && std::abs(p.x() - 50) > 8;
}

rt::Nanos thread_cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<rt::Nanos>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// One planner under test: its map, its planner, wall and CPU statistics per phase.
struct Subject {
  const char* label = "";
  std::unique_ptr<PlannerMap> map = std::make_unique<PlannerMap>();
  std::unique_ptr<GlobalPlanner> gp = std::make_unique<GlobalPlanner>();
  rt::MemoryBlock block;
  rt::TaskStats wall, cpu;
  rt::Nanos last_wall = 0, last_cpu = 0;
  rt::Nanos phase_cpu[4] = {};  // this cycle's, for --dump
  std::uint32_t min_clusters = UINT32_MAX, max_clusters = 0;
  std::uint64_t sum_clusters = 0, sum_nodes = 0, sum_kicks = 0, sum_inserted = 0, sum_frontier = 0, measured = 0;
  double sum_tour = 0.0;
  std::uint64_t sum_blocks = 0, sum_components = 0, sum_splits = 0, sum_small = 0, sum_dropped = 0, vis0 = 0, vis1 = 0;
  std::uint64_t sum_kept = 0, sum_reclustered = 0, sum_searches = 0, sum_reused = 0, sum_no_vp = 0;

  static void on_mark(void* ctx, int phase) {
    auto* s = static_cast<Subject*>(ctx);
    const rt::Nanos w = rt::monotonic_now(), c = thread_cpu_now();
    s->wall.record_phase(phase, w - s->last_wall);
    s->cpu.record_phase(phase, c - s->last_cpu);
    if (phase >= 0 && phase < static_cast<int>(std::size(s->phase_cpu))) s->phase_cpu[phase] = c - s->last_cpu;
    s->last_wall = w;
    s->last_cpu = c;
  }

  bool init(const char* name, const MapLimits& ml, const GlobalLimits& gl, const GlobalConfig& cfg,
            const Vec3& home) {
    label = name;
    rt::MemoryPlan plan;
    PlannerMap::plan(plan, ml);
    GlobalPlanner::plan(plan, gl);
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver carver(plan, block);
    if (!map->init(carver, ml) || !gp->init(carver, gl)) {
      std::fprintf(stderr, "bench_global: init failed: %s\n", carver.error());
      return false;
    }
    gp->reset(home, {});
    gp->set_config(cfg);
    const char* names[] = {"map", "frontier", "costs", "tsp"};
    wall.configure("global wall", 100'000'000, 100'000'000);
    cpu.configure("global cpu", 100'000'000, 100'000'000);
    for (const char* n : names) {
      wall.add_phase(n);
      cpu.add_phase(n);
    }
    return true;
  }

  void run(const Vec3& drone, const std::vector<VoxelChange>& changes, bool measure, std::FILE* dump = nullptr,
           int index = 0) {
    gp->observe_drone(*map, drone);
    last_wall = rt::monotonic_now();
    last_cpu = thread_cpu_now();
    const rt::Nanos w0 = last_wall, c0 = last_cpu;
    const GlobalOutput& out = gp->cycle(*map, drone, changes, changes.size(), rt::PhaseProbe{&Subject::on_mark, this});
    wall.record_cycle(0, rt::monotonic_now() - w0);
    const rt::Nanos cpu_run = thread_cpu_now() - c0;
    cpu.record_cycle(0, cpu_run);
    if (dump)
      std::fprintf(dump, "%d,%zu,%.1f,%.1f,%.1f,%.1f,%.1f,%u,%d\n", index, changes.size(),
                   static_cast<double>(cpu_run) / 1e3, phase_cpu[0] / 1e3, phase_cpu[1] / 1e3,
                   phase_cpu[2] / 1e3, phase_cpu[3] / 1e3, out.clusters, out.tsp.kicks);
    if (measure) {
      min_clusters = std::min(min_clusters, out.clusters);
      max_clusters = std::max(max_clusters, out.clusters);
      sum_clusters += out.clusters;
      sum_nodes += out.reachable + 2;
      sum_kicks += static_cast<std::uint64_t>(out.tsp.kicks);
      sum_inserted += static_cast<std::uint64_t>(out.tsp.warm_inserted);
      sum_frontier += gp->frontiers().stats().frontier_voxels;
      sum_tour += out.tour_length;
      const FrontierStats& fs = gp->frontiers().stats();
      sum_blocks += map->frontier_block_count();
      sum_components += fs.components;
      sum_splits += fs.splits;
      sum_small += fs.small_ignored;
      sum_dropped += fs.dropped;
      sum_kept += fs.kept;
      sum_reclustered += fs.reclustered;
      sum_searches += fs.viewpoint_searches;
      sum_reused += fs.viewpoints_reused;
      sum_no_vp += fs.without_viewpoint;
      if (measured == 0) vis0 = gp->roadmap().stats().visibility_checks;
      vis1 = gp->roadmap().stats().visibility_checks;
      ++measured;
    }
  }

  void print() const {
    const rt::TaskStats* tasks[] = {&wall, &cpu};
    std::printf("== %s\n", label);
    rt::print_task_table(stdout, tasks, 2);
    const double m = static_cast<double>(std::max<std::uint64_t>(measured, 1));
    std::printf("after the first tenth: clusters min %u, mean %.1f, max %u; TSP nodes mean %.1f; kicks mean %.1f; "
                "new to the warm tour mean %.1f; "
                "frontier voxels mean %.0f; tour mean %.1f m\n",
                min_clusters, static_cast<double>(sum_clusters) / m, max_clusters,
                static_cast<double>(sum_nodes) / m, static_cast<double>(sum_kicks) / m, static_cast<double>(sum_inserted) / m,
                static_cast<double>(sum_frontier) / m, sum_tour / m);
    std::printf("  per cycle: frontier blocks %.0f, components %.1f, splits %.1f, small %.1f, dropped %.1f, "
                "roadmap visibility checks %.0f\n",
                static_cast<double>(sum_blocks) / m, static_cast<double>(sum_components) / m,
                static_cast<double>(sum_splits) / m, static_cast<double>(sum_small) / m,
                static_cast<double>(sum_dropped) / m, static_cast<double>(vis1 - vis0) / m);
    std::printf("  per cycle: clusters kept from the last cycle %.1f, voxels clustered afresh %.0f, "
                "viewpoint searches %.1f (%.1f reused from the last cycle), clusters without a viewpoint %.1f\n",
                static_cast<double>(sum_kept) / m, static_cast<double>(sum_reclustered) / m,
                static_cast<double>(sum_searches) / m, static_cast<double>(sum_reused) / m, static_cast<double>(sum_no_vp) / m);
  }
};

// The scans of the whole flight, flattened: per cycle a count, then the changes packed as
// (voxel index, state).
struct Scans {
  std::vector<std::uint32_t> count;
  std::vector<std::uint32_t> packed;  // index << 2 | state
};

bool load_scans(const char* path, int cycles, double res, Scans* s) {
  std::FILE* f = std::fopen(path, "rb");
  if (!f) return false;
  int c = 0;
  double r = 0;
  bool ok = std::fread(&c, sizeof c, 1, f) == 1 && std::fread(&r, sizeof r, 1, f) == 1 && c == cycles && r == res;
  if (ok) {
    s->count.resize(static_cast<std::size_t>(cycles));
    ok = std::fread(s->count.data(), sizeof(std::uint32_t), s->count.size(), f) == s->count.size();
    std::size_t total = 0;
    for (std::uint32_t n : s->count) total += n;
    s->packed.resize(total);
    ok = ok && std::fread(s->packed.data(), sizeof(std::uint32_t), total, f) == total;
  }
  std::fclose(f);
  return ok;
}

void save_scans(const char* path, int cycles, double res, const Scans& s) {
  std::FILE* f = std::fopen(path, "wb");
  if (!f) return;
  std::fwrite(&cycles, sizeof cycles, 1, f);
  std::fwrite(&res, sizeof res, 1, f);
  std::fwrite(s.count.data(), sizeof(std::uint32_t), s.count.size(), f);
  std::fwrite(s.packed.data(), sizeof(std::uint32_t), s.packed.size(), f);
  std::fclose(f);
}

Vec3 drone_at(int c) {
  // A loop through the cavity, out along +x and round, flown at 1.5 m/s (0.15 m per 10 Hz
  // cycle): the loop is ~150 m, so 1000 cycles fly it once.
  const double t = std::fmod(static_cast<double>(c) / 1000.0, 1.0);
  return {12 + 70 * std::sin(M_PI * t) * std::sin(M_PI * t), 30 + 14 * std::sin(2 * M_PI * t), 20};
}

void cast_scans(const GridGeometry& g, int cycles, Scans* s) {
  std::vector<std::uint8_t> seen(g.voxel_count(), 0);
  std::vector<std::uint8_t> solid(g.voxel_count(), 0);  // the truth, rasterised once
  for (std::uint32_t i = 0; i < g.voxel_count(); ++i) solid[i] = rock(g.center(i));
  const double sensor = 15.0, res = g.resolution;
  for (int c = 0; c < cycles; ++c) {
    const Vec3 drone = drone_at(c);
    // This cycle's scan: rays stepped at a quarter voxel until rock or the range.
    std::uint32_t n = 0;
    for (int el = -178; el <= 178; el += 2)
      for (int az = 0; az < 720; az += 2) {
        const double e = el * M_PI / 360, a = az * M_PI / 360;
        const Vec3 dir(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
        for (double d = 0; d < sensor; d += 0.25 * res) {
          const Vec3 p = drone + d * dir;
          int x, y, z;
          g.voxel_of(p, &x, &y, &z);
          if (!g.in_bounds(x, y, z)) break;
          const std::uint32_t i = g.index(x, y, z);
          if (!seen[i]) {
            seen[i] = 1;
            const Occupancy st = solid[i] ? Occupancy::kOccupied : Occupancy::kFree;
            s->packed.push_back(i << 2 | static_cast<std::uint32_t>(st));
            ++n;
          }
          if (solid[i]) break;
        }
      }
    s->count.push_back(n);
  }
}

void print_ratio(const char* what, const rt::LatencyHistogram& a, const rt::LatencyHistogram& b) {
  auto r = [](rt::Nanos x, rt::Nanos y) { return y > 0 ? static_cast<double>(x) / static_cast<double>(y) : 0.0; };
  std::printf("  %-16s p50 %.2f  p99 %.2f  max %.2f\n", what, r(b.percentile(0.5), a.percentile(0.5)),
              r(b.percentile(0.99), a.percentile(0.99)), r(b.max(), a.max()));
}

}  // namespace

int main(int argc, char** argv) {
  int cycles = 1000;
  double res = 0.25;
  const char* scans_path = nullptr;
  const char* dump_path = nullptr;
  bool compare = false;
  GlobalConfig current;
  int positional = 0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--scans") && i + 1 < argc) {
      scans_path = argv[++i];
    } else if (!std::strcmp(argv[i], "--tsp-kicks") && i + 1 < argc) {
      current.tsp_kicks = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--warm-kicks") && i + 1 < argc) {
      current.tsp_warm_kicks = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--stall-kicks") && i + 1 < argc) {
      current.tsp_stall_kicks = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--hysteresis") && i + 1 < argc) {
      current.goal_hysteresis = std::atof(argv[++i]);
    } else if (!std::strcmp(argv[i], "--dump") && i + 1 < argc) {
      dump_path = argv[++i];
    } else if (!std::strcmp(argv[i], "--compare")) {
      compare = true;
    } else if (!std::strcmp(argv[i], "--incremental")) {
      current.incremental_clusters = true;  // not the default: missions stall with it (global_planner.h)
    } else if (argv[i][0] != '-' && positional == 0) {
      cycles = std::atoi(argv[i]);
      ++positional;
    } else if (argv[i][0] != '-' && positional == 1) {
      res = std::atof(argv[i]);
      ++positional;
    } else {
      std::fprintf(stderr, "usage: bench_global [cycles] [resolution] [--scans FILE] [--compare] [--incremental] [--tsp-kicks N] [--warm-kicks N] [--stall-kicks N] [--hysteresis M] [--dump FILE]\n");
      return 2;
    }
  }
  GlobalLimits gl;
  MapLimits ml;
  ml.volume = {Vec3(0, 0, 0), Vec3(100, 60, 40)};
  ml.resolution = res;
  ml.robot_radius = 0.5;
  if (!check_limits(ml).ok) {
    std::fprintf(stderr, "bench_global: %s\n", check_limits(ml).message);
    return 2;
  }
  const Vec3 home(12, 30, 20);
  Subject now, old;
  if (!now.init(current.incremental_clusters ? "current defaults + incremental clusters" : "current defaults", ml, gl,
                current, home))
    return 1;
  if (compare && !old.init("previous defaults (GlobalConfig::legacy())", ml, gl, GlobalConfig::legacy(), home)) return 1;
  const GridGeometry& g = now.map->grid();

  Scans scans;
  if (!scans_path || !load_scans(scans_path, cycles, res, &scans)) {
    cast_scans(g, cycles, &scans);
    if (scans_path) save_scans(scans_path, cycles, res, scans);
  }

  std::FILE* dump = nullptr;
  if (dump_path) {
    dump = std::fopen(dump_path, "w");
    if (!dump) {
      std::fprintf(stderr, "bench_global: %s: cannot write\n", dump_path);
      return 2;
    }
    std::fprintf(dump, "cycle,changes,cpu_us,map_us,frontier_us,costs_us,tsp_us,clusters,kicks\n");
  }
  std::vector<VoxelChange> changes;
  std::size_t at = 0;
  for (int c = 0; c < cycles; ++c) {
    const Vec3 drone = drone_at(c);
    changes.clear();
    for (std::uint32_t k = 0; k < scans.count[static_cast<std::size_t>(c)]; ++k) {
      const std::uint32_t v = scans.packed[at++];
      int x, y, z;
      g.coords(v >> 2, &x, &y, &z);
      changes.push_back({x, y, z, static_cast<Occupancy>(v & 3)});
    }
    const bool measure = c >= cycles / 10;
    if (compare && (c & 1)) old.run(drone, changes, measure);
    now.run(drone, changes, measure, dump, c);
    if (compare && !(c & 1)) old.run(drone, changes, measure);
  }
  if (dump) std::fclose(dump);
  now.print();
  if (compare) {
    old.print();
    std::printf("== ratio previous / current (same run)\n");
    print_ratio("wall cycle", now.wall.runtime(), old.wall.runtime());
    print_ratio("cpu cycle", now.cpu.runtime(), old.cpu.runtime());
    for (int p = 0; p < now.cpu.phase_count(); ++p) print_ratio(now.cpu.phase_name(p), now.cpu.phase(p), old.cpu.phase(p));
  }
  rt::MemoryPlan plan;
  PlannerMap::plan(plan, ml);
  GlobalPlanner::plan(plan, gl);
  std::printf("volume %.0f x %.0f x %.0f m at %.2f m: %.1f M voxels; planner memory (map + global) %zu bytes (%.1f MiB)\n",
              ml.volume.size().x(), ml.volume.size().y(), ml.volume.size().z(), res, g.voxel_count() / 1e6,
              plan.total_bytes(), plan.total_bytes() / 1048576.0);
  std::printf("{\"cycles\":%d,\"p50_us\":%.1f,\"p99_us\":%.1f,\"max_us\":%.1f,\"cpu_p50_us\":%.1f,\"cpu_p99_us\":%.1f,"
              "\"cpu_max_us\":%.1f,\"clusters_min\":%u,\"planner_memory_bytes\":%zu}\n",
              cycles, now.wall.runtime().percentile(0.5) / 1e3, now.wall.runtime().percentile(0.99) / 1e3,
              now.wall.runtime().max() / 1e3, now.cpu.runtime().percentile(0.5) / 1e3,
              now.cpu.runtime().percentile(0.99) / 1e3, now.cpu.runtime().max() / 1e3, now.min_clusters,
              plan.total_bytes());
  return 0;
}
