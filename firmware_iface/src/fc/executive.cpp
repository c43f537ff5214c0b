// tape-fc's executive (see tape/fi/fc/executive.h).
#include "tape/fi/fc/executive.h"

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace tape::fi::fc {

void* Executive::main(void* arg) {
  Group& g = *static_cast<Group*>(arg);
  Executive& e = *g.exec;
  // Leave headroom below the requested size for the frames above this one.
  if (g.stack > 64 * kKiB) rt::prefault_stack(g.stack - 32 * kKiB);
  rt::Nanos next[kRows];
  std::uint64_t cycle[kRows];
  for (std::size_t i = 0; i < g.count; ++i) {
    next[i] = e.start_;
    cycle[i] = 0;
  }
  while (!e.stop_.load(std::memory_order_relaxed)) {
    rt::Nanos release = next[0];
    for (std::size_t i = 1; i < g.count; ++i)
      if (next[i] < release) release = next[i];
    const timespec ts = rt::to_timespec(release);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    if (e.stop_.load(std::memory_order_relaxed)) break;
    // Rows due now, in table order (rows[] is in table order).
    for (std::size_t i = 0; i < g.count; ++i) {
      if (next[i] > release) continue;
      const FcRow row = g.rows[i];
      e.core_->run(row, rt::Tick{cycle[i], next[i], rt::monotonic_now()});
      const rt::Nanos end = rt::monotonic_now();
      const rt::Nanos period = kTasks[row].period;
      ++cycle[i];
      next[i] += period;
      if (end > next[i]) {
        const std::uint64_t missed = static_cast<std::uint64_t>((end - next[i]) / period) + 1;
        e.core_->note_skipped(row, missed);
        next[i] += static_cast<rt::Nanos>(missed) * period;
        cycle[i] += missed;
      }
    }
  }
  return nullptr;
}

bool Executive::start(FlightCore& core, std::uint32_t rows, bool fifo, bool pin) {
  stop();
  core_ = &core;
  stop_.store(false);
  report_ = ExecutiveReport{};
  for (std::size_t t = 0; t < kThreads; ++t) {
    Group& g = groups_[t];
    g = Group{};
    g.exec = this;
    g.thread = static_cast<FcThread>(t);
    for (std::size_t r = 0; r < kRows; ++r) {
      if (kTasks[r].thread != g.thread || !(rows & (1u << r))) continue;
      g.rows[g.count++] = static_cast<FcRow>(r);
      g.priority = fifo ? kTasks[r].priority : 0;
      g.cpu = pin ? kTasks[r].cpu : -1;
      if (kTasks[r].stack > g.stack) g.stack = kTasks[r].stack;
    }
  }
  for (std::size_t t = 0; t < kThreads; ++t) core.set_thread_active(static_cast<FcThread>(t), groups_[t].count > 0);
  start_ = rt::monotonic_now();
  const long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
  bool fifo_warned = false;
  for (Group& g : groups_) {
    if (g.count == 0) continue;
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    if (g.stack >= static_cast<std::size_t>(PTHREAD_STACK_MIN)) pthread_attr_setstacksize(&attr, g.stack);
    if (g.cpu >= 0) {
      if (g.cpu < ncpu) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(static_cast<unsigned>(g.cpu), &set);
        pthread_attr_setaffinity_np(&attr, sizeof set, &set);
      } else {
        FlightCore::log("warning: thread %s wants CPU %d, this machine has %ld: not pinned", to_string(g.thread),
                        g.cpu, ncpu);
        report_.pinned = false;
      }
    }
    if (g.priority > 0) {
      pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
      pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
      sched_param sp{};
      sp.sched_priority = g.priority;
      pthread_attr_setschedparam(&attr, &sp);
    }
    pthread_t th;
    int rc = pthread_create(&th, &attr, &Executive::main, &g);
    if (rc == EPERM && g.priority > 0) {
      // Not permitted (no CAP_SYS_NICE, RLIMIT_RTPRIO 0): best effort at normal priority.
      if (!fifo_warned)
        FlightCore::log("warning: SCHED_FIFO not permitted (grant CAP_SYS_NICE or raise RLIMIT_RTPRIO): "
                        "threads run with normal scheduling");
      fifo_warned = true;
      report_.fifo = false;
      pthread_attr_setinheritsched(&attr, PTHREAD_INHERIT_SCHED);
      rc = pthread_create(&th, &attr, &Executive::main, &g);
    }
    if (rc == EINVAL && g.cpu >= 0) {
      report_.pinned = false;
      cpu_set_t all;
      CPU_ZERO(&all);
      for (long c = 0; c < ncpu; ++c) CPU_SET(static_cast<unsigned>(c), &all);
      pthread_attr_setaffinity_np(&attr, sizeof all, &all);
      rc = pthread_create(&th, &attr, &Executive::main, &g);
    }
    pthread_attr_destroy(&attr);
    if (rc != 0) {
      FlightCore::log("error: cannot start thread %s: %s", to_string(g.thread), std::strerror(rc));
      stop();
      return false;
    }
    g.handle = static_cast<unsigned long>(th);
    g.running = true;
    ++report_.threads;
  }
  return true;
}

void Executive::stop() {
  stop_.store(true);
  for (Group& g : groups_) {
    if (!g.running) continue;
    pthread_join(static_cast<pthread_t>(g.handle), nullptr);
    g.running = false;
  }
}

}  // namespace tape::fi::fc
