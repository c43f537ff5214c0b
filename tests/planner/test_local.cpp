// The local planner (Alg. 3) on a planner map: the way home brings the tether home too.
#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <span>

#include "map_fixture.h"
#include "tape/planner/local_planner.h"
#include "tape/planner/tether.h"

using namespace tape;
using namespace tape::planner;

namespace {

using Hall = tape::test::PillarHall;

struct Planner {
  rt::MemoryPlan plan;
  rt::MemoryBlock block;
  LocalPlanner local;
  TetherModel tether;
  Planner() {
    LocalLimits l;
    LocalPlanner::plan(plan, l);
    TetherModel::plan(plan, l.tether);
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver c(plan, block);
    EXPECT_TRUE(local.init(c, l) && tether.init(c, l.tether) && c.complete()) << c.error();
  }
};

// The tether model flown along the polyline in 0.1 m steps.
void wind(TetherModel& tether, const PlannerMap& map, std::span<const Vec3> flight) {
  for (std::size_t i = 1; i < flight.size(); ++i) {
    const Vec3 a = flight[i - 1], q = flight[i];
    const int n = static_cast<int>(std::ceil((q - a).norm() / 0.1));
    for (int k = 1; k <= n; ++k) tether.update(map.obstacles(), a + (q - a) * (static_cast<double>(k) / n));
  }
}

OptionScore score(double f, double end_length) {
  OptionScore s;
  s.built = s.ok = true;
  s.f = f;
  s.end_length = end_length;
  return s;
}

}  // namespace

TEST(LocalPlanner, OnTheWayHomeRecoveringTheTetherRanksFirst) {
  Planner p;
  const OptionScore wrapped = score(200.0, 12.0), home = score(300.0, 0.4);
  EXPECT_TRUE(p.local.ranks_before(wrapped, home, false));  // exploring: f alone
  EXPECT_TRUE(p.local.ranks_before(home, wrapped, true));   // the way home: tether home first
  EXPECT_FALSE(p.local.ranks_before(wrapped, home, true));
  // Within a class, f with the margin.
  EXPECT_TRUE(p.local.ranks_before(score(100.0, 0.0), score(103.0, 0.0), true, 0.02));
  EXPECT_FALSE(p.local.ranks_before(score(100.0, 0.0), score(101.0, 0.0), true, 0.02));
}

// Wrapped once round the pillar and back beside home: straight home is short but leaves the loop
// round the pillar, so is the way back through the contacts once the rope shortcut has cut it (it
// checks segments, not homotopy); the flight reversed (the retrace, in T^t_HG's slot on the way
// home, as the explorer passes its breadcrumbs) brings the tether in and must be the plan home.
TEST(LocalPlanner, TheWayHomeUnwindsAPillar) {
  Hall h;
  Planner p;
  const Vec3 home(2, 6, 2);
  p.tether.reset(home);
  const Vec3 flight[] = {home, Vec3(10, 3, 2), Vec3(13, 3, 2), Vec3(13, 9, 2), Vec3(10, 9, 2), Vec3(4, 8, 2)};
  wind(p.tether, h.map, flight);
  const Vec3 at = flight[std::size(flight) - 1];
  ASSERT_GT(p.tether.length(), 15.0);
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const LocalPlan& lp = p.local.plan(h.map, p.tether, at, home, true, seed, flight);
    ASSERT_TRUE(lp.ok) << seed;
    const OptionScore& g = lp.options[static_cast<int>(PathOption::kG)];
    const OptionScore& s = lp.options[static_cast<int>(lp.chosen)];
    EXPECT_GT(g.end_length, 10.0) << "straight home leaves the loop";
    EXPECT_EQ(lp.chosen, PathOption::kHGt) << seed;
    EXPECT_LE(s.end_length, 2.0) << seed;
    EXPECT_EQ(s.end_contacts, 1u) << seed;
  }
}

