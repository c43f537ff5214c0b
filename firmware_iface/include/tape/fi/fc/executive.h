// The executive: one POSIX thread per thread group of the task table (fc/tasks.h). Each thread
// sleeps to its rows' next release (clock_nanosleep, TIMER_ABSTIME, CLOCK_MONOTONIC: no drift),
// runs the rows due, in table order, through FlightCore::run(), and after an overrun skips the
// releases already past instead of running a burst of late cycles (the row's histogram keeps the
// lateness; TaskStats counts the skips). Real-time setup as rt::ThreadRunner does it: SCHED_FIFO
// at the group's priority and its CPU when permitted, else one warning line and normal scheduling;
// stacks prefaulted. Init and stop allocate (thread creation); the loops do not.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "tape/fi/fc/core.h"
#include "tape/fi/fc/tasks.h"

namespace tape::fi::fc {

struct ExecutiveReport {
  bool fifo = true;       // every SCHED_FIFO request granted (or none asked)
  bool pinned = true;     // every CPU request granted (or none asked)
  std::size_t threads = 0;
};

class Executive {
 public:
  Executive() = default;
  ~Executive() { stop(); }
  Executive(const Executive&) = delete;
  Executive& operator=(const Executive&) = delete;

  // Starts a thread for every group with an enabled row (bit r of `rows` enables row r). `fifo`
  // and `pin` allow the table's priorities and CPUs. False (and the started threads stopped) if
  // a thread cannot be created at all.
  bool start(FlightCore& core, std::uint32_t rows, bool fifo, bool pin);
  // Asks every thread to stop after its current cycle and joins them. Idempotent.
  void stop();
  const ExecutiveReport& report() const { return report_; }

 private:
  struct Group {
    Executive* exec = nullptr;
    FcThread thread = FcThread::kCan;
    FcRow rows[kRows] = {};
    std::size_t count = 0;
    int priority = 0;
    int cpu = -1;
    std::size_t stack = 0;
    unsigned long handle = 0;
    bool running = false;
  };
  static void* main(void* arg);

  FlightCore* core_ = nullptr;
  Group groups_[kThreads];
  std::atomic<bool> stop_{false};
  rt::Nanos start_ = 0;
  ExecutiveReport report_{};
};

}  // namespace tape::fi::fc
