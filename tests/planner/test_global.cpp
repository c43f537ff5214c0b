#include <gtest/gtest.h>

#include <memory>
#include <set>

#include "map_fixture.h"
#include "tape/planner/explorer.h"
#include "tape/planner/global_planner.h"
#include "tape/rt/alloc_guard.h"

using namespace tape;
using namespace tape::planner;
using tape::test::MapFixture;

namespace {

struct Global {
  rt::MemoryPlan plan;
  rt::MemoryBlock block;
  GlobalPlanner gp;
  explicit Global(const GlobalLimits& l = {}) {
    GlobalPlanner::plan(plan, l);
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver c(plan, block);
    EXPECT_TRUE(gp.init(c, l) && c.complete()) << c.error();
  }
};

// A 30 × 20 × 6 m volume; the west part is known free (a room open to the unknown east), with
// rock walls to the north and south and the floor and ceiling known.
MapLimits room_limits() { return tape::test::box_limits(30, 20, 6, 0.25, 0.5); }
void make_room(PlannerMap& m) {
  tape::test::fill(m, Vec3(0, 0, 0), Vec3(30, 20, 0.6), Occupancy::kOccupied);
  tape::test::fill(m, Vec3(0, 0, 5.4), Vec3(30, 20, 6), Occupancy::kOccupied);
  tape::test::fill(m, Vec3(0.6, 0.6, 0.6), Vec3(16, 19.4, 5.4), Occupancy::kFree);
}
struct Room : MapFixture {
  Room() : MapFixture(room_limits()) { make_room(map); }
};
// A whole Explorer on the Room's map (in its own), a mission started from home at the west end.
struct RoomExplorer {
  rt::MemoryPlan plan;
  rt::MemoryBlock block;
  std::unique_ptr<Explorer> e = std::make_unique<Explorer>();
  const Vec3 home{2, 10, 3};
  bool ok = false;
  explicit RoomExplorer(const ExplorerLimits& l) {
    Explorer::plan(plan, l);
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver c(plan, block);
    ok = e->init(c, l) && c.complete();
    EXPECT_TRUE(ok) << c.error();
    if (!ok) return;
    e->start(home, ExplorerConfig{});
    make_room(e->map());
  }
};

void fly(GlobalPlanner& gp, const PlannerMap& m, const Vec3& a, const Vec3& b) {
  for (int k = 1; k <= 40; ++k) gp.observe_drone(m, a + (b - a) * (k / 40.0));
}

// A new mission with config c, flown from home to the room's north-east corner (12, 17): where
// the goal hysteresis tests begin.
void start_in_room(Global& g, const Room& f, const GlobalConfig& c, const Vec3& home) {
  g.gp.reset(home, {});
  g.gp.set_config(c);
  fly(g.gp, f.map, home, Vec3(12, 17, 3));
}

// Home at the room's west end, the drone flown to `drone`: the first cycle's output.
GlobalOutput first_cycle(Global& g, Room& f, const Vec3& drone) {
  const Vec3 home(2, 10, 3);
  g.gp.reset(home, {});
  fly(g.gp, f.map, home, drone);
  return g.gp.cycle(f.map, drone, {}, 0);
}

}  // namespace

TEST(GlobalPlanner, TourFromDroneThroughViewpointsToHome) {
  Room f;
  Global g;
  const Vec3 home(2, 10, 3), drone(12, 10, 3);
  g.gp.reset(home, {});
  fly(g.gp, f.map, home, drone);
  const GlobalOutput& out = g.gp.cycle(f.map, drone, {}, 0);
  ASSERT_TRUE(out.have_goal);
  EXPECT_FALSE(out.return_home);
  EXPECT_GT(out.clusters, 3u);
  EXPECT_EQ(out.reachable + out.no_viewpoint + out.set_aside + out.abandoned + out.out_of_tether, out.clusters);
  EXPECT_LT(out.estimated, out.reachable) << "most viewpoints are joined to the roadmap";
  EXPECT_GT(out.reachable, 3u);
  ASSERT_EQ(out.tour.size(), out.reachable + 2);
  EXPECT_EQ(out.tour.front(), drone);
  EXPECT_EQ(out.tour.back(), home);
  EXPECT_EQ(out.tour[1], out.goal);
  EXPECT_TRUE(out.tsp.ok());
  EXPECT_TRUE(f.map.in_xi_at(out.goal));
  // Every reachable viewpoint is on the tour once.
  std::set<std::pair<double, double>> seen;
  for (std::size_t i = 1; i + 1 < out.tour.size(); ++i) seen.insert({out.tour[i].x(), out.tour[i].y() * 1000 + out.tour[i].z()});
  EXPECT_EQ(seen.size(), out.reachable);
  EXPECT_GE(out.tour_length, (drone - home).norm());
}

