// RRT-Rope (RRT-Connect + rope shortcut), the rope shortcut on its own and the tether shortcut,
// on exact box worlds: validity, near-optimality where the optimum is known, homotopy, bounds and
// their defined failures, determinism, no heap.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <vector>

#include "box_world.h"
#include "fixtures.h"
#include "random_world.h"
#include "string_pull.h"
#include "tape/planner/grid_search.h"
#include "tape/planner/path.h"
#include "tape/planner/rrt.h"
#include "tape/planner/tether.h"
#include "tape/rt/alloc_guard.h"

using namespace tape;
using planner::Aabb;
using planner::InlinePath;
using planner::RrtConfig;
using planner::RrtLimits;
using planner::RrtStatus;
using planner::Vec3;
using test::BoxWorld;

namespace {

// A stope-like hall, 40 × 30 × 12 m, with pillars and a few floating boxes; Ξ^E is it inflated
// by a robot radius of 0.3 m.
BoxWorld hall(std::uint64_t seed, int pillars, int floating) {
  rt::Rng rng(seed, 3);
  test::HallSpec hs;
  hs.size = Vec3(40, 30, 12);
  hs.pillars = pillars;
  hs.beams = 0;
  hs.floating = floating;
  hs.max_side = 4.0;
  hs.home = Vec3(2, 2, 2);
  return test::make_hall(rng, hs).inflated(0.3);
}

Vec3 free_point(const BoxWorld& w, rt::Rng& rng) {
  const Aabb b = w.bounds();
  for (;;) {
    const Vec3 p = test::uniform_in(rng, b.lo + Vec3::Constant(0.5), b.hi - Vec3::Constant(0.5));
    if (w.point_free(p)) return p;
  }
}

// A loop once around a pillar [4,6]² from (0,5) to (10,5), as a wiggly polyline.
std::vector<Vec3> loop_around_pillar() {
  std::vector<Vec3> p;
  const Vec3 c(5, 5, 2);
  p.push_back(Vec3(0, 5, 2));
  for (int k = 0; k <= 40; ++k) {
    const double a = std::numbers::pi -
                     2.0 * std::numbers::pi * 1.25 * k / 40.0;  // from the left, round by 450°
    p.push_back(c + Vec3(3.0 * std::cos(a), 3.0 * std::sin(a), 0.02 * k));
  }
  p.push_back(Vec3(10, 5, 2.8));
  return p;
}

}  // namespace

// The fan tests' ray order: every k in 1 … n − 1 once, bisection order, stopping at the first
// false.
TEST(Geometry, CoarseToFineVisitsEachOnceAndStops) {
  for (int n = -1; n <= 130; ++n) {
    std::vector<int> seen;
    EXPECT_TRUE(planner::coarse_to_fine(n, [&](int k) { seen.push_back(k); return true; }));
    std::vector<int> sorted = seen;
    std::sort(sorted.begin(), sorted.end());
    ASSERT_EQ(sorted.size(), static_cast<std::size_t>(std::max(n - 1, 0))) << n;
    for (std::size_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], static_cast<int>(i) + 1) << n;
    if (n == 9) {
      EXPECT_EQ(seen, (std::vector<int>{8, 4, 2, 6, 1, 3, 5, 7}));
    }
  }
  int calls = 0;
  EXPECT_FALSE(planner::coarse_to_fine(100, [&](int k) { ++calls; return k != 32; }));
  EXPECT_EQ(calls, 2);  // 64, then 32: stopped
}

TEST(Path, LengthDensifyAndFree) {
  const std::vector<Vec3> p{Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(3, 4, 0)};
  EXPECT_DOUBLE_EQ(planner::path_length(p), 7.0);
  InlinePath<64> d;
  EXPECT_DOUBLE_EQ(planner::densify(p, 1.0, d), 1.0);
  EXPECT_EQ(d.size(), 8u);
  for (std::size_t i = 1; i < d.size(); ++i)
    EXPECT_LE(planner::distance(d[i - 1], d[i]), 1.0 + 1e-12);
  EXPECT_DOUBLE_EQ(planner::path_length(d.span()), 7.0);
  InlinePath<5> small;  // too small for 1 m: the spacing widens to fit
  const double used = planner::densify(p, 1.0, small);
  EXPECT_GT(used, 1.0);
  EXPECT_LE(small.size(), 5u);
  EXPECT_EQ(small.back(), p.back());
}

TEST(RopeShortcut, StraightensAFreeWigglyPath) {
  BoxWorld w(Aabb{Vec3::Constant(-20), Vec3::Constant(20)}, 0.1);
  std::vector<Vec3> p;
  for (int i = 0; i <= 20; ++i) p.push_back(Vec3(i, std::sin(i), 0.3 * std::cos(i)));
  InlinePath<1024> out, scratch;
  const planner::RopeStats st = planner::rope_shortcut(w, p, out, scratch);
  ASSERT_TRUE(st.ok);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out.front(), p.front());
  EXPECT_EQ(out.back(), p.back());
  EXPECT_NEAR(st.length_out, planner::distance(p.front(), p.back()), 1e-12);
}

