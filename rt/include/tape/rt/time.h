// Time in the project is a signed 64-bit count of nanoseconds (Nanos). The planner never reads a
// clock: the task runners (real or lock-step) read it and pass it down as an argument.
#pragma once

#include <cstdint>
#include <ctime>

namespace tape::rt {

using Nanos = std::int64_t;
inline constexpr Nanos kMicrosecond = 1'000;
inline constexpr Nanos kMillisecond = 1'000'000;
inline constexpr Nanos kSecond = 1'000'000'000;

constexpr Nanos period_from_hz(double hz) { return static_cast<Nanos>(1e9 / hz + 0.5); }
constexpr double to_seconds(Nanos t) { return static_cast<double>(t) * 1e-9; }
constexpr Nanos from_seconds(double s) { return static_cast<Nanos>(s * 1e9); }

// CLOCK_MONOTONIC, for the runners and for measurement only.
Nanos monotonic_now();
timespec to_timespec(Nanos t);

// The simulated clock of lock-step runs: time moves only when the runner moves it.
class SimClock {
 public:
  explicit SimClock(Nanos start = 0) : now_(start) {}
  Nanos now() const { return now_; }
  void advance_to(Nanos t) {
    if (t > now_) now_ = t;
  }

 private:
  Nanos now_;
};

}  // namespace tape::rt