// More clusters than the frontier holds: the smallest wait, and the cycle says how many did.
TEST(GlobalPlanner, ClustersBeyondTheCapacityAreCounted) {
  Room f;
  Global all;
  const GlobalOutput full = first_cycle(all, f, Vec3(12, 10, 3));
  ASSERT_GT(full.clusters, 3u);
  EXPECT_EQ(full.clusters_dropped, 0u);
  EXPECT_EQ(full.frontier_overflowed, 0u);
  GlobalLimits l;
  l.frontier.max_clusters = 3;
  Global capped(l);
  const GlobalOutput& out = first_cycle(capped, f, Vec3(12, 10, 3));
  EXPECT_EQ(out.clusters, 3u);
  EXPECT_EQ(out.clusters_dropped, full.clusters - 3);
  EXPECT_TRUE(out.have_goal);
}

// The mission's count of it: the solving cycles that reached the capacity, and the most left out.
TEST(GlobalPlanner, TheExplorerCountsTheCyclesThatReachedTheCapacity) {
  ExplorerLimits l;
  l.map = room_limits();
  l.global.frontier.max_clusters = 3;
  RoomExplorer r(l);
  ASSERT_TRUE(r.ok);
  Explorer* e = r.e.get();
  const Vec3 home = r.home;
  PlannerInput in;
  in.position = home;
  const GlobalOutput& g1 = e->global_cycle(in);
  ASSERT_FALSE(g1.idle);
  ASSERT_GT(g1.clusters_dropped, 0u);
  EXPECT_EQ(e->diagnostics().frontier_capped_cycles, 1u);
  EXPECT_EQ(e->diagnostics().clusters_dropped_max, g1.clusters_dropped);
  EXPECT_EQ(e->diagnostics().frontier_overflow_max, 0u);
  in.now += 100'000'000;
  const GlobalOutput& g2 = e->global_cycle(in);  // nothing changed: the last tour kept
  ASSERT_TRUE(g2.idle);
  EXPECT_EQ(e->diagnostics().frontier_capped_cycles, 1u) << "an idle cycle solves nothing";
  e->start(home, ExplorerConfig{});
  EXPECT_EQ(e->diagnostics().frontier_capped_cycles, 0u) << "a new mission counts afresh";
}

// The drone in Ξ^E's margin (the map found the rock nearer than the robot radius; here 0.3 m
// over the floor's rock, 0.2 m below Ξ^E): every RRT-Rope query from it is refused ("start
// blocked"), so the way home failed on every cycle and its fallback was blocked from there too
// (hall-cluttered seed 5 with L_MAX 78 m hovered at the tunnel's mouth for 3000 s). The plan
// starts from the nearest Ξ^E point in sight instead, flown to by a tight chord.
TEST(Explorer, ADroneInTheMarginIsPlannedFromTheNearestFreePoint) {
  ExplorerLimits l;
  l.map = room_limits();
  RoomExplorer r(l);
  ASSERT_TRUE(r.ok);
  Explorer* e = r.e.get();
  PlannerInput in;
  in.position = Vec3(8, 10, 0.9);
  ASSERT_FALSE(e->map().xi().point_free(in.position)) << "the premise: in the margin";
  ASSERT_TRUE(e->map().obstacles().point_free(in.position));
  in.device = DeviceRequest::kReturnHome;
  const PlannerOutput& o = e->local_cycle(in);
  ASSERT_EQ(o.state, MissionState::kReturnHome);
  EXPECT_EQ(e->diagnostics().plan_failures, 0u);
  EXPECT_EQ(e->diagnostics().margin_starts, 1u);
  ASSERT_GE(o.setpoints.size(), 3u);
  EXPECT_TRUE(e->map().xi().point_free(o.setpoints[1])) << "first to Ξ^E";
  EXPECT_LE((o.setpoints[1] - in.position).norm(), 0.5);
  EXPECT_EQ(e->diagnostics().tight_retraces, 0u) << "the margin's chord is not a retrace's";
  // Flown at 0.1 m a cycle towards the next setpoint: home, with no plan failing on the way.
  for (int k = 0; k < 2000 && e->output().state == MissionState::kReturnHome; ++k) {
    const auto& sp = e->output().setpoints;
    if (sp.size() >= 2) {
      const Vec3 d = sp[1] - in.position;
      in.position += d.norm() <= 0.1 ? d : Vec3(d * (0.1 / d.norm()));
    }
    in.now += 66'666'667;
    e->local_cycle(in);
  }
  EXPECT_EQ(e->output().state, MissionState::kDone);
  EXPECT_EQ(e->diagnostics().plan_failures, 0u);
  EXPECT_EQ(e->diagnostics().retrace_fallbacks, 0u);
}

