// `tape study`: planners × worlds × seeds (or a sweep of one k) as `tape sim` worker processes in
// parallel (sim/study.h), then results.csv, the figures of §V-A, summary.json and a table.
// `tape study merge DIR…` joins the folders of `--shard I/N` runs into one study.
//
// Every input is checked before a worker starts or anything is created. Output goes to a staging
// folder inside --out and is moved into place at the end, so an interrupted or refused study
// leaves nothing half-written; a later study into the same folder first removes the files the
// earlier one listed in its study.json (no stale figures of another study beside new results).
#include <sched.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "mission_options.h"
#include "sim/draw.h"
#include "sim/sim_output.h"
#include "sim/study.h"

namespace tape::hil {

namespace {

namespace fs = std::filesystem;

struct StudyOptions {
  MissionOptions m;
  std::string planners, worlds, seeds = "8", first_seed = "1", sweep, values, jobs, shard, out;
  std::string worker_timeout = "0";
  bool progress = true;
};

struct MergeOptions {
  std::vector<std::string> dirs;
  std::string out;
};

void error_line(const std::string& what) { std::fprintf(stderr, "tape: error: study: %s\n", what.c_str()); }

bool parse_uint(const std::string& s, std::uint64_t max, std::uint64_t* out) {
  if (s.empty() || s.size() > 19 || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  const unsigned long long v = std::stoull(s);
  if (v > max) return false;
  *out = v;
  return true;
}

bool parse_number(const std::string& s, double* out) {
  if (s.empty() || std::isspace(static_cast<unsigned char>(s[0]))) return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (errno || *end != '\0' || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

// "a,b,c" → items; an empty item or one given twice is an error naming the field.
std::string split_list(const std::string& s, const char* field, std::vector<std::string>* items) {
  items->clear();
  std::string item;
  std::istringstream in(s);
  std::set<std::string> seen;
  while (std::getline(in, item, ',')) {
    if (item.empty()) return std::string(field) + ": an empty entry in '" + s + "'";
    if (!seen.insert(item).second) return std::string(field) + ": '" + item + "' is given twice";
    items->push_back(item);
  }
  if (s.empty() || s.back() == ',') return std::string(field) + ": an empty entry in '" + s + "'";
  return {};
}

std::string lower_ext(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

// What make_world would refuse at once, checked here so a bad name fails the study, not every
// mission: the name, the file's type and presence, the home a file world needs. (A malformed file
// fails in the workers: one error row per mission.)
std::string check_world(const std::string& w, const MissionConfig& base) {
  const std::vector<std::string> builtin = builtin_world_names();
  if (std::find(builtin.begin(), builtin.end(), w) != builtin.end()) return {};
  const std::string ext = lower_ext(w);
  const bool octo = ext == ".bt" || ext == ".ot", mesh = ext == ".stl" || ext == ".obj" || ext == ".ply";
  if (octo || mesh) {
    if (mesh && !mesh_worlds_available()) return "--worlds: " + w + ": mesh worlds need the desk tools (not in this build)";
    std::error_code ec;
    if (!fs::is_regular_file(w, ec) || !std::ifstream(w)) return "--worlds: " + w + ": cannot open";
    if (!base.home) return "--worlds: " + w + ": a file world needs --home X,Y,Z";
    return {};
  }
  if (!ext.empty() || w.find('/') != std::string::npos)
    return "--worlds: " + w + ": unsupported world file (expected .bt, .ot, .stl, .obj or .ply)";
  std::string names;
  for (const std::string& b : builtin) names += (names.empty() ? "" : ", ") + b;
  return "--worlds: unknown world '" + w + "' (built-in worlds: " + names + "; or a .bt, .ot, .stl, .obj or .ply file)";
}

int cpu_count() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return static_cast<int>(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN)));
}

// The whole command line, checked; an empty string or one line naming the field.
std::string build_spec(StudyOptions& o, StudySpec* spec, Shard* shard, int* jobs, double* timeout) {
  std::string e = apply_mission_options(o.m);
  if (!e.empty()) return e;
  StudySpec s;
  s.base = o.m.mission;
  if (o.planners.empty()) {
    s.planners = o.sweep.empty() ? all_planner_names() : std::vector<std::string>{"tape"};
  } else {
    if (!(e = split_list(o.planners, "--planners", &s.planners)).empty()) return e;
    for (const std::string& p : s.planners) {
      planner::PlannerKind k;
      if (!planner::parse_planner_kind(p.c_str(), &k))
        return "--planners: unknown planner '" + p + "' (tape, tsp, nearest, nearest-local, biggest, gtape, gtape-local)";
    }
  }
  if (o.worlds.empty()) {
    // A sweep defaults to the paper's choice for Fig. 6/7: Env. 2, the smallest.
    s.worlds = o.sweep.empty() ? paper_world_names() : std::vector<std::string>{"stope-narrow"};
  } else {
    if (!(e = split_list(o.worlds, "--worlds", &s.worlds)).empty()) return e;
  }
  for (const std::string& w : s.worlds)
    if (!(e = check_world(w, s.base)).empty()) return e;
  if (!parse_uint(o.seeds, 100000, &s.seeds) || s.seeds == 0)
    return "--seeds: '" + o.seeds + "' is not a number of seeds in 1..100000";
  if (!parse_uint(o.first_seed, std::uint64_t{1} << 62, &s.first_seed))
    return "--first-seed: '" + o.first_seed + "' is not a seed (an integer >= 0)";
  if (!o.sweep.empty()) {
    static const char* const names[] = {"k1", "k2", "k3", "k4"};
    for (int k = 0; k < 4; ++k)
      if (o.sweep == names[k]) s.sweep = k + 1;
    if (!s.sweep) return "--sweep: '" + o.sweep + "' is not k1, k2, k3 or k4";
  }
  if (!o.values.empty()) {
    if (!s.sweep) return "--values: needs --sweep k1|k2|k3|k4";
    std::vector<std::string> items;
    if (!(e = split_list(o.values, "--values", &items)).empty()) return e;
    for (const std::string& it : items) {
      double v;
      if (!parse_number(it, &v)) return "--values: '" + it + "' is not a number";
      if (v < 0 || v > 1e4) return "--values: " + it + " is outside a k's range [0, 10000]";
      if (std::find(s.values.begin(), s.values.end(), v) != s.values.end()) return "--values: " + it + " is given twice";
      s.values.push_back(v);
    }
  } else if (s.sweep) {
    s.values = default_sweep_values(s.sweep);
  }
  std::uint64_t j = static_cast<std::uint64_t>(cpu_count());
  if (!o.jobs.empty() && (!parse_uint(o.jobs, 1024, &j) || j == 0))
    return "--jobs: '" + o.jobs + "' is not a number of workers in 1..1024";
  if (!o.shard.empty() && !(e = parse_shard(o.shard, shard)).empty()) return "--shard: " + e;
  if (!parse_number(o.worker_timeout, timeout) || *timeout < 0)
    return "--worker-timeout: '" + o.worker_timeout + "' is not a number of seconds >= 0";
  if (o.out.empty()) return "--out: a folder for the results is required";
  *jobs = static_cast<int>(j);
  *spec = std::move(s);
  return {};
}

// The output folder: files are made in DIR/.tape-study-PID and moved into DIR by commit().
class Staging {
 public:
  std::string open(const std::string& dir) {
    dir_ = dir;
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) return dir + ": exists and is not a folder";
    created_ = !fs::exists(dir, ec);
    fs::create_directories(dir, ec);
    if (ec) return dir + ": cannot create (" + ec.message() + ")";
    if (access(dir.c_str(), W_OK) != 0) {
      const std::string why = std::strerror(errno);
      abandon();
      return dir + ": not writable (" + why + ")";
    }
    tmp_ = dir + "/.tape-study-" + std::to_string(getpid());
    fs::remove_all(tmp_, ec);
    if (!fs::create_directories(tmp_ + "/work", ec) || ec) {
      const std::string why = ec.message();
      abandon();
      return dir + ": cannot write (" + why + ")";
    }
    return {};
  }
  const std::string& tmp() const { return tmp_; }
  const std::string& dir() const { return dir_; }

  // Removes the files the previous study here listed, then moves `files` (relative names) in.
  std::string commit(const std::vector<std::string>& files) {
    std::error_code ec;
    fs::remove_all(tmp_ + "/work", ec);
    std::ifstream old(dir_ + "/study.json");
    const nlohmann::json prev = nlohmann::json::parse(old, nullptr, false);
    if (prev.is_object() && prev.contains("files") && prev["files"].is_array())
      for (const nlohmann::json& f : prev["files"])
        if (f.is_string() && safe_name(f.get<std::string>())) fs::remove(dir_ + "/" + f.get<std::string>(), ec);
    if (fs::is_directory(dir_ + "/logs", ec) && fs::is_empty(dir_ + "/logs", ec)) fs::remove(dir_ + "/logs", ec);
    for (const std::string& f : files) {
      const fs::path to = fs::path(dir_) / f;
      fs::create_directories(to.parent_path(), ec);
      fs::rename(fs::path(tmp_) / f, to, ec);
      if (ec) return to.string() + ": cannot write (" + ec.message() + ")";
    }
    fs::remove_all(tmp_, ec);
    tmp_.clear();
    return {};
  }

  // Nothing of this run stays: the staging folder goes, and DIR too if this run made it.
  void abandon() {
    std::error_code ec;
    if (!tmp_.empty()) fs::remove_all(tmp_, ec);
    tmp_.clear();
    if (created_ && fs::is_empty(dir_, ec)) fs::remove(dir_, ec);
  }

 private:
  static bool safe_name(const std::string& f) {
    return !f.empty() && f[0] != '/' && f.find("..") == std::string::npos;
  }
  std::string dir_, tmp_;
  bool created_ = false;
};

struct Finished {
  std::size_t missions_total = 0;
  Shard shard;
  std::vector<std::string> merged_from;
  std::vector<std::string> files;  // already in the staging folder (logs/…)
};

// results.csv, and for a whole study summary.json, the figures and the table; then study.json
// and the move into place (renames within one folder: the only step that could fail half-way, and
// practically does not). Exit code: 0, or 1 if a mission failed or a file could not be written.
int finish(const StudySpec& spec, const std::vector<ResultRow>& rows, Finished f, Staging& st) {
  const std::string& tmp = st.tmp();
  std::string err = write_file_atomic(tmp + "/results.csv", results_csv(rows));
  std::size_t failed = 0;
  for (const ResultRow& r : rows) failed += r.count("error") && !r.at("error").empty();
  f.files.push_back("results.csv");
  const bool whole = f.shard.count == 1;
  nlohmann::json summary;
  std::string figures_note, figure_err;
  if (whole && err.empty()) {
    summary = study_summary(spec, rows);
    err = write_file_atomic(tmp + "/summary.json", summary.dump(2) + "\n");
    f.files.push_back("summary.json");
    if (err.empty()) {
      if (!drawing_available()) {
        figures_note = "no figures (built without cairo)";
      } else {
        // A figure that cannot be drawn does not cost the study its results: they are kept, the
        // error is reported and the exit code says so.
        std::vector<std::string> figs;
        if (draw_study_figures(spec, rows, tmp, &figs, &figure_err)) {
          f.files.insert(f.files.end(), figs.begin(), figs.end());
          figures_note = figs.empty() ? "no figures (no mission succeeded)" : std::to_string(figs.size() / 2) + " figures (PNG, SVG)";
        } else {
          std::error_code ec;
          for (const std::string& g : figs) fs::remove(tmp + "/" + g, ec);
          figures_note = "no figures";
        }
      }
    }
  }
  if (err.empty()) {
    nlohmann::json m;
    m["tape_study"] = 1;
    m["spec"] = spec_json(spec);
    m["missions_total"] = f.missions_total;
    m["shard"] = {{"index", f.shard.index}, {"count", f.shard.count}};
    m["rows"] = rows.size();
    m["failed"] = failed;
    if (!f.merged_from.empty()) m["merged_from"] = f.merged_from;
    m["files"] = f.files;  // what the next study into this folder removes first
    err = write_file_atomic(tmp + "/study.json", m.dump(2) + "\n");
    f.files.push_back("study.json");
  }
  if (err.empty()) err = st.commit(f.files);
  if (!err.empty()) {
    st.abandon();
    error_line("--out: " + err);
    return 1;
  }
  if (!figure_err.empty()) error_line("figures: " + figure_err);
  if (whole) {
    print_study_summary(stdout, spec, summary);
    std::printf("results.csv, summary.json and %s in %s/\n", figures_note.c_str(), st.dir().c_str());
  } else {
    std::printf("shard %zu/%zu: %zu missions in %s/results.csv; join the shards with `tape study merge DIR... --out DIR`\n",
                f.shard.index, f.shard.count, rows.size(), st.dir().c_str());
  }
  if (failed)
    std::fprintf(stderr, "tape: study: %zu of %zu missions failed (the error column of %s/results.csv, logs in %s/logs/)\n",
                 failed, rows.size(), st.dir().c_str(), st.dir().c_str());
  return failed || !figure_err.empty() ? 1 : 0;
}

int run_study(StudyOptions& o) {
  StudySpec spec;
  Shard shard;
  int jobs = 1;
  double timeout = 0;
  const std::string bad = build_spec(o, &spec, &shard, &jobs, &timeout);
  if (!bad.empty()) {
    error_line(bad);
    return 2;
  }
  const std::vector<StudyMission> all = expand_study(spec);
  std::vector<StudyMission> mine;
  for (const StudyMission& m : all)
    if (in_shard(m.index, shard)) mine.push_back(m);
  Staging st;
  const std::string e = st.open(o.out);
  if (!e.empty()) {
    error_line("--out: " + e);
    return 2;
  }
  RunnerOptions ro;
  ro.exe = "/proc/self/exe";  // this very binary, even if it is rebuilt while the study runs
  ro.jobs = std::min<int>(jobs, static_cast<int>(std::max<std::size_t>(1, mine.size())));
  ro.worker_timeout_s = timeout;
  ro.progress = o.progress && isatty(2);
  ro.work_dir = st.tmp() + "/work";
  ro.world_cache = ro.work_dir + "/worlds";  // removed with the work folder
  std::vector<WorkerOutcome> outcomes;
  if (!run_missions(mine, ro, &outcomes)) {
    st.abandon();
    error_line("interrupted; nothing written to " + o.out);
    return 130;
  }
  Finished f;
  f.missions_total = all.size();
  f.shard = shard;
  std::vector<ResultRow> rows;
  for (std::size_t i = 0; i < mine.size(); ++i) {
    rows.push_back(mission_row(mine[i], outcomes[i]));
    if (outcomes[i].ok) continue;
    // The failed worker's stderr, with the command that reproduces it.
    std::string cmd = "tape";
    for (const std::string& a : worker_arguments(mine[i])) cmd += " " + a;
    const std::string name = "logs/mission-" + std::to_string(mine[i].index) + ".txt";
    std::error_code ec;
    fs::create_directories(st.tmp() + "/logs", ec);
    if (write_file_atomic(st.tmp() + "/" + name, "# " + cmd + "\n# " + outcomes[i].error + "\n" + outcomes[i].log).empty())
      f.files.push_back(name);
  }
  return finish(spec, rows, std::move(f), st);
}

// ---- merge ------------------------------------------------------------------------------------

void merge_error(const std::string& what) { std::fprintf(stderr, "tape: error: study merge: %s\n", what.c_str()); }

std::string read_text(const std::string& path, bool* ok) {
  std::ifstream f(path, std::ios::binary);
  *ok = static_cast<bool>(f);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

int run_merge(MergeOptions& o) {
  if (o.dirs.empty()) {
    merge_error("give the shard folders: tape study merge DIR1 DIR2 ... --out DIR");
    return 2;
  }
  if (o.out.empty()) {
    merge_error("--out: a folder for the merged results is required");
    return 2;
  }
  struct Part {
    std::string dir;
    nlohmann::json manifest;
    Shard shard;
    std::vector<ResultRow> rows;
  };
  std::vector<Part> parts;
  for (const std::string& d : o.dirs) {
    Part p;
    p.dir = d;
    bool ok = false;
    const std::string mtext = read_text(d + "/study.json", &ok);
    if (!ok) {
      merge_error(d + ": not a study folder (no study.json)");
      return 2;
    }
    p.manifest = nlohmann::json::parse(mtext, nullptr, false);
    const nlohmann::json& m = p.manifest;
    if (!m.is_object() || m.value("tape_study", 0) != 1 || !m.contains("spec") || !m.contains("shard") ||
        !m["shard"].contains("index") || !m["shard"].contains("count") || !m.contains("missions_total")) {
      merge_error(d + "/study.json: not a tape study manifest");
      return 2;
    }
    p.shard.index = m["shard"]["index"].get<std::size_t>();
    p.shard.count = m["shard"]["count"].get<std::size_t>();
    std::string err;
    const std::string csv = read_text(d + "/results.csv", &ok);
    if (!ok) {
      merge_error(d + "/results.csv: cannot open");
      return 2;
    }
    if (!parse_results_csv(csv, &p.rows, &err)) {
      merge_error(d + "/results.csv: " + err);
      return 2;
    }
    parts.push_back(std::move(p));
  }
  const Part& first = parts[0];
  const std::size_t n = first.shard.count;
  const std::size_t total = first.manifest["missions_total"].get<std::size_t>();
  std::vector<const Part*> by_index(n + 1, nullptr);
  for (const Part& p : parts) {
    if (p.manifest["spec"] != first.manifest["spec"]) {
      std::string what = "the settings";
      for (const auto& [k, v] : first.manifest["spec"].items())
        if (!p.manifest["spec"].contains(k) || p.manifest["spec"][k] != v) {
          what = k;
          break;
        }
      merge_error(p.dir + ": not the same study as " + first.dir + " (" + what + " differ)");
      return 2;
    }
    if (p.shard.count != n || p.shard.index < 1 || p.shard.index > n) {
      merge_error(p.dir + ": shard " + std::to_string(p.shard.index) + "/" + std::to_string(p.shard.count) + ", but " +
                  first.dir + " is one of " + std::to_string(n));
      return 2;
    }
    if (by_index[p.shard.index]) {
      merge_error(p.dir + ": shard " + std::to_string(p.shard.index) + "/" + std::to_string(n) + " is given twice (also " +
                  by_index[p.shard.index]->dir + ")");
      return 2;
    }
    by_index[p.shard.index] = &p;
  }
  std::string missing;
  for (std::size_t i = 1; i <= n; ++i)
    if (!by_index[i]) missing += (missing.empty() ? "" : ", ") + std::to_string(i) + "/" + std::to_string(n);
  if (!missing.empty()) {
    merge_error("shard " + missing + " missing");
    return 2;
  }
  std::vector<ResultRow> rows;
  std::vector<bool> seen(total, false);
  for (const Part& p : parts) {
    std::size_t expect = 0;
    for (std::size_t i = 0; i < total; ++i) expect += in_shard(i, p.shard);
    for (const ResultRow& r : p.rows) {
      const std::size_t i = std::stoul(r.at("mission"));
      if (i >= total || !in_shard(i, p.shard)) {
        merge_error(p.dir + "/results.csv: mission " + r.at("mission") + " is not in shard " +
                    std::to_string(p.shard.index) + "/" + std::to_string(n));
        return 2;
      }
      if (seen[i]) {
        merge_error(p.dir + "/results.csv: mission " + r.at("mission") + " appears twice");
        return 2;
      }
      seen[i] = true;
      rows.push_back(r);
    }
    if (p.rows.size() != expect) {
      merge_error(p.dir + "/results.csv: " + std::to_string(p.rows.size()) + " rows for the shard's " +
                  std::to_string(expect) + " missions");
      return 2;
    }
  }
  std::sort(rows.begin(), rows.end(),
            [](const ResultRow& a, const ResultRow& b) { return std::stoul(a.at("mission")) < std::stoul(b.at("mission")); });
  StudySpec spec;
  std::string err;
  if (!spec_from_json(first.manifest["spec"], &spec, &err)) {
    merge_error(first.dir + "/study.json: " + err);
    return 2;
  }
  // Each row must be the mission the plan has at its index (a hand-edited or mixed-up CSV is not
  // merged silently).
  const std::vector<StudyMission> plan = expand_study(spec);
  if (plan.size() != total) {
    merge_error(first.dir + "/study.json: missions_total " + std::to_string(total) + ", the plan has " +
                std::to_string(plan.size()));
    return 2;
  }
  for (const ResultRow& r : rows) {
    const StudyMission& m = plan[std::stoul(r.at("mission"))];
    const auto cell = [&](const char* c) { return r.count(c) ? r.at(c) : std::string(); };
    if (cell("world") != m.world || cell("planner") != m.planner || cell("seed") != std::to_string(m.seed)) {
      merge_error("results.csv: mission " + r.at("mission") + " is " + cell("world") + " " + cell("planner") + " seed " +
                  cell("seed") + ", the plan has " + m.world + " " + m.planner + " seed " + std::to_string(m.seed));
      return 2;
    }
  }
  // Read everything before writing: --out may be one of the shard folders.
  Finished f;
  f.missions_total = total;
  f.merged_from = o.dirs;
  std::vector<std::pair<std::string, std::string>> logs;
  for (const Part& p : parts)
    if (p.manifest.contains("files"))
      for (const nlohmann::json& name : p.manifest["files"])
        if (name.is_string() && name.get<std::string>().rfind("logs/", 0) == 0) {
          bool ok = false;
          const std::string text = read_text(p.dir + "/" + name.get<std::string>(), &ok);
          if (ok) logs.emplace_back(name.get<std::string>(), text);
        }
  Staging st;
  const std::string e = st.open(o.out);
  if (!e.empty()) {
    merge_error("--out: " + e);
    return 2;
  }
  std::error_code ec;
  for (const auto& [name, text] : logs) {
    fs::create_directories(st.tmp() + "/logs", ec);
    if (write_file_atomic(st.tmp() + "/" + name, text).empty()) f.files.push_back(name);
  }
  return finish(spec, rows, std::move(f), st);
}

}  // namespace

void register_study(CLI::App& app, int& rc) {
  auto o = std::make_shared<StudyOptions>();
  auto mo = std::make_shared<MergeOptions>();
  CLI::App* s = app.add_subcommand("study", "planners x worlds x seeds in parallel: results.csv, figures, summary");
  s->add_option("--planners", o->planners, "planners, comma-separated (default: all seven; a sweep: tape)");
  s->add_option("--worlds", o->worlds, "built-in worlds or world files, comma-separated (default: the four built-in; a sweep: stope-narrow)");
  s->add_option("--seeds", o->seeds, "seeds per world and planner")->capture_default_str();
  s->add_option("--first-seed", o->first_seed, "the first seed")->capture_default_str();
  s->add_option("--sweep", o->sweep, "k1, k2, k3 or k4: fly tape with that k set to each of --values (Fig. 6/7)");
  s->add_option("--values", o->values, "the swept k's values, comma-separated, in [0, 10000]");
  s->add_option("--jobs", o->jobs, "worker processes at a time (default: the CPUs this process may use)");
  s->add_option("--shard", o->shard, "run only slice I of N of the missions (join with `tape study merge`)");
  s->add_option("--worker-timeout", o->worker_timeout, "wall seconds a mission may take before its worker is killed (0: no limit)")
      ->capture_default_str();
  s->add_option("--out", o->out, "the folder for results.csv, summary.json, study.json and the figures");
  s->add_flag("!--no-progress", o->progress, "no progress bar");
  add_mission_options(s, o->m);
  CLI::App* m = s->add_subcommand("merge", "join the folders of --shard runs into one study (figures and summary)");
  m->add_option("dirs", mo->dirs, "the shard folders");
  m->add_option("--out", mo->out, "the folder for the merged study");
  m->callback([mo, &rc] { rc = run_merge(*mo); });
  s->callback([o, m, &rc] {
    if (m->parsed()) return;  // `tape study merge`: its own callback ran
    rc = run_study(*o);
  });
}

}  // namespace tape::hil
