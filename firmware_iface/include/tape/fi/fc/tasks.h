// tape-fc's task table: every periodic task of the flight daemon in one screen (PX4's work-queue
// table is the model). Rows on the same thread run there in table order when released together,
// never concurrently: the two planner cycles share the planner's map (planner/explorer.h), so they
// share the planner thread. The executive (fc/executive.h) starts one thread per thread group
// with the group's priority (SCHED_FIFO when permitted) and CPU (when it exists).
//
// In lock-step mode (link.mode = "lockstep", the simulator drives the clock) the planner rows are
// not timed: each cycle runs on the link thread when a Pose step asks for it, and its run time
// goes into the same row's histogram.
#pragma once

#include <cstddef>
#include <cstdint>

#include "tape/rt/time.h"

namespace tape::fi::fc {

enum class FcThread : std::uint8_t { kCan, kPlanner, kLink, kTelemetry };
inline constexpr std::size_t kThreads = 4;
const char* to_string(FcThread t);

struct FcTask {
  const char* name;
  rt::Nanos period;
  int priority;          // SCHED_FIFO 1..99; 0 = normal scheduling
  int cpu;               // CPU to pin the thread to; -1 = any
  rt::Nanos deadline;    // relative to the release
  FcThread thread;
  std::size_t stack;     // bytes, prefaulted at thread start
};

enum FcRow : std::size_t { kRowCan, kRowGlobal, kRowLocal, kRowLink, kRowTelemetry, kRows };

using rt::kMillisecond;
inline constexpr std::size_t kKiB = 1024;

// clang-format off
inline constexpr FcTask kTasks[kRows] = {
  // name        period               prio  cpu  deadline             thread                stack
  // CAN I/O: the spool's command follows its status within one period (spool.h).
  {"can",        2 * kMillisecond,    80,   0,   2 * kMillisecond,    FcThread::kCan,       64 * kKiB},
  // Paper Alg. 2 at 10 Hz.
  {"global",     100 * kMillisecond,  50,   1,   100 * kMillisecond,  FcThread::kPlanner,   512 * kKiB},
  // Paper Alg. 3 at 15 Hz: same thread as the global cycle (they share the map).
  {"local",      66'666'667,          50,   1,   66'666'667,          FcThread::kPlanner,   512 * kKiB},
  // Vehicle link in: pose, map-change batches into the planner's queue, requests.
  {"link",       1 * kMillisecond,    60,   0,   1 * kMillisecond,    FcThread::kLink,      256 * kKiB},
  // Telemetry and logging: status line, histogram files, free-running output when stale.
  {"telemetry",  100 * kMillisecond,  10,   -1,  100 * kMillisecond,  FcThread::kTelemetry, 64 * kKiB},
};
// clang-format on

// The table's own checks, at compile time.
constexpr bool table_ok() {
  for (std::size_t i = 0; i < kRows; ++i) {
    const FcTask& t = kTasks[i];
    if (t.period <= 0 || t.deadline <= 0 || t.deadline > t.period) return false;
    if (t.priority < 0 || t.priority > 99 || t.cpu < -1) return false;
    // Rows sharing a thread share its priority and CPU.
    for (std::size_t j = 0; j < i; ++j)
      if (kTasks[j].thread == t.thread && (kTasks[j].priority != t.priority || kTasks[j].cpu != t.cpu)) return false;
  }
  return true;
}
static_assert(table_ok(), "tape-fc task table: bad period, deadline, priority or CPU");
static_assert(kTasks[kRowGlobal].thread == kTasks[kRowLocal].thread, "the planner cycles must share a thread");

}  // namespace tape::fi::fc
