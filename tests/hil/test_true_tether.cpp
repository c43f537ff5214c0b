// The true taut tether against analytic taut lengths: a wrap around one box edge (level and with a
// height difference: the unfolded length), two edges, unwrapping on the way back, and a pocket
// entered and left (errors printed), and random flights among walls flown back, which must unwind;
// against the exact taut string on pillar halls; and two hooks read off missions, which must come off.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <vector>

#include "sim/true_tether.h"
#include "sim/world.h"
#include "random_world.h"
#include "sim_fixture.h"
#include "string_pull.h"
#include "tape/rt/prng.h"

using namespace tape;
using namespace tape::hil;

namespace {

void fly(TrueTether& t, const Vec3& a, const Vec3& b, double step = 0.1) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
  for (int i = 1; i <= n; ++i) t.step(a + (b - a) * (static_cast<double>(i) / n));
}

double cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// A 20 × 20 × 6 m room with a 4 × 4 m column from floor to ceiling, corner at (8, 8).
std::unique_ptr<World> column_room(double res) {
  return tape::test::box_world(Vec3(20, 20, 6), res, Vec3(4, 10, 3), {{Vec3(8, 8, -1), Vec3(12, 12, 7)}});
}

// A built-in world (the hook below was read off one of its missions).
std::unique_ptr<World> builtin(const char* name, int seed) {
  WorldOptions o;
  o.seed = static_cast<std::uint64_t>(seed);
  std::string err;
  auto w = make_world(name, o, &err);
  EXPECT_TRUE(w) << name << ": " << err;
  return w;
}

}  // namespace

TEST(TrueTether, StraightLineOfSight) {
  auto w = column_room(0.25);
  ASSERT_TRUE(w);
  TrueTether t(w->truth(), Vec3(4, 10, 3));
  EXPECT_DOUBLE_EQ(t.length(), 0.0);
  fly(t, Vec3(4, 10, 3), Vec3(4, 2, 3));
  fly(t, Vec3(4, 2, 3), Vec3(16, 2, 2));
  EXPECT_NEAR(t.length(), (Vec3(16, 2, 2) - Vec3(4, 10, 3)).norm(), 1e-9);
  EXPECT_EQ(t.contact_count(), 0u);
  EXPECT_EQ(t.polyline().size(), 2u);
}

TEST(TrueTether, WrapAroundOneEdge) {
  for (double res : {0.25, 0.1}) {
    auto w = column_room(res);
    ASSERT_TRUE(w);
    for (double dz : {0.0, 3.0}) {
      const Vec3 home(4, 10, 1.5), drone(14, 6, 1.5 + dz);
      TrueTether t(w->truth(), home);
      const double t0 = cpu_s();
      fly(t, home, Vec3(4, 4, 1.5 + dz));
      fly(t, Vec3(4, 4, 1.5 + dz), Vec3(14, 4, 1.5 + dz));
      fly(t, Vec3(14, 4, 1.5 + dz), drone);
      const double us = 1e6 * (cpu_s() - t0) / static_cast<double>(t.stats().steps);
      // Unfolded about the edge x = 8, y = 8: L = sqrt((|h - e| + |e - d|)² + dz²) in the plane.
      const Eigen::Vector2d e(8, 8);
      const double flat = (home.head<2>() - e).norm() + (e - drone.head<2>()).norm();
      const double exact = std::hypot(flat, dz);
      std::printf("edge wrap at %.2f m, dz %.1f: L %.4f, exact %.4f, error %+.4f m, %zu contact(s), %.1f us/step\n", res, dz,
                  t.length(), exact, t.length() - exact, t.contact_count(), us);
      EXPECT_NEAR(t.length(), exact, res) << "within a voxel";
      EXPECT_GE(t.length(), exact - 1e-6) << "never shorter than the taut length";
      ASSERT_EQ(t.contact_count(), 1u);
      const Vec3 c = t.contacts()[0];
      EXPECT_NEAR(c.x(), 8.0, 2 * res);
      EXPECT_NEAR(c.y(), 8.0, 2 * res);
      EXPECT_GE(t.max_length(), t.length());
    }
  }
}

