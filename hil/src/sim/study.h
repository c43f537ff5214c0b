// A study (the paper's §V-A): planners × worlds × seeds, or one k of the decision function swept
// over values (Fig. 6/7), each mission flown by its own `tape sim` worker process.
//
// Why processes: Mission is not thread-safe in what it measures — cpu_s is the process CPU clock
// and heap_allocations_after_init reads the allocation hooks' process-wide counters — and a
// worker that crashes or runs out of memory must not take the study down. A worker's result is the
// JSON summary `tape sim --json -` prints as its last stdout line.
//
// The pieces here are pure (plan, shards, rows, CSV, summary, figures) except run_missions (the
// process pool); `tape study` (study_command.cpp) puts them together and owns the output folder.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "sim/mission.h"

namespace tape::hil {

// ---- The plan ---------------------------------------------------------------------------------

struct StudySpec {
  std::vector<std::string> planners;  // names, as parse_planner_kind takes them
  std::vector<std::string> worlds;    // built-in names or world files
  std::uint64_t seeds = 8, first_seed = 1;
  int sweep = 0;                      // 0: none; 1..4: that k takes each of `values`
  std::vector<double> values;
  MissionConfig base;                 // everything else, the k's included
};

std::vector<std::string> all_planner_names();  // the seven, in the paper's order
// The default values of a sweep of k (1..4): around the paper's (1, 7, 1, 10), a decade or two
// either side, where §V-A says each k starts to matter.
std::vector<double> default_sweep_values(int k);

struct StudyMission {
  std::size_t index = 0;  // position in the whole (unsharded) list
  std::string world, planner;
  std::uint64_t seed = 0;
  MissionConfig config;   // complete: world, planner, seed, the k's
};

// Order (deterministic; shards and merges rely on it): sweep value, then world, planner, seed.
std::vector<StudyMission> expand_study(const StudySpec& s);

struct Shard {
  std::size_t index = 1, count = 1;  // I/N, 1-based
};
// "I/N" with integers 1 <= I <= N <= 100000; an empty string, or why not.
std::string parse_shard(const std::string& text, Shard* out);
// Round robin (mission index mod N == I - 1): every shard gets a share of every world, so the
// shards' run times are alike even though worlds differ in cost.
bool in_shard(std::size_t mission_index, const Shard& s);

// The spec as JSON (study.json): what `merge` requires to be identical across shards.
nlohmann::json spec_json(const StudySpec& s);
// Back from spec_json (the k's and sweep settings; the mission arguments are compared, not parsed).
bool spec_from_json(const nlohmann::json& j, StudySpec* s, std::string* error);

// ---- Workers ----------------------------------------------------------------------------------

struct WorkerOutcome {
  bool ok = false;
  std::string error;          // one line, empty when ok
  nlohmann::json summary;     // the worker's JSON summary (null unless ok)
  std::string log;            // the worker's stderr when it failed (for logs/)
  double cpu_s = 0;           // the worker process's user + system CPU (world build included)
  double wall_s = 0;
  double max_rss_mib = 0;
};

// The worker's command line after the executable: `sim --world … --planner … --seed … <mission
// arguments> --json - --no-progress`, then for run_missions' workers (`world_cache` given) the
// hidden `--study-worker` (a fast exit) and, unless it is empty, `--world-cache DIR`. Without it:
// the command that reproduces a mission by itself.
std::vector<std::string> worker_arguments(const StudyMission& m, const std::string* world_cache = nullptr);

struct RunnerOptions {
  std::string exe;                // the tape binary (/proc/self/exe)
  int jobs = 1;
  double worker_timeout_s = 0;    // wall seconds per mission, 0: none; past it the worker is killed
  bool progress = false;          // the progress bar on stderr
  std::string work_dir;           // the workers' stdout/stderr files (exists, writable)
  // make_world_cached's folder: one subfolder for each world and seed flown more than once,
  // removed when its last mission is done; empty: every worker builds its own world. (Two
  // missions of a world and seed that start together both build it.)
  std::string world_cache;
};

// The order run_missions starts workers in: longest first, so that the cores finish together. A
// mission's length is guessed from its world's: the mean wall time of that world's missions done
// so far, or, while none is done, the longest a running one has taken yet (a lower bound); a
// world not started yet goes first. Within a world, by ascending seed (a seed's planners and
// sweep values one after another, so its world is read from the cache, then freed), each seed's
// missions in the plan's order. Only the start order
// changes: rows are kept by index. (The default study in plan order ended with hall missions of
// ~9 s: 4.6 s of one core idle at the end, STUDY_LOG.md stop 35.) Time: O(worlds × running) a call.
class SpawnOrder {
 public:
  explicit SpawnOrder(const std::vector<StudyMission>& missions);
  bool empty() const;  // every mission handed out
  // The next mission's index in `missions` (not empty()); `running` holds each running mission's
  // index and how long it has run, in seconds.
  std::size_t next(const std::vector<std::pair<std::size_t, double>>& running);
  void finished(std::size_t i, double wall_s);