// Around one pillar the optimum is the taut string; the rope shortcut gets within its
// densification.
TEST(RopeShortcut, NearOptimalAroundAPillar) {
  BoxWorld w(Aabb{Vec3(-5, -5, 0), Vec3(15, 15, 5)}, 0.1);
  w.set_solid_outside(true);
  w.add_box(Vec3(4, 4, 0), Vec3(6, 6, 5));
  // Half of the loop: from (0,5) over the top of the pillar to (10,5), wiggling.
  std::vector<Vec3> p{Vec3(0, 5, 2)};
  for (int k = 0; k <= 20; ++k) {
    const double a = std::numbers::pi - std::numbers::pi * k / 20.0;
    p.push_back(Vec3(5, 5, 2) +
                Vec3(3.0 * std::cos(a), 3.0 * std::sin(a) + 0.3 * std::sin(5.0 * k), 0));
  }
  p.push_back(Vec3(10, 5, 2));
  ASSERT_TRUE(planner::path_free(w, p));
  InlinePath<1024> out, scratch;
  planner::RopeConfig cfg;
  cfg.delta = 0.25;
  const planner::RopeStats st = planner::rope_shortcut(w, p, out, scratch, cfg);
  ASSERT_TRUE(st.ok);
  EXPECT_TRUE(planner::path_free(w, out.span()));
  const test::Taut2D truth = test::taut_pillars(w, p);
  ASSERT_TRUE(truth.ok);
  EXPECT_GE(st.length_out, truth.length - 1e-9);
  // Passes stop once one gains less than `tolerance` (0.1 m), and the shortcut only reaches the
  // corners through points of the path: a few percent with the defaults, closer with more passes.
  EXPECT_LT(st.length_out, truth.length * 1.05);
  EXPECT_LT(st.length_out, st.length_in);
  cfg.tolerance = 1e-4;
  cfg.max_passes = 50;
  InlinePath<1024> fine, fs;
  const planner::RopeStats sf = planner::rope_shortcut(w, p, fine, fs, cfg);
  EXPECT_TRUE(planner::path_free(w, fine.span()));
  EXPECT_LT(sf.length_out, truth.length * 1.01);
  EXPECT_LE(sf.length_out, st.length_out + 1e-9);
}

TEST(RopeShortcut, DeterministicAndBounded) {
  const BoxWorld w = hall(5, 12, 4);
  rt::Rng rng(9);
  test::OwnedRrt r;
  RrtConfig raw;
  raw.shortcut = false;
  InlinePath<1024> path;
  planner::RrtResult res;
  do {
    const Vec3 a = free_point(w, rng);
    const Vec3 b = free_point(w, rng);
    res = r->plan_path(w, a, b, rng, path, raw);
  } while (!res.ok() || res.straight);
  std::vector<Vec3> in(path.begin(), path.end());
  InlinePath<1024> a, b, s1, s2;
  const planner::RopeStats sa = planner::rope_shortcut(w, in, a, s1);
  const planner::RopeStats sb = planner::rope_shortcut(w, in, b, s2);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]);
  EXPECT_EQ(sa.checks, sb.checks);
  EXPECT_TRUE(planner::path_free(w, a.span()));
  EXPECT_LE(sa.length_out, sa.length_in + 1e-9);
  // A tiny check budget: stops early, still a valid path from start to goal.
  planner::RopeConfig tight;
  tight.max_checks = 5;
  InlinePath<1024> c, s3;
  const planner::RopeStats sc = planner::rope_shortcut(w, in, c, s3, tight);
  EXPECT_TRUE(sc.check_limit);
  EXPECT_EQ(sc.checks, 5u);
  EXPECT_TRUE(planner::path_free(w, c.span()));
  EXPECT_EQ(c.front(), in.front());
  EXPECT_EQ(c.back(), in.back());
}

// The tether shortcut keeps a loop round a pillar (the tether would stay wrapped); the rope
// shortcut cuts it. The tether shortcut's length is the exact taut string of that homotopy class.
TEST(TetherShortcut, StaysInTheHomotopyClassAndIsTaut) {
  BoxWorld w(Aabb{Vec3(-5, -5, 0), Vec3(15, 15, 5)}, 0.1);
  w.set_solid_outside(true);
  w.add_box(Vec3(4, 4, 0), Vec3(6, 6, 5));
  const std::vector<Vec3> p = loop_around_pillar();
  ASSERT_TRUE(planner::path_free(w, p));
  test::OwnedTether scratch;
  InlinePath<256> out;
  const planner::TetherShortcutStats st = planner::tether_shortcut(w, p, scratch.model, out);
  ASSERT_TRUE(st.ok);
  EXPECT_TRUE(st.verified);
  EXPECT_TRUE(planner::path_free(w, out.span()));
  const test::Taut2D truth = test::taut_pillars(w, p);
  ASSERT_TRUE(truth.ok);
  EXPECT_GE(st.length_out, truth.length - 1e-9);
  // The string pull (the default model) rests a little long, and may keep two vertices at a corner.
  EXPECT_NEAR(st.length_out, truth.length, 0.01 * truth.length);
  EXPECT_GE(static_cast<int>(out.size()) - 2, truth.bends);
  EXPECT_GE(truth.bends, 4) << "the loop wraps all four corners";
  InlinePath<256> rope, rs;
  const planner::RopeStats rst = planner::rope_shortcut(w, p, rope, rs);
  EXPECT_LT(rst.length_out, st.length_out - 5.0) << "the rope shortcut leaves the loop";
}

