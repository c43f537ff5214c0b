// Latency histograms (cyclictest's method): fixed log-linear buckets with nanosecond resolution,
// exact below 128 ns and within 1/64 (1.6 %) above, up to 2^43 ns (2.4 h); larger values land in an
// overflow bucket, and min/max/sum are kept exactly. Percentiles are reported as the upper edge of
// the bucket that holds them (never optimistic), clamped to the exact max.
//
// TaskStats adds what a periodic task needs: start lateness, run time, deadline misses, releases
// skipped after an overrun, and up to kMaxPhases named phases with their own run-time histogram.
//
// Time: record() O(1) (a count-leading-zeros and an increment); percentile() O(buckets).
// Memory: LatencyHistogram ~10 kB; TaskStats ~(2 + kMaxPhases) histograms.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "tape/rt/time.h"

namespace tape::rt {

class JsonWriter;

class LatencyHistogram {
 public:
  static constexpr int kSubBits = 6;                      // 64 sub-buckets per octave
  static constexpr int kLinear = 2 << kSubBits;           // values 0..127 exact
  static constexpr int kMaxExp = 43;
  static constexpr int kBuckets = kLinear + (kMaxExp - kSubBits - 1) * (1 << kSubBits) + 1;

  void record(Nanos v);
  void reset();
  void merge(const LatencyHistogram& o);

  std::uint64_t count() const { return count_; }
  Nanos min() const { return count_ ? min_ : 0; }
  Nanos max() const { return count_ ? max_ : 0; }
  double mean() const { return count_ ? static_cast<double>(sum_) / static_cast<double>(count_) : 0.0; }
  // q in [0, 1]; 0 when empty.
  Nanos percentile(double q) const;
  // Samples above `threshold` (counted by bucket: exact to the bucket resolution).
  std::uint64_t count_above(Nanos threshold) const;

  // {"count":…,"min_ns":…,"p50_ns":…,"p90_ns":…,"p99_ns":…,"p999_ns":…,"max_ns":…,"mean_ns":…}
  void write_json(JsonWriter& w) const;

  static int bucket_of(std::uint64_t v);
  static std::uint64_t bucket_upper(int b);  // largest value that falls in bucket b

 private:
  std::uint32_t buckets_[kBuckets]{};
  std::uint64_t count_ = 0;
  std::int64_t sum_ = 0;
  Nanos min_ = 0;
  Nanos max_ = 0;
};

class TaskStats {
 public:
  static constexpr int kMaxPhases = 8;

  void configure(const char* name, Nanos period, Nanos deadline);
  // A phase index, or -1 when kMaxPhases are already named (the phase is then not recorded).
  int add_phase(const char* name);

  // One completed cycle: started `lateness` after its release and ran for `runtime`.
  void record_cycle(Nanos lateness, Nanos runtime);
  void record_phase(int phase, Nanos runtime) {
    if (phase >= 0 && phase < phase_count_) phases_[phase].record(runtime);
  }
  void record_skipped(std::uint64_t n) { skipped_ += n; }
  void reset();

  const char* name() const { return name_; }
  Nanos period() const { return period_; }
  Nanos deadline() const { return deadline_; }
  std::uint64_t cycles() const { return runtime_.count(); }
  std::uint64_t deadline_misses() const { return misses_; }
  std::uint64_t skipped_releases() const { return skipped_; }
  const LatencyHistogram& lateness() const { return lateness_; }
  const LatencyHistogram& runtime() const { return runtime_; }
  int phase_count() const { return phase_count_; }
  const char* phase_name(int i) const { return phase_names_[i]; }
  const LatencyHistogram& phase(int i) const { return phases_[i]; }

  void write_json(JsonWriter& w) const;

 private:
  const char* name_ = "";
  Nanos period_ = 0;
  Nanos deadline_ = 0;
  std::uint64_t misses_ = 0;
  std::uint64_t skipped_ = 0;
  LatencyHistogram lateness_;
  LatencyHistogram runtime_;
  int phase_count_ = 0;
  const char* phase_names_[kMaxPhases]{};
  LatencyHistogram phases_[kMaxPhases];
};

// A table of tasks (and their phases) with p50/p90/p99/p99.9/max in microseconds.
void print_task_table(std::FILE* out, const TaskStats* const* tasks, std::size_t n);

// Phase marks for code that must not read the clock (the planner): it calls mark(k) when phase k
// ends; whoever owns the probe timestamps the marks. A default probe does nothing.
struct PhaseProbe {
  void (*mark_fn)(void* ctx, int phase) = nullptr;
  void* ctx = nullptr;
  void mark(int phase) const {
    if (mark_fn) mark_fn(ctx, phase);
  }
};

// A PhaseProbe that records each phase's duration into a TaskStats with the monotonic clock.
class PhaseRecorder {
 public:
  explicit PhaseRecorder(TaskStats& stats) : stats_(stats) {}
  void begin() { last_ = monotonic_now(); }
  PhaseProbe probe() { return PhaseProbe{&PhaseRecorder::on_mark, this}; }

 private:
  static void on_mark(void* ctx, int phase);
  TaskStats& stats_;
  Nanos last_ = 0;
};

}  // namespace tape::rt
