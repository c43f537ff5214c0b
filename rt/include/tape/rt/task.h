// Periodic tasks. A task is a TaskSpec (the line of the program's constexpr task table: name,
// period, priority, CPU, deadline, stack) plus a plain function pointer and its context. The same
// tasks run in two ways:
//  - ThreadRunner: one POSIX thread per task on the flight computer: absolute-time sleeps
//    (clock_nanosleep, TIMER_ABSTIME, CLOCK_MONOTONIC) so the period never drifts, SCHED_FIFO at the
//    task's priority and the task's CPU when permitted (one warning line and normal scheduling when
//    not), a prefaulted stack, deadline-miss detection, and releases skipped (and counted) after an
//    overrun instead of a burst of late cycles.
//  - LockstepRunner: the same tasks in the calling thread against a SimClock, deterministic: at each
//    step the clock jumps to the earliest release and the due tasks run in table order. Used by
//    tests and the simulator.
// Both record each cycle's start lateness and run time into the task's TaskStats.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "tape/rt/fixed_vector.h"
#include "tape/rt/histogram.h"
#include "tape/rt/time.h"

namespace tape::rt {

struct TaskSpec {
  const char* name;
  Nanos period;             // > 0
  Nanos offset;             // first release = runner start + offset
  int priority;             // SCHED_FIFO priority 1..99 (0: normal scheduling)
  int cpu;                  // CPU to pin to, -1 for any
  Nanos deadline;           // relative to the release; <= period
  std::size_t stack_bytes;  // prefaulted at thread start
};

struct Tick {
  std::uint64_t cycle;  // 0, 1, 2, … per task
  Nanos release;        // the cycle's nominal start (sim time in lock-step)
  Nanos now;            // when it actually started (equals release in lock-step)
};

using TaskFn = void (*)(void* user, const Tick& tick);

// What the real-time setup achieved, for the start-up log.
struct RtSetupReport {
  bool fifo = false;      // every FIFO request granted
  bool affinity = false;  // every CPU request granted
};

// mlockall(MCL_CURRENT | MCL_FUTURE); one warning line on stderr when not permitted.
bool lock_memory();
// Touches `bytes` of the calling thread's stack so that later use does not fault.
void prefault_stack(std::size_t bytes);

class ThreadRunner {
 public:
  static constexpr std::size_t kMaxTasks = 8;

  ThreadRunner() = default;
  ~ThreadRunner() { stop(); }
  ThreadRunner(const ThreadRunner&) = delete;
  ThreadRunner& operator=(const ThreadRunner&) = delete;

  // Before start() only; false if kMaxTasks are already added or the spec is invalid.
  bool add(const TaskSpec& spec, TaskFn fn, void* user);
  // Starts every task; the first releases are now + offset. False if a thread could not start.
  bool start();
  // Asks every task to stop after its current cycle and joins them. Idempotent.
  void stop();
  bool running() const { return running_; }

  std::size_t task_count() const { return tasks_.size(); }
  TaskStats& stats(std::size_t i) { return tasks_[i].stats; }
  const RtSetupReport& report() const { return report_; }

 private:
  struct Task {
    TaskSpec spec;
    TaskFn fn;
    void* user;
    TaskStats stats;
    unsigned long thread;  // pthread_t
    ThreadRunner* runner;
    Nanos start;
  };
  static void* thread_main(void* arg);

  FixedVector<Task, kMaxTasks> tasks_;
  std::atomic<bool> stop_{false};
  bool running_ = false;
  RtSetupReport report_{};
};

class LockstepRunner {
 public:
  static constexpr std::size_t kMaxTasks = 8;

  explicit LockstepRunner(Nanos start = 0) : clock_(start) {}
  bool add(const TaskSpec& spec, TaskFn fn, void* user);

  // Runs every release up to and including time t; the clock ends at t.
  void run_until(Nanos t);
  // Runs the next due release(s) (all tasks released at the same instant); returns that time.
  Nanos step();
  Nanos now() const { return clock_.now(); }
  Nanos next_release() const;

  std::size_t task_count() const { return tasks_.size(); }
  TaskStats& stats(std::size_t i) { return tasks_[i].stats; }

 private:
  struct Task {
    TaskSpec spec;
    TaskFn fn;
    void* user;
    TaskStats stats;
    Nanos next;
    std::uint64_t cycle;
  };
  FixedVector<Task, kMaxTasks> tasks_;
  SimClock clock_;
};

}  // namespace tape::rt
