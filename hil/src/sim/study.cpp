#include "sim/study.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "mission_options.h"
#include "sim/draw.h"

extern char** environ;

namespace tape::hil {

namespace {

const char* const kSweepNames[] = {"", "k1", "k2", "k3", "k4"};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string num(double v) { return nlohmann::json(v).dump(); }

double& k_of(MissionConfig& c, int k) {
  switch (k) {
    case 1: return c.k1;
    case 2: return c.k2;
    case 3: return c.k3;
    default: return c.k4;
  }
}

bool parse_size(const std::string& s, std::size_t* out) {
  if (s.empty() || s.size() > 9 || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  *out = static_cast<std::size_t>(std::stoul(s));
  return true;
}

}  // namespace

// ---- The plan ---------------------------------------------------------------------------------

std::vector<std::string> all_planner_names() {
  return {"tape", "tsp", "nearest", "nearest-local", "biggest", "gtape", "gtape-local"};
}

std::vector<double> default_sweep_values(int k) {
  switch (k) {
    case 1: return {0, 1, 2, 5, 10, 20};
    case 2: return {0, 1, 3, 7, 10, 30, 100};
    case 3: return {0, 0.1, 1, 10, 100};
    default: return {0, 1, 10, 100, 1000};
  }
}

std::vector<StudyMission> expand_study(const StudySpec& s) {
  std::vector<StudyMission> out;
  const std::vector<double> none{0.0};
  for (double v : s.sweep ? s.values : none)
    for (const std::string& w : s.worlds)
      for (const std::string& p : s.planners)
        for (std::uint64_t i = 0; i < s.seeds; ++i) {
          StudyMission m;
          m.index = out.size();
          m.world = w;
          m.planner = p;
          m.seed = s.first_seed + i;
          m.config = s.base;
          m.config.world = w;
          m.config.seed = m.seed;
          planner::parse_planner_kind(p.c_str(), &m.config.planner);
          if (s.sweep) k_of(m.config, s.sweep) = v;
          out.push_back(std::move(m));
        }
  return out;
}

std::string parse_shard(const std::string& text, Shard* out) {
  const std::size_t slash = text.find('/');
  Shard s;
  if (slash == std::string::npos || !parse_size(text.substr(0, slash), &s.index) ||
      !parse_size(text.substr(slash + 1), &s.count))
    return "'" + text + "' is not I/N (shard I of N, e.g. 2/8)";
  if (s.count < 1 || s.count > 100000) return "'" + text + "': N must be in 1..100000";
  if (s.index < 1 || s.index > s.count) return "'" + text + "': I must be in 1..N";
  *out = s;
  return {};
}

bool in_shard(std::size_t mission_index, const Shard& s) { return mission_index % s.count == s.index - 1; }

nlohmann::json spec_json(const StudySpec& s) {
  nlohmann::json j;
  j["planners"] = s.planners;
  j["worlds"] = s.worlds;
  j["seeds"] = s.seeds;
  j["first_seed"] = s.first_seed;
  j["sweep"] = s.sweep ? nlohmann::json(kSweepNames[s.sweep]) : nlohmann::json(nullptr);
  j["values"] = s.values;
  j["k"] = {s.base.k1, s.base.k2, s.base.k3, s.base.k4};
  j["mission_arguments"] = mission_arguments(s.base);
  return j;
}

bool spec_from_json(const nlohmann::json& j, StudySpec* s, std::string* error) {
  try {
    StudySpec r;
    r.planners = j.at("planners").get<std::vector<std::string>>();
    r.worlds = j.at("worlds").get<std::vector<std::string>>();
    r.seeds = j.at("seeds").get<std::uint64_t>();
    r.first_seed = j.at("first_seed").get<std::uint64_t>();
    const nlohmann::json& sw = j.at("sweep");
    if (!sw.is_null()) {
      const std::string name = sw.get<std::string>();
      for (int k = 1; k <= 4; ++k)
        if (name == kSweepNames[k]) r.sweep = k;
      if (!r.sweep) throw std::runtime_error("sweep: '" + name + "' is not k1..k4");
    }
    r.values = j.at("values").get<std::vector<double>>();
    const auto k = j.at("k").get<std::vector<double>>();
    if (k.size() != 4) throw std::runtime_error("k: not four numbers");
    r.base.k1 = k[0];
    r.base.k2 = k[1];
    r.base.k3 = k[2];
    r.base.k4 = k[3];
    *s = std::move(r);
    return true;
  } catch (const std::exception& e) {
    *error = std::string("spec: ") + e.what();
    return false;
  }
}

// ---- Workers ----------------------------------------------------------------------------------

std::vector<std::string> worker_arguments(const StudyMission& m, const std::string* world_cache) {
  std::vector<std::string> a{"sim", "--world", m.world, "--planner", m.planner, "--seed", std::to_string(m.seed)};
  const auto rest = mission_arguments(m.config);
  a.insert(a.end(), rest.begin(), rest.end());
  a.insert(a.end(), {"--json", "-", "--no-progress"});
  if (!world_cache) return a;
  a.push_back("--study-worker");
  if (!world_cache->empty()) a.insert(a.end(), {"--world-cache", *world_cache});
  return a;
}

namespace {

volatile sig_atomic_t g_stop = 0;
void on_stop_signal(int) { g_stop = 1; }

std::string read_file(const std::string& path, std::size_t cap = std::size_t{1} << 20) {
  std::ifstream f(path, std::ios::binary);
  std::string s;
  if (!f) return s;
  s.resize(cap);
  f.read(s.data(), static_cast<std::streamsize>(cap));
  s.resize(static_cast<std::size_t>(f.gcount()));
  return s;
}

// The last non-empty line, CR/tabs folded, cut to `cap` characters.
std::string last_line(const std::string& text, std::size_t cap = 300) {
  std::size_t end = text.find_last_not_of("\r\n \t");
  if (end == std::string::npos) return {};
  const std::size_t begin = text.rfind('\n', end);
  std::string s = text.substr(begin == std::string::npos ? 0 : begin + 1, end + 1 - (begin == std::string::npos ? 0 : begin + 1));
  for (char& c : s)
    if (c == '\r' || c == '\t') c = ' ';
  if (s.size() > cap) s = s.substr(0, cap - 3) + "...";
  return s;
}

std::string clock_text(double s) {
  if (!std::isfinite(s) || s < 0) return "--";
  const long t = std::lround(s);
  char b[32];
  if (t >= 3600)
    std::snprintf(b, sizeof b, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else
    std::snprintf(b, sizeof b, "%ldm%02lds", t / 60, t % 60);
  return b;
}

void draw_progress(std::size_t done, std::size_t total, std::size_t failed, std::size_t running, double elapsed) {
  const int width = 24;
  const int filled = total ? static_cast<int>(static_cast<double>(width) * static_cast<double>(done) / static_cast<double>(total)) : width;
  const double eta = done ? elapsed * static_cast<double>(total - done) / static_cast<double>(done) : kNaN;
  std::fprintf(stderr, "\rstudy [%.*s%*s] %zu/%zu done, %zu failed, %zu running, %s, ETA %s   ", filled,
               "########################", width - filled, "", done, total, failed, running,
               clock_text(elapsed).c_str(), clock_text(eta).c_str());
  std::fflush(stderr);
}

struct Running {
  pid_t pid;
  std::size_t i;
  std::chrono::steady_clock::time_point start;
  bool killed_for_time = false;
};

std::string spawn_worker(const std::string& exe, const std::vector<std::string>& args, const std::string& out_path,
                         const std::string& err_path, pid_t* pid) {
  std::vector<std::string> argv_s{exe};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  argv_s[0] = "tape";
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  // A launcher may have set SIGINT/SIGTERM to ignored (nohup, some batch systems), which exec
  // keeps: default them, so an interrupted study can end its workers.
  posix_spawnattr_t at;
  posix_spawnattr_init(&at);
  sigset_t def;
  sigemptyset(&def);
  sigaddset(&def, SIGINT);
  sigaddset(&def, SIGTERM);
  posix_spawnattr_setsigdefault(&at, &def);
  posix_spawnattr_setflags(&at, POSIX_SPAWN_SETSIGDEF);
  const int e = posix_spawn(pid, exe.c_str(), &fa, &at, argv.data(), environ);
  posix_spawnattr_destroy(&at);
  posix_spawn_file_actions_destroy(&fa);
  return e == 0 ? std::string() : std::string("cannot start the worker ") + exe + ": " + std::strerror(e);
}

WorkerOutcome outcome_of(int status, const rusage& ru, bool killed_for_time, double timeout, const std::string& out_path,
                         const std::string& err_path) {
  WorkerOutcome w;
  w.cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
            1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  w.max_rss_mib = static_cast<double>(ru.ru_maxrss) / 1024.0;
  const std::string err = read_file(err_path);
  const std::string why = last_line(err);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    const std::string line = last_line(read_file(out_path, std::size_t{16} << 20), std::string::npos);
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_object() && j.contains("distance_m")) {
      w.ok = true;
      w.summary = std::move(j);
      return w;
    }
    w.error = "the worker exited 0 without a JSON summary on its last stdout line";
  } else if (WIFEXITED(status)) {
    w.error = "exit " + std::to_string(WEXITSTATUS(status)) + (why.empty() ? "" : ": " + why);
  } else if (killed_for_time) {
    char b[96];
    std::snprintf(b, sizeof b, "no result within the --worker-timeout of %g s (worker killed)", timeout);
    w.error = b;
  } else if (WIFSIGNALED(status)) {
    w.error = "killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")" +
              (why.empty() ? "" : ": " + why);
  } else {
    w.error = "ended with wait status " + std::to_string(status);
  }
  w.log = err;
  return w;
}

}  // namespace

