// `tape world`: the simulator's worlds.
//   tape world list
//   tape world info NAME|FILE [--seed N] [--res M] [--home X,Y,Z] [--radius M] [--range M]
//                   [--entrance X,Y,Z --forward X,Y,Z] [--out DIR] [--no-flight] [--scan-every M]
//                   [--compare-octomap] [--json FILE|-]
// `info` builds the world and prints what it measured: the grid, V, the free / Ξ / observable
// volumes, the build phases' times, L_MAX and its cost; then a benchmark flight home → farthest
// point → home along the L_MAX path: LiDAR scans and OctoMap mapping (CPU ms per scan, tree
// updates per scan), the change-detected ingest into a planner map, the true tether (µs per step),
// the explored fraction; optionally one OctoMap insertPointCloud scan from the same place as the
// baseline. With --out it draws the world's top and side views (PNG and SVG).
#include <octomap/OcTree.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "mission_options.h"
#include "sim/draw.h"
#include "sim/mapper.h"
#include "sim/true_tether.h"
#include "sim/world.h"
#include "tape/fi/octomap_ingest.h"
#include "tape/planner/map.h"
#include "tape/rt/memory_plan.h"

namespace tape::hil {

namespace {

struct WorldCmd {
  std::string world;
  std::uint64_t seed = 1;
  double res = 0.25;
  bool res_given = false;
  std::string home, entrance, forward;
  double radius = 0.5, range = 20.0, scan_every = 1.0;
  std::string out, json;
  bool flight = true, compare = false;
};

double cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}


double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5))];
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

std::string vstr(const Vec3& v) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.2f, %.2f, %.2f)", v.x(), v.y(), v.z());
  return b;
}

nlohmann::json vjson(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

// Points every `step` metres along a polyline.
std::vector<Vec3> resample(const std::vector<Vec3>& p, double step) {
  std::vector<Vec3> out;
  if (p.empty()) return out;
  out.push_back(p[0]);
  for (std::size_t k = 1; k < p.size(); ++k) {
    const double l = (p[k] - p[k - 1]).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(l / step)));
    for (int i = 1; i <= n; ++i) out.push_back(p[k - 1] + (p[k] - p[k - 1]) * (static_cast<double>(i) / n));
  }
  return out;
}

int run_list() {
  for (const std::string& n : builtin_world_names())
    std::printf("%-15s %4.2f m  %s\n", n.c_str(), builtin_world_resolution(n), builtin_world_description(n).c_str());
  return 0;
}