TEST(TetherShortcut, FallsBackWhenTheModelIsTooSmall) {
  BoxWorld w(Aabb{Vec3(-5, -5, 0), Vec3(15, 15, 5)}, 0.1);
  w.set_solid_outside(true);
  w.add_box(Vec3(4, 4, 0), Vec3(6, 6, 5));
  const std::vector<Vec3> p = loop_around_pillar();
  planner::TetherLimits lim;
  lim.max_contacts = 3;
  test::OwnedTether scratch(lim);
  InlinePath<256> out;
  const planner::TetherShortcutStats st = planner::tether_shortcut(w, p, scratch.model, out);
  EXPECT_FALSE(st.ok);
  EXPECT_TRUE(st.degraded);
  ASSERT_EQ(out.size(), p.size());
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(out[i], p[i]);
}

TEST(Rrt, StraightSegmentShortcut) {
  const BoxWorld w = hall(1, 0, 0);
  test::OwnedRrt r;
  rt::Rng rng(1);
  InlinePath<64> out;
  const planner::RrtResult res = r->plan_path(w, Vec3(3, 3, 3), Vec3(30, 20, 8), rng, out);
  ASSERT_TRUE(res.ok());
  EXPECT_TRUE(res.straight);
  EXPECT_EQ(res.iterations, 0u);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1], Vec3(30, 20, 8));
}

TEST(Rrt, FindsValidShortPathsInClutter) {
  const BoxWorld w = hall(2, 25, 10);
  test::OwnedRrt r;
  rt::Rng pick(2);
  int found = 0, bent = 0;
  double ratio_sum = 0.0;
  for (int q = 0; q < 30; ++q) {
    const Vec3 a = free_point(w, pick), b = free_point(w, pick);
    rt::Rng rng(77, static_cast<std::uint64_t>(q));
    InlinePath<1024> out;
    const planner::RrtResult res = r->plan_path(w, a, b, rng, out);
    ASSERT_TRUE(res.ok()) << q << " " << planner::to_string(res.status);
    ++found;
    EXPECT_TRUE(planner::path_free(w, out.span())) << q;
    EXPECT_EQ(out.front(), a);
    EXPECT_EQ(out.back(), b);
    EXPECT_LE(res.length, res.raw_length + 1e-9);
    EXPECT_GE(res.length, planner::distance(a, b) - 1e-9);
    if (!res.straight) {
      ++bent;
      ratio_sum += res.length / planner::distance(a, b);
    }
  }
  EXPECT_EQ(found, 30);
  ASSERT_GT(bent, 5) << "the sample should need some real planning";
  EXPECT_LT(ratio_sum / bent, 1.25);
}

TEST(Rrt, DeterministicForASeed) {
  const BoxWorld w = hall(3, 25, 10);
  test::OwnedRrt r1, r2;
  rt::Rng pick(3);
  int differ = 0;
  for (int q = 0; q < 10; ++q) {
    const Vec3 a = free_point(w, pick), b = free_point(w, pick);
    RrtConfig raw;
    raw.shortcut = false;
    raw.straight_first = false;
    rt::Rng g1(42, static_cast<std::uint64_t>(q)), g2(42, static_cast<std::uint64_t>(q)),
        g3(43, static_cast<std::uint64_t>(q));
    InlinePath<1024> p1, p2, p3;
    const planner::RrtResult x = r1->plan_path(w, a, b, g1, p1, raw);
    const planner::RrtResult y = r2->plan_path(w, a, b, g2, p2, raw);
    ASSERT_TRUE(x.ok());
    ASSERT_EQ(p1.size(), p2.size());
    for (std::size_t i = 0; i < p1.size(); ++i) ASSERT_EQ(p1[i], p2[i]);
    EXPECT_EQ(x.iterations, y.iterations);
    r1->plan_path(w, a, b, g3, p3, raw);
    differ += p3.size() != p1.size() || p3.back() != p1.back() || !(p3[1] == p1[1]);
  }
  EXPECT_GT(differ, 5) << "another seed gives other trees";
}

