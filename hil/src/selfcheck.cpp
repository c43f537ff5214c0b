// `tape selfcheck`: the runtime's own check on this machine, printing what it measured: the
// allocation guard catches a planted allocation, a memory plan carves and reports its block, the
// containers run allocation-free, and a periodic task (15 Hz by default) keeps its schedule, with
// SCHED_FIFO and mlockall where permitted.
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "commands.h"
#include "tape/rt/alloc_guard.h"
#include "tape/rt/json_writer.h"
#include "tape/rt/memory_plan.h"
#include "tape/rt/pool.h"
#include "tape/rt/spsc_queue.h"
#include "tape/rt/task.h"

namespace tape::hil {

namespace {

struct Options {
  double hz = 15.0;
  int periods = 30;
  bool fifo = true;
  int cpu = -1;
  std::string json;
};

struct Work {
  rt::SpscQueue<std::uint64_t, 256> queue;
  rt::ObjectPool<std::uint64_t, 64> pool;
  std::uint64_t sum = 0;
};

// A small, allocation-free cycle body: pool churn and queue traffic.
void cycle_body(void* user, const rt::Tick& tick) {
  auto* w = static_cast<Work*>(user);
  std::uint64_t* p[32];
  for (auto& x : p) x = w->pool.allocate(tick.cycle);
  for (auto* x : p) w->pool.free(x);
  for (std::uint64_t i = 0; i < 128; ++i) w->queue.try_push(i + tick.cycle);
  std::uint64_t v;
  while (w->queue.try_pop(v)) w->sum += v;
}

__attribute__((noinline)) void planted_allocation() {
  auto p = std::make_unique<int>(1);
  asm volatile("" : : "r"(p.get()) : "memory");
}

int run(const Options& o) {
  bool ok = true;
  nlohmann::json out;

  // 1. The allocation guard must see a planted allocation, and nothing in the quiet scope.
  {
    rt::AllocGuard g;
    planted_allocation();
    const bool caught = g.allocations() == 1;
    std::printf("alloc guard: planted allocation %s (%s)\n", caught ? "caught" : "MISSED", g.describe());
    ok = ok && caught;
    out["alloc_guard_catches"] = caught;
  }

  // 2. A memory plan: three pieces carved from one block.
  rt::MemoryPlan plan;
  plan.add<double>("selfcheck.points", 4096);
  plan.add<std::uint32_t>("selfcheck.edges", 10000);
  plan.add_bytes("selfcheck.scratch", 64 * 1024);
  rt::MemoryBlock block = rt::MemoryBlock::allocate(plan.total_bytes());
  rt::Carver carver(plan, block);
  double* pts = carver.take<double>("selfcheck.points", 4096);
  carver.take<std::uint32_t>("selfcheck.edges", 10000);
  carver.take_bytes("selfcheck.scratch", 64 * 1024);
  const bool carved = carver.complete() && pts != nullptr;
  std::printf("memory plan: %zu pieces, %zu bytes, carved %s\n", plan.entry_count(),
              plan.total_bytes(), carved ? "ok" : carver.error());
  ok = ok && carved;
  out["memory_plan_bytes"] = plan.total_bytes();

  // 3. The periodic task, after the real-time setup.
  const bool locked = rt::lock_memory();
  auto work = std::make_unique<Work>();
  rt::ThreadRunner runner;
  const rt::Nanos period = rt::period_from_hz(o.hz);
  const rt::TaskSpec spec{"selfcheck", period, 0, o.fifo ? 80 : 0, o.cpu, period, 256 * 1024};
  if (!runner.add(spec, cycle_body, work.get()) || !runner.start()) {
    std::fprintf(stderr, "tape: error: selfcheck: the periodic task did not start\n");
    return 1;
  }
  rt::AllocCounts before = rt::process_alloc_counts();
  while (runner.stats(0).cycles() < static_cast<std::uint64_t>(o.periods)) {
    timespec ts{0, 20'000'000};
    nanosleep(&ts, nullptr);
  }
  runner.stop();
  const std::uint64_t cycle_allocs = rt::process_alloc_counts().allocations - before.allocations;
  const rt::TaskStats& st = runner.stats(0);
  const rt::TaskStats* tasks[] = {&st};
  std::printf("periodic task: %.1f Hz, %llu cycles, SCHED_FIFO %s, mlockall %s, CPU %s\n", o.hz,
              static_cast<unsigned long long>(st.cycles()),
              o.fifo ? (runner.report().fifo ? "granted" : "refused") : "not asked",
              locked ? "locked" : "not locked",
              o.cpu < 0 ? "any" : (runner.report().affinity ? "pinned" : "not pinned"));
  rt::print_task_table(stdout, tasks, 1);
  // The sleeping main thread may allocate (stdio); the task's own cycles must not.
  std::printf("heap allocations in the process while the task ran: %llu\n",
              static_cast<unsigned long long>(cycle_allocs));
  ok = ok && st.cycles() >= static_cast<std::uint64_t>(o.periods);

  char buf[64 * 1024];
  rt::JsonWriter w(buf, sizeof buf);
  st.write_json(w);
  out["task"] = nlohmann::json::parse(buf);
  out["fifo"] = runner.report().fifo && o.fifo;
  out["memory_locked"] = locked;
  out["ok"] = ok;
  if (!o.json.empty()) {
    if (o.json == "-") {
      std::cout << out.dump() << "\n";
    } else {
      std::ofstream f(o.json);
      f << out.dump(2) << "\n";
      if (!f) {
        std::fprintf(stderr, "tape: error: %s: cannot write\n", o.json.c_str());
        return 1;
      }
    }
  }
  std::printf("selfcheck: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}

}  // namespace

void register_selfcheck(CLI::App& app, int& rc) {
  auto o = std::make_shared<Options>();
  CLI::App* c = app.add_subcommand("selfcheck", "check the real-time runtime on this machine and print what it measured");
  c->add_option("--hz", o->hz, "task rate")->check(CLI::Range(0.1, 10000.0));
  c->add_option("--periods", o->periods, "periods to run (1000 at 15 Hz: about 67 s)")->check(CLI::Range(1, 10'000'000));
  c->add_option("--cpu", o->cpu, "CPU to pin the task to (-1: any)")->check(CLI::Range(-1, 1023));
  c->add_flag("!--no-fifo", o->fifo, "do not ask for SCHED_FIFO");
  c->add_option("--json", o->json, "write the measurements as JSON to FILE, or - for the last line of stdout");
  c->callback([o, &rc] { rc = run(*o); });
}

}  // namespace tape::hil