TEST(GlobalPlanner, NothingLeftMeansReturnHome) {
  MapFixture f(tape::test::box_limits(12, 12, 6, 0.25, 0.5));
  f.fill(Vec3(0, 0, 0), Vec3(12, 12, 6), Occupancy::kOccupied);
  f.fill(Vec3(1, 1, 1), Vec3(11, 11, 5), Occupancy::kFree);  // a closed, fully known cave
  Global g;
  g.gp.reset(Vec3(2, 2, 2), {});
  const GlobalOutput& out = g.gp.cycle(f.map, Vec3(6, 6, 3), {}, 0);
  EXPECT_EQ(out.clusters, 0u);
  EXPECT_TRUE(out.return_home);
  EXPECT_FALSE(out.have_goal);
  EXPECT_FALSE(out.beyond_tether);
}

TEST(GlobalPlanner, TetherReachLimitsTheGoals) {
  Room f;
  Global g;
  const Vec3 home(2, 10, 3), drone(12, 10, 3);
  g.gp.reset(home, {});
  fly(g.gp, f.map, home, drone);
  GlobalConfig c;
  c.l_max = 12.0;  // the east face (x = 16) is ~14 m from home
  g.gp.set_config(c);
  const GlobalOutput& some = g.gp.cycle(f.map, drone, {}, 0);
  EXPECT_GT(some.out_of_tether, 0u);
  for (std::size_t i = 1; i + 1 < some.tour.size(); ++i) EXPECT_LT((some.tour[i] - home).norm(), 12.0) << "within reach";
  c.l_max = 1.0;
  g.gp.set_config(c);
  const GlobalOutput& none = g.gp.cycle(f.map, drone, {}, 0);
  EXPECT_TRUE(none.return_home);
  EXPECT_TRUE(none.beyond_tether);
}

TEST(GlobalPlanner, NearestAndBiggestBaselines) {
  Room f;
  Global g;
  const Vec3 home(2, 10, 3), drone(12, 10, 3);
  g.gp.reset(home, {});
  fly(g.gp, f.map, home, drone);
  GlobalConfig c;
  c.selection = GoalSelection::kNearest;
  g.gp.set_config(c);
  const GlobalOutput near = g.gp.cycle(f.map, drone, {}, 0);
  ASSERT_TRUE(near.have_goal);
  for (std::size_t i = 2; i + 1 < near.tour.size(); ++i)
    EXPECT_LE((near.goal - drone).norm(), (near.tour[i] - drone).norm() + 1.0) << "open room: nearest by path ~ by distance";
  c.selection = GoalSelection::kBiggest;
  g.gp.set_config(c);
  const GlobalOutput big = g.gp.cycle(f.map, drone, {}, 0);
  ASSERT_TRUE(big.have_goal);
  std::uint32_t largest = 0;
  for (const Cluster& cl : g.gp.frontiers().clusters())
    if (cl.has_viewpoint) largest = std::max(largest, cl.count);
  EXPECT_EQ(g.gp.frontiers().clusters()[static_cast<std::size_t>(big.goal_cluster)].count, largest);
}

