#include "tape/rt/task.h"

#include <alloca.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace tape::rt {

namespace {

bool spec_valid(const TaskSpec& s) {
  return s.name != nullptr && s.period > 0 && s.offset >= 0 && s.deadline >= 0 &&
         s.priority >= 0 && s.priority <= 99;
}

}  // namespace

bool lock_memory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return true;
  std::fprintf(stderr,
               "tape-rt: warning: mlockall failed (%s): memory is not locked, page faults may add "
               "latency (grant CAP_IPC_LOCK or raise RLIMIT_MEMLOCK)\n",
               std::strerror(errno));
  return false;
}

void prefault_stack(std::size_t bytes) {
  if (bytes == 0) return;
  // alloca keeps the touched pages inside this frame; volatile stops the compiler dropping it.
  volatile unsigned char* p = static_cast<volatile unsigned char*>(alloca(bytes));
  const long page = sysconf(_SC_PAGESIZE);
  for (std::size_t i = 0; i < bytes; i += static_cast<std::size_t>(page > 0 ? page : 4096)) p[i] = 0;
  p[bytes - 1] = 0;
}

bool ThreadRunner::add(const TaskSpec& spec, TaskFn fn, void* user) {
  if (running_ || fn == nullptr || !spec_valid(spec)) return false;
  Task* t = tasks_.emplace_back();
  if (!t) return false;
  t->spec = spec;
  t->fn = fn;
  t->user = user;
  t->runner = this;
  t->stats.configure(spec.name, spec.period, spec.deadline ? spec.deadline : spec.period);
  return true;
}

void* ThreadRunner::thread_main(void* arg) {
  Task& t = *static_cast<Task*>(arg);
  ThreadRunner& r = *t.runner;
  // Leave headroom below the requested size for the frames above this one.
  if (t.spec.stack_bytes > 32 * 1024) prefault_stack(t.spec.stack_bytes - 16 * 1024);
  Nanos release = t.start + t.spec.offset;
  std::uint64_t cycle = 0;
  while (!r.stop_.load(std::memory_order_relaxed)) {
    const timespec ts = to_timespec(release);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    if (r.stop_.load(std::memory_order_relaxed)) break;
    const Nanos start = monotonic_now();
    t.fn(t.user, Tick{cycle, release, start});
    const Nanos end = monotonic_now();
    t.stats.record_cycle(start - release, end - start);
    ++cycle;
    release += t.spec.period;
    // After an overrun, skip the releases already in the past rather than running a burst.
    if (end > release) {
      const std::uint64_t missed = static_cast<std::uint64_t>((end - release) / t.spec.period) + 1;
      t.stats.record_skipped(missed);
      release += static_cast<Nanos>(missed) * t.spec.period;
      cycle += missed;
    }
  }
  return nullptr;
}

bool ThreadRunner::start() {
  if (running_) return false;
  stop_.store(false);
  report_ = RtSetupReport{};
  report_.fifo = true;
  report_.affinity = true;
  const Nanos start = monotonic_now();
  const long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
  bool fifo_warned = false;
  std::size_t started = 0;
  for (Task& t : tasks_) {
    t.start = start;
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    if (t.spec.stack_bytes >= static_cast<std::size_t>(PTHREAD_STACK_MIN))
      pthread_attr_setstacksize(&attr, t.spec.stack_bytes);
    if (t.spec.cpu >= 0) {
      if (t.spec.cpu < ncpu) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(static_cast<unsigned>(t.spec.cpu), &set);
        pthread_attr_setaffinity_np(&attr, sizeof set, &set);
      } else {
        std::fprintf(stderr, "tape-rt: warning: task %s wants CPU %d, this machine has %ld: not pinned\n",
                     t.spec.name, t.spec.cpu, ncpu);
        report_.affinity = false;
      }
    }
    if (t.spec.priority > 0) {
      pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
      pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
      sched_param sp{};
      sp.sched_priority = t.spec.priority;
      pthread_attr_setschedparam(&attr, &sp);
    }
    pthread_t th;
    int rc = pthread_create(&th, &attr, &ThreadRunner::thread_main, &t);
    if (rc == EPERM && t.spec.priority > 0) {
      // Not permitted (no CAP_SYS_NICE / RLIMIT_RTPRIO): best effort at normal priority.
      if (!fifo_warned)
        std::fprintf(stderr,
                     "tape-rt: warning: SCHED_FIFO not permitted (grant CAP_SYS_NICE or "
                     "RLIMIT_RTPRIO): tasks run with normal scheduling\n");
      fifo_warned = true;
      report_.fifo = false;
      pthread_attr_setinheritsched(&attr, PTHREAD_INHERIT_SCHED);
      rc = pthread_create(&th, &attr, &ThreadRunner::thread_main, &t);
    }
    if (rc == EINVAL && t.spec.cpu >= 0) {
      report_.affinity = false;
      cpu_set_t all;
      CPU_ZERO(&all);
      for (long c = 0; c < ncpu; ++c) CPU_SET(static_cast<unsigned>(c), &all);
      pthread_attr_setaffinity_np(&attr, sizeof all, &all);
      rc = pthread_create(&th, &attr, &ThreadRunner::thread_main, &t);
    }
    pthread_attr_destroy(&attr);
    if (rc != 0) {
      std::fprintf(stderr, "tape-rt: error: cannot start task %s: %s\n", t.spec.name,
                   std::strerror(rc));
      stop_.store(true);
      for (std::size_t i = 0; i < started; ++i)
        pthread_join(static_cast<pthread_t>(tasks_[i].thread), nullptr);
      return false;
    }
    t.thread = static_cast<unsigned long>(th);
    ++started;
  }
  running_ = true;
  return true;
}

void ThreadRunner::stop() {
  if (!running_) return;
  stop_.store(true);
  for (Task& t : tasks_) pthread_join(static_cast<pthread_t>(t.thread), nullptr);
  running_ = false;
}

bool LockstepRunner::add(const TaskSpec& spec, TaskFn fn, void* user) {
  if (fn == nullptr || !spec_valid(spec)) return false;
  Task* t = tasks_.emplace_back();
  if (!t) return false;
  t->spec = spec;
  t->fn = fn;
  t->user = user;
  t->next = clock_.now() + spec.offset;
  t->cycle = 0;
  t->stats.configure(spec.name, spec.period, spec.deadline ? spec.deadline : spec.period);
  return true;
}

Nanos LockstepRunner::next_release() const {
  Nanos best = INT64_MAX;
  for (const Task& t : tasks_)
    if (t.next < best) best = t.next;
  return best;
}

Nanos LockstepRunner::step() {
  const Nanos t0 = next_release();
  if (t0 == INT64_MAX) return clock_.now();
  clock_.advance_to(t0);
  // Table order among tasks released at the same instant: deterministic.
  for (Task& t : tasks_) {
    if (t.next != t0) continue;
    const Nanos a = monotonic_now();
    t.fn(t.user, Tick{t.cycle, t0, t0});
    const Nanos b = monotonic_now();
    t.stats.record_cycle(0, b - a);
    ++t.cycle;
    t.next += t.spec.period;
  }
  return t0;
}

void LockstepRunner::run_until(Nanos t) {
  while (next_release() <= t) step();
  clock_.advance_to(t);
}

}  // namespace tape::rt
