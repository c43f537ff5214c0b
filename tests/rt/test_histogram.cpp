#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "tape/rt/histogram.h"
#include "tape/rt/json_writer.h"
#include "tape/rt/prng.h"

using namespace tape::rt;

TEST(LatencyHistogram, ExactBelow128AndBucketEdgesConsistent) {
  for (std::uint64_t v = 0; v < 128; ++v) EXPECT_EQ(LatencyHistogram::bucket_upper(LatencyHistogram::bucket_of(v)), v);
  // Every value lies in its bucket, and the bucket's width is at most 1/64 of its lower edge.
  Rng rng(7);
  for (int i = 0; i < 100000; ++i) {
    const std::uint64_t v = rng.next() >> (rng.below(44) + 20);
    const int b = LatencyHistogram::bucket_of(v);
    const std::uint64_t up = LatencyHistogram::bucket_upper(b);
    ASSERT_GE(up, v);
    if (b > 0 && b < LatencyHistogram::kBuckets - 1) {
      const std::uint64_t lo = LatencyHistogram::bucket_upper(b - 1) + 1;
      ASSERT_LE(lo, v);
      if (v >= 128) {
        ASSERT_LE(static_cast<double>(up - lo + 1), static_cast<double>(lo) / 64.0 + 1.0);
      }
    }
  }
}

TEST(LatencyHistogram, PercentilesMatchSortedSamplesWithinResolution) {
  LatencyHistogram h;
  std::vector<Nanos> xs;
  Rng rng(42);
  for (int i = 0; i < 20000; ++i) {
    const Nanos v = 1000 + static_cast<Nanos>(rng.uniform(0, 1) * rng.uniform(0, 1) * 5e6);
    xs.push_back(v);
    h.record(v);
  }
  std::sort(xs.begin(), xs.end());
  for (double q : {0.5, 0.9, 0.99, 0.999}) {
    const Nanos exact = xs[static_cast<std::size_t>(q * static_cast<double>(xs.size()) + 0.999999999) - 1];
    const Nanos got = h.percentile(q);
    EXPECT_GE(got, exact) << "percentiles are never optimistic, q=" << q;
    EXPECT_LE(static_cast<double>(got), static_cast<double>(exact) * (1.0 + 1.0 / 64.0) + 1.0) << q;
  }
  EXPECT_EQ(h.max(), xs.back());
  EXPECT_EQ(h.min(), xs.front());
  EXPECT_EQ(h.percentile(1.0), xs.back());
  EXPECT_EQ(h.count(), 20000u);
}

TEST(LatencyHistogram, MergeAndCountAbove) {
  LatencyHistogram a, b;
  for (int i = 0; i < 100; ++i) a.record(i * 1000);
  for (int i = 0; i < 50; ++i) b.record(10'000'000);
  a.merge(b);
  EXPECT_EQ(a.count(), 150u);
  EXPECT_EQ(a.max(), 10'000'000);
  EXPECT_EQ(a.count_above(5'000'000), 50u);
  EXPECT_EQ(a.percentile(0.5), a.percentile(0.5));
  EXPECT_GE(a.percentile(0.7), 10'000'000 - 10'000'000 / 64);
}

TEST(TaskStats, MissesPhasesAndJson) {
  TaskStats s;
  s.configure("local", 66'666'667, 10'000'000);
  const int p0 = s.add_phase("tether");
  const int p1 = s.add_phase("options");
  EXPECT_EQ(s.add_phase("tether"), p0);
  s.record_cycle(1000, 5'000'000);
  s.record_cycle(6'000'000, 5'000'000);  // ends 11 ms after release: a miss
  s.record_phase(p0, 1000);
  s.record_phase(p1, 2000);
  s.record_phase(7, 1);  // unknown phase: ignored
  EXPECT_EQ(s.deadline_misses(), 1u);
  EXPECT_EQ(s.cycles(), 2u);
  char buf[8192];
  JsonWriter w(buf, sizeof buf);
  s.write_json(w);
  ASSERT_TRUE(w.ok());
  EXPECT_NE(std::strstr(buf, "\"name\":\"local\""), nullptr) << buf;
  EXPECT_NE(std::strstr(buf, "\"deadline_misses\":1"), nullptr) << buf;
  EXPECT_NE(std::strstr(buf, "\"tether\":{\"count\":1"), nullptr) << buf;
  for (int i = 0; i < TaskStats::kMaxPhases; ++i) s.add_phase(i % 2 ? "a" : "b");
  static const char* names[] = {"p2", "p3", "p4", "p5", "p6", "p7", "p8"};
  int last = 0;
  for (const char* n : names) last = s.add_phase(n);
  EXPECT_EQ(last, -1) << "phase table full";
}