TEST(GlobalPlanner, SetAsideGoalIsSkippedThenReturnsThenIsAbandoned) {
  Room f;
  Global g;
  const Vec3 drone(12, 10, 3);
  const GlobalOutput first = first_cycle(g, f, drone);
  ASSERT_TRUE(first.have_goal);
  g.gp.set_aside(first.goal, 2);
  const GlobalOutput second = g.gp.cycle(f.map, drone, {}, 0);
  EXPECT_NE(second.goal_id, first.goal_id);
  EXPECT_EQ(second.set_aside, 1u);
  EXPECT_EQ(second.reachable, first.reachable - 1);
  g.gp.cycle(f.map, drone, {}, 0);
  const GlobalOutput fourth = g.gp.cycle(f.map, drone, {}, 0);
  EXPECT_EQ(fourth.set_aside, 0u) << "back after its cycles";
  EXPECT_EQ(fourth.reachable, first.reachable);
  for (int k = 1; k < GlobalPlanner::kMaxRetries; ++k) g.gp.set_aside(first.goal, 2);
  for (int c = 0; c < 5; ++c) g.gp.cycle(f.map, drone, {}, 0);
  EXPECT_EQ(g.gp.output().abandoned, 1u) << "the third time for good, and still counted";
  EXPECT_EQ(g.gp.output().reachable, first.reachable - 1);
  EXPECT_EQ(g.gp.output().aside_forgotten, 0u);
}

// Which places were set aside as beyond the tether is remembered with them (the explorer's
// return reason: the tether only if such a goal is left), and a place keeps it once given.
TEST(GlobalPlanner, PlacesSetAsideAsBeyondTheTetherAreCounted) {
  Room f;
  Global g;
  const Vec3 drone(12, 10, 3);
  const GlobalOutput first = first_cycle(g, f, drone);
  ASSERT_TRUE(first.have_goal);
  g.gp.set_aside(first.goal, 3);
  const GlobalOutput plain = g.gp.cycle(f.map, drone, {}, 0);
  EXPECT_EQ(plain.set_aside, 1u);
  EXPECT_EQ(plain.aside_beyond_tether, 0u) << "no path is not the tether";
  ASSERT_TRUE(plain.have_goal);
  g.gp.set_aside(plain.goal, 3, /*beyond_tether=*/true);
  const GlobalOutput both = g.gp.cycle(f.map, drone, {}, 0);
  EXPECT_EQ(both.set_aside, 2u);
  EXPECT_EQ(both.aside_beyond_tether, 1u);
  g.gp.set_aside(plain.goal, 3);  // again, for another reason: still the tether's
  EXPECT_EQ(g.gp.cycle(f.map, drone, {}, 0).aside_beyond_tether, 1u);
  for (int c = 0; c < 5; ++c) g.gp.cycle(f.map, drone, {}, 0);
  EXPECT_EQ(g.gp.output().set_aside, 0u) << "both back after their cycles";
  EXPECT_EQ(g.gp.output().aside_beyond_tether, 0u);
}

// With every remembered place abandoned, a new place still gets remembered: the oldest abandoned
// one makes room, counted. Before, the new place was not remembered and came back every cycle.
TEST(GlobalPlanner, AFullAsideListForgetsTheOldestAbandonedPlace) {
  Room f;
  Global g;
  const Vec3 drone(12, 10, 3);
  const GlobalOutput first = first_cycle(g, f, drone);
  ASSERT_TRUE(first.have_goal);
  for (std::size_t i = 0; i < GlobalPlanner::kMaxAside; ++i)  // far from every viewpoint, 2 m apart
    for (int k = 0; k < GlobalPlanner::kMaxRetries; ++k) g.gp.set_aside(Vec3(100.0 + 2.0 * static_cast<double>(i), -50, 0), 2);
  for (int k = 0; k < GlobalPlanner::kMaxRetries; ++k) g.gp.set_aside(first.goal, 2);
  for (int c = 0; c < 5; ++c) g.gp.cycle(f.map, drone, {}, 0);
  const GlobalOutput& out = g.gp.output();
  EXPECT_EQ(out.aside_forgotten, 1u);
  EXPECT_EQ(out.abandoned, 1u) << "the new place is remembered, abandoned";
  EXPECT_EQ(out.reachable, first.reachable - 1);
  EXPECT_NE(out.goal_id, first.goal_id);
}