TEST(Rrt, GridNearestEqualsBruteForce) {
  const BoxWorld w = hall(4, 25, 10);
  test::OwnedRrt r;
  rt::Rng pick(4);
  RrtConfig cfg;
  cfg.straight_first = false;
  cfg.max_iterations = 3000;
  // A far, hard query so the trees grow large.
  InlinePath<1024> out;
  rt::Rng g(5);
  r->plan_path(w, Vec3(1, 1, 1), Vec3(38, 28, 10), g, out, cfg);
  ASSERT_GT(r->tree_size(0) + r->tree_size(1), 50u);
  for (int k = 0; k < 2000; ++k) {
    const Vec3 q = test::uniform_in(pick, Vec3(-5, -5, -2), Vec3(45, 35, 14));
    for (int t = 0; t < 2; ++t) ASSERT_EQ(r->nearest(t, q, false), r->nearest(t, q, true)) << k;
  }
}

// Bounds of any shape get a grid that fits the cell budget: a flat box 1000 km across needed a
// cell 28 times coarser than its first guess, more than the 64 steps of 5 % the sizing loop used
// to allow, and then indexed past the grid. Infinite bounds are refused.
TEST(Rrt, AnyBoundsGetAGridThatFits) {
  for (const Vec3& hi : {Vec3(1e6, 1e6, 0.25), Vec3(1e7, 0.5, 0.5), Vec3(40, 30, 10)}) {
    BoxWorld w(Aabb{Vec3::Zero(), hi}, 0.1);
    // No straight line from start to goal: the trees grow (past kBruteNodes, onto the grid).
    w.add_box(Vec3(4, 0, 0), Vec3(4.5, std::min(0.8 * hi.y(), 12.0), std::min(0.8 * hi.z(), 8.0)));
    test::OwnedRrt r;
    RrtConfig cfg;
    cfg.straight_first = false;
    InlinePath<1024> out;
    rt::Rng g(9);
    const planner::RrtResult res = r->plan_path(w, Vec3(1, 0.1, 0.1), Vec3(8, 0.1, 0.1), g, out, cfg);
    SCOPED_TRACE(hi.x());
    // Round the wall in the room; in the huge boxes the samples rarely fall near it, and giving
    // up at the iteration bound is the defined outcome there.
    if (hi.x() < 100) {
      EXPECT_TRUE(res.ok()) << planner::to_string(res.status);
    } else {
      EXPECT_TRUE(res.ok() || res.status == RrtStatus::kIterationLimit) << planner::to_string(res.status);
    }
    EXPECT_LE(r->grid_cells_used(), r->limits().grid_cells);
    EXPECT_GE(r->grid_cells_used(), 1u);
    EXPECT_GT(r->tree_size(0) + r->tree_size(1), 2 * planner::RrtRope::kBruteNodes);
    rt::Rng pick(3);
    for (int k = 0; k < 200; ++k) {
      const Vec3 q = test::uniform_in(pick, Vec3::Zero(), hi);
      for (int t = 0; t < 2; ++t) ASSERT_EQ(r->nearest(t, q, false), r->nearest(t, q, true)) << k;
    }
  }
  BoxWorld inf(Aabb{Vec3::Zero(), Vec3(std::numeric_limits<double>::infinity(), 10, 10)}, 0.1);
  test::OwnedRrt r;
  InlinePath<64> out;
  rt::Rng g(1);
  EXPECT_EQ(r->plan_path(inf, Vec3(1, 1, 1), Vec3(3, 1, 1), g, out).status, RrtStatus::kBadBounds);
}

TEST(Rrt, DefinedFailures) {
  BoxWorld w(Aabb{Vec3::Zero(), Vec3(20, 20, 10)}, 0.1);
  w.set_solid_outside(true);
  // The goal sealed in a hollow box (six walls).
  const Vec3 lo(12, 12, 3), hi(16, 16, 7);
  w.add_box(lo, Vec3(hi.x(), hi.y(), lo.z() + 0.2));
  w.add_box(Vec3(lo.x(), lo.y(), hi.z() - 0.2), hi);
  w.add_box(lo, Vec3(lo.x() + 0.2, hi.y(), hi.z()));
  w.add_box(Vec3(hi.x() - 0.2, lo.y(), lo.z()), hi);
  w.add_box(lo, Vec3(hi.x(), lo.y() + 0.2, hi.z()));
  w.add_box(Vec3(lo.x(), hi.y() - 0.2, lo.z()), hi);
  test::OwnedRrt r;
  rt::Rng rng(6);
  InlinePath<256> out;
  RrtConfig cfg;
  cfg.max_iterations = 500;
  planner::RrtResult res = r->plan_path(w, Vec3(2, 2, 2), Vec3(14, 14, 5), rng, out, cfg);
  EXPECT_EQ(res.status, RrtStatus::kIterationLimit);
  EXPECT_EQ(res.iterations, 500u);
  ASSERT_EQ(out.size(), 1u);
  res = r->plan_path(w, Vec3(12.1, 14, 5), Vec3(2, 2, 2), rng, out, cfg);
  EXPECT_EQ(res.status, RrtStatus::kStartBlocked);
  res = r->plan_path(w, Vec3(2, 2, 2), Vec3(25, 2, 2), rng, out, cfg);
  EXPECT_EQ(res.status, RrtStatus::kGoalBlocked);
  // Node capacity before the iteration bound.
  RrtLimits tiny;
  tiny.max_nodes = 40;
  test::OwnedRrt small(tiny);
  cfg.max_iterations = 100000;
  res = small->plan_path(w, Vec3(2, 2, 2), Vec3(14, 14, 5), rng, out, cfg);
  EXPECT_EQ(res.status, RrtStatus::kNodeLimit);
  EXPECT_EQ(res.nodes, 40u);
  // An output too small for the path.
  BoxWorld wall(Aabb{Vec3::Zero(), Vec3(20, 20, 10)}, 0.1);
  wall.set_solid_outside(true);
  wall.add_box(Vec3(9, 0, 0), Vec3(11, 18, 10));
  InlinePath<2> two;
  res = r->plan_path(wall, Vec3(2, 2, 5), Vec3(18, 2, 5), rng, two);
  EXPECT_EQ(res.status, RrtStatus::kPathOverflow);
  InlinePath<64> enough;
  res = r->plan_path(wall, Vec3(2, 2, 5), Vec3(18, 2, 5), rng, enough);
  EXPECT_TRUE(res.ok()) << planner::to_string(res.status);
}