// Exploring, every option ends at the goal. With no way there (here: inside the pillar), the
// options through the contacts must fail too, not end at home: they did, and won on f, being
// the shortest, so the drone flew home and back (stope-narrow seed 1, 600 s).
TEST(LocalPlanner, AnOptionThatCannotReachTheGoalFails) {
  Hall h;
  Planner p;
  const Vec3 home(2, 6, 2);
  p.tether.reset(home);
  const Vec3 flight[] = {home, Vec3(10, 3, 2), Vec3(13, 3, 2), Vec3(13, 9, 2)};
  wind(p.tether, h.map, flight);
  ASSERT_GT(p.tether.contact_count(), 1u) << "the contact options are built";
  const Vec3 at = flight[std::size(flight) - 1];
  const LocalPlan& no = p.local.plan(h.map, p.tether, at, Vec3(10, 6, 2), false, 1);
  EXPECT_FALSE(no.ok);
  EXPECT_TRUE(no.options[static_cast<int>(PathOption::kCPG)].built);
  for (int o = 0; o < kPathOptions; ++o) EXPECT_FALSE(no.options[o].ok) << to_string(static_cast<PathOption>(o));
  // A reachable goal: every option that is ok ends there.
  const Vec3 goal(17, 9, 2);
  const LocalPlan& yes = p.local.plan(h.map, p.tether, at, goal, false, 1);
  ASSERT_TRUE(yes.ok);
  for (int o = 0; o < kPathOptions; ++o)
    if (yes.options[o].ok) {
      const auto path = p.local.option_path(static_cast<PathOption>(o));
      EXPECT_LT((path.back() - goal).norm(), 1e-9) << to_string(static_cast<PathOption>(o));
    }
}

// Objective (2): exploring, an option that needs more tether than L_MAX ranks after one that does
// not, whatever f; when every option does, there is no plan (beyond the tether). On the way home
// L_MAX does not refuse anything.
TEST(LocalPlanner, ExploringBeyondLMaxIsRefused) {
  Planner p;
  OptionScore over = score(100.0, 0.0), within = score(400.0, 0.0);
  over.over = true;
  EXPECT_TRUE(p.local.ranks_before(within, over, false));
  EXPECT_FALSE(p.local.ranks_before(over, within, false));
  EXPECT_TRUE(p.local.ranks_before(over, within, true)) << "the way home: f alone";

  Hall h;
  const Vec3 home(2, 6, 2), goal(17, 6, 2);  // behind the pillar: ≥ 15 m of tether there
  p.tether.reset(home);
  LocalConfig c = p.local.config();
  c.l_max = 30.0;
  p.local.set_config(c);
  const LocalPlan& ok = p.local.plan(h.map, p.tether, home, goal, false, 1);
  ASSERT_TRUE(ok.ok);
  EXPECT_FALSE(ok.beyond_tether);
  EXPECT_LE(ok.options[static_cast<int>(ok.chosen)].max_length, 30.0);
  c.l_max = 12.0;
  p.local.set_config(c);
  const LocalPlan& no = p.local.plan(h.map, p.tether, home, goal, false, 1);
  EXPECT_FALSE(no.ok);
  EXPECT_TRUE(no.beyond_tether);
  for (const OptionScore& s : no.options)
    if (s.built && s.ok) {
      EXPECT_TRUE(s.over);
    }
  c.options = false;  // the T_G-only baselines fly unconstrained, as in the paper
  p.local.set_config(c);
  EXPECT_TRUE(p.local.plan(h.map, p.tether, home, goal, false, 1).ok);
}

