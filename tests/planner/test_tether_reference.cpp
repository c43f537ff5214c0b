// The tether model against the truth on seeded random worlds and flights.
//
//  - Pillar halls (pillars floor to ceiling, disjoint): the exact taut string (taut_pillars, the
//    2D homotopic shortest path lifted linearly in z) is the truth. The model is a valid tether
//    homotopic to the flight, so its length can only be longer: any shortfall is a homotopy jump.
//  - Halls with wall-to-wall beams and floating (some oriented) boxes: the slow string-pulling
//    reference is compared for information; it is itself only an upper bound there (see the
//    report's reference-vs-truth line on pillar halls).
// The unit tests assert on a small sample; the `slow` ones print the report for a large sample:
//   build/release/tests/planner/test_planner_tether_report
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "box_world.h"
#include "fixtures.h"
#include "random_world.h"
#include "string_pull.h"

using namespace tape;
using planner::Aabb;
using planner::TetherConfig;
using planner::Vec3;
using test::BoxWorld;

namespace {

struct Case {
  double model = 0, truth = 0;
  int model_contacts = 0, truth_contacts = 0;
  bool valid = true;  // every segment of the modelled tether free (ends trimmed by the tolerances)
};

struct Summary {
  int n = 0;
  double mean_abs = 0, max_abs = 0, mean_rel = 0, max_rel = 0, min_err = 0;
  int contact_mismatch = 0, invalid = 0, shorter = 0;  // shorter: model below truth by > 1 mm
  void add(const Case& c) {
    const double e = c.model - c.truth;
    const double rel = c.truth > 0 ? std::abs(e) / c.truth : 0.0;
    mean_abs += std::abs(e);
    mean_rel += rel;
    max_abs = std::max(max_abs, std::abs(e));
    max_rel = std::max(max_rel, rel);
    min_err = std::min(min_err, e);
    contact_mismatch += c.model_contacts != c.truth_contacts;
    invalid += !c.valid;
    shorter += e < -1e-3;
    ++n;
  }
  void finish() {
    if (n) {
      mean_abs /= n;
      mean_rel /= n;
    }
  }
  void print(const char* what) const {
    std::printf(
        "  %-44s n=%3d  |err| mean %.2e max %.2e m  rel mean %.2e max %.2e  "
        "min(err) %+.2e  contacts differ %d  shorter %d  invalid %d\n",
        what, n, mean_abs, max_abs, mean_rel, max_rel, min_err, contact_mismatch, shorter, invalid);
  }
};

test::HallSpec pillar_hall() {
  test::HallSpec hs;
  hs.beams = 0;
  hs.pillar_gap = 0.3;
  return hs;
}

bool tether_valid(const planner::TetherModel& m, const BoxWorld& w) {
  std::vector<Vec3> p;
  for (const auto& c : m.contacts()) p.push_back(c.p);
  p.push_back(m.drone());
  const double trim = 2.0 * m.config().apex_fraction * w.resolution();
  for (std::size_t k = 1; k < p.size(); ++k) {
    const Vec3 d = p[k] - p[k - 1];
    const double l = d.norm();
    if (l <= 2 * trim) continue;
    if (!w.segment_free(p[k - 1] + (trim / l) * d, p[k] - (trim / l) * d)) return false;
  }
  return true;
}

// One seeded hall and flight; the model flies the waypoints (every `stride`-th) and is compared
// with the exact taut string of the polyline it was given.
Case pillar_case(int seed, const TetherConfig& cfg, int stride = 1) {
  rt::Rng rng(static_cast<std::uint64_t>(seed), 7);
  const test::HallSpec hs = pillar_hall();
  const BoxWorld w = test::make_hall(rng, hs);
  test::FlightSpec fs;
  fs.steps = 100 * test::kSampleScale;
  const std::vector<Vec3> flight = test::random_flight(w, rng, hs.home, fs);
  std::vector<Vec3> fed{flight[0]};
  for (std::size_t i = static_cast<std::size_t>(stride); i < flight.size();
       i += static_cast<std::size_t>(stride))
    fed.push_back(flight[i]);
  test::OwnedTether t({}, cfg);
  t->reset(hs.home);
  for (std::size_t i = 1; i < fed.size(); ++i) t->update(w, fed[i]);
  const test::Taut2D truth = test::taut_pillars(w, fed);
  EXPECT_TRUE(truth.ok) << seed;
  Case c;
  c.model = t->length();
  c.truth = truth.length;
  c.model_contacts = static_cast<int>(t->contact_count()) - 1;
  c.truth_contacts = truth.bends;
  c.valid = tether_valid(t.model, w);
  return c;
}

Summary pillar_summary(int first, int count, const TetherConfig& cfg, int stride = 1) {
  Summary s;
  for (int seed = first; seed < first + count; ++seed) s.add(pillar_case(seed, cfg, stride));
  s.finish();
  return s;
}

}  // namespace

