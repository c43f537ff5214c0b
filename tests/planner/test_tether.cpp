// The tether model (Alg. 1 + swept check + sliding) on analytic cases with exact answers, its
// bounds and capacities, determinism, prediction and zero heap use.
//
// Truth for strings around vertical edges (pillars floor to ceiling): the horizontal projection
// is the 2D taut string through the designed corners, and unrolling the wrapped faces makes the
// 3D string straight in (arc length, z), so L = sqrt(L_xy² + Δz²) and each contact's height is
// interpolated along the arc.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "box_world.h"
#include "fixtures.h"
#include "random_world.h"
#include "tape/planner/tether.h"
#include "tape/rt/alloc_guard.h"
#include "tape/rt/prng.h"

using namespace tape;
using planner::Aabb;
using planner::TetherConfig;
using planner::TetherLimits;
using planner::Vec3;
using test::BoxWorld;
using test::OwnedTether;

// Built twice (tests/planner/CMakeLists.txt): for the string-pull method (the default) and for
// Alg. 1's contacts. The string pull leaves vertices a hair apart at one corner (both resting on
// it) and converges to the taut length within centimetres rather than micrometres.
#ifndef TAPE_TETHER_METHOD
#define TAPE_TETHER_METHOD kContacts
#endif
constexpr planner::TetherMethod kMethod = planner::TetherMethod::TAPE_TETHER_METHOD;
constexpr bool kPull = kMethod == planner::TetherMethod::kStringPull;

namespace {

constexpr double kRes = 0.1;

TetherConfig base() {
  TetherConfig c;
  c.method = kMethod;
  return c;
}

// The string pull is checked on its length (within 4 % of the taut one; measured: 0.2 % on the
// pillar cases, 3.1 % on the oblique bar, whose contact it does not slide along the edge) and on
// homotopy (never shorter, full relaxation); where its vertices rest is not checked.
double len_tol(double t, double length = 10.0) { return kPull ? std::max(t, 0.04 * length) : t; }

// The contacts without home, with vertices closer than 1 mm (string pull) taken as one.
std::vector<Vec3> distinct(const planner::TetherModel& m) {
  std::vector<Vec3> v;
  for (std::size_t i = 1; i < m.contact_count(); ++i) {
    const Vec3& p = m.contacts()[i].p;
    if (kPull && !v.empty() && (v.back() - p).norm() < 1e-3) continue;
    v.push_back(p);
  }
  return v;
}
std::size_t count(const planner::TetherModel& m) { return distinct(m).size() + 1; }

// A hall with walls, floor and ceiling solid: boxes reaching the bounds are attached.
BoxWorld hall(const Vec3& lo, const Vec3& hi) {
  BoxWorld w(Aabb{lo, hi}, kRes);
  w.set_solid_outside(true);
  return w;
}

// Flies the route (straight legs between the given points) in waypoints `spacing` apart.
void fly(planner::TetherModel& m, const BoxWorld& w, const std::vector<Vec3>& route,
         double spacing = 0.05) {
  Vec3 p = m.drone();
  for (const Vec3& q : route) {
    const int n = std::max(1, static_cast<int>(std::ceil((q - p).norm() / spacing)));
    for (int i = 1; i <= n; ++i) m.update(w, i == n ? q : Vec3(p + (double(i) / n) * (q - p)));
    p = q;
  }
}

struct Truth {
  double length;
  std::vector<Vec3> contacts;  // without home
};

// The taut string through vertical edges at the given xy corners, from home to the drone.
Truth vertical_edges(const Vec3& home, const std::vector<Eigen::Vector2d>& corners,
                     const Vec3& drone) {
  std::vector<Eigen::Vector2d> xy{home.head<2>()};
  for (const auto& c : corners) xy.push_back(c);
  xy.push_back(drone.head<2>());
  std::vector<double> arc{0.0};
  for (std::size_t i = 1; i < xy.size(); ++i)
    arc.push_back(arc.back() + (xy[i] - xy[i - 1]).norm());
  const double lxy = arc.back(), dz = drone.z() - home.z();
  Truth t{std::sqrt(lxy * lxy + dz * dz), {}};
  for (std::size_t i = 0; i < corners.size(); ++i)
    t.contacts.emplace_back(corners[i].x(), corners[i].y(), home.z() + dz * arc[i + 1] / lxy);
  return t;
}

// Minimises |a − y| + |y − b| for y on the line e0 + s·e by ternary search (an independent check
// of the unfolding formula the model uses).
double edge_optimum(const Vec3& a, const Vec3& b, const Vec3& e0, const Vec3& e, Vec3* at) {
  double lo = -100, hi = 100;
  auto f = [&](double s) { return (a - (e0 + s * e)).norm() + (b - (e0 + s * e)).norm(); };
  for (int i = 0; i < 300; ++i) {
    const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
    (f(m1) < f(m2) ? hi : lo) = (f(m1) < f(m2) ? m2 : m1);
  }
  *at = e0 + 0.5 * (lo + hi) * e;
  return f(0.5 * (lo + hi));
}

void expect_contacts(const planner::TetherModel& m, const std::vector<Vec3>& want, double tol) {
  if (kPull) return;
  const std::vector<Vec3> have = distinct(m);
  if (std::getenv("TAPE_TEST_PRINT")) for (const Vec3& p : have) std::printf("  (%.4f %.4f %.4f)\n", p.x(), p.y(), p.z());
  ASSERT_EQ(have.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    const Vec3 got = have[i];
    EXPECT_NEAR(got.x(), want[i].x(), tol) << "contact " << i + 1;
    EXPECT_NEAR(got.y(), want[i].y(), tol) << "contact " << i + 1;
    // The string pull settles vertices along a vertical edge slowly (each slides given its
    // neighbours, round robin): heights are not checked for it, the length is.
    if (!kPull) {
      EXPECT_NEAR(got.z(), want[i].z(), tol) << "contact " << i + 1;
    }
  }
}

}  // namespace

