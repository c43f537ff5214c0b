// `tape tsp FILE.tsp [--open START END] [--json] [--budget KICKS] [--seed S] [--baseline] …`:
// reads a TSPLIB instance, solves it with the planner's TSP solver (or the NN + 2-opt baseline)
// exactly as the global cycle calls it (memory plan, carved solver, no heap in the solve), and
// prints the length, the gap to the known optimum and the solve time. With --json the last line
// of stdout is one JSON object. Any problem is one line "tape: error: FILE:LINE: field …" on
// stderr and exit code 1.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "tape/planner/tsp.h"
#include "tape/rt/memory_plan.h"
#include "tape/rt/time.h"
#include "tsplib.h"

namespace tape::hil {

namespace {

struct Options {
  std::string file;
  std::vector<int> open;  // START END, 1-based
  bool json = false;
  bool baseline = false;
  bool tour = false;
  int kicks = planner::TspBudget{}.max_kicks;
  std::uint64_t seed = 1;
  int repeat = 1;
  int max_nodes = planner::TspLimits{}.max_nodes;
  int neighbours = planner::TspLimits{}.neighbours;
  double optimum = 0.0;
};

int error(const std::string& msg) {
  std::fprintf(stderr, "tape: error: %s\n", msg.c_str());
  return 1;
}

int run(const Options& o) {
  TsplibInstance inst;
  std::string err;
  if (!read_tsplib(o.file, o.max_nodes, inst, err)) return error(err);
  const int n = inst.n;
  const bool open = !o.open.empty();
  int start = -1, end = -1;
  if (open) {
    const std::string where = o.file + ":" + std::to_string(inst.dimension_line) + ": --open: ";
    for (int i = 0; i < 2; ++i) {
      if (o.open[i] < 1 || o.open[i] > n)
        return error(where + (i == 0 ? "START " : "END ") + std::to_string(o.open[i]) +
                     " is not a node number (1.." + std::to_string(n) + ", DIMENSION)");
    }
    start = o.open[0] - 1;
    end = o.open[1] - 1;
  }

  planner::TspLimits limits;
  limits.max_nodes = o.max_nodes;
  limits.neighbours = o.neighbours;
  rt::MemoryPlan plan;
  planner::TspSolver::plan(plan, limits);
  rt::MemoryBlock block = rt::MemoryBlock::allocate(plan.total_bytes());
  rt::Carver carver(plan, block);
  planner::TspSolver solver;
  planner::TspBaseline baseline;
  // Both solvers declare the same pieces: carve the one that runs.
  const bool inited = o.baseline ? baseline.init(carver, limits) : solver.init(carver, limits);
  if (!inited || !carver.complete()) return error(o.file + ":0: solver: " + (carver.ok() ? "bad limits" : carver.error()));

  planner::TspBudget budget;
  budget.max_kicks = o.kicks;
  budget.seed = o.seed;
  std::vector<std::int32_t> order(static_cast<std::size_t>(n));
  std::vector<double> times_ms;
  planner::TspResult r;
  for (int rep = 0; rep < o.repeat; ++rep) {
    const rt::Nanos t0 = rt::monotonic_now();
    if (o.baseline) {
      r = open ? baseline.solve_open(inst.cost.data(), n, start, end, {}, budget, order.data())
               : baseline.solve_closed(inst.cost.data(), n, {}, budget, order.data());
    } else {
      r = open ? solver.solve_open(inst.cost.data(), n, start, end, {}, budget, order.data())
               : solver.solve_closed(inst.cost.data(), n, {}, budget, order.data());
    }
    times_ms.push_back(static_cast<double>(rt::monotonic_now() - t0) * 1e-6);
    if (!r.ok()) return error(o.file + ":0: solver: " + planner::to_string(r.status));
  }
  std::vector<double> sorted = times_ms;
  std::sort(sorted.begin(), sorted.end());
  const double median_ms = sorted[sorted.size() / 2];

  const double optimum = o.optimum > 0.0 ? o.optimum : (open ? 0.0 : tsplib_known_optimum(inst.name));
  const double gap = optimum > 0.0 ? 100.0 * (r.length - optimum) / optimum : 0.0;
  const char* method = o.baseline ? "nn-2opt" : "or3opt-ils";

  std::printf("%s: %d nodes (%s), %s, %s", inst.name.c_str(), n, inst.edge_weight_type.c_str(),
              open ? "open path" : "closed tour", method);
  if (open) std::printf(" from %d to %d", start + 1, end + 1);
  std::printf("\n  length %.0f", r.length);
  if (optimum > 0.0) std::printf(" (optimum %.0f, gap %.2f %%)", optimum, gap);
  std::printf(", start tour %.0f\n", r.initial_length);
  std::printf("  solve %.3f ms (median of %d), %d kicks, %d improving, %lld moves, %lld evaluations, stopped by %s\n",
              median_ms, o.repeat, r.kicks, r.improvements, static_cast<long long>(r.moves),
              static_cast<long long>(r.evaluations), planner::to_string(r.stopped_by));
  if (o.tour) {
    std::printf("  tour:");
    for (int i = 0; i < n; ++i) std::printf(" %d", order[i] + 1);
    std::printf("\n");
  }
  if (o.json) {
    nlohmann::json j;
    j["name"] = inst.name;
    j["n"] = n;
    j["mode"] = open ? "open" : "closed";
    if (open) {
      j["start"] = start + 1;
      j["end"] = end + 1;
    }
    j["solver"] = method;
    j["length"] = r.length;
    j["initial_length"] = r.initial_length;
    j["time_ms"] = median_ms;
    j["time_ms_min"] = sorted.front();
    j["repeats"] = o.repeat;
    j["kicks"] = r.kicks;
    j["improvements"] = r.improvements;
    j["moves"] = r.moves;
    j["evaluations"] = r.evaluations;
    j["stopped_by"] = planner::to_string(r.stopped_by);
    j["budget_kicks"] = o.kicks;
    j["seed"] = o.seed;
    if (optimum > 0.0) {
      j["optimum"] = optimum;
      j["gap_pct"] = gap;
    }
    std::vector<int> tour1(order.begin(), order.end());
    for (int& v : tour1) ++v;
    j["tour"] = tour1;
    std::cout << j.dump() << "\n";
  }
  return 0;
}

}  // namespace

void register_tsp(CLI::App& app, int& rc) {
  auto o = std::make_shared<Options>();
  CLI::App* c = app.add_subcommand("tsp", "solve a TSPLIB instance with the planner's TSP solver");
  c->add_option("file", o->file, "TSPLIB .tsp file")->required();
  c->add_option("--open", o->open, "open path from START to END (1-based TSPLIB node numbers)")
      ->expected(2)
      ->type_name("START END");
  c->add_flag("--json", o->json, "print the result as one JSON object on the last line of stdout");
  c->add_option("--budget", o->kicks, "iterated-local-search kicks (the deterministic work budget)")
      ->check(CLI::Range(0, 100'000'000));
  c->add_option("--seed", o->seed, "seed of the kicks")->check(seed_check());
  c->add_flag("--baseline", o->baseline, "nearest neighbour + 2-opt instead");
  c->add_option("--repeat", o->repeat, "solve N times, report the median time")->check(CLI::Range(1, 100000));
  c->add_option("--max-nodes", o->max_nodes, "solver capacity (the flight limit by default)")
      ->check(CLI::Range(1, 65536));
  c->add_option("--neighbours", o->neighbours, "candidate-list length")->check(CLI::Range(1, 64));
  c->add_option("--optimum", o->optimum, "known optimal length, for the gap (closed tours of ../shared/data/tsplib are known)");
  c->add_flag("--tour", o->tour, "print the tour (1-based)");
  c->callback([o, &rc] { rc = run(*o); });
}

}  // namespace tape::hil