TEST(TrueTether, TwoEdgesAndUnwrappingOnTheWayBack) {
  auto w = column_room(0.25);
  ASSERT_TRUE(w);
  const Vec3 home(4, 10, 3), drone(16, 10, 3);
  TrueTether t(w->truth(), home);
  fly(t, home, Vec3(4, 4, 3));
  fly(t, Vec3(4, 4, 3), Vec3(16, 4, 3));
  fly(t, Vec3(16, 4, 3), drone);
  const double exact = (Vec3(8, 8, 3) - home).norm() + 4.0 + (drone - Vec3(12, 8, 3)).norm();
  std::printf("two edges: L %.4f, exact %.4f, error %+.4f m\n", t.length(), exact, t.length() - exact);
  EXPECT_NEAR(t.length(), exact, 0.25);
  EXPECT_EQ(t.contact_count(), 2u);
  const double max_out = t.max_length();
  // Back the same way: the tether unwraps to the straight line.
  fly(t, drone, Vec3(16, 4, 3));
  fly(t, Vec3(16, 4, 3), Vec3(4, 4, 3));
  fly(t, Vec3(4, 4, 3), Vec3(5, 9, 3));
  EXPECT_NEAR(t.length(), (Vec3(5, 9, 3) - home).norm(), 1e-9);
  EXPECT_EQ(t.contact_count(), 0u);
  EXPECT_DOUBLE_EQ(t.max_length(), max_out);
  // Around the other side instead: the tether wraps the column the other way, not back.
  TrueTether u(w->truth(), home);
  fly(u, home, Vec3(4, 4, 3));
  fly(u, Vec3(4, 4, 3), Vec3(16, 4, 3));
  fly(u, Vec3(16, 4, 3), Vec3(16, 16, 3));
  fly(u, Vec3(16, 16, 3), Vec3(6, 16, 3));
  // Taut: home → (8, 8) → (12, 8) → (12, 12) → drone.
  const double wrapped = (Vec3(8, 8, 3) - home).norm() + 4 + 4 + (Vec3(6, 16, 3) - Vec3(12, 12, 3)).norm();
  std::printf("three edges (all the way round): L %.4f, exact %.4f, error %+.4f m\n", u.length(), wrapped, u.length() - wrapped);
  EXPECT_NEAR(u.length(), wrapped, 0.3);
  EXPECT_EQ(u.contact_count(), 3u);
}

TEST(TrueTether, APocketEnteredAndLeft) {
  // A room with a side pocket behind a bend: x 0–12, y 0–8 plus a passage at x 9–11 going up
  // from y = 8 to 14 and a chamber x 3–11, y 12–14 to the left of it.
  WorldOptions o;
  WorldBuilder b("pocket", {Vec3(-1, -1, -1), Vec3(13, 15, 5)}, o);
  b.carve(Shape::box({Vec3(0, 0, 0), Vec3(12, 8, 4)}));
  b.carve(Shape::box({Vec3(9, 7, 0), Vec3(11, 14, 4)}));
  b.carve(Shape::box({Vec3(3, 12, 0), Vec3(11, 14, 4)}));
  std::string err;
  const Vec3 home(2, 2, 2);
  auto w = b.build(home, std::nullopt, Entrance{}, -std::numeric_limits<double>::infinity(), &err);
  ASSERT_TRUE(w) << err;
  TrueTether t(w->truth(), home);
  fly(t, home, Vec3(10, 4, 2));
  fly(t, Vec3(10, 4, 2), Vec3(10, 13, 2));
  fly(t, Vec3(10, 13, 2), Vec3(4, 13, 2));
  // In the chamber: wrapped round the passage's inner corner (9, 8) and the chamber's (9, 12).
  const double inside = (Vec3(9, 8, 2) - home).norm() + 4.0 + (Vec3(4, 13, 2) - Vec3(9, 12, 2)).norm();
  std::printf("pocket: inside L %.4f, exact %.4f, error %+.4f m, %zu contacts\n", t.length(), inside, t.length() - inside,
              t.contact_count());
  EXPECT_NEAR(t.length(), inside, 0.3);
  EXPECT_EQ(t.contact_count(), 2u);
  // Out again and to a point in the room: the tether is straight again.
  fly(t, Vec3(4, 13, 2), Vec3(10, 13, 2));
  fly(t, Vec3(10, 13, 2), Vec3(10, 6, 2));
  fly(t, Vec3(10, 6, 2), Vec3(7, 5, 3));
  std::printf("pocket: left, L %.4f, |home - drone| %.4f\n", t.length(), (Vec3(7, 5, 3) - home).norm());
  EXPECT_NEAR(t.length(), (Vec3(7, 5, 3) - home).norm(), 1e-9);
  EXPECT_EQ(t.contact_count(), 0u);
}

