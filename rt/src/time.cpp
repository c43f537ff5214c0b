#include "tape/rt/time.h"

namespace tape::rt {

Nanos monotonic_now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Nanos>(ts.tv_sec) * kSecond + ts.tv_nsec;
}

timespec to_timespec(Nanos t) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t / kSecond);
  ts.tv_nsec = static_cast<long>(t % kSecond);
  return ts;
}

}  // namespace tape::rt