TEST(Tether, StraightWhileNothingIsInTheWay) {
  BoxWorld w = hall(Vec3(-10, -10, 0), Vec3(10, 10, 5));
  OwnedTether t({}, base());
  t->reset(Vec3(0, 0, 1));
  fly(t.model, w, {Vec3(5, 3, 2), Vec3(-4, 6, 4), Vec3(-6, -7, 1)});
  EXPECT_EQ(count(t.model), 1u);
  EXPECT_NEAR(t->length(), (Vec3(-6, -7, 1) - Vec3(0, 0, 1)).norm(), 1e-12);
  EXPECT_NEAR(t->max_length(), (Vec3(-6, -7, 1) - Vec3(0, 0, 1)).norm(), 1e-12);
}

// (a) one vertical edge, home and drone at different heights: the contact must slide up the edge
// to the unfolded optimum.
TEST(Tether, WrapsOneVerticalEdge) {
  BoxWorld w = hall(Vec3(-10, -10, 0), Vec3(10, 10, 6));
  w.add_box(Vec3(0, 0, 0), Vec3(4, 4, 6));
  const Vec3 home(-3, -1, 1);
  OwnedTether t({}, base());
  t->reset(home);
  fly(t.model, w, {Vec3(6, -2, 2), Vec3(6, 6, 4)});
  const Truth truth = vertical_edges(home, {{4, 0}}, Vec3(6, 6, 4));
  EXPECT_NEAR(t->length(), truth.length, len_tol(1e-3, truth.length));
  expect_contacts(t.model, truth.contacts, kRes / 2);
  EXPECT_GE(t->length(), truth.length - 1e-9) << "shorter than the taut string: homotopy lost";
  EXPECT_GE(t->max_length(), t->length());
}

