// Global-cycle latency on a stope-sized volume (100 × 60 × 40 m at 0.25 m: 15.4 M voxels):
//   build/release/tests/bench/bench_global [cycles] [resolution]
// A cavity (an ellipsoid with pillars in rock) is revealed around a drone that flies a loop
// through it by an omnidirectional LiDAR (1° rays, 15 m, stopped by rock), one scan per cycle as
// if scans arrived at 10 Hz; every cycle applies
// that cycle's map changes and runs the whole global cycle (frontiers, clusters, viewpoints, path
// costs, TSP). Prints p50/p99/max per phase and for the cycle, the cluster counts, and the
// planner memory for the volume.
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

}  // namespace

int main(int argc, char** argv) {
  const int cycles = argc > 1 ? std::atoi(argv[1]) : 1000;
  const double res = argc > 2 ? std::atof(argv[2]) : 0.25;
  GlobalLimits gl;
  MapLimits ml;
  ml.volume = {Vec3(0, 0, 0), Vec3(100, 60, 40)};
  ml.resolution = res;
  ml.robot_radius = 0.5;
  if (!check_limits(ml).ok) {
    std::fprintf(stderr, "bench_global: %s\n", check_limits(ml).message);
    return 2;
  }
  rt::MemoryPlan plan;
  PlannerMap::plan(plan, ml);
  GlobalPlanner::plan(plan, gl);
  rt::MemoryBlock block = rt::MemoryBlock::allocate(plan.total_bytes());
  rt::Carver carver(plan, block);
  auto map = std::make_unique<PlannerMap>();
  auto gp = std::make_unique<GlobalPlanner>();
  if (!map->init(carver, ml) || !gp->init(carver, gl)) {
    std::fprintf(stderr, "bench_global: init failed: %s\n", carver.error());
    return 1;
  }
  const Vec3 home(12, 30, 20);
  gp->reset(home, {});
  const GridGeometry& g = map->grid();
  std::vector<std::uint8_t> seen(g.voxel_count(), 0);
  std::vector<std::uint8_t> solid(g.voxel_count(), 0);  // the truth, rasterised once
  for (std::uint32_t i = 0; i < g.voxel_count(); ++i) solid[i] = rock(g.center(i));
  const double sensor = 15.0;

  rt::TaskStats stats;
  stats.configure("global", 100'000'000, 100'000'000);
  const char* names[] = {"map", "frontier", "costs", "tsp"};
  for (const char* n : names) stats.add_phase(n);
  rt::PhaseRecorder rec(stats);
  std::vector<VoxelChange> changes;
  std::uint32_t min_clusters = UINT32_MAX, max_clusters = 0, sum_clusters = 0, measured = 0;
  // A loop through the cavity, out along +x and round, flown at 1.5 m/s (0.15 m per 10 Hz
  // cycle): the loop is ~150 m, so 1000 cycles fly it once.
  for (int c = 0; c < cycles; ++c) {
    const double t = std::fmod(static_cast<double>(c) / 1000.0, 1.0);
    const Vec3 drone(12 + 70 * std::sin(M_PI * t) * std::sin(M_PI * t), 30 + 14 * std::sin(2 * M_PI * t), 20);
    gp->observe_drone(*map, drone);
    // This cycle's scan: rays stepped at a quarter voxel until rock or the range.
    changes.clear();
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
            changes.push_back({x, y, z, solid[i] ? Occupancy::kOccupied : Occupancy::kFree});
          }
          if (solid[i]) break;
        }
      }
    rec.begin();
    const rt::Nanos t0 = rt::monotonic_now();
    const GlobalOutput& out = gp->cycle(*map, drone, changes, changes.size(), rec.probe());
    const rt::Nanos t1 = rt::monotonic_now();
    stats.record_cycle(0, t1 - t0);
    if (c >= cycles / 10) {
      min_clusters = std::min(min_clusters, out.clusters);
      max_clusters = std::max(max_clusters, out.clusters);
      sum_clusters += out.clusters;
      ++measured;
    }
  }
  const rt::TaskStats* tasks[] = {&stats};
  rt::print_task_table(stdout, tasks, 1);
  std::printf("clusters per cycle (after the first tenth): min %u, mean %.1f, max %u\n", min_clusters,
              static_cast<double>(sum_clusters) / measured, max_clusters);
  std::printf("volume %.0f x %.0f x %.0f m at %.2f m: %.1f M voxels; planner memory (map + global) %zu bytes (%.1f MiB)\n",
              ml.volume.size().x(), ml.volume.size().y(), ml.volume.size().z(), res, g.voxel_count() / 1e6,
              plan.total_bytes(), plan.total_bytes() / 1048576.0);
  std::printf("{\"cycles\":%d,\"p50_us\":%.1f,\"p99_us\":%.1f,\"max_us\":%.1f,\"clusters_min\":%u,\"planner_memory_bytes\":%zu}\n",
              cycles, stats.runtime().percentile(0.5) / 1e3, stats.runtime().percentile(0.99) / 1e3,
              stats.runtime().max() / 1e3, min_clusters, plan.total_bytes());
  return 0;
}
