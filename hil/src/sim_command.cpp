// `tape sim`: one mission in the simulator (sim/mission.h), with a progress bar on a terminal, a
// summary table, `--json FILE|-` and `--out DIR` (pictures, trajectory and tether CSV, the final
// map as .bt). Every input is checked before anything is built or written.
#include <octomap/OcTree.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "commands.h"
#include "mission_options.h"
#include "sim/draw.h"
#include "sim/mission.h"
#include "sim/sim_output.h"
#include "sim/true_tether.h"

namespace tape::hil {

namespace {

struct SimOptions {
  MissionOptions m;
  std::string planner = "tape";
  std::string json;
  std::string out;
  bool progress = true;
};

void print_progress(const std::string& label, double explored, double t, const char* state) {
  const int width = 30;
  const int filled = static_cast<int>(explored * width + 0.5);
  std::fprintf(stderr, "\r%s [%.*s%*s] %5.1f%% explored  t=%6.1f s  %-12s", label.c_str(), filled,
               "##############################", width - filled, "", 100.0 * explored, t, state);
  std::fflush(stderr);
}

int run(SimOptions& o) {
  MissionConfig& c = o.m.mission;
  if (!planner::parse_planner_kind(o.planner.c_str(), &c.planner)) {
    std::fprintf(stderr, "tape: error: sim: --planner: unknown planner '%s' (tape, tsp, nearest, nearest-local, biggest, gtape, gtape-local)\n",
                 o.planner.c_str());
    return 2;
  }
  const std::string bad = apply_mission_options(o.m);
  if (!bad.empty()) {
    std::fprintf(stderr, "tape: error: sim: %s\n", bad.c_str());
    return 2;
  }
  std::string err;
  auto mission = Mission::create(c, &err);
  if (!mission) {
    std::fprintf(stderr, "tape: error: sim: %s\n", err.c_str());
    return 2;
  }
  if (!o.out.empty()) {
    err = prepare_out_dir(o.out);
    if (!err.empty()) {
      std::fprintf(stderr, "tape: error: sim: --out: %s\n", err.c_str());
      return 2;
    }
  }
  const bool tty = o.progress && isatty(2);
  const std::string label = c.world + " " + o.planner + " seed " + std::to_string(c.seed);
  SnapshotRecorder snap;
  const MissionResult& r = mission->run([&](double explored, double t, const char* state) {
    if (tty) print_progress(label, explored, t, state);
  }, &snap);
  if (tty) std::fprintf(stderr, "\n");

  print_summary(stdout, r);
  const nlohmann::json j = to_json(r);
  if (!o.out.empty()) {
    err = write_outputs(o.out, *mission, snap, j);
    if (!err.empty()) {
      std::fprintf(stderr, "tape: error: sim: --out: %s\n", err.c_str());
      return 1;
    }
    std::printf("pictures, trajectory, tether and map in %s/\n", o.out.c_str());
  }
  if (!o.json.empty()) {
    if (o.json == "-") {
      std::cout << j.dump() << std::endl;
    } else {
      err = write_file_atomic(o.json, j.dump(2) + "\n");
      if (!err.empty()) {
        std::fprintf(stderr, "tape: error: sim: --json: %s\n", err.c_str());
        return 1;
      }
    }
  }
  return 0;
}

}  // namespace

void register_sim(CLI::App& app, int& rc) {
  auto o = std::make_shared<SimOptions>();
  CLI::App* s = app.add_subcommand("sim", "fly one simulated mission and report it");
  MissionConfig& m = o->m.mission;
  s->add_option("--world", m.world, "stope-incline, stope-narrow, stope-large, hall-cluttered, or a .bt/.ot/.stl/.obj/.ply file")
      ->capture_default_str();
  s->add_option("--planner", o->planner, "tape, tsp, nearest, nearest-local, biggest, gtape, gtape-local")->capture_default_str();
  s->add_option("--seed", m.seed, "mission seed (world details, RRT)")->capture_default_str();
  add_mission_options(s, o->m);
  s->add_option("--json", o->json, "write the summary as JSON to FILE, or - for the last line of stdout");
  s->add_option("--out", o->out, "write pictures (PNG, SVG), trajectory and tether CSV and the map (.bt) to DIR");
  s->add_flag("!--no-progress", o->progress, "no progress bar");
  s->callback([o, &rc] { rc = run(*o); });
}

}  // namespace tape::hil