// Without sliding, Alg. 1 leaves the contact where the string first touched: the test above
// would fail on the length, which shows it can.
TEST(Tether, WithoutSlidingTheContactSticksWhereItTouched) {
  if (kPull) GTEST_SKIP() << "Alg. 1's contacts only (the string pull always slides the last vertex)";
  BoxWorld w = hall(Vec3(-10, -10, 0), Vec3(10, 10, 6));
  w.add_box(Vec3(0, 0, 0), Vec3(4, 4, 6));
  const Vec3 home(-3, -1, 1);
  TetherConfig cfg = base();
  cfg.slide = false;
  OwnedTether t({}, cfg);
  t->reset(home);
  fly(t.model, w, {Vec3(6, -2, 2), Vec3(6, 6, 4)});
  const Truth truth = vertical_edges(home, {{4, 0}}, Vec3(6, 6, 4));
  ASSERT_EQ(count(t.model), 2u);
  EXPECT_GT(t->length() - truth.length, 1e-3);
  EXPECT_GT(std::abs(t->contacts()[1].p.z() - truth.contacts[0].z()), 0.2);
}

// (b) two pillars side by side, the string over A (two corners) and under B (two corners).
TEST(Tether, WrapsTwoPillars) {
  BoxWorld w = hall(Vec3(-10, -10, 0), Vec3(12, 10, 6));
  w.add_box(Vec3(0, 0, 0), Vec3(2, 2, 6));
  w.add_box(Vec3(4, 0, 0), Vec3(6, 2, 6));
  const Vec3 home(-2, 1, 1);
  OwnedTether t({}, base());
  t->reset(home);
  fly(t.model, w,
      {Vec3(-2, 3, 1.5), Vec3(3, 3, 2), Vec3(3, -1, 2.5), Vec3(7.5, -1, 3), Vec3(7.5, 3, 3)});
  const Truth truth = vertical_edges(home, {{0, 2}, {2, 2}, {4, 0}, {6, 0}}, Vec3(7.5, 3, 3));
  EXPECT_NEAR(t->length(), truth.length, len_tol(1e-3, truth.length));
  expect_contacts(t.model, truth.contacts, kRes / 2);
}

// A loop round a thin pillar with both legs back towards home is a real wrap: the string turns
// back on two or more contacts within a few voxels, and the fold over a run of contacts
// (pull_release_span) must not take it off (the fan from its probe crosses the pillar).
// Pillars of one and two voxels at three heights; without its fan check the run rule took the
// loops round the one-voxel pillar off.
TEST(Tether, ALoopRoundAThinPillarStays) {
  for (const double width : {kRes, 2 * kRes}) {
    BoxWorld w = hall(Vec3(0, 0, 0), Vec3(12, 10, 5));
    w.add_box(Vec3(6, 5, 0), Vec3(6 + width, 5 + width, 5));
    for (const double z : {1.5, 2.5, 3.5}) {
      const Vec3 home(2, 5.04, z);
      OwnedTether t({}, base());
      t->reset(home);
      fly(t.model, w, {Vec3(8, 4.2, z), Vec3(8, 6.2, z), Vec3(3, 5.3, z)});
      const double legs = (6.0 - home.x()) + (6.0 - 3.0);
      EXPECT_GT(t->length(), legs) << "width " << width << " z " << z << ": the loop came off the pillar";
      EXPECT_GE(count(t.model), 3u) << "width " << width << " z " << z;
    }
  }
}

// (c) a slalom through a row of pillars: six corners.
TEST(Tether, FollowsASlalom) {
  BoxWorld w = hall(Vec3(-6, -6, 0), Vec3(14, 6, 5));
  for (int i = 0; i < 3; ++i) w.add_box(Vec3(4 * i - 0.5, -1, 0), Vec3(4 * i + 0.5, 1, 5));
  const Vec3 home(-4, 0, 1);
  OwnedTether t({}, base());
  t->reset(home);
  fly(t.model, w,
      {Vec3(-1, 2.5, 1.5), Vec3(1, 2.5, 2), Vec3(2, -2.5, 2.5), Vec3(5, -2.5, 3), Vec3(6, 2.5, 3),
       Vec3(9, 2.5, 3), Vec3(12, 0, 3.5)});
  const Truth truth = vertical_edges(
      home, {{-0.5, 1}, {0.5, 1}, {3.5, -1}, {4.5, -1}, {7.5, 1}, {8.5, 1}}, Vec3(12, 0, 3.5));
  EXPECT_NEAR(t->length(), truth.length, len_tol(2e-3, truth.length));
  expect_contacts(t.model, truth.contacts, kRes / 2);
  EXPECT_GE(t->max_length(), truth.length - 1e-9);
}