SpawnOrder::SpawnOrder(const std::vector<StudyMission>& missions) {
  for (std::size_t i = 0; i < missions.size(); ++i) {
    std::size_t w = 0;
    while (w < queues_.size() && queues_[w].world != missions[i].world) ++w;
    if (w == queues_.size()) queues_.push_back({missions[i].world, {}, 0, 0.0, 0});
    queues_[w].pending.push_back(i);
    queue_of_.push_back(w);
  }
  // Seed by seed: a world and seed's missions (its planners, its sweep values) one after another.
  for (Queue& q : queues_)
    std::stable_sort(q.pending.begin(), q.pending.end(),
                     [&](std::size_t x, std::size_t y) { return missions[x].seed < missions[y].seed; });
}

bool SpawnOrder::empty() const {
  for (const Queue& q : queues_)
    if (q.next < q.pending.size()) return false;
  return true;
}

std::size_t SpawnOrder::next(const std::vector<std::pair<std::size_t, double>>& running) {
  std::size_t best = queues_.size();
  double best_guess = 0.0;
  for (std::size_t w = 0; w < queues_.size(); ++w) {
    Queue& q = queues_[w];
    if (q.next >= q.pending.size()) continue;
    double guess = std::numeric_limits<double>::infinity();  // not started yet
    if (q.done > 0) {
      guess = q.wall / static_cast<double>(q.done);
    } else if (q.next > 0) {
      guess = 0.0;
      for (const auto& [i, t] : running)
        if (queue_of_[i] == w) guess = std::max(guess, t);
    }
    if (best == queues_.size() || guess > best_guess) {
      best = w;
      best_guess = guess;
    }
  }
  return queues_[best].pending[queues_[best].next++];
}

