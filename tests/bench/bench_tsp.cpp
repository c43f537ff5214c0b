// The TSP solver against the TSPLIB optima and the nearest-neighbour + 2-opt baseline, in the same
// run, on every instance of ../shared/data/tsplib (DESIGN.md §9):
//
//   build/release/tests/bench/bench_tsp [--dir DIR] [--budget K] [--fast-budget K] [--seeds S]
//                                       [--repeats R] [--open] [--json FILE]
//
// Per instance: our length and gap (mean and worst over S seeds) at the default budget and at a
// small one, the baseline's, and the solve times (median over S × R solves, each solve timed
// alone around the call, matrix already in memory); at the end the percentiles over all solves,
// in wall time and in the thread's CPU time (which leaves out preemption by other processes). Solves of the three solvers are
// interleaved so that machine noise hits them alike. --open solves the open path from node 1 to
// node n instead; no optima are known for those, so the gap columns show our length relative to
// the baseline's. Not linked with the allocation hooks: the timings are the real ones.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tape/planner/tsp.h"
#include "tape/rt/memory_plan.h"
#include "tape/rt/time.h"
#include "tsplib.h"

namespace {

using tape::planner::TspBaseline;
using tape::planner::TspBudget;
using tape::planner::TspLimits;
using tape::planner::TspResult;
using tape::planner::TspSolver;

// CPU time of this thread: what the solve itself cost, without the time other processes on this
// shared machine held the core (wall time includes that).
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

struct Series {
  std::vector<double> gap;   // per seed
  std::vector<double> len;   // per seed
  std::vector<double> ms;    // per solve, wall
  std::vector<double> cpu;   // per solve, thread CPU time
  double gap_mean() const {
    double s = 0;
    for (double g : gap) s += g;
    return gap.empty() ? 0.0 : s / static_cast<double>(gap.size());
  }
  double gap_max() const { return gap.empty() ? 0.0 : *std::max_element(gap.begin(), gap.end()); }
  double pct(double q) const {
    if (ms.empty()) return 0.0;
    std::vector<double> s = ms;
    std::sort(s.begin(), s.end());
    const auto i = static_cast<std::size_t>(q * static_cast<double>(s.size() - 1) + 0.5);
    return s[std::min(i, s.size() - 1)];
  }
  double worst_ms() const { return ms.empty() ? 0.0 : *std::max_element(ms.begin(), ms.end()); }
  double cpu_pct(double q) const { return Series{{}, {}, cpu, {}}.pct(q); }
  double worst_cpu() const { return cpu.empty() ? 0.0 : *std::max_element(cpu.begin(), cpu.end()); }
};

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_tsp: TSP solver vs TSPLIB optima and NN + 2-opt"};
  std::string dir = std::string(TAPE_SHARED_DIR) + "/data/tsplib";
  int budget_kicks = TspBudget{}.max_kicks;
  int fast_kicks = 250;
  int seeds = 5;
  int repeats = 5;
  bool open = false;
  std::string json_file;
  int neighbours = TspLimits{}.neighbours;
  app.add_option("--dir", dir, "folder of .tsp files");
  app.add_option("--neighbours", neighbours, "candidate-list length")->check(CLI::Range(1, 64));
  app.add_option("--budget", budget_kicks, "kicks of the default budget");
  app.add_option("--fast-budget", fast_kicks, "kicks of the small budget");
  app.add_option("--seeds", seeds, "seeds per instance")->check(CLI::Range(1, 1000));
  app.add_option("--repeats", repeats, "timed solves per seed")->check(CLI::Range(1, 1000));
  app.add_flag("--open", open, "open path from node 1 to node n instead of the closed tour");
  app.add_option("--json", json_file, "also write the figures as JSON to FILE");
  CLI11_PARSE(app, argc, argv);

  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().extension() == ".tsp") files.push_back(e.path().string());
  if (ec || files.empty()) {
    std::fprintf(stderr, "bench_tsp: no .tsp files in %s\n", dir.c_str());
    return 1;
  }
  struct Inst {
    tape::hil::TsplibInstance t;
    double opt;
  };
  std::vector<Inst> insts;
  int max_n = 1;
  for (const auto& f : files) {
    Inst in;
    std::string err;
    if (!tape::hil::read_tsplib(f, 100000, in.t, err)) {
      std::fprintf(stderr, "bench_tsp: %s\n", err.c_str());
      return 1;
    }
    in.opt = open ? 0.0 : tape::hil::tsplib_known_optimum(in.t.name);
    max_n = std::max(max_n, in.t.n);
    insts.push_back(std::move(in));
  }
  std::sort(insts.begin(), insts.end(), [](const Inst& a, const Inst& b) { return a.t.n < b.t.n || (a.t.n == b.t.n && a.t.name < b.t.name); });

  TspLimits limits;
  limits.neighbours = neighbours;
  limits.max_nodes = std::max(limits.max_nodes, max_n);  // a280 is above the flight capacity
  tape::rt::MemoryPlan plan;
  TspSolver::plan(plan, limits);
  TspBaseline::plan(plan, limits);
  tape::rt::MemoryBlock block = tape::rt::MemoryBlock::allocate(plan.total_bytes());
  tape::rt::Carver carver(plan, block);
  TspSolver ours;
  TspBaseline base;
  if (!ours.init(carver, limits) || !base.init(carver, limits) || !carver.complete()) {
    std::fprintf(stderr, "bench_tsp: memory plan: %s\n", carver.error());
    return 1;
  }

  std::printf("TSP bench: %zu instances, %s, %d seeds x %d repeats; budgets %d and %d kicks; capacity %d, k = %d\n",
              insts.size(), open ? "open path 1 -> n" : "closed tours", seeds, repeats, budget_kicks, fast_kicks,
              limits.max_nodes, limits.neighbours);
  const std::string head1 = "  Or-3opt ILS, " + std::to_string(budget_kicks) + " kicks";
  const std::string head2 = "  Or-3opt ILS, " + std::to_string(fast_kicks) + " kicks";
  std::printf("%-9s %4s %7s | %-34s | %-27s | %-21s | %s\n", "", "", "", head1.c_str(), head2.c_str(),
              "  NN + 2-opt", "CPU time");
  std::printf("%-9s %4s %7s | %7s %6s %5s %6s %6s | %7s %6s %5s %6s | %7s %6s %6s | %s\n", "instance", "n",
              "optimum", "length", open ? "vs2o%" : "gap%", "max%", "wallms", "cpums", "length", open ? "vs2o%" : "gap%",
              "max%", "cpums", "length", open ? "" : "gap%", "cpums", "ours/2opt");

  nlohmann::json out = nlohmann::json::array();
  std::vector<double> all_gap, all_fast_gap, all_base_gap, all_ms, all_fast_ms, all_cpu, all_fast_cpu;
  double worst_gap = -1e300, worst_p50 = 0.0, worst_ms = 0.0, worst_fast_p50 = 0.0;
  bool deterministic = true;
  for (const Inst& in : insts) {
    const int n = in.t.n;
    const double* c = in.t.cost.data();
    std::vector<std::int32_t> order(static_cast<std::size_t>(n));
    double last_cpu = 0.0;
    Series s_ours, s_fast, s_base;
    // The reference of the gap columns: the optimum, or (open paths) the baseline's length.
    const bool vs_base = in.opt <= 0.0;
    auto solve = [&](int which, const TspBudget& b) {
      const double c0 = thread_cpu_ms();
      const tape::rt::Nanos t0 = tape::rt::monotonic_now();
      TspResult r;
      if (which == 2) {
        r = open ? base.solve_open(c, n, 0, n - 1, {}, b, order.data()) : base.solve_closed(c, n, {}, b, order.data());
      } else {
        r = open ? ours.solve_open(c, n, 0, n - 1, {}, b, order.data()) : ours.solve_closed(c, n, {}, b, order.data());
      }
      const double ms = static_cast<double>(tape::rt::monotonic_now() - t0) * 1e-6;
      last_cpu = thread_cpu_ms() - c0;
      if (!r.ok()) {
        std::fprintf(stderr, "bench_tsp: %s: %s\n", in.t.name.c_str(), tape::planner::to_string(r.status));
        std::exit(1);
      }
      return std::make_pair(r.length, ms);
    };
    TspBudget warmup;
    warmup.max_kicks = 50;
    solve(0, warmup);
    for (int seed = 1; seed <= seeds; ++seed) {
      TspBudget b;
      b.max_kicks = budget_kicks;
      b.seed = static_cast<std::uint64_t>(seed);
      TspBudget f = b;
      f.max_kicks = fast_kicks;
      double len[3] = {0, 0, 0};
      for (int rep = 0; rep < repeats; ++rep) {
        Series* ser[3] = {&s_ours, &s_fast, &s_base};
        for (int which = 0; which < 3; ++which) {
          const auto [l, ms] = solve(which, which == 1 ? f : b);
          if (rep > 0 && l != len[which]) deterministic = false;
          len[which] = l;
          ser[which]->ms.push_back(ms);
          ser[which]->cpu.push_back(last_cpu);
        }
      }
      Series* ser[3] = {&s_ours, &s_fast, &s_base};
      const double ref = vs_base ? len[2] : in.opt;
      for (int which = 0; which < 3; ++which) {
        ser[which]->len.push_back(len[which]);
        ser[which]->gap.push_back(100.0 * (len[which] - ref) / ref);
      }
    }
    std::printf("%-9s %4d %7.0f | %7.0f %6.2f %5.2f %6.2f %6.2f | %7.0f %6.2f %5.2f %6.2f | %7.0f %6.2f %6.2f | %5.1f\n",
                in.t.name.c_str(), n, in.opt, mean(s_ours.len), s_ours.gap_mean(), s_ours.gap_max(), s_ours.pct(0.5),
                s_ours.cpu_pct(0.5), mean(s_fast.len), s_fast.gap_mean(), s_fast.gap_max(), s_fast.cpu_pct(0.5),
                mean(s_base.len), s_base.gap_mean(), s_base.cpu_pct(0.5), s_ours.cpu_pct(0.5) / s_base.cpu_pct(0.5));
    all_gap.push_back(s_ours.gap_mean());
    all_fast_gap.push_back(s_fast.gap_mean());
    all_base_gap.push_back(s_base.gap_mean());
    all_ms.insert(all_ms.end(), s_ours.ms.begin(), s_ours.ms.end());
    all_fast_ms.insert(all_fast_ms.end(), s_fast.ms.begin(), s_fast.ms.end());
    all_cpu.insert(all_cpu.end(), s_ours.cpu.begin(), s_ours.cpu.end());
    all_fast_cpu.insert(all_fast_cpu.end(), s_fast.cpu.begin(), s_fast.cpu.end());
    worst_gap = std::max(worst_gap, s_ours.gap_max());
    worst_p50 = std::max(worst_p50, s_ours.pct(0.5));
    worst_fast_p50 = std::max(worst_fast_p50, s_fast.pct(0.5));
    worst_ms = std::max(worst_ms, s_ours.worst_ms());
    out.push_back({{"name", in.t.name},
                   {"n", n},
                   {"optimum", in.opt},
                   {"ours", {{"length_mean", mean(s_ours.len)}, {"gap_mean_pct", s_ours.gap_mean()}, {"gap_max_pct", s_ours.gap_max()},
                             {"ms_p50", s_ours.pct(0.5)}, {"ms_p90", s_ours.pct(0.9)}, {"ms_max", s_ours.worst_ms()},
                             {"cpu_ms_p50", s_ours.cpu_pct(0.5)}, {"cpu_ms_max", s_ours.worst_cpu()}}},
                   {"small", {{"length_mean", mean(s_fast.len)}, {"gap_mean_pct", s_fast.gap_mean()}, {"gap_max_pct", s_fast.gap_max()},
                              {"ms_p50", s_fast.pct(0.5)}, {"cpu_ms_p50", s_fast.cpu_pct(0.5)}}},
                   {"baseline", {{"length_mean", mean(s_base.len)}, {"gap_mean_pct", s_base.gap_mean()}, {"ms_p50", s_base.pct(0.5)},
                                 {"cpu_ms_p50", s_base.cpu_pct(0.5)}}}});
  }
  Series all{{}, {}, all_ms, all_cpu}, fast{{}, {}, all_fast_ms, all_fast_cpu};
  std::printf("%-22s | mean gap %5.2f %%, worst %5.2f %%       | mean gap %5.2f %%           | mean gap %5.2f %%\n",
              "all", mean(all_gap), worst_gap, mean(all_fast_gap), mean(all_base_gap));
  std::printf("%d kicks: worst per-instance median %.2f ms; all %zu solves: p50 %.2f, p90 %.2f, p99 %.2f, max %.2f ms\n",
              budget_kicks, worst_p50, all_ms.size(), all.pct(0.5), all.pct(0.9), all.pct(0.99), worst_ms);
  std::printf("    thread CPU time of the same solves: p50 %.2f, p90 %.2f, p99 %.2f, max %.2f ms\n",
              all.cpu_pct(0.5), all.cpu_pct(0.9), all.cpu_pct(0.99), all.worst_cpu());
  std::printf("%d kicks: worst per-instance median %.2f ms; all %zu solves: p50 %.2f, p90 %.2f, p99 %.2f, max %.2f ms\n",
              fast_kicks, worst_fast_p50, all_fast_ms.size(), fast.pct(0.5), fast.pct(0.9), fast.pct(0.99), fast.worst_ms());
  std::printf("    thread CPU time of the same solves: p50 %.2f, p90 %.2f, p99 %.2f, max %.2f ms\n", fast.cpu_pct(0.5),
              fast.cpu_pct(0.9), fast.cpu_pct(0.99), fast.worst_cpu());
  std::printf("repeated solves gave the same length every time: %s\n", deterministic ? "yes" : "NO");
  if (!json_file.empty()) {
    std::ofstream f(json_file);
    f << nlohmann::json{{"instances", out}, {"mean_gap_pct", mean(all_gap)}, {"small_mean_gap_pct", mean(all_fast_gap)},
                        {"baseline_mean_gap_pct", mean(all_base_gap)}, {"worst_gap_pct", worst_gap},
                        {"deterministic", deterministic}}
             .dump(2)
      << "\n";
  }
  return deterministic ? 0 : 1;
}