// A wall 4 m thick with one slit two cells (0.5 m) wide through it, full height and bent twice
// (in at y = 7, along x = 10 to y = 3, out): sheets of free space as thin as Ξ^E gets beside a
// frontier, at the planner map's 0.25 m. RRT-Connect's samples rarely fall in them and its
// straight connections do not turn the corners; the grid fallback finds the way through, and
// without it the query fails.
namespace {
BoxWorld slit_world() {
  BoxWorld w(Aabb{Vec3::Zero(), Vec3(20, 10, 6)}, 0.25);
  w.set_solid_outside(true);
  w.add_box(Vec3(8, 0, 0), Vec3(9.75, 6.75, 6));
  w.add_box(Vec3(8, 7.25, 0), Vec3(9.75, 10, 6));
  w.add_box(Vec3(9.75, 0, 0), Vec3(10.25, 2.75, 6));
  w.add_box(Vec3(9.75, 7.25, 0), Vec3(10.25, 10, 6));
  w.add_box(Vec3(10.25, 0, 0), Vec3(12, 2.75, 6));
  w.add_box(Vec3(10.25, 3.25, 0), Vec3(12, 10, 6));
  return w;
}

// The goal sealed in a hollow box (13 × 13 × 8 free cells inside), in a world small enough to
// flood (40 × 40 × 20 cells of the space's resolution).
BoxWorld hollow_box_world() {
  BoxWorld w(Aabb{Vec3::Zero(), Vec3(4, 4, 2)}, 0.1);
  w.set_solid_outside(true);
  w.add_box(Vec3(2, 2, 0.5), Vec3(3.5, 3.5, 0.6));
  w.add_box(Vec3(2, 2, 1.4), Vec3(3.5, 3.5, 1.5));
  w.add_box(Vec3(2, 2, 0.5), Vec3(2.1, 3.5, 1.5));
  w.add_box(Vec3(3.4, 2, 0.5), Vec3(3.5, 3.5, 1.5));
  w.add_box(Vec3(2, 2, 0.5), Vec3(3.5, 2.1, 1.5));
  w.add_box(Vec3(2, 3.4, 0.5), Vec3(3.5, 3.5, 1.5));
  return w;
}

struct OwnedGridSearch {
  rt::MemoryBlock block;
  planner::GridSearch search;
  explicit OwnedGridSearch(std::uint32_t max_visited = 131072) {
    rt::MemoryPlan plan;
    planner::GridSearch::plan(plan, planner::GridSearchLimits{max_visited});
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver carver(plan, block);
    TAPE_ASSERT(search.init(carver, planner::GridSearchLimits{max_visited}));
    TAPE_ASSERT(carver.complete());
  }
};
}  // namespace

TEST(Rrt, GridFallbackThreadsAThinSlit) {
  const BoxWorld w = slit_world();
  test::OwnedRrt r;
  const Vec3 a(2, 2, 3), b(18, 3, 1);
  int tree_failures = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    RrtConfig cfg;
    cfg.max_iterations = 300;
    cfg.grid_fallback = false;
    InlinePath<1024> out;
    rt::Rng g1(seed);
    const bool tree_ok = r->plan_path(w, a, b, g1, out, cfg).ok();
    tree_failures += !tree_ok;
    // The same draws with the fallback: the trees do what they did, the grid answers the rest.
    cfg.grid_fallback = true;
    rt::Rng g2(seed);
    const planner::RrtResult res = r->plan_path(w, a, b, g2, out, cfg);
    ASSERT_TRUE(res.ok()) << planner::to_string(res.status) << " grid " << planner::to_string(res.grid_result.status);
    EXPECT_EQ(res.grid, !tree_ok) << seed;
    EXPECT_TRUE(planner::path_free(w, out.span()));
    EXPECT_EQ(out.front(), a);
    EXPECT_EQ(out.back(), b);
    // Through the slit: at least its corners' chain, and not much more after the rope.
    const double via = planner::distance(a, Vec3(8, 6.75, 2)) + 1.75 + 3.5 + 1.75 + planner::distance(Vec3(12, 3.25, 1), b);
    EXPECT_GE(res.length, via - 1.0);
    EXPECT_LE(res.length, via * 1.15);
  }
  EXPECT_GE(tree_failures, 6) << "the slit should defeat 300 iterations of RRT-Connect mostly";
}