// The exact reference itself, on the analytic two-pillar case of test_tether.cpp.
TEST(Reference, PillarTruthReproducesTheAnalyticCase) {
  BoxWorld w(Aabb{Vec3(-10, -10, 0), Vec3(12, 10, 6)}, 0.1);
  w.set_solid_outside(true);
  w.add_box(Vec3(0, 0, 0), Vec3(2, 2, 6));
  w.add_box(Vec3(4, 0, 0), Vec3(6, 2, 6));
  const std::vector<Vec3> route{Vec3(-2, 1, 1),   Vec3(-2, 3, 1.5), Vec3(3, 3, 2),
                                Vec3(3, -1, 2.5), Vec3(7.5, -1, 3), Vec3(7.5, 3, 3)};
  std::vector<Vec3> dense{route[0]};
  for (std::size_t i = 1; i < route.size(); ++i)
    for (int k = 1; k <= 20; ++k)
      dense.push_back(route[i - 1] + (k / 20.0) * (route[i] - route[i - 1]));
  const test::Taut2D t = test::taut_pillars(w, dense);
  ASSERT_TRUE(t.ok);
  const double lxy = std::sqrt(5.0) + 2 + 2 * std::sqrt(2.0) + 2 + std::sqrt(2.25 + 9);
  EXPECT_NEAR(t.length_xy, lxy, 1e-9);
  EXPECT_NEAR(t.length, std::hypot(lxy, 2.0), 1e-9);
  EXPECT_EQ(t.bends, 4);
  // The general 3D string-pulling reference only gives an upper bound (it can stall with a vertex
  // crept along a face next to its corner); it is reported, not trusted.
  const test::PullResult p = test::string_pull(w, dense);
  EXPECT_GE(p.length, t.length - 1e-6);
  std::printf("  3D string pulling on this case: %.6f (truth %.6f)\n", p.length, t.length);
}

namespace {
// Alg. 1's contacts with sliding (TetherMethod::kContacts) and the string pull (the default).
TetherConfig contacts_cfg() {
  TetherConfig c;
  c.method = planner::TetherMethod::kContacts;
  return c;
}
}  // namespace

TEST(TetherVsTruth, PillarHalls) {
  const Summary s = pillar_summary(1, 4 * test::kSampleScale, contacts_cfg());
  s.print("contacts model vs exact, pillar halls");
  EXPECT_EQ(s.invalid, 0);
  EXPECT_GE(s.min_err, -1e-6) << "model shorter than the taut string: homotopy jump";
  EXPECT_LT(s.mean_abs, 5e-3);  // 0.05 × resolution
  EXPECT_LT(s.max_abs, 0.05);   // 0.5 × resolution
  EXPECT_LE(s.contact_mismatch, 1);
}

// Waypoints 1 m apart (every 4th of the flight): the sub-steps and sweeps keep the homotopy.
TEST(TetherVsTruth, FarApartWaypoints) {
  const Summary s = pillar_summary(1, 4 * test::kSampleScale, contacts_cfg(), 4);
  s.print("contacts model, waypoints 1 m apart");
  EXPECT_EQ(s.invalid, 0);
  EXPECT_GE(s.min_err, -1e-6);
  EXPECT_LT(s.mean_abs, 1e-2);
}

// Alg. 1 as printed (chord check, one step per waypoint, no sliding) loses the homotopy on this
// sample: the test can fail, and the swept check is what prevents it.
TEST(TetherVsTruth, ChordOnlyAlgorithmJumps) {
  TetherConfig literal = contacts_cfg();
  literal.swept_check = false;
  literal.slide = false;
  literal.step_fraction = 1e9;
  const Summary s = pillar_summary(1, 4 * test::kSampleScale, literal);
  s.print("Alg. 1 as printed (chord check)");
  EXPECT_GT(s.shorter + s.invalid, 0);
}

// The string pull (the default) on the same sample: never shorter than the taut string (its
// vertices sweep only free area), but a few per cent long on these exact boxes, where vertices
// come to rest in pairs on the faces next to a corner and hold each other (measured: mean 2.5 %,
// max 7.6 %). On the voxel maps of the missions it tracks the simulator's truth where the contacts
// model keeps stuck contacts (hil/STUDY_LOG.md).
TEST(TetherVsTruth, StringPullNeverShorter) {
  const Summary s = pillar_summary(1, 4 * test::kSampleScale, TetherConfig{});
  s.print("string pull vs exact, pillar halls");
  EXPECT_EQ(s.invalid, 0);
  EXPECT_GE(s.min_err, -1e-6) << "string shorter than the taut string: homotopy jump";
  EXPECT_EQ(s.shorter, 0);
  EXPECT_LT(s.max_rel, 0.10);
}

