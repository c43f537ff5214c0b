#include "sim/sim_output.h"

#include <octomap/OcTree.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/draw.h"
#include "sim/true_tether.h"

namespace tape::hil {

namespace {

nlohmann::json cycles_json(const CycleFigures& f) {
  return {{"count", f.count}, {"p50_us", f.p50_us}, {"p99_us", f.p99_us}, {"max_us", f.max_us}};
}

std::string temp_name(const std::string& path) { return path + ".tmp-" + std::to_string(getpid()); }

std::string finish_temp(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return path + ": cannot write (" + ec.message() + ")";
  }
  return {};
}

}  // namespace

nlohmann::json to_json(const MissionResult& r) {
  nlohmann::json j;
  j["world"] = r.world;
  j["planner"] = r.planner;
  j["seed"] = r.seed;
  j["completed"] = r.completed;
  j["returned_home"] = r.returned_home;
  j["timed_out"] = r.timed_out;
  j["end_state"] = r.end_state;
  j["return_reason"] = r.return_reason;
  j["distance_m"] = r.distance_m;
  j["max_tether_m"] = r.max_tether_m;
  j["final_tether_m"] = r.final_tether_m;
  j["l_max_m"] = r.l_max_m;
  j["resolution_m"] = r.resolution_m;
  j["within_l_max"] = r.max_tether_m <= r.l_max_m;
  j["model_max_tether_m"] = r.model_max_tether_m;
  j["model_final_tether_m"] = r.model_final_tether_m;
  j["explored_fraction"] = r.explored_fraction;
  j["mission_time_s"] = r.mission_time_s;
  j["contact_points_max"] = r.contact_points_max;
  j["cycles"] = {{"global", cycles_json(r.global)}, {"local", cycles_json(r.local)}};
  j["planner_memory_bytes"] = r.planner_memory_bytes;
  j["heap_allocations_after_init"] = r.heap_allocations_after_init;
  j["cpu_s"] = r.cpu_s;
  j["scans"] = r.scans;
  const auto& d = r.diagnostics;
  nlohmann::json opts;
  for (int o = 0; o < planner::kPathOptions; ++o)
    opts[planner::to_string(static_cast<planner::PathOption>(o))] = d.option_chosen[o];
  j["options_chosen"] = opts;
  j["replans"] = d.replans;
  j["plan_failures"] = d.plan_failures;
  j["retrace_fallbacks"] = d.retrace_fallbacks;
  j["goals_set_aside"] = d.goals_set_aside;
  j["goals_not_cleared"] = d.goals_not_cleared;
  j["goals_beyond_tether"] = d.goals_beyond_tether;
  j["goals_unreachable"] = d.goals_unreachable;
  j["way_home_overflows"] = d.way_home_overflows;
  j["tight_retraces"] = d.tight_retraces;
  j["margin_starts"] = d.margin_starts;
  j["stand_ins"] = d.stand_ins;
  j["sorties"] = d.sorties;
  j["predictions"] = {{"run", d.predictions}, {"shared", d.predictions_shared}, {"pruned", d.predictions_pruned}};
  j["frontier_capacity"] = {{"capped_cycles", d.frontier_capped_cycles},
                            {"clusters_dropped_max", d.clusters_dropped_max},
                            {"voxels_overflowed_max", d.frontier_overflow_max}};
  if (r.can)
    j["can"] = {{"holds", r.can_holds}, {"return_homes", r.can_return_homes}, {"reasons", r.can_reasons}};
  if (!r.fc.empty())
    j["fc"] = {{"address", r.fc},           {"software", r.fc_software},         {"steps", r.fc_steps},
               {"retries", r.fc_retries},   {"need_changes", r.fc_need_changes}, {"changes_sent", r.fc_changes_sent},
               {"device_requests", r.fc_device_requests}, {"error", r.fc_error}};
  return j;
}