TEST(GridSearch, OpenSpaceIsOneChordAndDeterministic) {
  const BoxWorld w(Aabb{Vec3::Zero(), Vec3(10, 10, 4)}, 0.1);
  OwnedGridSearch g;
  InlinePath<64> out;
  planner::GridSearchResult res = g.search.find(w, Vec3(1, 1, 1), Vec3(5, 4, 2), out);
  ASSERT_TRUE(res.ok()) << planner::to_string(res.status);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0], Vec3(1, 1, 1));
  EXPECT_EQ(out[1], Vec3(5, 4, 2));
  // Manhattan A* in open space expands the chain and little else.
  EXPECT_LE(res.expanded, 2u * res.chain);

  const BoxWorld s = slit_world();
  InlinePath<64> first, again;
  rt::AllocGuard guard;
  res = g.search.find(s, Vec3(2, 2, 3), Vec3(18, 3, 1), first);
  const planner::GridSearchResult res2 = g.search.find(s, Vec3(2, 2, 3), Vec3(18, 3, 1), again);
  EXPECT_EQ(guard.allocations(), 0u) << guard.describe();
  ASSERT_TRUE(res.ok()) << planner::to_string(res.status);
  EXPECT_TRUE(planner::path_free(s, first.span()));
  ASSERT_EQ(first.size(), again.size());
  for (std::size_t i = 0; i < first.size(); ++i) EXPECT_EQ(first[i], again[i]);
  EXPECT_EQ(res.expanded, res2.expanded);
}

TEST(GridSearch, DefinedFailures) {
  const BoxWorld w = hollow_box_world();
  const Vec3 out_side(0.5, 0.5, 1), in_side(2.75, 2.75, 1);
  OwnedGridSearch g;
  InlinePath<64> out;
  planner::GridSearchResult res = g.search.find(w, out_side, in_side, out);
  EXPECT_EQ(res.status, planner::GridSearchStatus::kNoPath);
  EXPECT_GT(res.visited, 10000u);  // it flooded the outside
  EXPECT_LT(res.visited, 32000u);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0], out_side);
  OwnedGridSearch tiny(100);
  res = tiny.search.find(w, out_side, in_side, out);
  EXPECT_EQ(res.status, planner::GridSearchStatus::kVisitLimit);
  EXPECT_EQ(res.visited, 100u);
  res = g.search.find(w, Vec3(2.05, 3, 1), out_side, out);  // in a wall
  EXPECT_EQ(res.status, planner::GridSearchStatus::kBlocked);
  res = g.search.find(w, out_side, Vec3(5, 1, 1), out);  // outside the bounds
  EXPECT_EQ(res.status, planner::GridSearchStatus::kBlocked);
  // A path with a corner does not fit two points; it fits three.
  const BoxWorld s = slit_world();
  InlinePath<2> two;
  res = g.search.find(s, Vec3(2, 2, 3), Vec3(18, 3, 1), two);
  EXPECT_EQ(res.status, planner::GridSearchStatus::kPathOverflow);
  ASSERT_EQ(two.size(), 1u);
  EXPECT_TRUE(g.search.find(s, Vec3(2, 2, 3), Vec3(18, 3, 1), out).ok());
}

// reaches(): the same search without a path, on a budget of its own. From inside a sealed pocket
// it runs dry within the pocket's cells (proof: not joined); from outside, the budget runs out.
TEST(GridSearch, ReachesProvesASealedPocketFromItsSide) {
  BoxWorld w = hollow_box_world();
  const Vec3 out_side(0.5, 0.5, 1), in_side(2.75, 2.75, 1);
  OwnedGridSearch g;
  planner::GridSearchResult res = g.search.reaches(w, in_side, out_side, 4000);
  EXPECT_EQ(res.status, planner::GridSearchStatus::kNoPath);
  EXPECT_EQ(res.visited, 13u * 13u * 8u) << "the pocket's cells, and no more";
  res = g.search.reaches(w, out_side, in_side, 4000);
  EXPECT_EQ(res.status, planner::GridSearchStatus::kVisitLimit);
  EXPECT_EQ(res.visited, 4000u);
  res = g.search.reaches(w, out_side, Vec3(3.8, 1, 1.5), 4000);
  EXPECT_TRUE(res.ok()) << planner::to_string(res.status);
  EXPECT_LT(res.visited, 4000u);
  InlinePath<64> out;
  EXPECT_TRUE(g.search.find(w, out_side, Vec3(3.8, 1, 1.5), out).ok()) << "find after reaches";
  EXPECT_EQ(out.back(), Vec3(3.8, 1, 1.5));
}

