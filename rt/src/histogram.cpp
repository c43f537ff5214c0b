#include "tape/rt/histogram.h"

#include <algorithm>
#include <cstring>

#include "tape/rt/json_writer.h"

namespace tape::rt {

int LatencyHistogram::bucket_of(std::uint64_t v) {
  if (v < static_cast<std::uint64_t>(kLinear)) return static_cast<int>(v);
  const int e = 63 - __builtin_clzll(v);  // >= kSubBits + 1
  if (e >= kMaxExp) return kBuckets - 1;
  const int sub = static_cast<int>((v >> (e - kSubBits)) & ((1u << kSubBits) - 1));
  return kLinear + (e - kSubBits - 1) * (1 << kSubBits) + sub;
}

std::uint64_t LatencyHistogram::bucket_upper(int b) {
  if (b < kLinear) return static_cast<std::uint64_t>(b);
  if (b >= kBuckets - 1) return UINT64_MAX;
  const int k = b - kLinear;
  const int e = k / (1 << kSubBits) + kSubBits + 1;
  const std::uint64_t sub = static_cast<std::uint64_t>(k % (1 << kSubBits));
  const std::uint64_t lower = ((std::uint64_t{1} << kSubBits) + sub) << (e - kSubBits);
  return lower + (std::uint64_t{1} << (e - kSubBits)) - 1;
}

void LatencyHistogram::record(Nanos v) {
  if (v < 0) v = 0;
  const int b = bucket_of(static_cast<std::uint64_t>(v));
  if (buckets_[b] != UINT32_MAX) ++buckets_[b];
  if (count_ == 0 || v < min_) min_ = v;
  if (count_ == 0 || v > max_) max_ = v;
  ++count_;
  sum_ += v;
}

void LatencyHistogram::reset() { *this = LatencyHistogram{}; }

void LatencyHistogram::merge(const LatencyHistogram& o) {
  if (o.count_ == 0) return;
  for (int i = 0; i < kBuckets; ++i) {
    const std::uint64_t s = std::uint64_t{buckets_[i]} + o.buckets_[i];
    buckets_[i] = s > UINT32_MAX ? UINT32_MAX : static_cast<std::uint32_t>(s);
  }
  if (count_ == 0 || o.min_ < min_) min_ = o.min_;
  if (count_ == 0 || o.max_ > max_) max_ = o.max_;
  count_ += o.count_;
  sum_ += o.sum_;
}

Nanos LatencyHistogram::percentile(double q) const {
  if (count_ == 0) return 0;
  q = std::clamp(q, 0.0, 1.0);
  // The smallest value v such that at least ceil(q * count) samples are <= v.
  std::uint64_t rank = static_cast<std::uint64_t>(q * static_cast<double>(count_) + 0.999999999);
  if (rank == 0) rank = 1;
  std::uint64_t seen = 0;
  for (int b = 0; b < kBuckets; ++b) {
    seen += buckets_[b];
    if (seen >= rank) {
      const std::uint64_t up = bucket_upper(b);
      const Nanos v = up > static_cast<std::uint64_t>(max_) ? max_ : static_cast<Nanos>(up);
      return std::max(v, min_);
    }
  }
  return max_;
}

std::uint64_t LatencyHistogram::count_above(Nanos threshold) const {
  if (threshold < 0) return count_;
  std::uint64_t n = 0;
  for (int b = bucket_of(static_cast<std::uint64_t>(threshold)) + 1; b < kBuckets; ++b)
    n += buckets_[b];
  return n;
}

void LatencyHistogram::write_json(JsonWriter& w) const {
  w.begin_object()
      .field("count", count_)
      .field("min_ns", min())
      .field("p50_ns", percentile(0.50))
      .field("p90_ns", percentile(0.90))
      .field("p99_ns", percentile(0.99))
      .field("p999_ns", percentile(0.999))
      .field("max_ns", max())
      .field("mean_ns", mean())
      .end_object();
}

void TaskStats::configure(const char* name, Nanos period, Nanos deadline) {
  name_ = name;
  period_ = period;
  deadline_ = deadline;
}

int TaskStats::add_phase(const char* name) {
  for (int i = 0; i < phase_count_; ++i)
    if (std::strcmp(phase_names_[i], name) == 0) return i;
  if (phase_count_ == kMaxPhases) return -1;
  phase_names_[phase_count_] = name;
  return phase_count_++;
}

void TaskStats::record_cycle(Nanos lateness, Nanos runtime) {
  lateness_.record(lateness);
  runtime_.record(runtime);
  if (deadline_ > 0 && lateness + runtime > deadline_) ++misses_;
}

void TaskStats::reset() {
  misses_ = 0;
  skipped_ = 0;
  lateness_.reset();
  runtime_.reset();
  for (auto& p : phases_) p.reset();
}

void TaskStats::write_json(JsonWriter& w) const {
  w.begin_object()
      .field("name", name_)
      .field("period_ns", period_)
      .field("deadline_ns", deadline_)
      .field("cycles", cycles())
      .field("deadline_misses", misses_)
      .field("skipped_releases", skipped_);
  w.key("lateness");
  lateness_.write_json(w);
  w.key("runtime");
  runtime_.write_json(w);
  w.key("phases").begin_object();
  for (int i = 0; i < phase_count_; ++i) {
    w.key(phase_names_[i]);
    phases_[i].write_json(w);
  }
  w.end_object().end_object();
}

namespace {
void print_row(std::FILE* out, const char* task, const char* what, const LatencyHistogram& h,
               const char* extra) {
  auto us = [](Nanos v) { return static_cast<double>(v) / 1000.0; };
  std::fprintf(out, "%-14s %-14s %8llu %9.1f %9.1f %9.1f %9.1f %9.1f  %s\n", task, what,
               static_cast<unsigned long long>(h.count()), us(h.percentile(0.5)),
               us(h.percentile(0.9)), us(h.percentile(0.99)), us(h.percentile(0.999)), us(h.max()),
               extra);
}
}  // namespace

void print_task_table(std::FILE* out, const TaskStats* const* tasks, std::size_t n) {
  std::fprintf(out, "%-14s %-14s %8s %9s %9s %9s %9s %9s  %s\n", "task", "measure", "count",
               "p50 us", "p90 us", "p99 us", "p99.9 us", "max us", "misses/skipped");
  for (std::size_t i = 0; i < n; ++i) {
    const TaskStats& t = *tasks[i];
    char extra[48];
    std::snprintf(extra, sizeof extra, "%llu/%llu",
                  static_cast<unsigned long long>(t.deadline_misses()),
                  static_cast<unsigned long long>(t.skipped_releases()));
    print_row(out, t.name(), "start late", t.lateness(), "");
    print_row(out, t.name(), "run time", t.runtime(), extra);
    for (int p = 0; p < t.phase_count(); ++p) print_row(out, "", t.phase_name(p), t.phase(p), "");
  }
}

void PhaseRecorder::on_mark(void* ctx, int phase) {
  auto* self = static_cast<PhaseRecorder*>(ctx);
  const Nanos now = monotonic_now();
  self->stats_.record_phase(phase, now - self->last_);
  self->last_ = now;
}

}  // namespace tape::rt