TEST(TrueTether, BoundedWorkAndSettle) {
  auto w = column_room(0.25);
  ASSERT_TRUE(w);
  TrueTetherConfig c;
  c.max_checks = 8;  // starved: converges over more steps
  TrueTether t(w->truth(), Vec3(4, 10, 3), c);
  fly(t, Vec3(4, 10, 3), Vec3(4, 4, 3));
  fly(t, Vec3(4, 4, 3), Vec3(14, 4, 3));
  t.step(Vec3(14, 6, 3));  // a big step: one step's work cannot finish
  EXPECT_LE(t.stats().checks, 8 * t.stats().steps);
  const double before = t.length();
  t.settle(20000);
  const double exact = (Vec3(8, 8, 3) - Vec3(4, 10, 3)).norm() + (Vec3(14, 6, 3) - Vec3(8, 8, 3)).norm();
  EXPECT_LE(t.length(), before + 1e-12);
  EXPECT_NEAR(t.length(), exact, 0.25);
  t.reset(Vec3(1, 1, 1));
  EXPECT_EQ(t.polyline().size(), 1u);
  EXPECT_DOUBLE_EQ(t.max_length(), 0.0);
}

// Random flights among pillars and walls from floor to ceiling whose faces lie on voxel
// boundaries, then the same flight backwards: the taut string is then unique in its homotopy
// class, the reversed flight's class is trivial, so the tether must come home straight. Contacts
// end up on voxel edges, where rounding decides whether a ray along a face is free. (Among blocks
// with free ends — a short pillar, a bar, a shelf — some flights do not unwind: 43 of 200 without
// the release of folds over runs of vertices, 26 of 200 with it. A taut string in 3D is a local
// minimum that depends on its history, and whether those are that or errors of the true tether
// is not settled; see hil/STUDY_LOG.md.)
TEST(TrueTether, EveryFlightFlownBackUnwindsCompletely) {
  const double res = 0.25;
  auto w = tape::test::box_world(Vec3(12, 12, 5), res, Vec3(1, 1, 1),
                                 {{Vec3(3, 3, -1), Vec3(4, 4, 6)},
                                  {Vec3(6, 2, -1), Vec3(7.25, 5, 6)},
                                  {Vec3(3, 7, -1), Vec3(8, 7.5, 6)},
                                  {Vec3(8.5, 8.5, -1), Vec3(9.5, 9.5, 6)},
                                  {Vec3(5, 5.5, -1), Vec3(5.75, 9, 6)}},
                                 0.25);
  ASSERT_TRUE(w);
  const Vec3 home(1, 1, 1);
  int failed = 0, wrapped = 0;
  const int flights = 60;
  for (int f = 0; f < flights; ++f) {
    rt::Rng rng(static_cast<std::uint64_t>(f) + 1);
    std::vector<Vec3> route{home};
    while (route.size() < 12) {
      const Vec3 q = test::uniform_in(rng, Vec3(0.2, 0.2, 0.2), Vec3(11.8, 11.8, 4.8));
      if (w->xi().segment_free(route.back(), q)) route.push_back(q);
    }
    TrueTether t(w->truth(), home);
    for (std::size_t i = 1; i < route.size(); ++i) fly(t, route[i - 1], route[i], 0.07);
    const double out = t.length(), straight = (route.back() - home).norm();
    if (out > straight + 0.5) ++wrapped;
    for (std::size_t i = route.size() - 1; i >= 1; --i) fly(t, route[i], route[i - 1], 0.07);
    if (t.length() > 1e-6) {
      ++failed;
      std::printf("flight %d: back home with %.3f m out (%zu contacts; out there %.2f m, straight %.2f m)\n", f,
                  t.length(), t.contact_count(), out, straight);
    }
  }
  std::printf("%d of %d flights wrapped a block; %d did not unwind\n", wrapped, flights, failed);
  EXPECT_GT(wrapped, flights / 3) << "the flights must wrap blocks to test anything";
  EXPECT_EQ(failed, 0);
}

// A loop round a thin floor-to-ceiling pillar with both legs running back towards home is a
// real wrap: the string turns back on two or more contacts close together, the fold over a run
// of contacts (release_span) must not take it off (the fan from its probe over the run crosses
// the pillar), and neither the drone flown back nor settle() may. Pillars of one and two voxels,
// at three heights of the flight.
TEST(TrueTether, ALoopRoundAThinPillarStays) {
  const double res = 0.25;
  for (const double width : {0.25, 0.5}) {
    auto w = tape::test::box_world(Vec3(12, 10, 5), res, Vec3(2, 5, 2.5), {{Vec3(6, 5, -1), Vec3(6 + width, 5 + width, 6)}},
                                   0.25);
    ASSERT_TRUE(w);
    for (const double z : {1.5, 2.5, 3.5}) {
      const Vec3 home(2, 5.1, z);
      TrueTether t(w->truth(), home);
      const Vec3 route[] = {home, Vec3(8, 4.2, z), Vec3(8, 6.2, z), Vec3(3, 5.4, z)};
      for (std::size_t i = 1; i < std::size(route); ++i) fly(t, route[i - 1], route[i], 0.07);
      t.settle(4000);
      // Round the pillar and back: at least the two legs out to the pillar's near face.
      const double legs = (6.0 - home.x()) + (6.0 - route[3].x());
      EXPECT_GT(t.length(), legs) << "width " << width << " z " << z << ": the loop came off the pillar";
      EXPECT_GE(t.contact_count(), 2u) << "width " << width << " z " << z;
      EXPECT_EQ(t.stats().span_folds, 0u) << "width " << width << " z " << z;
    }
  }
}