int run_info(const WorldCmd& o) {
  WorldOptions wo;
  wo.seed = o.seed;
  wo.robot_radius = o.radius;
  wo.sensor_range = o.range;
  wo.resolution = o.res_given ? o.res : 0.0;  // the world's own (default_resolution())
  if (!o.home.empty()) {
    Vec3 h;
    if (!parse_vec3(o.home, &h)) {
      std::fprintf(stderr, "tape: error: --home: expected X,Y,Z in metres, got '%s'\n", o.home.c_str());
      return 2;
    }
    wo.home = h;
  }
  if (!o.entrance.empty() || !o.forward.empty()) {
    Entrance e;
    if (!parse_vec3(o.entrance, &e.center) || !parse_vec3(o.forward, &e.forward) || e.forward.norm() < 1e-9) {
      std::fprintf(stderr, "tape: error: --entrance and --forward: expected X,Y,Z each (forward non-zero)\n");
      return 2;
    }
    e.enabled = true;
    wo.entrance = e;
  }
  LidarConfig lc;
  lc.range = o.range;
  if (const std::string e = Lidar::check(lc); !e.empty()) {
    std::fprintf(stderr, "tape: error: %s\n", e.c_str());
    return 2;
  }
  std::string err;
  const double t_build = cpu_s();
  std::unique_ptr<World> w = make_world(o.world, wo, &err);
  if (!w) {
    std::fprintf(stderr, "tape: error: %s\n", err.c_str());
    return 1;
  }
  const double build_cpu = cpu_s() - t_build;
  const auto& g = w->grid();
  const auto& tm = w->timings();
  const auto& lm = w->l_max_info();
  const double vox = g.resolution * g.resolution * g.resolution;
  nlohmann::json j;
  j["world"] = w->name();
  j["seed"] = w->seed();
  j["hash"] = w->hash();
  j["grid"] = {{"nx", g.nx}, {"ny", g.ny}, {"nz", g.nz}, {"resolution", g.resolution}, {"voxels", g.voxel_count()},
               {"origin", vjson(g.origin)}};
  j["volume"] = {{"lo", vjson(w->volume().lo)}, {"hi", vjson(w->volume().hi)}};
  j["home"] = vjson(w->home());
  j["free_voxels"] = w->free_voxels();
  j["xi_voxels"] = w->xi_voxels();
  j["observable_voxels"] = w->observable().size();
  j["residual_voxels"] = w->residual_voxels();
  j["build_s"] = {{"generate", tm.generate}, {"connect", tm.connect}, {"erode", tm.erode}, {"l_max", tm.l_max},
                  {"observable", tm.observable}, {"total", tm.total}, {"total_cpu", build_cpu}};
  j["l_max"] = {{"value", lm.l_max}, {"grid", lm.grid_max}, {"cell", lm.cell}, {"cells", lm.cells},
                {"candidates", lm.candidates}, {"farthest", vjson(lm.farthest)}, {"seconds", tm.l_max}};

  std::printf("world %s (seed %llu): %s\n", w->name().c_str(), static_cast<unsigned long long>(w->seed()),
              builtin_world_description(w->name()).c_str());
  std::printf("grid %d x %d x %d = %.2f M voxels at %.3g m; hash %016llx\n", g.nx, g.ny, g.nz, static_cast<double>(g.voxel_count()) / 1e6,
              g.resolution, static_cast<unsigned long long>(w->hash()));
  const Vec3 vs = w->volume().size();
  std::printf("V %s to %s: %.1f x %.1f x %.1f m\n", vstr(w->volume().lo).c_str(), vstr(w->volume().hi).c_str(), vs.x(), vs.y(), vs.z());
  std::printf("home %s", vstr(w->home()).c_str());
  if (w->entrance().enabled)
    std::printf("; entrance %s, forward %s", vstr(w->entrance().center).c_str(), vstr(w->entrance().forward).c_str());
  std::printf("\n");
  std::printf("free %.0f m3 (%zu voxels), Xi %.0f m3, observable %.0f m3, residual V_res %.2f m3 (%zu voxels)\n",
              static_cast<double>(w->free_voxels()) * vox, w->free_voxels(), static_cast<double>(w->xi_voxels()) * vox,
              static_cast<double>(w->observable().size()) * vox, static_cast<double>(w->residual_voxels()) * vox,
              w->residual_voxels());
  std::printf("build %.3f s wall, %.3f s CPU: generate %.3f, connect %.3f, erode %.3f, L_MAX %.3f, observable %.3f\n",
              tm.total, build_cpu, tm.generate, tm.connect, tm.erode, tm.l_max, tm.observable);
  std::printf("L_MAX %.2f m (Dijkstra on %.2f m cells: %.2f m, %zu cells, %d candidates refined) in %.3f s; farthest %s\n",
              lm.l_max, lm.cell, lm.grid_max, lm.cells, lm.candidates, tm.l_max, vstr(lm.farthest).c_str());
  for (const std::string& n : w->notes()) std::printf("note: %s\n", n.c_str());

  MissionPicture pic;
  std::vector<Vec3> tether_at_far, contacts_at_far;
  if (o.flight) {
    // Out along the L_MAX path and back.
    std::vector<Vec3> route = lm.path;
    for (std::size_t k = lm.path.size(); k-- > 1;) route.push_back(lm.path[k - 1]);
    const std::vector<Vec3> scans = resample(route, o.scan_every);
    const std::vector<Vec3> steps = resample(route, 0.1);
    Mapper mapper(*w, lc);
    const planner::MapLimits lim = w->map_limits();
    rt::MemoryPlan plan;
    planner::PlannerMap::plan(plan, lim);
    rt::MemoryBlock block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver carver(plan, block);
    auto map = std::make_unique<planner::PlannerMap>();
    if (!map->init(carver, lim)) {
      std::fprintf(stderr, "tape: error: %s: the planner map refused V (%s)\n", w->name().c_str(), planner::check_limits(lim).message);
      return 1;
    }
    fi::OctomapIngest ingest(map->grid());
    std::vector<double> scan_ms, cast_ms, tree_ms, ingest_ms, updates;
    for (const Vec3& p : scans) {
      const ScanStats& s = mapper.scan(p);
      const double t0 = cpu_s();
      ingest.add_changes(mapper.tree());
      ingest.apply_all(*map);
      ingest_ms.push_back(1e3 * (cpu_s() - t0));
      scan_ms.push_back(s.cast_ms + s.tree_ms);
      cast_ms.push_back(s.cast_ms);
      tree_ms.push_back(s.tree_ms);
      updates.push_back(static_cast<double>(s.updates()));
    }
    TrueTether tether(w->truth(), w->home());
    std::vector<double> step_us;
    const std::size_t half = steps.size() / 2;
    std::size_t far_index = 0;
    double far_d = -1;
    for (std::size_t k = 0; k < steps.size(); ++k)
      if ((steps[k] - lm.farthest).norm() < 1e-9 && far_d < 0) {
        far_index = k;
        far_d = 0;
      }
    if (far_d < 0) far_index = half;
    double at_far = 0;
    for (std::size_t k = 0; k < steps.size(); ++k) {
      const double t0 = cpu_s();
      tether.step(steps[k]);
      step_us.push_back(1e6 * (cpu_s() - t0));
      if (k == far_index) {
        at_far = tether.length();
        tether_at_far = tether.polyline();
        contacts_at_far = tether.contacts();
      }
    }
    const double frac_mirror = mapper.explored_fraction(), frac_map = explored_fraction(*w, *map);
    std::printf("flight: home -> farthest point -> home, %.1f m, %zu scans every %.2f m, %zu tether steps of 0.1 m\n",
                2 * lm.l_max, scans.size(), o.scan_every, steps.size());
    std::printf("lidar %zu rays, range %.1f m: %.2f ms CPU per scan + mapping (median %.2f, p90 %.2f, max %.2f): cast %.2f, tree %.2f; "
                "%.0f tree updates per scan (first scan %.0f); %.0f %% of the rays not walked (nothing new on them)\n",
                mapper.lidar().ray_count(), lc.range, mean(scan_ms), percentile(scan_ms, 0.5), percentile(scan_ms, 0.9),
                percentile(scan_ms, 1.0), mean(cast_ms), mean(tree_ms), mean(updates), updates.empty() ? 0.0 : updates[0],
                mapper.total().rays ? 100.0 * static_cast<double>(mapper.total().quiet_rays) / static_cast<double>(mapper.total().rays) : 0.0);
    std::printf("ingest (add_changes + apply into the planner map): %.2f ms CPU per scan; tree %zu nodes, %.1f MB\n", mean(ingest_ms),
                mapper.tree().size(), static_cast<double>(mapper.tree().memoryUsage()) / 1e6);
    std::printf("true tether: %.2f us CPU per step (p99 %.1f, max %.1f), %.1f checks per step; at the farthest point %.2f m "
                "with %zu contacts; max %.2f m; back home %.2f m\n",
                mean(step_us), percentile(step_us, 0.99), percentile(step_us, 1.0),
                static_cast<double>(tether.stats().checks) / static_cast<double>(std::max<std::uint64_t>(1, tether.stats().steps)),
                at_far, contacts_at_far.size(), tether.max_length(), tether.length());
    std::printf("explored fraction after the flight: %.3f (planner map), %.3f (tree mirror)\n", frac_map, frac_mirror);
    j["flight"] = {{"scans", scans.size()},
                   {"scan_every_m", o.scan_every},
                   {"rays", mapper.lidar().ray_count()},
                   {"scan_ms_cpu", {{"mean", mean(scan_ms)}, {"median", percentile(scan_ms, 0.5)}, {"p90", percentile(scan_ms, 0.9)},
                                    {"max", percentile(scan_ms, 1.0)}, {"cast_mean", mean(cast_ms)}, {"tree_mean", mean(tree_ms)}}},
                   {"updates_per_scan", mean(updates)},
                   {"ingest_ms_cpu", mean(ingest_ms)},
                   {"tree_nodes", mapper.tree().size()},
                   {"tether_us_per_step", {{"mean", mean(step_us)}, {"p99", percentile(step_us, 0.99)}, {"max", percentile(step_us, 1.0)}}},
                   {"tether_at_farthest_m", at_far},
                   {"tether_max_m", tether.max_length()},
                   {"tether_final_m", tether.length()},
                   {"explored_fraction", frac_map},
                   {"explored_fraction_mirror", frac_mirror}};
    pic.trajectory = route;
    if (o.compare) {
      // Baseline: OctoMap's own insertPointCloud for one scan from a quarter of the route, on a fresh
      // tree and on a copy of the mapped tree (a scan in the middle of a mission), against ours in
      // the same two states.
      const Vec3 c = scans[scans.size() / 4];
      std::vector<Vec3> hits, ends;
      mapper.lidar().points(*w, c, &hits, &ends);
      octomap::Pointcloud cloud;
      for (const Vec3& h : hits) cloud.push_back(static_cast<float>(h.x()), static_cast<float>(h.y()), static_cast<float>(h.z()));
      for (const Vec3& e : ends) cloud.push_back(static_cast<float>(e.x()), static_cast<float>(e.y()), static_cast<float>(e.z()));
      const octomap::point3d origin(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z()));
      octomap::OcTree fresh_tree(g.resolution);
      double t0 = cpu_s();
      fresh_tree.insertPointCloud(cloud, origin, lc.range);
      const double base_fresh = 1e3 * (cpu_s() - t0);
      octomap::OcTree mapped_tree(mapper.tree());
      t0 = cpu_s();
      mapped_tree.insertPointCloud(cloud, origin, lc.range);
      const double base_mapped = 1e3 * (cpu_s() - t0);
      Mapper fresh(*w, lc);
      const ScanStats s1 = fresh.scan(c);
      const ScanStats s2 = mapper.scan(c);
      const double ours_fresh = s1.cast_ms + s1.tree_ms, ours_mapped = s2.cast_ms + s2.tree_ms;
      std::printf("baseline OctoMap insertPointCloud (%zu points) vs ours, CPU ms per scan: on a fresh tree %.1f vs %.1f (%zu updates), "
                  "%.1fx; on the mapped tree %.1f vs %.2f (%zu updates), %.0fx\n",
                  cloud.size(), base_fresh, ours_fresh, s1.updates(), base_fresh / std::max(1e-9, ours_fresh), base_mapped,
                  ours_mapped, s2.updates(), base_mapped / std::max(1e-9, ours_mapped));
      j["baseline"] = {{"points", cloud.size()},
                       {"insert_point_cloud_fresh_ms", base_fresh},
                       {"ours_fresh_ms", ours_fresh},
                       {"insert_point_cloud_mapped_ms", base_mapped},
                       {"ours_mapped_ms", ours_mapped}};
    }
  }

  if (!o.out.empty()) {
    pic.title = w->name() + (builtin_world_description(w->name()).empty() ? "" : " (seed " + std::to_string(w->seed()) + ")");
    pic.bounds = w->grid().bounds();
    add_world_layers(pic, *w);
    pic.paths.push_back({"geodesic to the farthest point", {0.84, 0.15, 0.16}, lm.path, false});
    pic.tether = tether_at_far;
    pic.contacts = contacts_at_far;
    if (!tether_at_far.empty()) pic.drone = tether_at_far.back();
    char b[160];
    std::snprintf(b, sizeof b, "L_MAX %.1f m (largest geodesic over Xi)", lm.l_max);
    pic.notes.push_back(b);
    std::snprintf(b, sizeof b, "V %.0f x %.0f x %.0f m, %.3g m voxels", vs.x(), vs.y(), vs.z(), g.resolution);
    pic.notes.push_back(b);
    if (!tether_at_far.empty()) pic.notes.push_back("tether: the true taut tether at the farthest point");
    std::string base = w->name();
    if (const auto slash = base.find_last_of('/'); slash != std::string::npos) base = base.substr(slash + 1);
    if (const auto dot = base.find_last_of('.'); dot != std::string::npos) base = base.substr(0, dot);
    base = o.out + "/" + base + "-" + std::to_string(w->seed());
    if (!draw_mission(pic, base + ".png", base + ".svg", &err)) {
      std::fprintf(stderr, "tape: error: %s\n", err.c_str());
      return 1;
    }
    std::printf("picture: %s.png, %s.svg\n", base.c_str(), base.c_str());
    j["picture"] = base + ".png";
  }
  if (!o.json.empty()) {
    if (o.json == "-") {
      std::cout << j.dump() << "\n";
    } else {
      std::ofstream f(o.json);
      f << j.dump(2) << "\n";
      if (!f) {
        std::fprintf(stderr, "tape: error: %s: cannot write\n", o.json.c_str());
        return 1;
      }
    }
  }
  return 0;
}

}  // namespace