void print_summary(std::FILE* out, const MissionResult& r) {
  std::fprintf(out, "%-26s %s (%.3g m voxels)\n", "world", r.world.c_str(), r.resolution_m);
  std::fprintf(out, "%-26s %s (seed %llu)\n", "planner", r.planner.c_str(), static_cast<unsigned long long>(r.seed));
  std::fprintf(out, "%-26s %s%s (%s, %s)\n", "outcome", r.completed ? "completed" : "not completed",
               r.timed_out ? ", timed out" : "", r.end_state.c_str(), r.return_reason.c_str());
  std::fprintf(out, "%-26s %.1f %%\n", "explored", 100.0 * r.explored_fraction);
  std::fprintf(out, "%-26s %.1f m in %.1f s\n", "distance", r.distance_m, r.mission_time_s);
  std::fprintf(out, "%-26s max %.1f m (L_MAX %.1f m, %s), final %.2f m\n", "tether (true)", r.max_tether_m,
               r.l_max_m, r.max_tether_m <= r.l_max_m ? "within" : "EXCEEDED", r.final_tether_m);
  std::fprintf(out, "%-26s max %.1f m, final %.2f m, up to %u contact points\n", "tether (planner model)",
               r.model_max_tether_m, r.model_final_tether_m, r.contact_points_max);
  std::fprintf(out, "%-26s %llu cycles, p50 %.0f us, p99 %.0f us, max %.0f us\n", "global cycle",
               static_cast<unsigned long long>(r.global.count), r.global.p50_us, r.global.p99_us, r.global.max_us);
  std::fprintf(out, "%-26s %llu cycles, p50 %.0f us, p99 %.0f us, max %.0f us\n", "local cycle",
               static_cast<unsigned long long>(r.local.count), r.local.p50_us, r.local.p99_us, r.local.max_us);
  std::fprintf(out, "%-26s %llu replans;", "local planner", static_cast<unsigned long long>(r.diagnostics.replans));
  for (int o = 0; o < planner::kPathOptions; ++o)
    std::fprintf(out, " %s %llu", planner::to_string(static_cast<planner::PathOption>(o)),
                 static_cast<unsigned long long>(r.diagnostics.option_chosen[o]));
  std::fprintf(out, "\n");
  if (r.diagnostics.frontier_capped_cycles > 0)
    std::fprintf(out, "%-26s reached in %llu global cycles: up to %u clusters and %u voxels left for later\n",
                 "frontier capacity", static_cast<unsigned long long>(r.diagnostics.frontier_capped_cycles),
                 r.diagnostics.clusters_dropped_max, r.diagnostics.frontier_overflow_max);
  std::fprintf(out, "%-26s %.1f MiB, %llu heap allocations in the planner's cycles after init\n", "planner memory",
               static_cast<double>(r.planner_memory_bytes) / 1048576.0,
               static_cast<unsigned long long>(r.heap_allocations_after_init));
  if (r.can)
    std::fprintf(out, "%-26s %u holds, %u return homes%s%s\n", "CAN devices", r.can_holds, r.can_return_homes,
                 r.can_reasons.empty() ? "" : ": ", r.can_reasons.c_str());
  if (!r.fc.empty())
    std::fprintf(out, "%-26s %s at %s: %llu lock-step steps, %llu retries, %llu change resends%s%s\n", "planner in",
                 r.fc_software.c_str(), r.fc.c_str(), static_cast<unsigned long long>(r.fc_steps),
                 static_cast<unsigned long long>(r.fc_retries), static_cast<unsigned long long>(r.fc_need_changes),
                 r.fc_error.empty() ? "" : "; FAILED: ", r.fc_error.c_str());
  std::fprintf(out, "%-26s %.2f s\n", "CPU time", r.cpu_s);
}

std::string prepare_out_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return dir + ": cannot create (" + ec.message() + ")";
  if (access(dir.c_str(), W_OK) != 0) return dir + ": not writable (" + std::strerror(errno) + ")";
  return {};
}

std::string write_file_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = temp_name(path);
  {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    if (!f) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      return path + ": cannot write";
    }
  }
  return finish_temp(tmp, path);
}