// (d) into a pocket and out again: the tether relaxes fully back to home.
TEST(Tether, RelaxesFullyAfterAPocket) {
  BoxWorld w = hall(Vec3(-5, -8, 0), Vec3(14, 8, 5));
  w.add_box(Vec3(10, -3, 0), Vec3(11, 3, 5));  // back wall
  w.add_box(Vec3(5, 2, 0), Vec3(11, 3, 5));    // side walls
  w.add_box(Vec3(5, -3, 0), Vec3(11, -2, 5));
  const Vec3 home(0, 5, 1);
  OwnedTether t({}, base());
  t->reset(home);
  fly(t.model, w, {Vec3(3, 0, 2), Vec3(9, 1.5, 3)});
  // Deep in the pocket's upper corner the string bends round the mouth's upper edge (5, 2).
  if (!kPull) {
    ASSERT_EQ(count(t.model), 2u);
    // (the contact sits at the standoff, 1e-5 × resolution, off the corner)
    EXPECT_NEAR(t->contacts()[1].p.x(), 5.0, 1e-5);
    EXPECT_NEAR(t->contacts()[1].p.y(), 2.0, 1e-5);
  } else {
    ASSERT_GE(count(t.model), 2u);  // (vertices resting near the corner (5, 2))
    for (std::size_t i = 1; i < t->contact_count(); ++i)
      EXPECT_LT((t->contacts()[i].p.head<2>() - Eigen::Vector2d(5, 2)).norm(), 0.05) << i;
  }
  const double deep = t->length();
  fly(t.model, w, {Vec3(9, -1.5, 2), Vec3(3, 0, 2), Vec3(1, 4, 1.5)});
  EXPECT_EQ(count(t.model), 1u);
  EXPECT_NEAR(t->length(), (Vec3(1, 4, 1.5) - home).norm(), 1e-12);
  EXPECT_GE(t->max_length(), deep);
}

// (e) around two pillars and back the same way: contacts pop in reverse order.
TEST(Tether, UnwrapsInReverseOrder) {
  BoxWorld w = hall(Vec3(-10, -10, 0), Vec3(12, 10, 6));
  w.add_box(Vec3(0, 0, 0), Vec3(2, 2, 6));
  w.add_box(Vec3(4, 0, 0), Vec3(6, 2, 6));
  const Vec3 home(-2, 1, 1);
  OwnedTether t({}, base());
  t->reset(home);
  const std::vector<Vec3> out{Vec3(-2, 3, 1.5), Vec3(3, 3, 2), Vec3(3, -1, 2.5), Vec3(7.5, -1, 3),
                              Vec3(7.5, 3, 3)};
  fly(t.model, w, out);
  if (!kPull) {
    ASSERT_EQ(count(t.model), 5u);
  }
  std::vector<std::size_t> counts;
  for (int i = static_cast<int>(out.size()) - 2; i >= 0; --i) {
    fly(t.model, w, {out[static_cast<std::size_t>(i)]});
    counts.push_back(t->contact_count());
    if (std::getenv("TAPE_TEST_PRINT")) {
      std::printf("at (%.2f %.2f %.2f):", t->drone().x(), t->drone().y(), t->drone().z());
      for (const auto& c : t->contacts()) std::printf(" (%.10f %.10f %.10f)", c.p.x(), c.p.y(), c.p.z());
      std::printf("\n");
    }
  }
  fly(t.model, w, {Vec3(-1, 1.5, 1)});
  if (!kPull) {
    EXPECT_EQ(counts, (std::vector<std::size_t>{4, 3, 2, 1}));
  }
  EXPECT_EQ(count(t.model), 1u);
  EXPECT_NEAR(t->length(), (Vec3(-1, 1.5, 1) - home).norm(), 1e-12);
}