// A search that does not reach its goal says where it came nearest: from outside the sealed box,
// just outside its floor or roof (the goal's cell is 5 cells above the floor's underside, 8 from
// a side wall's face), whether the outside ran dry or the budget ran out first.
TEST(GridSearch, AFailedSearchSaysWhereItCameNearest) {
  BoxWorld w = hollow_box_world();
  const Vec3 out_side(0.5, 0.5, 1), in_side(2.75, 2.75, 1);
  OwnedGridSearch g;
  for (const std::uint32_t budget : {40000u, 4000u}) {
    const planner::GridSearchResult res = g.search.reaches(w, out_side, in_side, budget);
    EXPECT_EQ(res.status, budget == 40000u ? planner::GridSearchStatus::kNoPath : planner::GridSearchStatus::kVisitLimit);
    EXPECT_EQ(res.closest_cells, 5u) << budget;
    EXPECT_TRUE(w.point_free(res.closest));
    EXPECT_TRUE(res.closest.z() < 0.5 || res.closest.z() > 1.5) << res.closest.transpose() << ": outside the box";
    EXPECT_LE((res.closest - in_side).norm(), 0.6);
  }
  // Reached: the goal's own cell.
  const planner::GridSearchResult res = g.search.reaches(w, out_side, Vec3(3.8, 1, 1.5), 4000);
  ASSERT_TRUE(res.ok());
  EXPECT_EQ(res.closest_cells, 0u);
}

// RRT-Rope's fallback towards a goal sealed in a pocket: the same answer (no path) with the
// search from the goal's side first (RrtConfig::grid_pocket_cells), without the flood of the
// start's side. And with a grid search too small to flood the outside (as the drone's side of a
// cavity is for the default 131072 cells), only the search from the goal's side proves it: the
// search from the start alone ends at its limit, which proves nothing.
TEST(Rrt, ASealedGoalIsProvedUnreachableFromItsSide) {
  const BoxWorld w = hollow_box_world();
  const Vec3 out_side(0.5, 0.5, 1), in_side(2.75, 2.75, 1);
  test::OwnedRrt r;
  planner::RrtLimits small;
  small.grid_visited = 8192;  // the outside has ~30000 free cells
  test::OwnedRrt r_small(small);
  RrtConfig cfg;
  cfg.max_iterations = 200;
  InlinePath<1024> out;
  rt::Rng g1(1);
  cfg.grid_pocket_cells = 2048;
  const planner::RrtResult pocket = r->plan_path(w, out_side, in_side, g1, out, cfg);
  rt::Rng g2(1);
  cfg.grid_pocket_cells = 0;
  const planner::RrtResult flood = r->plan_path(w, out_side, in_side, g2, out, cfg);
  for (const planner::RrtResult* res : {&pocket, &flood}) {
    EXPECT_FALSE(res->ok());
    EXPECT_TRUE(res->grid);
    EXPECT_EQ(res->grid_result.status, planner::GridSearchStatus::kNoPath);
  }
  EXPECT_EQ(pocket.iterations, flood.iterations) << "the trees did the same";
  EXPECT_LE(pocket.grid_result.visited, 2048u);
  EXPECT_GT(flood.grid_result.visited, 10000u);
  ASSERT_EQ(out.size(), 1u);
  for (const std::uint32_t cells : {2048u, 0u}) {
    cfg.grid_pocket_cells = cells;
    rt::Rng g(1);
    const planner::RrtResult res = r_small->plan_path(w, out_side, in_side, g, out, cfg);
    EXPECT_FALSE(res.ok());
    EXPECT_EQ(res.grid_result.status,
              cells ? planner::GridSearchStatus::kNoPath : planner::GridSearchStatus::kVisitLimit)
        << cells;
  }
  // A reachable goal past a small budget: the trees fail (few iterations), and the search from
  // the start finds the way as before.
  rt::Rng g3(1);
  cfg.grid_pocket_cells = 16;
  cfg.max_iterations = 20;
  const planner::RrtResult slit = r->plan_path(slit_world(), Vec3(2, 2, 3), Vec3(18, 3, 1), g3, out, cfg);
  EXPECT_TRUE(slit.ok());
  EXPECT_TRUE(slit.grid) << "the grid fallback found it";
  EXPECT_EQ(slit.grid_result.status, planner::GridSearchStatus::kOk);
}