// Large sample and ablations (slow): the report.
TEST(TetherReport, PillarHallsAndAblations) {
  const int n = 300;
  std::printf(
      "\nTether model vs exact taut string, pillar halls 20 x 16 x 6 m, 8 pillars, "
      "resolution 0.1 m, flights of 400 waypoints 0.25 m apart (100 m)\n");
  const Summary def = pillar_summary(1, n, contacts_cfg());
  def.print("contacts (swept + relaxations + sliding)");
  EXPECT_EQ(def.invalid, 0);
  EXPECT_GE(def.min_err, -1e-6);
  pillar_summary(1, n, contacts_cfg(), 4).print("contacts, waypoints 1 m apart");
  const Summary pull = pillar_summary(1, n, TetherConfig{});
  pull.print("string pull (the default)");
  EXPECT_GE(pull.min_err, -1e-6);
  TetherConfig no_wrap = contacts_cfg();
  no_wrap.slide_wraps = false;
  pillar_summary(1, 100, no_wrap).print("sliding without slide wraps (100)");
  TetherConfig no_slide = contacts_cfg();
  no_slide.slide = false;
  pillar_summary(1, 100, no_slide).print("swept + relaxations, no sliding (100)");
  TetherConfig literal = contacts_cfg();
  literal.swept_check = false;
  literal.slide = false;
  literal.step_fraction = 1e9;
  pillar_summary(1, 100, literal).print("Alg. 1 as printed, chord check (100)");
}

// Where the taut string need not be unique (beams cross pillars, boxes float), two checks without
// a truth: the model flown back along the reversed trajectory (same homotopy class, different
// history) and the slow string pulling (an upper bound).
TEST(TetherReport, BeamsAndFloatingBoxes) {
  std::printf(
      "\nWorlds with wall-to-wall beams / floating boxes (60 halls each): forward model "
      "vs the model flown back along the reversed flight, and vs 3D string pulling\n");
  for (int family = 0; family < 2; ++family) {
    Summary rev, pull;
    for (int seed = 1; seed <= 60; ++seed) {
      rt::Rng rng(static_cast<std::uint64_t>(seed), 11);
      test::HallSpec hs;
      if (family == 1) {
        hs.pillars = 3;
        hs.beams = 1;
        hs.floating = 8;
        hs.oriented = 3;
      }
      const BoxWorld w = test::make_hall(rng, hs);
      const std::vector<Vec3> flight = test::random_flight(w, rng, hs.home, test::FlightSpec{});
      test::OwnedTether fwd, back;
      fwd->reset(hs.home);
      for (std::size_t i = 1; i < flight.size(); ++i) fwd->update(w, flight[i]);
      back->reset(flight.back());
      for (std::size_t i = flight.size() - 1; i-- > 0;) back->update(w, flight[i]);
      Case r;
      r.model = fwd->length();
      r.truth = back->length();
      r.model_contacts = static_cast<int>(fwd->contact_count());
      r.truth_contacts = static_cast<int>(back->contact_count());
      r.valid = tether_valid(fwd.model, w) && tether_valid(back.model, w);
      rev.add(r);
      const test::PullResult ref = test::string_pull(w, flight);
      Case p;
      p.model = fwd->length();
      p.truth = ref.length;
      p.model_contacts = r.model_contacts - 1;
      p.truth_contacts = test::count_bends(ref.path, 1e-3, 2 * w.resolution());
      pull.add(p);
    }
    rev.finish();
    pull.finish();
    std::printf("  %s\n", family == 0 ? "8 pillars + 2 wall-to-wall beams"
                                      : "3 pillars, 1 beam, 8 floating boxes (3 oriented)");
    rev.print("forward vs reversed flight");
    pull.print("forward vs 3D string pulling (err < 0: model shorter)");
    EXPECT_EQ(rev.invalid, 0);
  }
  // How good the string-pulling reference is where the truth is known.
  Summary pull;
  for (int seed = 1; seed <= 60; ++seed) {
    rt::Rng rng(static_cast<std::uint64_t>(seed), 7);
    const test::HallSpec hs = pillar_hall();
    const BoxWorld w = test::make_hall(rng, hs);
    const std::vector<Vec3> flight = test::random_flight(w, rng, hs.home, test::FlightSpec{});
    Case c;
    c.model = test::string_pull(w, flight).length;
    c.truth = test::taut_pillars(w, flight).length;
    pull.add(c);
  }
  pull.finish();
  pull.print("3D string pulling vs exact, pillar halls (60)");
}