void register_world(CLI::App& app, int& rc) {
  auto o = std::make_shared<WorldCmd>();
  CLI::App* c = app.add_subcommand("world", "the simulator's worlds: list them, or build one and measure it");
  c->require_subcommand(1);
  CLI::App* list = c->add_subcommand("list", "the built-in worlds");
  list->callback([&rc] { rc = run_list(); });
  CLI::App* info = c->add_subcommand("info", "build a world, print its figures and costs, optionally draw it");
  info->add_option("world", o->world, "a built-in world (tape world list) or a .bt/.ot/.stl/.obj/.ply file")->required();
  info->add_option("--seed", o->seed, "built-in worlds: the seed")->check(seed_check());
  info->add_option("--res", o->res, "voxel edge in metres (default: the world's own: 0.25, stope-large 0.5, a tree's own, 0.25 for a mesh)")
      ->check(CLI::PositiveNumber)
      ->each([o](const std::string&) { o->res_given = true; });
  info->add_option("--home", o->home, "home X,Y,Z in metres (required for files)");
  info->add_option("--entrance", o->entrance, "files: a point X,Y,Z on the entrance slice");
  info->add_option("--forward", o->forward, "files: the direction X,Y,Z into the cavity");
  info->add_option("--radius", o->radius, "robot radius in metres (the erosion of Xi)")->check(CLI::Range(0.0, 5.0));
  info->add_option("--range", o->range, "LiDAR range d_max in metres")->check(CLI::Range(0.5, 200.0));
  info->add_option("--scan-every", o->scan_every, "benchmark flight: metres between scans")->check(CLI::Range(0.05, 50.0));
  info->add_flag("!--no-flight", o->flight, "skip the benchmark flight");
  info->add_flag("--compare-octomap", o->compare, "also time OctoMap's insertPointCloud for one scan");
  info->add_option("--out", o->out, "folder for the pictures (top and side views, PNG and SVG)");
  info->add_option("--json", o->json, "write the figures as JSON to FILE, or - for the last line of stdout");
  info->callback([o, &rc] { rc = run_info(*o); });
}

}  // namespace tape::hil
