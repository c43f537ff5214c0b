// `tape sim`: one mission in the simulator (sim/mission.h), with a progress bar on a terminal, a
// summary table, `--json FILE|-` and `--out DIR` (pictures, trajectory and tether CSV, the final
// map as .bt). Every input is checked before anything is built or written.
#include <octomap/OcTree.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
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
#include "tape/fi/fc/config.h"

namespace tape::hil {

namespace {

struct SimOptions {
  MissionOptions m;
  std::string planner = "tape";
  std::string json;
  std::string out;
  bool progress = true;
  std::string write_fc_config;
  std::string fc_can = "none";
  std::string fc_histograms = "tape-fc-histograms.json";
  bool study_worker = false;  // tape study's worker: exit without tearing the mission down
};

void print_progress(const std::string& label, double explored, double t, const char* state) {
  const int width = 30;
  const int filled = static_cast<int>(explored * width + 0.5);
  std::fprintf(stderr, "\r%s [%.*s%*s] %5.1f%% explored  t=%6.1f s  %-12s", label.c_str(), filled,
               "##############################", width - filled, "", 100.0 * explored, t, state);
  std::fflush(stderr);
}

// tape-fc's configuration for this mission: the planner's numbers from the mission as built here,
// so a lock-step run plans from exactly what the in-process one would (the Hello checks it too).
int write_fc_config(SimOptions& o) {
  MissionConfig c = o.m.mission;
  if (c.fc.empty()) {
    std::fprintf(stderr, "tape: error: sim: --write-fc-config needs --fc ADDRESS (where tape-fc will listen)\n");
    return 2;
  }
  const std::string address = c.fc;
  c.fc.clear();
  c.pace = 0;
  std::string err;
  auto mission = Mission::create(c, &err);
  if (!mission) {
    std::fprintf(stderr, "tape: error: sim: %s\n", err.c_str());
    return 2;
  }
  const planner::Explorer& e = mission->explorer();
  fi::fc::FcConfig f;
  f.link_address = address;
  f.link_mode = fi::fc::LinkMode::kLockstep;
  if (o.fc_can == "none") {
    f.can_backend = fi::fc::CanBackend::kNone;
  } else {
    f.can_backend = fi::fc::CanBackend::kSocketCan;
    f.can_interface = o.fc_can;
  }
  fi::fc::set_mission(&f, e.map().limits(), e.config(), e.home());
  f.histograms = o.fc_histograms;
  const std::string bad = fi::fc::check_config(f);
  if (!bad.empty()) {
    std::fprintf(stderr, "tape: error: sim: --write-fc-config: %s\n", bad.c_str());
    return 2;
  }
  err = write_file_atomic(o.write_fc_config, fi::fc::format_config(f));
  if (!err.empty()) {
    std::fprintf(stderr, "tape: error: sim: --write-fc-config: %s\n", err.c_str());
    return 1;
  }
  std::printf("tape-fc configuration for %s seed %llu in %s\n", c.world.c_str(),
              static_cast<unsigned long long>(c.seed), o.write_fc_config.c_str());
  return 0;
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
  if (!o.write_fc_config.empty()) return write_fc_config(o);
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
  for (const std::string& n : mission->world().notes()) std::fprintf(stderr, "tape: note: sim: %s: %s\n", c.world.c_str(), n.c_str());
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
  if (!r.fc_error.empty()) {
    std::fprintf(stderr, "tape: error: sim: %s\n", r.fc_error.c_str());
    return 1;
  }
  // A study worker's result is its last stdout line, written and flushed above. Freeing the
  // mission (OctoMap's tree node by node, ~1 % of a mission's CPU) is left to the kernel. Not
  // with --out or --fc (files to close, a session to end), and not for plain `tape sim`, whose
  // teardown the sanitizer builds check for leaks.
  if (o.study_worker && o.out.empty() && c.fc.empty()) {
    std::fflush(nullptr);
    std::_Exit(0);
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
  s->add_option("--seed", m.seed, "mission seed (world details, RRT)")->check(seed_check())->capture_default_str();
  add_mission_options(s, o->m);
  s->add_option("--fc", m.fc, "run the planner in tape-fc at ADDRESS (udp:HOST:PORT or unix:PATH), lock-step");
  s->add_option("--fc-timeout", m.fc_timeout, "seconds to wait for each of tape-fc's answers")->capture_default_str();
  s->add_option("--pace", m.pace, "with --fc: at most this many mission seconds per wall second (0: no limit)");
  s->add_option("--write-fc-config", o->write_fc_config,
                "write tape-fc's configuration for this mission (with --fc ADDRESS) to FILE and exit");
  s->add_option("--fc-can", o->fc_can, "with --write-fc-config: tape-fc's CAN interface, or none")->capture_default_str();
  s->add_option("--fc-histograms", o->fc_histograms, "with --write-fc-config: tape-fc's histogram file")
      ->capture_default_str();
  s->add_option("--json", o->json, "write the summary as JSON to FILE, or - for the last line of stdout");
  s->add_option("--out", o->out, "write pictures (PNG, SVG), trajectory and tether CSV and the map (.bt) to DIR");
  s->add_flag("!--no-progress", o->progress, "no progress bar");
  s->add_flag("--study-worker", o->study_worker, "")->group("");  // hidden: tape study's workers
  s->add_option("--world-cache", m.world_cache, "")->group("");  // hidden: tape study's folder of built worlds
  s->callback([o, &rc] { rc = run(*o); });
}

}  // namespace tape::hil