std::string write_outputs(const std::string& dir, const Mission& m, const SnapshotRecorder& snap,
                          const nlohmann::json& summary) {
  const MissionResult& r = m.result();
  const World& w = m.world();
  std::string err;
  // Trajectory and tether.
  std::ostringstream traj;
  traj << "t_s,x,y,z,tether_true_m,tether_model_m,contacts,state,option\n";
  for (const Mission::Sample& s : m.samples())
    traj << s.t << ',' << s.p.x() << ',' << s.p.y() << ',' << s.p.z() << ',' << s.tether_true << ','
         << s.tether_model << ',' << s.contacts << ',' << planner::to_string(s.state) << ','
         << planner::to_string(s.option) << '\n';
  if (!(err = write_file_atomic(dir + "/trajectory.csv", traj.str())).empty()) return err;
  std::ostringstream teth;
  teth << "kind,index,x,y,z\n";
  const auto& tp = m.true_tether().polyline();
  for (std::size_t i = 0; i < tp.size(); ++i)
    teth << "true," << i << ',' << tp[i].x() << ',' << tp[i].y() << ',' << tp[i].z() << '\n';
  const auto contacts = m.explorer().tether().contacts();
  for (std::size_t i = 0; i < contacts.size(); ++i)
    teth << "model_contact," << i << ',' << contacts[i].p.x() << ',' << contacts[i].p.y() << ','
         << contacts[i].p.z() << '\n';
  if (!(err = write_file_atomic(dir + "/tether.csv", teth.str())).empty()) return err;
  if (!(err = write_file_atomic(dir + "/summary.json", summary.dump(2) + "\n")).empty()) return err;
  // The final map, pruned, for octovis.
  {
    octomap::OcTree tree(m.tree());
    tree.prune();
    const std::string path = dir + "/map.bt", tmp = temp_name(path);
    if (!tree.writeBinary(tmp)) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      return path + ": cannot write";
    }
    if (!(err = finish_temp(tmp, path)).empty()) return err;
  }
  if (!drawing_available()) return {};
  // The end of the mission (Fig. 4): map, trajectory, the true tether.
  char title[256];
  std::snprintf(title, sizeof title, "%s, %s, seed %llu", r.world.c_str(), r.planner.c_str(),
                static_cast<unsigned long long>(r.seed));
  MissionPicture pic;
  pic.title = title;
  add_map_layers(pic, m.explorer().map());
  pic.trajectory = m.trajectory();
  pic.tether = tp;
  for (std::size_t i = 1; i + 1 < tp.size(); ++i) pic.contacts.push_back(tp[i]);
  pic.home = w.home();
  pic.drone = m.trajectory().back();
  char line[160];
  std::snprintf(line, sizeof line, "distance %.1f m, explored %.1f %%", r.distance_m, 100 * r.explored_fraction);
  pic.notes.push_back(line);
  std::snprintf(line, sizeof line, "tether max %.1f m (L_MAX %.1f m), final %.2f m", r.max_tether_m, r.l_max_m,
                r.final_tether_m);
  pic.notes.push_back(line);
  if (!draw_mission(pic, dir + "/mission.png", dir + "/mission.svg", &err)) return err;
  // The snapshot (Fig. 1): clusters, tour, the five options, the tether model with its contacts.
  const Snapshot& s = snap.snapshot();
  if (s.taken) {
    MissionPicture p;
    std::snprintf(title, sizeof title, "%s, %s, seed %llu, t = %.0f s", r.world.c_str(), r.planner.c_str(),
                  static_cast<unsigned long long>(r.seed), s.t);
    p.title = title;
    add_map_layers(p, m.explorer().map());
    p.trajectory.assign(m.trajectory().begin(), m.trajectory().begin() + static_cast<std::ptrdiff_t>(s.trajectory_points));
    p.tether = s.tether;
    p.contacts = s.contacts;
    p.frontiers = s.frontiers;
    p.viewpoints = s.viewpoints;
    p.tour = s.tour;
    p.goal = s.goal;
    p.home = w.home();
    p.drone = s.drone;
    static const Rgb kColors[] = {{0.1, 0.3, 0.9}, {0.85, 0.1, 0.1}, {0.1, 0.6, 0.2}, {0.9, 0.7, 0.0}, {0.55, 0.2, 0.7}};
    for (int o = 0; o < planner::kPathOptions; ++o)
      if (s.options[static_cast<std::size_t>(o)].size() >= 2)
        p.paths.push_back({planner::to_string(static_cast<planner::PathOption>(o)), kColors[o], s.options[static_cast<std::size_t>(o)], false});
    std::snprintf(line, sizeof line, "%u frontier clusters; the map at the end of the mission", s.clusters);
    p.notes.push_back(line);
    if (!draw_mission(p, dir + "/explore.png", dir + "/explore.svg", &err)) return err;
  }
  return {};
}

}  // namespace tape::hil
