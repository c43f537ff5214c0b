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
void wind(TetherModel& tether, const Hall& h, std::span<const Vec3> flight) {
  for (std::size_t i = 1; i < flight.size(); ++i) {
    const Vec3 a = flight[i - 1], q = flight[i];
    const int n = static_cast<int>(std::ceil((q - a).norm() / 0.1));
    for (int k = 1; k <= n; ++k) tether.update(h.map.obstacles(), a + (q - a) * (static_cast<double>(k) / n));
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
  wind(p.tether, h, flight);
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
  wind(p.tether, h, flight);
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