TEST(GlobalPlanner, DeterministicAndAllocationFree) {
  Room f1, f2;
  Global g1, g2;
  const Vec3 home(2, 10, 3), drone(12, 10, 3);
  for (Global* g : {&g1, &g2}) g->gp.reset(home, {});
  fly(g1.gp, f1.map, home, drone);
  fly(g2.gp, f2.map, home, drone);
  std::vector<VoxelChange> reveal;
  for (int x = 64; x < 80; ++x)
    for (int y = 4; y < 76; ++y)
      for (int z = 3; z < 21; ++z) reveal.push_back({x, y, z, Occupancy::kFree});
  rt::AllocGuard guard;
  for (int cycle = 0; cycle < 6; ++cycle) {
    const std::span<const VoxelChange> part(reveal.data() + cycle * 2000, 2000);
    const GlobalOutput& a = g1.gp.cycle(f1.map, drone, part, 2000);
    const GlobalOutput& b = g2.gp.cycle(f2.map, drone, part, 2000);
    ASSERT_EQ(a.tour.size(), b.tour.size());
    for (std::size_t i = 0; i < a.tour.size(); ++i) ASSERT_EQ(a.tour[i], b.tour[i]);
    EXPECT_EQ(a.goal_id, b.goal_id);
    EXPECT_EQ(a.map_changes, 2000u);
  }
  EXPECT_EQ(guard.allocations(), 0u) << guard.describe();
}

// GlobalConfig::tsp_stall_kicks reaches the solver: a cycle's solve ends once that many kicks in
// a row found nothing shorter, instead of spending its whole budget; 0 spends it all.
TEST(GlobalPlanner, TheTourSolveEndsWhenItsKicksStall) {
  Room f;
  double length[2] = {};
  for (const int stall : {0, 10}) {
    Global g;
    GlobalConfig c;
    c.tsp_stall_kicks = stall;
    g.gp.set_config(c);
    const GlobalOutput& out = first_cycle(g, f, Vec3(12, 10, 3));
    ASSERT_TRUE(out.have_goal);
    ASSERT_TRUE(out.tsp.ok());
    ASSERT_GT(out.reachable, 3u);
    if (stall == 0) {
      EXPECT_EQ(out.tsp.stopped_by, TspStop::kBudget);
      EXPECT_EQ(out.tsp.kicks, c.tsp_kicks);
    } else {
      EXPECT_EQ(out.tsp.stopped_by, TspStop::kConverged);
      EXPECT_GE(out.tsp.kicks, stall);
      EXPECT_LT(out.tsp.kicks, c.tsp_kicks);
    }
    length[stall != 0] = out.tsp.length;
  }
  EXPECT_LE(length[1], length[0] * 1.05) << "a few viewpoints: the stalled search is as good, or nearly";
}

// The drone crosses the room north to south in front of the frontier (x = 16): the first
// viewpoint of the best tour changes hands along the way. With the hysteresis the last goal
// stays first while its tour is at most goal_hysteresis longer, so the goal changes less often,
// and every hold is within that bound of the tour solved without it.
TEST(GlobalPlanner, GoalHysteresisKeepsTheGoalWhileTheToursAreClose) {
  Room f;
  Global on, off;
  const Vec3 home(2, 10, 3);
  GlobalConfig c_on, c_off;
  c_on.goal_hold_radius = c_off.goal_hold_radius = 0.0;  // by identity, the margin alone
  c_on.goal_hysteresis_share = c_off.goal_hysteresis_share = 0.0;
  c_off.goal_hysteresis = 0.0;
  ASSERT_GT(c_on.goal_hysteresis, 0.0);
  start_in_room(on, f, c_on, home);
  start_in_room(off, f, c_off, home);
  int switches_on = 0, switches_off = 0, held = 0;
  Vec3 goal_on = Vec3::Constant(-1), goal_off = Vec3::Constant(-1);
  for (int k = 0; k <= 60; ++k) {
    const Vec3 drone(12, 17.0 - 14.0 * k / 60.0, 3);
    on.gp.observe_drone(f.map, drone);
    off.gp.observe_drone(f.map, drone);
    const GlobalOutput& a = on.gp.cycle(f.map, drone, {}, 0);
    ASSERT_TRUE(a.have_goal);
    if (a.goal != goal_on) ++switches_on;
    goal_on = a.goal;
    if (a.goal_held) ++held;
    const GlobalOutput& b = off.gp.cycle(f.map, drone, {}, 0);
    ASSERT_TRUE(b.have_goal);
    EXPECT_FALSE(b.goal_held);
    if (b.goal != goal_off) ++switches_off;
    goal_off = b.goal;
    if (a.goal_held) {
      EXPECT_LE(a.tsp.length, b.tsp.length + a.goal_margin + 1e-6) << k;
      EXPECT_LE(a.goal_margin, 32.0 * c_on.goal_hysteresis) << k;
    }
  }
  EXPECT_GT(switches_off, 2);
  EXPECT_GT(held, 0);
  EXPECT_LT(switches_on, switches_off);
}