// (f) a thin bar lies across the swept triangle while both chords are free: one far-apart
// waypoint must still wrap the bar at its far lower edge. Alg. 1's chord check jumps across.
TEST(Tether, SweptTriangleCatchesABarTheChordsMiss) {
  BoxWorld w = hall(Vec3(-2, -10, 0), Vec3(12, 10, 6));
  w.add_box(Vec3(4.9, -10, 1.9), Vec3(5.1, 10, 2.1));  // wall to wall
  const Vec3 home(0, 0, 1), d0(10, 0, 1), d1(10, 0, 4.5);
  ASSERT_TRUE(w.segment_free(home, d0));
  ASSERT_TRUE(w.segment_free(home, d1));
  ASSERT_FALSE(w.triangle_free(home, d0, d1));
  const Vec3 edge(5.1, 0, 1.9);
  const double truth = (edge - home).norm() + (d1 - edge).norm();

  OwnedTether t({}, base());
  t->reset(home);
  t->update(w, d0);
  t->update(w, d1);  // one waypoint, 3.5 m away
  EXPECT_NEAR(t->length(), truth, len_tol(1e-6, truth));
  expect_contacts(t.model, {edge}, 1e-3);

  // Alg. 1 as printed handles each waypoint in one step (no sub-steps, which would rescue it).
  TetherConfig literal;
  literal.method = planner::TetherMethod::kContacts;
  literal.swept_check = false;
  literal.slide = false;
  literal.step_fraction = 1e9;
  OwnedTether a({}, literal);
  a->reset(home);
  a->update(w, d0);
  a->update(w, d1);
  EXPECT_EQ(a->contact_count(), 1u) << "the chord-only check is expected to miss the bar";
  EXPECT_LT(a->length(), truth - 0.1);
}

// (f') the same bar crossed obliquely: the contact is on the bar's edge where the unfolded string
// crosses it, found by sliding along the edge (y).
TEST(Tether, ObliqueSweepWrapsAndSlidesAlongAHorizontalEdge) {
  BoxWorld w = hall(Vec3(-2, -10, 0), Vec3(12, 10, 6));
  w.add_box(Vec3(4.9, -10, 1.9), Vec3(5.1, 10, 2.1));
  const Vec3 home(0, 0, 1), d0(10, -3, 1), d1(10, 3, 4.5);
  Vec3 at;
  const double truth = edge_optimum(home, d1, Vec3(5.1, 0, 1.9), Vec3::UnitY(), &at);
  OwnedTether t({}, base());
  t->reset(home);
  t->update(w, d0);
  t->update(w, d1);
  EXPECT_NEAR(t->length(), truth, len_tol(1e-3, truth));
  expect_contacts(t.model, {at}, kRes / 2);
}

// (g) the drone flies along the block it is wrapped over; the two contacts on the block's parallel
// top edges slide with it. Unrolling the faces makes the string straight in (transverse arc, y).
TEST(Tether, ContactsFollowTheDroneAlongEdges) {
  if (kPull) GTEST_SKIP() << "Alg. 1's contacts only (string-pull vertices are not slid along edges)";
  BoxWorld w = hall(Vec3(-2, -10, 0), Vec3(12, 10, 6));
  w.add_box(Vec3(4, -10, 0), Vec3(6, 10, 2));  // a low wall-to-wall block, string over its top
  const Vec3 home(0, 0, 1);
  OwnedTether t({}, base());
  t->reset(home);
  fly(t.model, w, {Vec3(3, 0, 4), Vec3(8, 0, 4), Vec3(8, -6, 1)});
  const double transverse = std::hypot(4.0, 1.0) + 2.0 + std::hypot(2.0, 1.0);
  double worst = 0;
  for (int i = 0; i <= 40; ++i) {
    const Vec3 d(8, -6 + 0.3 * i, 1);
    fly(t.model, w, {d});
    const double truth = std::hypot(transverse, d.y() - home.y());
    worst = std::max(worst, std::abs(t->length() - truth));
    EXPECT_GE(t->length(), truth - 1e-9);
    ASSERT_EQ(count(t.model), 3u) << i;
    const double y1 = home.y() + (d.y() - home.y()) * std::hypot(4.0, 1.0) / transverse;
    EXPECT_NEAR(t->contacts()[1].p.y(), y1, kRes / 2) << i;
  }
  EXPECT_LT(worst, 1e-3);
}