void SpawnOrder::finished(std::size_t i, double wall_s) {
  Queue& q = queues_[queue_of_[i]];
  q.wall += wall_s;
  ++q.done;
}

bool run_missions(const std::vector<StudyMission>& missions, const RunnerOptions& o, std::vector<WorkerOutcome>* out) {
  out->assign(missions.size(), WorkerOutcome{});
  g_stop = 0;
  struct sigaction sa {}, old_int {}, old_term {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);

  const auto t0 = std::chrono::steady_clock::now();
  auto seconds_since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  auto paths = [&](std::size_t i) {
    const std::string base = o.work_dir + "/mission-" + std::to_string(missions[i].index);
    return std::make_pair(base + ".out", base + ".err");
  };
  // The world cache's folder of each world and seed, removed once its last mission is done.
  std::map<std::pair<std::string, std::uint64_t>, std::size_t> group_ids;
  std::vector<std::size_t> group_of(missions.size()), group_left;
  for (std::size_t i = 0; i < missions.size(); ++i) {
    const auto [it, fresh] = group_ids.emplace(std::make_pair(missions[i].world, missions[i].seed), group_left.size());
    if (fresh) group_left.push_back(0);
    group_of[i] = it->second;
    ++group_left[it->second];
  }
  std::vector<std::string> group_dir(group_left.size());  // none for a world flown once: nothing to save
  if (!o.world_cache.empty())
    for (std::size_t g = 0; g < group_dir.size(); ++g)
      if (group_left[g] >= 2) group_dir[g] = o.world_cache + "/" + std::to_string(g);
  auto cache_dir = [&](std::size_t i) -> const std::string& { return group_dir[group_of[i]]; };
  auto mission_done = [&](std::size_t i) {
    if (--group_left[group_of[i]] == 0 && !cache_dir(i).empty()) {
      std::error_code ec;
      std::filesystem::remove_all(cache_dir(i), ec);
    }
  };
  std::vector<Running> running;
  SpawnOrder order(missions);
  std::vector<std::pair<std::size_t, double>> running_for;  // (index, seconds run): the order's guesses
  std::size_t done = 0, failed = 0;
  const std::size_t jobs = static_cast<std::size_t>(std::max(1, o.jobs));
  auto last_draw = t0 - std::chrono::seconds(1);
  bool reaped = true;
  while (done < missions.size() && !g_stop) {
    while (running.size() < jobs && !order.empty()) {
      running_for.clear();
      for (const Running& r : running) running_for.emplace_back(r.i, seconds_since(r.start));
      const std::size_t i = order.next(running_for);
      const auto [po, pe] = paths(i);
      pid_t pid = 0;
      const std::string e = spawn_worker(o.exe, worker_arguments(missions[i], &cache_dir(i)), po, pe, &pid);
      if (!e.empty()) {
        (*out)[i].error = e;
        ++done;
        ++failed;
        mission_done(i);
        continue;
      }
      running.push_back({pid, i, std::chrono::steady_clock::now()});
    }
    // Drawn after the refill, so "running" counts the replacement of a finished worker.
    if (o.progress && (reaped || seconds_since(last_draw) >= 1.0)) {
      draw_progress(done, missions.size(), failed, running.size(), seconds_since(t0));
      last_draw = std::chrono::steady_clock::now();
    }
    reaped = false;
    for (std::size_t r = 0; r < running.size();) {
      int status = 0;
      rusage ru{};
      const pid_t got = wait4(running[r].pid, &status, WNOHANG, &ru);
      if (got == running[r].pid) {
        const std::size_t i = running[r].i;
        const auto [po, pe] = paths(i);
        WorkerOutcome& w = (*out)[i];
        w = outcome_of(status, ru, running[r].killed_for_time, o.worker_timeout_s, po, pe);
        w.wall_s = seconds_since(running[r].start);
        order.finished(i, w.wall_s);
        mission_done(i);
        std::error_code ec;
        std::filesystem::remove(po, ec);
        std::filesystem::remove(pe, ec);
        if (!w.ok) ++failed;
        ++done;
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(r));
        reaped = true;
        continue;
      }
      if (o.worker_timeout_s > 0 && !running[r].killed_for_time && seconds_since(running[r].start) > o.worker_timeout_s) {
        kill(running[r].pid, SIGKILL);
        running[r].killed_for_time = true;
      }
      ++r;
    }
    if (!reaped && done < missions.size()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const bool stopped = g_stop != 0;
  if (o.progress && !stopped) draw_progress(done, missions.size(), failed, 0, seconds_since(t0));
  // Interrupted: end our own workers (by pid) and reap them, so none outlives the study; one that
  // has not ended 5 s after SIGTERM gets SIGKILL.
  for (const Running& r : running) kill(r.pid, SIGTERM);
  const auto term = std::chrono::steady_clock::now();
  for (const Running& r : running) {
    int status = 0;
    bool killed = false;
    while (waitpid(r.pid, &status, WNOHANG) == 0) {
      if (!killed && seconds_since(term) > 5.0) {
        kill(r.pid, SIGKILL);
        killed = true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const auto [po, pe] = paths(r.i);
    std::error_code ec;
    std::filesystem::remove(po, ec);
    std::filesystem::remove(pe, ec);
  }
  if (o.progress) std::fprintf(stderr, "\n");
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  return !stopped;
}

// ---- Rows and results.csv ---------------------------------------------------------------------

namespace {

const char* const kKnownColumns[] = {
    "mission", "world", "planner", "seed", "k1", "k2", "k3", "k4", "error", "completed", "returned_home",
    "timed_out", "end_state", "return_reason", "distance_m", "max_tether_m", "final_tether_m", "l_max_m",
    "resolution_m", "within_l_max", "model_max_tether_m", "model_final_tether_m", "explored_fraction", "mission_time_s",
    "contact_points_max", "cycles.global.count", "cycles.global.p50_us", "cycles.global.p99_us",
    "cycles.global.max_us", "cycles.local.count", "cycles.local.p50_us", "cycles.local.p99_us",
    "cycles.local.max_us", "planner_memory_bytes", "heap_allocations_after_init", "cpu_s", "worker_cpu_s",
    "worker_wall_s", "worker_max_rss_mib", "scans", "replans", "plan_failures", "retrace_fallbacks",
    "goals_set_aside", "goals_not_cleared", "goals_beyond_tether", "goals_unreachable", "way_home_overflows", "tight_retraces", "margin_starts", "stand_ins", "sorties",
    "predictions.run", "predictions.shared", "predictions.pruned", "frontier_capacity.capped_cycles",
    "frontier_capacity.clusters_dropped_max", "frontier_capacity.voxels_overflowed_max"};

std::string cell_text(const nlohmann::json& v) {
  if (v.is_null()) return {};
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

void flatten(const nlohmann::json& j, const std::string& prefix, ResultRow& row) {
  if (j.is_object() && !j.empty()) {
    for (const auto& [k, v] : j.items()) flatten(v, prefix.empty() ? k : prefix + "." + k, row);
    return;
  }
  row[prefix] = cell_text(j);
}

std::string quote(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

}  // namespace

ResultRow mission_row(const StudyMission& m, const WorkerOutcome& w) {
  ResultRow r;
  if (w.ok)
    for (const auto& [k, v] : w.summary.items())
      if (k != "world" && k != "planner" && k != "seed") flatten(v, k, r);
  r["mission"] = std::to_string(m.index);
  r["world"] = m.world;
  r["planner"] = m.planner;
  r["seed"] = std::to_string(m.seed);
  r["k1"] = num(m.config.k1);
  r["k2"] = num(m.config.k2);
  r["k3"] = num(m.config.k3);
  r["k4"] = num(m.config.k4);
  r["error"] = w.ok ? std::string() : w.error;
  r["worker_cpu_s"] = num(w.cpu_s);
  r["worker_wall_s"] = num(w.wall_s);
  r["worker_max_rss_mib"] = num(w.max_rss_mib);
  // An empty cell reads back as absent: drop them here too, so a merged table equals the original.
  std::erase_if(r, [](const auto& kv) { return kv.second.empty(); });
  return r;
}

std::vector<std::string> result_columns(const std::vector<ResultRow>& rows) {
  std::vector<std::string> cols(std::begin(kKnownColumns), std::end(kKnownColumns));
  const std::set<std::string> known(cols.begin(), cols.end());
  std::set<std::string> extra;
  for (const ResultRow& r : rows)
    for (const auto& [k, v] : r)
      if (!known.count(k)) extra.insert(k);
  cols.insert(cols.end(), extra.begin(), extra.end());
  return cols;
}

std::string results_csv(const std::vector<ResultRow>& rows) {
  const std::vector<std::string> cols = result_columns(rows);
  std::string s;
  for (std::size_t c = 0; c < cols.size(); ++c) s += (c ? "," : "") + quote(cols[c]);
  s += '\n';
  for (const ResultRow& r : rows) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      if (c) s += ',';
      const auto it = r.find(cols[c]);
      if (it != r.end()) s += quote(it->second);
    }
    s += '\n';
  }
  return s;
}

bool parse_results_csv(const std::string& text, std::vector<ResultRow>* rows, std::string* error) {
  std::vector<std::pair<std::size_t, std::vector<std::string>>> records;  // (line, fields)
  std::vector<std::string> rec;
  std::string field;
  std::size_t line = 1, rec_line = 1;
  bool quoted = false, any = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        if (c == '\n') ++line;
        field += c;
      }
      continue;
    }
    if (c == '"' && field.empty()) {
      quoted = any = true;
    } else if (c == ',') {
      rec.push_back(std::move(field));
      field.clear();
      any = true;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      if (any || !field.empty()) {
        rec.push_back(std::move(field));
        records.emplace_back(rec_line, std::move(rec));
      }
      rec.clear();
      field.clear();
      any = false;
      rec_line = ++line;
    } else if (c == '"') {
      *error = "line " + std::to_string(line) + ": a quote inside an unquoted field";
      return false;
    } else {
      field += c;
      any = true;
    }
  }
  if (quoted) {
    *error = "line " + std::to_string(rec_line) + ": a quoted field runs to the end of the file";
    return false;
  }
  if (any || !field.empty()) {
    rec.push_back(std::move(field));
    records.emplace_back(rec_line, std::move(rec));
  }
  if (records.empty()) {
    *error = "line 1: no header";
    return false;
  }
  const std::vector<std::string>& head = records[0].second;
  const std::set<std::string> names(head.begin(), head.end());
  if (names.size() != head.size()) {
    *error = "line 1: a column name appears twice";
    return false;
  }
  for (const char* need : {"mission", "world", "planner", "seed", "error"})
    if (!names.count(need)) {
      *error = std::string("line 1: no '") + need + "' column";
      return false;
    }
  rows->clear();
  for (std::size_t r = 1; r < records.size(); ++r) {
    const auto& [ln, f] = records[r];
    if (f.size() != head.size()) {
      *error = "line " + std::to_string(ln) + ": " + std::to_string(f.size()) + " fields, the header has " +
               std::to_string(head.size());
      return false;
    }
    ResultRow row;
    for (std::size_t c = 0; c < f.size(); ++c)
      if (!f[c].empty()) row[head[c]] = f[c];
    std::size_t idx;
    if (!parse_size(row["mission"], &idx)) {
      *error = "line " + std::to_string(ln) + ": mission '" + row["mission"] + "' is not a mission number";
      return false;
    }
    rows->push_back(std::move(row));
  }
  return true;
}