// The drone flying to and fro between the same goals (as on a detour the estimates do not see):
// every switch away from a goal still in the tour doubles the margin, so the switches die out,
// while without the hysteresis they go on at every pass.
TEST(GlobalPlanner, GoalSwitchesBackAndForthDieOut) {
  Room f;
  Global on, off;
  const Vec3 home(2, 10, 3);
  GlobalConfig c_on, c_off;
  c_on.goal_hold_radius = c_off.goal_hold_radius = 0.0;  // by identity, the margin alone
  c_on.goal_hysteresis_share = c_off.goal_hysteresis_share = 0.0;
  c_off.goal_hysteresis = 0.0;
  start_in_room(on, f, c_on, home);
  start_in_room(off, f, c_off, home);
  int first_on = 0, last_on = 0, first_off = 0, last_off = 0;
  Vec3 goal_on = Vec3::Constant(-1), goal_off = Vec3::Constant(-1);
  double margin = 0.0;
  constexpr int kPasses = 8;
  for (int pass = 0; pass < kPasses; ++pass)
    for (int k = 0; k <= 60; ++k) {
      const double s = pass % 2 ? 1.0 - k / 60.0 : k / 60.0;
      const Vec3 drone(12, 17.0 - 14.0 * s, 3);
      on.gp.observe_drone(f.map, drone);
      off.gp.observe_drone(f.map, drone);
      const GlobalOutput& a = on.gp.cycle(f.map, drone, {}, 0);
      const GlobalOutput& b = off.gp.cycle(f.map, drone, {}, 0);
      ASSERT_TRUE(a.have_goal && b.have_goal);
      if (a.goal != goal_on) ++(pass < 2 ? first_on : last_on);
      if (b.goal != goal_off) ++(pass < 2 ? first_off : last_off);
      goal_on = a.goal;
      goal_off = b.goal;
      EXPECT_GE(a.goal_margin, margin - 1e-9) << "the same goals all along: the margin never shrinks";
      margin = std::max(margin, a.goal_margin);
    }
  std::printf("goal switches, passes 1-2 / 3-%d: hysteresis %d / %d, none %d / %d; margin %.0f m\n", kPasses, first_on,
              last_on, first_off, last_off, margin);
  EXPECT_GT(last_off, kPasses - 2) << "without it, the goal changes on every pass";
  EXPECT_LE(last_on, 1);
  EXPECT_GT(margin, c_on.goal_hysteresis);
}