// Leaving out the predictions of options that cannot be chosen changes no choice: flown out round
// the pillar to several places, exploring to goals on both sides and coming home, with and without
// a tight L_MAX, the plan with pruning equals the plan with every option predicted, and each
// pruned option's bound is at most the f its prediction gives.
TEST(LocalPlanner, PruningPredictionsChangesNoChoice) {
  Hall h;
  Planner on, off;
  const Vec3 home(2, 6, 2);
  const Vec3 flights[][4] = {{home, Vec3(10, 3, 2), Vec3(13, 3, 2), Vec3(13, 9, 2)},
                             {home, Vec3(10, 9, 2), Vec3(13, 9, 2), Vec3(13, 3, 2)},
                             {home, Vec3(5, 2, 2), Vec3(15, 2, 2), Vec3(18, 6, 2)},
                             {home, Vec3(10, 3, 1), Vec3(12, 4, 3), Vec3(12, 8, 1)}};
  const Vec3 goals[] = {Vec3(17, 9, 2), Vec3(4, 10, 2), Vec3(18, 2, 3), Vec3(8, 8, 1), home};
  std::uint64_t pruned = 0, cases = 0;
  for (const double l_max : {1e9, 20.0})
    for (const auto& flight : flights)
      for (const Vec3& goal : goals)
        for (std::uint64_t seed = 1; seed <= 3; ++seed) {
          LocalConfig c = on.local.config();
          c.l_max = l_max;
          on.local.set_config(c);
          c.prune_predictions = false;
          off.local.set_config(c);
          for (Planner* p : {&on, &off}) {
            p->tether.reset(home);
            wind(p->tether, h.map, flight);
          }
          const Vec3 at = flight[3];
          const bool rth = goal == home;
          const LocalPlan& a = on.local.plan(h.map, on.tether, at, goal, rth, seed, flight);
          const LocalPlan& b = off.local.plan(h.map, off.tether, at, goal, rth, seed, flight);
          ++cases;
          ASSERT_EQ(b.predictions_pruned, 0u);
          pruned += a.predictions_pruned;
          EXPECT_EQ(a.ok, b.ok) << cases;
          EXPECT_EQ(a.beyond_tether, b.beyond_tether) << cases;
          if (!a.ok || !b.ok) continue;
          EXPECT_EQ(a.chosen, b.chosen) << cases;
          EXPECT_EQ(a.options[static_cast<int>(a.chosen)].f, b.options[static_cast<int>(b.chosen)].f) << cases;
          for (int o = 0; o < kPathOptions; ++o)
            if (a.options[o].pruned) {
              EXPECT_TRUE(b.options[o].ok) << cases;
              EXPECT_LE(a.options[o].f, b.options[o].f) << cases << " " << o;
            }
        }
  EXPECT_GT(pruned, 10u) << "the cases exercise the pruning";
}

// Exploring to a goal in a free pocket sealed off in the rock: T_G's trees miss, its grid search
// runs dry (no chain of free cells), and τ2 from home is not tried — it would cost a second full
// RRT and grid search for an answer already known. The goal fails as unreachable, not beyond the
// tether.
TEST(LocalPlanner, AGoalCutOffFromTheDroneIsNotTriedFromHome) {
  test::MapFixture m(test::box_limits(20, 12, 4, 0.25, 0.5));
  m.fill(Vec3(0, 0, 0), Vec3(20, 12, 4), Occupancy::kOccupied);
  m.fill(Vec3(0.3, 0.3, 0.3), Vec3(13.7, 11.7, 3.7), Occupancy::kFree);
  m.fill(Vec3(15.3, 3.3, 0.3), Vec3(19.7, 8.7, 3.7), Occupancy::kFree);  // the pocket, behind 1.6 m of rock
  Planner p;
  const Vec3 home(2, 6, 2), at(10, 3, 2), pocket(17.5, 6, 2);
  p.tether.reset(home);
  const Vec3 flight[] = {home, at};
  wind(p.tether, m.map, flight);
  ASSERT_TRUE(m.map.xi().point_free(pocket));
  const LocalPlan& no = p.local.plan(m.map, p.tether, at, pocket, false, 1);
  EXPECT_FALSE(no.ok);
  EXPECT_TRUE(no.goal_unreachable);
  EXPECT_FALSE(no.beyond_tether);
  EXPECT_EQ(no.rrt_queries, 1u) << "T_G only: τ2 and the ways through home were not tried";
  EXPECT_GT(no.from_home_length, 1e299);
  // A goal in the hall: reachable, and τ2 is built.
  const LocalPlan& yes = p.local.plan(m.map, p.tether, at, Vec3(12, 10, 2), false, 1);
  EXPECT_TRUE(yes.ok);
  EXPECT_FALSE(yes.goal_unreachable);
  EXPECT_LT(yes.from_home_length, 1e299);
}