// Against the exact taut string (tests/planner/support: taut_pillars, the 2D homotopic shortest
// path among disjoint floor-to-ceiling box pillars, lifted in z) on seeded pillar halls whose
// boxes lie on the voxel grid, so that the truth's voxels and the exact boxes are the same rock.
// The truth holds a string homotopic to the flight, so it can only be longer: shorter by more than
// rounding would be a homotopy jump. How much longer it ends is the error of its string pulling.
TEST(TrueTether, PillarHallsAgainstTheExactTautString) {
  const double res = 0.25;
  double sum_rel = 0, max_rel = 0, min_err = 0;
  int n = 0;
  for (int seed = 1; seed <= 12; ++seed) {
    rt::Rng rng(static_cast<std::uint64_t>(seed), 7);
    tape::test::HallSpec hs;
    hs.beams = 0;
    hs.pillar_gap = 0.8;  // still disjoint once snapped out to the voxels
    hs.resolution = res;
    hs.home = Vec3(1.125, 1.125, 1.125);
    const tape::test::BoxWorld drawn = tape::test::make_hall(rng, hs);
    tape::test::BoxWorld exact(drawn.bounds(), res);
    exact.set_solid_outside(true);
    std::vector<hil::Aabb> solids;
    for (const tape::test::Box& b : drawn.boxes()) {
      // Snapped out to the voxels, floor to ceiling and beyond.
      const Vec3 lo = (b.aabb.lo / res).array().floor().matrix() * res, hi = (b.aabb.hi / res).array().ceil().matrix() * res;
      const hil::Aabb box{Vec3(lo.x(), lo.y(), -1.0), Vec3(hi.x(), hi.y(), hs.size.z() + 1.0)};
      exact.add_box(box.lo, box.hi);
      solids.push_back(box);
    }
    auto w = tape::test::box_world(hs.size, res, hs.home, solids, 0.25);
    ASSERT_TRUE(w);
    tape::test::FlightSpec fs;
    fs.steps = 300;
    const std::vector<Vec3> flight = tape::test::random_flight(exact, rng, hs.home, fs);
    TrueTether t(w->truth(), hs.home);
    for (std::size_t i = 1; i < flight.size(); ++i) fly(t, flight[i - 1], flight[i], 0.1);
    t.settle(20000);
    const tape::test::Taut2D taut = tape::test::taut_pillars(exact, flight);
    ASSERT_TRUE(taut.ok) << seed;
    const double err = t.length() - taut.length;
    SCOPED_TRACE(seed);
    EXPECT_GE(err, -0.01) << "shorter than the taut string: a homotopy jump";
    min_err = std::min(min_err, err);
    sum_rel += err / std::max(taut.length, 1.0);
    max_rel = std::max(max_rel, err / std::max(taut.length, 1.0));
    ++n;
    std::printf("  seed %2d: truth %7.2f m (%zu contacts), exact %7.2f m (%d bends)\n", seed, t.length(),
                t.contact_count(), taut.length, taut.bends);
  }
  std::printf("truth vs exact taut string, %d pillar halls: error mean %.2f %%, max %.2f %%, min %+.3f m\n", n,
              100 * sum_rel / n, 100 * max_rel, min_err);
  // Measured: mean +2.5 %, max +5.3 % (contacts held on the faces next to a corner, each holding
  // the other; slides along the world axes bring it to +0.05 %, but were not kept: hil/STUDY_LOG.md).
  EXPECT_LE(sum_rel / n, 0.04);
  EXPECT_LE(max_rel, 0.08);
}