// Clusters are cut afresh as the frontier changes, so their viewpoints move, and a viewpoint that
// moved more than the roadmap's match distance is a new slot: held by identity alone, every such
// cycle is a fresh choice. Here the frontier's face moves by 1 m at every cycle (x = 16 / 17)
// while the drone crosses the room as above: held by place (goal_hold_radius), the goal stays
// where it was more often than held by identity. The share of the tour widens the margin.
TEST(GlobalPlanner, TheGoalIsHeldByPlaceWhenItsClusterIsCutAfresh) {
  Room f;
  Global place, id;
  const Vec3 home(2, 10, 3);
  GlobalConfig c_place, c_id;
  c_place.goal_hold_radius = 2.0;
  c_place.goal_hysteresis_share = 0.05;
  c_id.goal_hold_radius = 0.0;
  c_id.goal_hysteresis_share = 0.0;
  start_in_room(place, f, c_place, home);
  start_in_room(id, f, c_id, home);
  int moves_place = 0, moves_id = 0, held_place = 0, held_id = 0;
  Vec3 goal_place = Vec3::Constant(-100), goal_id = Vec3::Constant(-100);
  for (int k = 0; k <= 60; ++k) {
    f.fill(Vec3(16, 0.6, 0.6), Vec3(17, 19.4, 5.4), k % 2 ? Occupancy::kFree : Occupancy::kUnknown);
    const Vec3 drone(12, 17.0 - 14.0 * k / 60.0, 3);
    place.gp.observe_drone(f.map, drone);
    id.gp.observe_drone(f.map, drone);
    const GlobalOutput& a = place.gp.cycle(f.map, drone, {}, 0);
    ASSERT_TRUE(a.have_goal);
    if ((a.goal - goal_place).norm() > 2.5) ++moves_place;
    goal_place = a.goal;
    held_place += a.goal_held;
    if (a.goal_margin > 0.0 && !a.goal_held) {
      EXPECT_GE(a.goal_margin, 0.05 * a.tsp.length - 1e-9) << k;
    }
    const GlobalOutput& b = id.gp.cycle(f.map, drone, {}, 0);
    ASSERT_TRUE(b.have_goal);
    if ((b.goal - goal_id).norm() > 2.5) ++moves_id;
    goal_id = b.goal;
    held_id += b.goal_held;
  }
  std::printf("goal moves > 2.5 m: held by place %d (held %d), by identity %d (held %d)\n", moves_place, held_place,
              moves_id, held_id);
  EXPECT_GT(held_place, held_id);
  EXPECT_LT(moves_place, moves_id);
}

// kBiggest flies to its pick before it picks again (GlobalConfig::greedy_hold). A closed, known
// cave with a small hole to the unknown: the goal is there. Then a larger hole opens: with the
// hold the goal stays at the small one; without it, it moves to the new largest cluster.
TEST(GlobalPlanner, BiggestKeepsItsGoalWhileItIsThere) {
  for (const bool hold : {true, false}) {
    MapFixture f(tape::test::box_limits(12, 12, 6, 0.25, 0.5));
    f.fill(Vec3(0, 0, 0), Vec3(12, 12, 6), Occupancy::kOccupied);
    f.fill(Vec3(1, 1, 1), Vec3(11, 11, 5), Occupancy::kFree);
    f.fill(Vec3(11, 2, 2), Vec3(12, 3, 3), Occupancy::kUnknown);  // the small hole
    Global g;
    const Vec3 home(2, 6, 3), drone(6, 6, 3);
    GlobalConfig c;
    c.selection = GoalSelection::kBiggest;
    c.greedy_hold = hold;
    g.gp.reset(home, {});
    g.gp.set_config(c);
    fly(g.gp, f.map, home, drone);
    const GlobalOutput first = g.gp.cycle(f.map, drone, {}, 0);
    ASSERT_TRUE(first.have_goal);
    EXPECT_LT(first.goal.y(), 4.0) << "at the small hole";
    f.fill(Vec3(11, 6, 1.5), Vec3(12, 9, 4.5), Occupancy::kUnknown);  // the large one
    const Vec3 moved(7, 6, 3);  // a moved drone, else the cycle is idle (GlobalConfig::idle_move)
    fly(g.gp, f.map, drone, moved);
    const GlobalOutput last = g.gp.cycle(f.map, moved, {}, 0);
    ASSERT_TRUE(last.have_goal);
    std::uint32_t largest = 0, small = 0;
    for (const Cluster& cl : g.gp.frontiers().clusters()) {
      if (!cl.has_viewpoint) continue;
      largest = std::max(largest, cl.count);
      if (cl.viewpoint.y() < 4.0) small = std::max(small, cl.count);
    }
    ASSERT_GT(small, 0u);
    ASSERT_GT(largest, 2 * small) << "the new hole is the largest cluster";
    const std::uint32_t goal_count = g.gp.frontiers().clusters()[static_cast<std::size_t>(last.goal_cluster)].count;
    if (hold) {
      EXPECT_LT(last.goal.y(), 4.0) << "held at the small hole";
      EXPECT_EQ(goal_count, small);
    } else {
      EXPECT_GT(last.goal.y(), 5.0) << "moved to the large hole";
      EXPECT_EQ(goal_count, largest);
    }
  }
}