// (h) the same flight as (b) with waypoints only at the route's corners (metres apart): the
// sub-steps and sweeps must give the same tether.
TEST(Tether, FarApartWaypointsGiveTheSameTether) {
  BoxWorld w = hall(Vec3(-10, -10, 0), Vec3(12, 10, 6));
  w.add_box(Vec3(0, 0, 0), Vec3(2, 2, 6));
  w.add_box(Vec3(4, 0, 0), Vec3(6, 2, 6));
  const Vec3 home(-2, 1, 1);
  const std::vector<Vec3> route{Vec3(-2, 3, 1.5), Vec3(3, 3, 2), Vec3(3, -1, 2.5), Vec3(7.5, -1, 3),
                                Vec3(7.5, 3, 3)};
  OwnedTether t({}, base());
  t->reset(home);
  for (const Vec3& p : route) t->update(w, p);
  const Truth truth = vertical_edges(home, {{0, 2}, {2, 2}, {4, 0}, {6, 0}}, Vec3(7.5, 3, 3));
  EXPECT_NEAR(t->length(), truth.length, len_tol(1e-3, truth.length));
  expect_contacts(t.model, truth.contacts, kRes / 2);
  EXPECT_EQ(t->stats().step_limit_hits, 0u);
}

TEST(Tether, FullStackKeepsTheNewestContactAndTheLength) {
  BoxWorld w = hall(Vec3(-6, -6, 0), Vec3(14, 6, 5));
  for (int i = 0; i < 3; ++i) w.add_box(Vec3(4 * i - 0.5, -1, 0), Vec3(4 * i + 0.5, 1, 5));
  const Vec3 home(-4, 0, 1);
  TetherLimits lim;
  lim.max_contacts = 3;
  OwnedTether t(lim, base());
  t->reset(home);
  fly(t.model, w,
      {Vec3(-1, 2.5, 1.5), Vec3(1, 2.5, 2), Vec3(2, -2.5, 2.5), Vec3(5, -2.5, 3), Vec3(6, 2.5, 3),
       Vec3(9, 2.5, 3), Vec3(12, 0, 3.5)});
  EXPECT_EQ(count(t.model), 3u);
  EXPECT_GT(t->stats().contact_overflows, 0u);
  EXPECT_TRUE(t->degraded());
  const Truth truth = vertical_edges(
      home, {{-0.5, 1}, {0.5, 1}, {3.5, -1}, {4.5, -1}, {7.5, 1}, {8.5, 1}}, Vec3(12, 0, 3.5));
  // The newest contact is the last corner, and the folded length keeps L near the truth. (The
  // string pull then slides its few vertices across the forgotten corners: 1.2 m short here, a
  // known limit of its degraded mode.)
  EXPECT_NEAR(t->contacts().back().p.x(), 8.5, kRes / 2);
  EXPECT_NEAR(t->length(), truth.length, kPull ? 1.5 : 0.5);
}

TEST(Tether, BoundedWorkPerUpdate) {
  BoxWorld w = hall(Vec3(-10, -10, 0), Vec3(12, 10, 6));
  w.add_box(Vec3(0, 0, 0), Vec3(2, 2, 6));
  TetherConfig cfg = base();
  cfg.max_steps_per_update = 16;
  OwnedTether t({}, cfg);
  t->reset(Vec3(-2, 1, 1));
  const planner::TetherUpdate u = t->update(w, Vec3(9, 9, 5));  // ~17 m: > 16 half-resolution steps
  EXPECT_EQ(u.steps, 16u);
  EXPECT_EQ(t->stats().step_limit_hits, 1u);
}

