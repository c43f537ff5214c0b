// The planner map against OctoMap, in the same run (ratios are the figures; absolute times on this
// shared machine are noise):
//   build/release/tests/bench/bench_map [--benchmark_min_time=0.2]
// - frontier maintenance: PlannerMap::apply() of a changed region of K voxels (Ξ^E erosion and
//   frontier flags included) on two maps of very different size, against a full OctoMap leaf scan
//   of the same map (the least any rescanning frontier extractor pays);
// - look-ups and 10 m segment checks against OcTree::search and castRay.
#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "random_world.h"
#include "tape/fi/octomap_ingest.h"
#include "tape/planner/map.h"
#include "tape/rt/memory_plan.h"
#include "tape/rt/prng.h"

using namespace tape;
using namespace tape::planner;

namespace {

struct World {
  rt::MemoryPlan plan;
  rt::MemoryBlock block;
  PlannerMap map;
  std::unique_ptr<octomap::OcTree> tree;
  std::vector<Vec3> free_points;  // for queries
};

// 0: geb079 (39 × 15 × 3 m at 0.08 m: 3.5 M voxels); 1 and 2: a free ellipsoid in rock filling a
// small (25 × 15 × 10 m) or a stope-sized (100 × 60 × 40 m) volume at 0.25 m (0.24 M and 15.4 M
// voxels, the same robot ball); each as planner map and OcTree.
World& world(int which) {
  static std::map<int, std::unique_ptr<World>> cache;
  auto& w = cache[which];
  if (w) return *w;
  w = std::make_unique<World>();
  MapLimits l;
  if (which == 0) {
    std::string err;
    w->tree = fi::load_octree(std::string(TAPE_SHARED_DIR) + "/worlds/geb079.bt", &err);
    if (!w->tree) {
      std::fprintf(stderr, "%s\n", err.c_str());
      std::exit(1);
    }
    double x0, y0, z0, x1, y1, z1;
    w->tree->getMetricMin(x0, y0, z0);
    w->tree->getMetricMax(x1, y1, z1);
    l.volume = {Vec3(x0, y0, z0), Vec3(x1, y1, z1)};
    l.resolution = w->tree->getResolution();
    l.robot_radius = 0.24;
  } else {
    const double f = which == 1 ? 0.25 : 1.0;
    w->tree = std::make_unique<octomap::OcTree>(0.25);
    l.volume = {Vec3(0, 0, 0), Vec3(100 * f, 60 * f, 40 * f)};
    l.resolution = 0.25;
    l.robot_radius = 0.5;
    for (double z = 0.125; z < 40 * f; z += 0.25)
      for (double y = 0.125; y < 60 * f; y += 0.25)
        for (double x = 0.125; x < 100 * f; x += 0.25) {
          const double e = std::pow((x - 50 * f) / (48 * f), 2) + std::pow((y - 30 * f) / (28 * f), 2) +
                           std::pow((z - 20 * f) / (18 * f), 2);
          if (e < 1.0) w->tree->updateNode(x, y, z, false, true);
          else if (e < 1.08) w->tree->updateNode(x, y, z, true, true);
        }
    w->tree->updateInnerOccupancy();
  }
  PlannerMap::plan(w->plan, l);
  w->block = rt::MemoryBlock::allocate(w->plan.total_bytes());
  rt::Carver c(w->plan, w->block);
  w->map.init(c, l);
  fi::OctomapIngest ingest(w->map.grid());
  ingest.add_tree(*w->tree);
  ingest.apply_all(w->map);
  rt::Rng rng(3);
  const Aabb b = w->map.grid().bounds();
  while (w->free_points.size() < 4096) {
    const Vec3 p = test::uniform_in(rng, b.lo, b.hi);
    if (w->map.in_xi_at(p)) w->free_points.push_back(p);
  }
  return *w;
}

// A changed region of about `k` voxels: a blob around a free point toggled unknown <-> free, the
// way a scan reveals (and, for the benchmark's repetition, forgets) a patch.
void BM_PlannerMap_ApplyRegion(benchmark::State& s) {
  World& w = world(static_cast<int>(s.range(1)));
  const int k = static_cast<int>(s.range(0));
  const int r = std::max(1, static_cast<int>(std::cbrt(k * 3.0 / (4.0 * M_PI))));
  const auto& g = w.map.grid();
  int cx, cy, cz;
  g.voxel_of(w.free_points[7], &cx, &cy, &cz);
  std::vector<VoxelChange> reveal, forget;
  for (int z = -r; z <= r; ++z)
    for (int y = -r; y <= r; ++y)
      for (int x = -r; x <= r; ++x)
        if (x * x + y * y + z * z <= r * r && g.in_bounds(cx + x, cy + y, cz + z)) {
          forget.push_back({cx + x, cy + y, cz + z, Occupancy::kUnknown});
          reveal.push_back({cx + x, cy + y, cz + z, w.map.state(g.index(cx + x, cy + y, cz + z))});
        }
  // Each iteration is two updates (forget, reveal): the figure per update is half the time.
  for (auto _ : s) {
    w.map.apply(forget.data(), forget.size(), forget.size());
    w.map.apply(reveal.data(), reveal.size(), reveal.size());
  }
  s.SetItemsProcessed(s.iterations() * static_cast<std::int64_t>(2 * reveal.size()));
  s.counters["voxels"] = static_cast<double>(reveal.size());
  s.counters["map_Mvoxels"] = static_cast<double>(g.voxel_count()) / 1e6;
}
BENCHMARK(BM_PlannerMap_ApplyRegion)->ArgsProduct({{100, 1000, 10000}, {0, 1, 2}})->Unit(benchmark::kMicrosecond);

void BM_Octomap_FullLeafScan(benchmark::State& s) {
  World& w = world(static_cast<int>(s.range(0)));
  for (auto _ : s) {
    std::size_t n = 0;
    for (auto it = w.tree->begin_leafs(); it != w.tree->end_leafs(); ++it) n += w.tree->isNodeOccupied(*it);
    benchmark::DoNotOptimize(n);
  }
  s.counters["leaves"] = static_cast<double>(w.tree->getNumLeafNodes());
}
BENCHMARK(BM_Octomap_FullLeafScan)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

void BM_PlannerMap_Lookup(benchmark::State& s) {
  World& w = world(0);
  std::size_t i = 0, n = 0;
  for (auto _ : s) {
    n += w.map.in_xi_at(w.free_points[i++ & 4095]);
  }
  benchmark::DoNotOptimize(n);
}
BENCHMARK(BM_PlannerMap_Lookup);

void BM_Octomap_Search(benchmark::State& s) {
  World& w = world(0);
  std::size_t i = 0, n = 0;
  for (auto _ : s) {
    const Vec3& p = w.free_points[i++ & 4095];
    n += w.tree->search(p.x(), p.y(), p.z()) != nullptr;
  }
  benchmark::DoNotOptimize(n);
}
BENCHMARK(BM_Octomap_Search);

// 10 m segments in random directions from free points (clipped to the volume).
std::vector<std::pair<Vec3, Vec3>> segments(World& w) {
  std::vector<std::pair<Vec3, Vec3>> out;
  rt::Rng rng(5);
  const Aabb b = w.map.grid().bounds();
  for (const Vec3& p : w.free_points) {
    Vec3 d = test::uniform_in(rng, Vec3(-1, -1, -0.2), Vec3(1, 1, 0.2));
    d.normalize();
    Vec3 q = p + 10.0 * d;
    q = q.cwiseMax(b.lo + Vec3::Constant(0.01)).cwiseMin(b.hi - Vec3::Constant(0.01));
    out.push_back({p, q});
  }
  return out;
}

void BM_PlannerMap_Segment10m(benchmark::State& s) {
  World& w = world(0);
  static const auto segs = segments(w);
  std::size_t i = 0, n = 0;
  for (auto _ : s) {
    const auto& [a, b] = segs[i++ & 4095];
    n += w.map.obstacles().segment_free(a, b);
  }
  benchmark::DoNotOptimize(n);
}
BENCHMARK(BM_PlannerMap_Segment10m);

void BM_Octomap_CastRay10m(benchmark::State& s) {
  World& w = world(0);
  static const auto segs = segments(w);
  std::size_t i = 0, n = 0;
  for (auto _ : s) {
    const auto& [a, b] = segs[i++ & 4095];
    const Vec3 d = b - a;
    octomap::point3d end;
    n += w.tree->castRay(octomap::point3d(float(a.x()), float(a.y()), float(a.z())),
                         octomap::point3d(float(d.x()), float(d.y()), float(d.z())), end, true, d.norm());
  }
  benchmark::DoNotOptimize(n);
}
BENCHMARK(BM_Octomap_CastRay10m);

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) t[r.benchmark_name()] = r.GetAdjustedRealTime();
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> t;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  RatioReporter rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  auto ratio = [&](const std::string& slow, const std::string& fast, double fast_div, const char* what) {
    if (!rep.t.count(slow) || !rep.t.count(fast)) return;
    std::printf("ratio %-52s %9.1fx faster (%s)\n", (fast + " vs " + slow).c_str(),
                rep.t[slow] / (rep.t[fast] / fast_div), what);
  };
  static const char* names[] = {"geb079 3.5 Mvox", "small 0.24 Mvox", "stope 15.4 Mvox"};
  for (int w = 0; w <= 2; ++w) {
    for (int k : {100, 1000, 10000}) {
      const std::string apply = "BM_PlannerMap_ApplyRegion/" + std::to_string(k) + "/" + std::to_string(w);
      if (rep.t.count(apply))
        std::printf("update %-16s region %5d voxels: %9.1f us per update\n", names[w], k, rep.t[apply] / 2.0);
      ratio("BM_Octomap_FullLeafScan/" + std::to_string(w), apply, 2.0,
            "one region update's frontier maintenance vs a full leaf scan of the same map");
    }
  }
  ratio("BM_Octomap_Search", "BM_PlannerMap_Lookup", 1.0, "voxel look-up");
  ratio("BM_Octomap_CastRay10m", "BM_PlannerMap_Segment10m", 1.0, "10 m segment check");
  return 0;
}