 private:
  struct Queue {  // one world's missions
    std::string world;
    std::vector<std::size_t> pending;  // plan order
    std::size_t next;
    double wall;
    std::size_t done;
  };
  std::vector<Queue> queues_;
  std::vector<std::size_t> queue_of_;
};

// Runs every mission, `jobs` workers at a time, and fills (*out)[i] for missions[i]. Returns false
// if SIGINT/SIGTERM arrived: the workers still running are terminated and reaped first.
bool run_missions(const std::vector<StudyMission>& missions, const RunnerOptions& o,
                  std::vector<WorkerOutcome>* out);

// ---- Rows and results.csv ---------------------------------------------------------------------

// One row of results.csv: column → text as written. Identity columns (mission, world, planner,
// seed, k1..k4), `error` (empty if the worker succeeded), the worker's JSON summary flattened
// ("cycles.global.p50_us"), and worker_cpu_s, worker_wall_s, worker_max_rss_mib.
using ResultRow = std::map<std::string, std::string>;

ResultRow mission_row(const StudyMission& m, const WorkerOutcome& w);
// The columns of rows: the known ones in a fixed order, then any others sorted by name.
std::vector<std::string> result_columns(const std::vector<ResultRow>& rows);
std::string results_csv(const std::vector<ResultRow>& rows);
// RFC 4180 (our writer's dialect); false with "line N: …" in *error.
bool parse_results_csv(const std::string& text, std::vector<ResultRow>* rows, std::string* error);
// The columns whose values depend on the machine's speed, not on the mission (timings, memory).
bool is_timing_column(const std::string& column);

// ---- Summary and figures ----------------------------------------------------------------------

// Per planner (and per world × planner; per sweep value): runs, failed, % within L_MAX
// (max_tether_m <= l_max_m), % final tether <= 0.5 m, % explored >= 0.99, % completed, mean
// distance overhead against tsp on the same world, seed and k's (pairs where both completed),
// median worker CPU. Percentages are of the runs that did not fail.
nlohmann::json study_summary(const StudySpec& s, const std::vector<ResultRow>& rows);
void print_study_summary(std::FILE* out, const StudySpec& s, const nlohmann::json& summary);

// Fig. 3 (fig3-distance, fig3-max-tether with L_MAX marked) and Fig. 5 (fig5-final-tether) as box
// plots per world and planner; for a sweep, sweep-kN-{distance,max-tether,final-tether,options}
// against the value (Fig. 6/7). PNG and SVG into dir; the file names written are appended to
// *files. False with *error on the first failure.
bool draw_study_figures(const StudySpec& s, const std::vector<ResultRow>& rows, const std::string& dir,
                        std::vector<std::string>* files, std::string* error);

}  // namespace tape::hil