// stope-large seed 3 (stop 23): the drone flew over a step of the roof and down past it, and the
// truth's vertex stayed in the step, where its chord direction points into the rock, paying out
// 25 m more than the planner's model, which let go. Here the rock within a metre of that vertex
// (the truth's voxels, copied into a box world so that no world generator is involved: read off
// the built world, the case came off on x86-64 but not on aarch64, whose generator then built a
// different world; hil/STUDY_LOG.md, stop 25) and the string's two legs,
// cut to 2 m along their directions. Without the detours the vertex stays; with them a move of
// one voxel sweeps free area and frees the chord triangle, and the string straightens.
TEST(TrueTether, AVertexInAStepOfTheRockComesOff) {
  const char* const rock[9][9] = {  // [z][y], x along each string; voxel (0, 0, 0) at (1, 1, 1)
      {"####.....", ".##......", ".###.....", ".........", ".........", ".........", ".........", ".........", "........."},  // z 0
      {"####.....", "###......", "####.....", "####.....", ".........", ".........", ".........", ".........", "........."},  // z 1
      {"####.....", "####.....", "####.....", "####.....", "##.......", ".........", ".........", ".........", "........."},  // z 2
      {"####.....", "####.....", "####.....", "####.....", "####.....", "##.......", ".....#...", "......###", ".......##"},  // z 3
      {"####.....", "####.....", "####.....", "####.....", "####.....", "#####....", "######...", "..#######", "...######"},  // z 4
      {"####.....", "####.....", "####.....", "####.....", "####.....", "#####....", "######...", "#########", "#########"},  // z 5
      {"####.....", "####.....", "####.....", "####.....", "####.....", "#####....", "######...", "#########", "#########"},  // z 6
      {"####.....", "###......", "####.....", "####.....", "####.....", "#####....", "#####....", "#####....", "#####...."},  // z 7
      {".........", ".........", ".........", "#........", "#........", "#........", "##.......", "###......", "###......"},  // z 8
  };
  std::vector<hil::Aabb> solids;
  for (int z = 0; z < 9; ++z)
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 9; ++x)
        if (rock[z][y][x] == '#') {
          const Vec3 lo = Vec3::Constant(1.0) + 0.25 * Vec3(x, y, z);
          solids.push_back({lo, lo + Vec3::Constant(0.25)});
        }
  const Vec3 v(2.0426, 2.2425, 2.0256);  // the vertex in the step
  const Vec3 a = v + 2.0 * Vec3(-0.84343, 0.15074, -0.51565), d = v + 2.0 * Vec3(0.25179, -0.57854, -0.77581);
  auto w = tape::test::box_world(Vec3::Constant(4.25), 0.25, a, solids, 0.25);
  ASSERT_TRUE(w);
  ASSERT_TRUE(w->truth().segment_free(a, v) && w->truth().segment_free(v, d));
  const double chord = (d - a).norm();
  for (int on = 0; on < 2; ++on) {
    TrueTetherConfig c;
    c.detour_checks = on ? 24 : 0;
    TrueTether t(w->truth(), a, c);
    t.assign({a, v, d});
    t.settle(20000);
    SCOPED_TRACE(on);
    if (on) {
      EXPECT_LT(t.length(), chord + 1e-6) << "with the detours it comes off, and the tether is straight";
      EXPECT_EQ(t.contact_count(), 0u);
      EXPECT_GE(t.stats().detours, 1u);
    } else {
      EXPECT_GT(t.length(), chord + 1.0) << "the scenario: without the detours the vertex stays in the step";
    }
  }
}

// stope-incline seed 4 (stop 21's diagnosis): the truth came home with a fold of three vertices
// within 0.2 m round the tip of a rock knob at the tunnel mouth, both legs back to home, where
// the planner's model let go. Settling that string (read off the mission) without the detours it
// stays; with them the run is drawn off the knob's tip and the string straightens.
TEST(TrueTether, AFoldRoundAKnobsTipComesOff) {
  auto w = builtin("stope-incline", 4);
  ASSERT_TRUE(w);
  const std::vector<Vec3> hooked = {Vec3(0, 0, 2), Vec3(8.57665, -1.75410, 3.75412), Vec3(8.75004, -1.82736, 3.75003),
                                    Vec3(8.75000, -1.74996, 3.70015), Vec3(-0.45792, -0.11000, 1.89607)};
  const double chord = (hooked.back() - hooked.front()).norm();
  for (int on = 0; on < 2; ++on) {
    TrueTetherConfig c;
    c.detour_checks = on ? 24 : 0;
    TrueTether t(w->truth(), hooked.front(), c);
    t.assign(hooked);
    EXPECT_GT(t.length(), 18.0);
    t.settle(20000);
    SCOPED_TRACE(on);
    if (on) {
      EXPECT_LT(t.length(), chord + 1e-6);
      EXPECT_EQ(t.contact_count(), 0u);
      EXPECT_GE(t.stats().detours, 1u);
    } else {
      EXPECT_GT(t.length(), 18.0) << "the scenario: without the detours the fold stays";
    }
  }
}