// A cavity is mostly rock: samples drawn until one is free (RrtConfig::free_sample_tries) waste
// fewer iterations stepping into walls than uniform samples over the bounds. A serpentine tunnel,
// 2 m wide, through a 40 × 40 × 4 m block that is three quarters rock (the legs at y 0–2, 8–10, …).
TEST(Rrt, FreeSamplesNeedFewerIterationsInRock) {
  BoxWorld tunnel(Aabb{Vec3::Zero(), Vec3(40, 40, 4)}, 0.1);
  tunnel.set_solid_outside(true);
  for (int k = 0; k < 4; ++k) {  // rock between the legs; the turns alternate ends
    const double y = 8.0 * k + 2;
    if (k % 2 == 0)
      tunnel.add_box(Vec3(0, y, 0), Vec3(38, y + 6, 4));
    else
      tunnel.add_box(Vec3(2, y, 0), Vec3(40, y + 6, 4));
  }
  test::OwnedRrt r;
  long it_free = 0, it_uniform = 0;
  int ok_free = 0, ok_uniform = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    RrtConfig cfg;
    cfg.max_iterations = 20000;
    InlinePath<1024> out;
    rt::Rng g1(seed);
    planner::RrtResult res = r->plan_path(tunnel, Vec3(1, 1, 2), Vec3(39, 33, 2), g1, out, cfg);
    ok_free += res.ok();
    it_free += res.iterations;
    if (res.ok()) {
      EXPECT_TRUE(planner::path_free(tunnel, out.span()));
    }
    cfg.free_sample_tries = 1;
    rt::Rng g2(seed);
    res = r->plan_path(tunnel, Vec3(1, 1, 2), Vec3(39, 33, 2), g2, out, cfg);
    ok_uniform += res.ok();
    it_uniform += res.iterations;
  }
  EXPECT_EQ(ok_free, 10);
  EXPECT_GE(ok_free, ok_uniform);
  std::printf("  serpentine: mean iterations %.0f with free samples, %.0f uniform\n", it_free / 10.0,
              it_uniform / 10.0);
  EXPECT_LT(it_free, it_uniform * 3 / 4);
}

TEST(Rrt, NoHeapAcrossQueries) {
  const BoxWorld w = hall(7, 25, 10);
  test::OwnedRrt r;
  test::OwnedTether scratch;
  rt::Rng pick(7);
  std::vector<std::pair<Vec3, Vec3>> queries;
  for (int q = 0; q < 5 * test::kSampleScale; ++q) {
    const Vec3 a = free_point(w, pick);
    queries.emplace_back(a, free_point(w, pick));
  }
  InlinePath<1024> out, rope, rs, ts;
  rt::AllocGuard guard;
  int ok = 0;
  for (std::size_t q = 0; q < queries.size(); ++q) {
    rt::Rng rng(99, q);
    ok += r->plan_path(w, queries[q].first, queries[q].second, rng, out).ok();
    planner::rope_shortcut(w, out.span(), rope, rs);
    planner::tether_shortcut(w, out.span(), scratch.model, ts);
  }
  EXPECT_EQ(guard.allocations(), 0u) << guard.describe();
  EXPECT_EQ(ok, static_cast<int>(queries.size()));
}

// Same inputs, same outputs on every architecture (DESIGN.md §4): a digest of an RRT-Rope path and
// of a tether state after a flight, printed so the host and the aarch64 (qemu) runs can be
// compared; within one run the digest must also be stable.
namespace {
std::uint64_t fnv(std::uint64_t h, const Vec3& v) {
  for (int k = 0; k < 3; ++k) {
    const double d = v[k];
    unsigned char b[sizeof d];
    std::memcpy(b, &d, sizeof d);
    for (unsigned char c : b) h = (h ^ c) * 1099511628211ull;
  }
  return h;
}
std::uint64_t digest_run() {
  const BoxWorld w = hall(11, 25, 10);
  test::OwnedRrt r;
  std::uint64_t h = 1469598103934665603ull;
  rt::Rng pick(11);
  for (int q = 0; q < 8; ++q) {
    rt::Rng rng(123, static_cast<std::uint64_t>(q));
    InlinePath<1024> out;
    const Vec3 a = free_point(w, pick);  // sequenced: argument order is unspecified
    const Vec3 b = free_point(w, pick);
    r->plan_path(w, a, b, rng, out);
    for (const Vec3& p : out) h = fnv(h, p);
  }
  rt::Rng rng(5, 7);
  test::HallSpec hs;
  hs.beams = 2;
  const BoxWorld t = test::make_hall(rng, hs);
  const std::vector<Vec3> flight = test::random_flight(t, rng, hs.home, test::FlightSpec{});
  test::OwnedTether m;
  m->reset(hs.home);
  for (std::size_t i = 1; i < flight.size(); ++i) m->update(t, flight[i]);
  for (const auto& c : m->contacts()) h = fnv(h, c.p);
  return h;
}
}  // namespace

TEST(Determinism, DigestOfPlansAndTether) {
  const std::uint64_t a = digest_run(), b = digest_run();
  EXPECT_EQ(a, b);
  std::printf("  determinism digest (compare across architectures): %016llx\n",
              static_cast<unsigned long long>(a));
}