// The flight went round the pillar through a gap between it and a rock wall that the map later
// found only 0.5 m wide: free in the obstacle view, but no Ξ^E voxel in it (robot radius 0.5 m).
// Every Ξ^E bridge for the gap's chord goes round the pillar or the wall the other way, so none
// is kept, and without tight chords no retrace can be built: on the way home the options left
// wound the tether (hall-cluttered seed 12 with goals held by place: 58 m of 53). With
// LocalConfig::tight_chords the chord is kept as flown, named in tight_chords(), and the retrace
// brings the tether home.
TEST(LocalPlanner, AGapThatNarrowedIsRetracedThroughAsATightChord) {
  Hall h;
  h.fill(Vec3(8, 3.5, 0), Vec3(12, 4.4, 4), Occupancy::kOccupied);  // the wall: y ≤ 4.5, the pillar y ≥ 5
  Planner p;
  const Vec3 home(2, 6, 2), in(7.5, 4.7, 2), out(12.5, 4.7, 2);
  ASSERT_TRUE(h.map.obstacles().segment_free(in, out));
  ASSERT_FALSE(h.map.xi().segment_free(in, out));
  ASSERT_TRUE(h.map.xi().point_free(in) && h.map.xi().point_free(out));
  const Vec3 flight[] = {home, in, out, Vec3(13, 9, 2), Vec3(10, 9, 2), Vec3(4, 8, 2)};
  p.tether.reset(home);
  wind(p.tether, h.map, flight);
  const Vec3 at = flight[std::size(flight) - 1];
  ASSERT_GT(p.tether.length(), 15.0);
  ASSERT_GE(p.tether.contact_count(), 3u) << "wound round the pillar";
  ASSERT_TRUE(p.local.config().tight_chords) << "on by default";
  LocalConfig c = p.local.config();
  c.tight_chords = false;
  p.local.set_config(c);
  const LocalPlan& off = p.local.plan(h.map, p.tether, at, home, true, 1, flight);
  EXPECT_FALSE(off.options[static_cast<int>(PathOption::kHGt)].ok) << "no bridge: no retrace";
  EXPECT_EQ(off.retrace_failures, 1u);
  c.tight_chords = true;
  p.local.set_config(c);
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const LocalPlan& lp = p.local.plan(h.map, p.tether, at, home, true, seed, flight);
    const OptionScore& r = lp.options[static_cast<int>(PathOption::kHGt)];
    ASSERT_TRUE(r.ok) << seed;
    EXPECT_EQ(lp.retrace_failures, 0u) << seed;
    EXPECT_EQ(lp.retrace_tight, 1u) << seed;
    EXPECT_LE(r.end_length, 2.0) << seed;
    ASSERT_TRUE(lp.ok) << seed;
    EXPECT_LE(lp.options[static_cast<int>(lp.chosen)].end_length, 2.0) << seed;
    const auto path = p.local.option_path(PathOption::kHGt);
    if (lp.chosen != PathOption::kHGt) {
      EXPECT_TRUE(p.local.tight_chords().empty()) << "named only for the retrace";
      continue;
    }
    ASSERT_EQ(p.local.tight_chords().size(), 1u) << seed;
    const std::uint32_t k = p.local.tight_chords()[0];
    ASSERT_LT(k + 1, path.size());
    EXPECT_EQ(path[k], out) << seed;
    EXPECT_EQ(path[k + 1], in) << seed;
    for (std::size_t j = 0; j + 1 < path.size(); ++j) {  // every other edge is in Ξ^E
      if (j == k) continue;
      EXPECT_TRUE(h.map.xi().segment_free(path[j], path[j + 1])) << seed << " " << j;
    }
  }
}