bool is_timing_column(const std::string& c) {
  const bool us = c.size() > 3 && c.compare(c.size() - 3, 3, "_us") == 0;
  return us || c == "cpu_s" || c.rfind("worker_", 0) == 0;
}

// ---- Summary and figures ----------------------------------------------------------------------

namespace {

double value(const ResultRow& r, const std::string& col) {
  const auto it = r.find(col);
  if (it == r.end() || it->second.empty()) return kNaN;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  return end && *end == '\0' ? v : kNaN;
}

bool flag(const ResultRow& r, const std::string& col) {
  const auto it = r.find(col);
  return it != r.end() && it->second == "true";
}

const std::string& text_of(const ResultRow& r, const std::string& col) {
  static const std::string empty;
  const auto it = r.find(col);
  return it == r.end() ? empty : it->second;
}

bool failed(const ResultRow& r) { return !text_of(r, "error").empty(); }

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct MeanSd {
  double mean, sd;
};
MeanSd mean_sd(const std::vector<double>& v) {
  double s = 0, s2 = 0;
  std::size_t n = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      s += x;
      s2 += x * x;
      ++n;
    }
  if (!n) return {kNaN, kNaN};
  const double m = s / static_cast<double>(n);
  const double var = n > 1 ? std::max(0.0, (s2 - static_cast<double>(n) * m * m) / static_cast<double>(n - 1)) : 0.0;
  return {m, std::sqrt(var)};
}