TEST(Tether, PredictLeavesTheModelAloneAndMatchesFlying) {
  BoxWorld w = hall(Vec3(-10, -10, 0), Vec3(12, 10, 6));
  w.add_box(Vec3(0, 0, 0), Vec3(2, 2, 6));
  w.add_box(Vec3(4, 0, 0), Vec3(6, 2, 6));
  OwnedTether t({}, base()), scratch({}, base()), copy({}, base());
  t->reset(Vec3(-2, 1, 1));
  fly(t.model, w, {Vec3(-2, 3, 1.5), Vec3(3, 3, 2)});
  const std::vector<Vec3> plan{Vec3(3, 1, 2), Vec3(3, -1, 2.5), Vec3(7.5, -1, 3), Vec3(7.5, 3, 3)};
  const std::size_t before = t->contact_count();
  const double len_before = t->length();
  const planner::TetherPrediction p = t->predict(w, plan, scratch.model);
  ASSERT_TRUE(p.ok);
  EXPECT_EQ(t->contact_count(), before);
  EXPECT_EQ(t->length(), len_before);
  ASSERT_TRUE(copy->copy_state_from(t.model));
  double mx = copy->length();
  for (const Vec3& q : plan) mx = std::max(mx, copy->update(w, q).peak_length);
  EXPECT_EQ(p.end_length, copy->length());
  EXPECT_EQ(p.end_contacts, copy->contact_count());
  EXPECT_EQ(p.max_length, mx);
  if (!kPull) {
    EXPECT_EQ(p.end_contacts, 5u);
  }
}

TEST(Tether, ScratchTooSmallIsRefused) {
  BoxWorld w = hall(Vec3(-6, -6, 0), Vec3(14, 6, 5));
  for (int i = 0; i < 3; ++i) w.add_box(Vec3(4 * i - 0.5, -1, 0), Vec3(4 * i + 0.5, 1, 5));
  OwnedTether t({}, base());
  TetherLimits small;
  small.max_contacts = 3;
  OwnedTether scratch(small, base());
  t->reset(Vec3(-4, 0, 1));
  fly(t.model, w,
      {Vec3(-1, 2.5, 1.5), Vec3(1, 2.5, 2), Vec3(2, -2.5, 2.5), Vec3(5, -2.5, 3), Vec3(6, 2.5, 3)});
  ASSERT_GT(t->contact_count(), 3u);
  const std::vector<Vec3> plan{Vec3(9, 2.5, 3)};
  EXPECT_FALSE(t->predict(w, plan, scratch.model).ok);
}

TEST(Tether, DeterministicAndAllocationFree) {
  BoxWorld w = hall(Vec3(-6, -6, 0), Vec3(14, 6, 5));
  for (int i = 0; i < 3; ++i) w.add_box(Vec3(4 * i - 0.5, -1, 0), Vec3(4 * i + 0.5, 1, 5));
  // A long random walk, precomputed (the vector allocates; the model must not).
  rt::Rng rng(5);
  std::vector<Vec3> wps;
  const BoxWorld fat = w.inflated(0.2);
  Vec3 p(-4, 0, 1);
  while (wps.size() < 3000) {
    const Vec3 q = p + 0.15 * test::uniform_in(rng, Vec3(-1, -1, -0.3), Vec3(1, 1, 0.3));
    if (fat.segment_free(p, q) && Aabb{Vec3(-5.5, -5.5, 0.3), Vec3(13.5, 5.5, 4.7)}.contains(q)) {
      wps.push_back(q);
      p = q;
    }
  }
  OwnedTether a({}, base()), b({}, base()), scratch({}, base());
  a->reset(Vec3(-4, 0, 1));
  b->reset(Vec3(-4, 0, 1));
  {
    rt::AllocGuard guard;
    for (const Vec3& q : wps) a->update(w, q);
    const planner::TetherPrediction pr =
        a->predict(w, std::span<const Vec3>(wps).first(200), scratch.model);
    EXPECT_TRUE(pr.ok);
    EXPECT_EQ(guard.allocations(), 0u) << guard.describe();
  }
  for (const Vec3& q : wps) b->update(w, q);
  ASSERT_EQ(a->contact_count(), b->contact_count());
  for (std::size_t i = 0; i < a->contact_count(); ++i) {
    EXPECT_EQ(a->contacts()[i].p, b->contacts()[i].p);
    EXPECT_EQ(a->contacts()[i].cost, b->contacts()[i].cost);
  }
  EXPECT_EQ(a->length(), b->length());
  EXPECT_EQ(a->max_length(), b->max_length());
}