nlohmann::json jnum(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// The distance of a completed tsp mission with the same world, seed and k's.
std::string pair_key(const ResultRow& r) {
  return text_of(r, "world") + "|" + text_of(r, "seed") + "|" + text_of(r, "k1") + "|" + text_of(r, "k2") + "|" +
         text_of(r, "k3") + "|" + text_of(r, "k4");
}

nlohmann::json group_stats(const std::vector<const ResultRow*>& rows, const std::map<std::string, double>& tsp) {
  std::size_t runs = 0, bad = 0, ok = 0, within = 0, recovered = 0, explored = 0, completed = 0;
  std::vector<double> dist, maxt, fin, cpu, mcpu, over;
  for (const ResultRow* r : rows) {
    ++runs;
    if (failed(*r)) {
      ++bad;
      continue;
    }
    ++ok;
    const double d = value(*r, "distance_m"), mt = value(*r, "max_tether_m"), ft = value(*r, "final_tether_m");
    if (mt <= value(*r, "l_max_m")) ++within;
    if (ft <= 0.5) ++recovered;
    if (value(*r, "explored_fraction") >= 0.99) ++explored;
    if (flag(*r, "completed")) {
      ++completed;
      const auto it = tsp.find(pair_key(*r));
      if (it != tsp.end() && it->second > 0) over.push_back(100.0 * (d - it->second) / it->second);
    }
    dist.push_back(d);
    maxt.push_back(mt);
    fin.push_back(ft);
    cpu.push_back(value(*r, "worker_cpu_s"));
    mcpu.push_back(value(*r, "cpu_s"));
  }
  auto pct = [&](std::size_t k) { return ok ? nlohmann::json(100.0 * static_cast<double>(k) / static_cast<double>(ok)) : nlohmann::json(nullptr); };
  nlohmann::json j;
  j["runs"] = runs;
  j["failed"] = bad;
  j["within_l_max_pct"] = pct(within);
  j["final_tether_le_0_5_m_pct"] = pct(recovered);
  j["explored_ge_0_99_pct"] = pct(explored);
  j["completed_pct"] = pct(completed);
  const auto [dm, ds] = mean_sd(dist);
  const auto [mm, ms] = mean_sd(maxt);
  const auto [fm, fs] = mean_sd(fin);
  j["mean_distance_m"] = jnum(dm);
  j["sd_distance_m"] = jnum(ds);
  j["mean_max_tether_m"] = jnum(mm);
  j["sd_max_tether_m"] = jnum(ms);
  j["mean_final_tether_m"] = jnum(fm);
  j["sd_final_tether_m"] = jnum(fs);
  j["distance_overhead_vs_tsp_pct"] = jnum(mean_sd(over).mean);
  j["overhead_pairs"] = over.size();
  j["median_cpu_s"] = jnum(median(cpu));
  j["median_mission_cpu_s"] = jnum(median(mcpu));
  return j;
}

std::string display_world(const std::string& w) {
  if (w.find('/') == std::string::npos && w.find('.') == std::string::npos) return w;
  return std::filesystem::path(w).stem().string();
}

std::string value_label(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

}  // namespace

nlohmann::json study_summary(const StudySpec& s, const std::vector<ResultRow>& rows) {
  std::map<std::string, double> tsp;
  for (const ResultRow& r : rows)
    if (!failed(r) && text_of(r, "planner") == "tsp" && flag(r, "completed")) tsp[pair_key(r)] = value(r, "distance_m");
  auto select = [&](auto&& keep) {
    std::vector<const ResultRow*> v;
    for (const ResultRow& r : rows)
      if (keep(r)) v.push_back(&r);
    return v;
  };
  nlohmann::json j;
  std::size_t bad = 0;
  for (const ResultRow& r : rows) bad += failed(r);
  j["missions"] = rows.size();
  j["failed"] = bad;
  j["sweep"] = s.sweep ? nlohmann::json(kSweepNames[s.sweep]) : nlohmann::json(nullptr);
  j["planners"] = nlohmann::json::array();
  for (const std::string& p : s.planners) {
    nlohmann::json g = group_stats(select([&](const ResultRow& r) { return text_of(r, "planner") == p; }), tsp);
    g["planner"] = p;
    j["planners"].push_back(g);
  }
  j["by_world"] = nlohmann::json::array();
  for (const std::string& w : s.worlds)
    for (const std::string& p : s.planners) {
      nlohmann::json g = group_stats(
          select([&](const ResultRow& r) { return text_of(r, "world") == w && text_of(r, "planner") == p; }), tsp);
      g["world"] = w;
      g["planner"] = p;
      j["by_world"].push_back(g);
    }
  if (s.sweep) {
    const std::string col = kSweepNames[s.sweep];
    j["by_value"] = nlohmann::json::array();
    for (double v : s.values)
      for (const std::string& w : s.worlds)
        for (const std::string& p : s.planners) {
          nlohmann::json g = group_stats(select([&](const ResultRow& r) {
                                           return value(r, col) == v && text_of(r, "world") == w &&
                                                  text_of(r, "planner") == p;
                                         }),
                                         tsp);
          g[col] = v;
          g["world"] = w;
          g["planner"] = p;
          j["by_value"].push_back(g);
        }
  }
  return j;
}

void print_study_summary(std::FILE* out, const StudySpec& s, const nlohmann::json& summary) {
  auto pct = [](const nlohmann::json& v) {
    char b[32];
    if (v.is_null()) return std::string("-");
    std::snprintf(b, sizeof b, "%.1f %%", v.get<double>());
    return std::string(b);
  };
  auto fixed = [](const nlohmann::json& v, int decimals) {
    char b[32];
    if (v.is_null()) return std::string("-");
    std::snprintf(b, sizeof b, "%.*f", decimals, v.get<double>());
    return std::string(b);
  };
  if (s.sweep) {
    const std::string col = kSweepNames[s.sweep];
    std::fprintf(out, "%-8s %-16s %-13s %5s %6s %13s %13s %13s %9s %9s %9s\n", col.c_str(), "world", "planner", "runs",
                 "failed", "distance m", "max tether m", "final teth. m", "<= L_MAX", "fin<=0.5", "expl.99");
    for (const nlohmann::json& g : summary["by_value"])
      std::fprintf(out, "%-8s %-16s %-13s %5zu %6zu %13s %13s %13s %9s %9s %9s\n", value_label(g[col].get<double>()).c_str(),
                   display_world(g["world"].get<std::string>()).c_str(), g["planner"].get<std::string>().c_str(),
                   g["runs"].get<std::size_t>(), g["failed"].get<std::size_t>(), fixed(g["mean_distance_m"], 1).c_str(),
                   fixed(g["mean_max_tether_m"], 1).c_str(), fixed(g["mean_final_tether_m"], 2).c_str(),
                   pct(g["within_l_max_pct"]).c_str(), pct(g["final_tether_le_0_5_m_pct"]).c_str(),
                   pct(g["explored_ge_0_99_pct"]).c_str());
    return;
  }
  std::fprintf(out, "%-13s %5s %6s %10s %12s %12s %10s %14s %11s\n", "planner", "runs", "failed", "<= L_MAX",
               "final<=0.5m", "explored.99", "completed", "dist. vs tsp", "median CPU");
  for (const nlohmann::json& g : summary["planners"]) {
    std::string over = "-";
    if (!g["distance_overhead_vs_tsp_pct"].is_null()) {
      char b[48];
      std::snprintf(b, sizeof b, "%+.1f %% (%zu)", g["distance_overhead_vs_tsp_pct"].get<double>(),
                    g["overhead_pairs"].get<std::size_t>());
      over = b;
    }
    std::fprintf(out, "%-13s %5zu %6zu %10s %12s %12s %10s %14s %11s\n", g["planner"].get<std::string>().c_str(),
                 g["runs"].get<std::size_t>(), g["failed"].get<std::size_t>(), pct(g["within_l_max_pct"]).c_str(),
                 pct(g["final_tether_le_0_5_m_pct"]).c_str(), pct(g["explored_ge_0_99_pct"]).c_str(),
                 pct(g["completed_pct"]).c_str(), over.c_str(), (g["median_cpu_s"].is_null() ? std::string("-") : fixed(g["median_cpu_s"], 2) + " s").c_str());
  }
  std::fprintf(out, "(percentages of the runs that did not fail; dist. vs tsp: mean over (pairs) of missions that "
                    "both completed on the same world and seed)\n");
}

bool draw_study_figures(const StudySpec& s, const std::vector<ResultRow>& rows, const std::string& dir,
                        std::vector<std::string>* files, std::string* error) {
  std::vector<const ResultRow*> ok;
  for (const ResultRow& r : rows)
    if (!failed(r)) ok.push_back(&r);
  if (ok.empty()) return true;  // nothing to draw; the summary says why
  auto out = [&](const std::string& name) {
    files->push_back(name + ".png");
    files->push_back(name + ".svg");
    return std::make_pair(dir + "/" + name + ".png", dir + "/" + name + ".svg");
  };
  std::vector<std::string> worlds;
  for (const std::string& w : s.worlds) worlds.push_back(display_world(w));
  if (!s.sweep) {
    struct Fig {
      const char* name;
      const char* title;
      const char* y;
      const char* column;
      bool l_max;
    };
    const Fig figs[] = {{"fig3-distance", "Covered distance (Fig. 3)", "distance (m)", "distance_m", false},
                        {"fig3-max-tether", "Maximum tether length (Fig. 3)", "max tether (m)",
                         "max_tether_m", true},
                        {"fig5-final-tether", "Final tether length (Fig. 5)", "final tether (m)",
                         "final_tether_m", false}};
    for (const Fig& f : figs) {
      BoxPlotChart c;
      c.title = f.title;
      c.y_label = f.y;
      c.group_order = worlds;
      c.category_order = s.planners;
      for (const ResultRow* r : ok) c.rows.push_back({display_world(text_of(*r, "world")), text_of(*r, "planner"), value(*r, f.column)});
      if (f.l_max)
        for (const std::string& w : s.worlds)
          for (const ResultRow* r : ok)
            if (text_of(*r, "world") == w && std::isfinite(value(*r, "l_max_m"))) {
              c.references.emplace_back(display_world(w), value(*r, "l_max_m"));
              break;
            }
      const auto [png, svg] = out(f.name);
      if (!draw_box_plots(c, png, svg, error)) return false;
    }
    return true;
  }
  const std::string k = kSweepNames[s.sweep];
  std::vector<std::string> groups;
  for (double v : s.values) groups.push_back(value_label(v));
  // One series per world (and planner, when there are several).
  auto series = [&](const ResultRow& r) {
    std::string n = display_world(text_of(r, "world"));
    if (s.planners.size() > 1) n += " " + text_of(r, "planner");
    return n;
  };
  std::vector<std::string> cats;
  for (const std::string& w : s.worlds)
    for (const std::string& p : s.planners) cats.push_back(display_world(w) + (s.planners.size() > 1 ? " " + p : ""));
  struct Fig {
    const char* name;
    const char* title;
    const char* y;
    const char* column;
  };
  const Fig figs[] = {{"distance", "Covered distance", "distance (m)", "distance_m"},
                      {"max-tether", "Maximum tether length", "max tether (m)", "max_tether_m"},
                      {"final-tether", "Final tether length", "final tether (m)", "final_tether_m"}};
  for (const Fig& f : figs) {
    SweepChart c;
    c.title = std::string(f.title) + " against " + k + " (Fig. " + (s.sweep == 1 ? "6" : "7") + ")";
    c.x_label = k;
    c.y_label = f.y;
    c.group_order = groups;
    c.category_order = cats;
    for (const ResultRow* r : ok) c.rows.push_back({value_label(value(*r, k)), series(*r), value(*r, f.column)});
    const auto [png, svg] = out("sweep-" + k + "-" + f.name);
    if (!draw_sweep(c, png, svg, error)) return false;
  }
  // Fig. 6a: how often each path option was chosen, per value (share of the mission's choices).
  SweepChart c;
  c.title = "Path options chosen against " + k + " (Fig. 6a)";
  c.x_label = k;
  c.y_label = "chosen (% of replans)";
  c.group_order = groups;
  for (int o = 0; o < planner::kPathOptions; ++o)
    c.category_order.emplace_back(planner::to_string(static_cast<planner::PathOption>(o)));
  for (const ResultRow* r : ok) {
    double total = 0;
    for (const std::string& o : c.category_order) total += std::max(0.0, std::isfinite(value(*r, "options_chosen." + o)) ? value(*r, "options_chosen." + o) : 0.0);
    if (total <= 0) continue;
    for (const std::string& o : c.category_order) {
      const double n = value(*r, "options_chosen." + o);
      c.rows.push_back({value_label(value(*r, k)), o, 100.0 * (std::isfinite(n) ? n : 0.0) / total});
    }
  }
  if (!c.rows.empty()) {
    const auto [png, svg] = out("sweep-" + k + "-options");
    if (!draw_sweep(c, png, svg, error)) return false;
  }
  return true;
}

}  // namespace tape::hil
