// The global cycle (paper Alg. 2, 10 Hz): apply map changes (bounded) → extract and filter
// frontiers → cluster → one viewpoint per cluster → path costs → open-path TSP from the drone
// through every reachable viewpoint to home → the next goal. With no frontier left, or none that
// the tether can reach, the answer is: return home.
//
// Goal selection is a switch, for the paper's baselines (Fig. 3): kTsp (TAPE and the TSP
// baseline), kNearest (the viewpoint with the least path cost from the drone), kBiggest (the
// largest frontier cluster), kTetherTsp (gTAPE: the TSP over costs that also charge the tether,
// in the spirit of the paper's [23]).
//
// Pure and deterministic; all memory from the plan; the TSP's work budget is deterministic.
// Time per cycle: see frontier.h, roadmap.h and tsp.h; the phases are reported through the probe
// (kPhaseMap, kPhaseFrontier, kPhaseCosts, kPhaseTsp) so the caller can time them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "tape/planner/frontier.h"
#include "tape/planner/map.h"
#include "tape/planner/roadmap.h"
#include "tape/planner/tsp.h"
#include "tape/rt/fixed_vector.h"
#include "tape/rt/histogram.h"
#include "tape/rt/memory_plan.h"

namespace tape::planner {

enum class GoalSelection : std::uint8_t { kTsp, kNearest, kBiggest, kTetherTsp };

struct GlobalLimits {
  FrontierLimits frontier;
  RoadmapLimits roadmap;
  TspLimits tsp;
};

struct GlobalConfig {
  GoalSelection selection = GoalSelection::kTsp;
  double l_max = 1e9;            // the tether available, metres
  double tether_margin = 0.0;    // viewpoints farther than (1 − margin) · l_max from home are out of reach
  double tether_weight = 1.0;    // kTetherTsp: metres of cost per metre of extra tether
  std::int32_t tsp_kicks = 500;  // the TSP's deterministic work budget per cycle (~2 ms, tsp.h)
  // … when the tour is warm-started from the last cycle's: this many, plus the share of tsp_kicks
  // that the new viewpoints call for (TspBudget::warm_kicks); −1: tsp_kicks every cycle.
  std::int32_t tsp_warm_kicks = 100;
  // … and a solve ends after this many kicks in a row that did not shorten the tour
  // (TspBudget::stall_kicks; 0: never). A warm tour is mostly at its optimum already, so most of a
  // cycle's kicks confirm it: 40 halves the kicks and takes a quarter off the TSP's time for
  // +0.12 % of tour (bench_global; planner/README.md). Not the default: it changes every tour,
  // so every flight, and the hall's outcomes are chaotic: with 40 the default study met every
  // target again with 7 % less CPU, but two of 48 held-out TAPE flights broke L_MAX (hall seeds
  // 10 and 22, hil/STUDY_LOG.md stop 39), none without.
  std::int32_t tsp_stall_kicks = 0;
  int revalidate_budget = 64;    // roadmap edges re-checked per cycle after Ξ^E losses
  // An idle cycle — no map change applied, no goal set aside or back, the drone within
  // idle_move metres of where the tour was last solved — keeps the last tour (O(1)): the map
  // arrives at the SLAM rate, well below 10 Hz, and re-solving an unchanged problem gives the
  // same goal. At least every max_idle_cycles cycles the tour is solved again anyway.
  double idle_move = 0.5;
  int max_idle_cycles = 10;

  // Frontier clusters carried over from the last cycle where the frontier did not change
  // (frontier.h); false: every cycle clusters all frontier voxels afresh. Off: 2.2× cheaper
  // frontier phase (bench_global), but missions then stall with frontiers left (4 of 12 timed
  // out at 79–99 % explored, all 4 complete without it: the partition follows the order the
  // frontier grew in, and some clusters keep a viewpoint that never clears them). Not solved.
  bool incremental_clusters = false;
  // The roadmap's visibility checks per cycle (≤ 0: RoadmapLimits::attach_checks_per_cycle), the
  // nearest viewpoint pairs first (false: in slot order). Nearest first, half the checks give a
  // lower tour estimate than all of them in slot order (bench_global).
  int visibility_checks = 1500;
  bool nearest_pairs_first = true;
  // Goal hysteresis, metres: when the solved tour starts elsewhere, the TSP is solved a second
  // time with the last goal first (tsp_warm_kicks), and that tour is kept if it is at most this much
  // longer. The estimates jitter by about a metre as the drone moves (its join to the roadmap
  // changes), and two nearly equal tours that start at different goals would otherwise take
  // turns every few cycles with the drone stopped between them. The margin doubles with each
  // switch away from a goal that is still in the tour (up to 32×), and starts again at this when
  // the last goal leaves it (reached and cleared, or set aside). ≤ 0: off.
  double goal_hysteresis = 2.0;
  // The last goal is the one in the tour with its identity (Roadmap::slot_id), else, with a
  // radius > 0, the viewpoint nearest to where it was within that many metres: clusters are cut
  // afresh as the frontier changes, and in a large open stope nearly every viewpoint moves by
  // more than the roadmap's match distance at every scan (stope-large seed 1: 254 clusters, a
  // goal 5+ m from the last one 54 times per 100 s). And the margin is at least this share of
  // the tour's length: tours through ~250 viewpoints differ by a few per cent from one cycle to
  // the next. With 2 m and 3 % the goal jumped 14 times per 100 s instead of 54. On by default
  // since stop 28, with LocalConfig::tight_chords and TetherConfig::pull_push_off: alone it broke
  // L_MAX or came home wound in 3 of 72 TAPE missions on the three small worlds (seeds 1–24),
  // from far corners where no retrace could be built; with those two, 0 of 72 and 0 of 8 on
  // stope-large (hil/STUDY_LOG.md, stops 26–28). ≤ 0: by identity only.
  double goal_hold_radius = 2.0;
  double goal_hysteresis_share = 0.03;
  // kBiggest keeps its last goal (found as above) while it is in the set, as a greedy frontier
  // explorer flies to its pick before it picks again. Without it the largest cluster changes as
  // the map grows, and the drone turns after each new largest one: hall-cluttered seed 1 flew
  // 1111 m with it off, 620 m with it on (TSP: 354 m). false: the largest cluster every cycle.
  // No cap on the hold: a pick found by place moves with its viewpoint, so a frontier that keeps
  // moving is followed until it is cleared or set aside (the explorer's rules), or the mission's
  // time runs out; none of the study's 32 `biggest` runs timed out.
  bool greedy_hold = true;

  // The defaults before the global cycle's speed-up (bench_global --compare measures against it).
  static GlobalConfig legacy() {
    GlobalConfig c;
    c.tsp_warm_kicks = -1;
    c.incremental_clusters = false;
    c.visibility_checks = 3000;
    c.nearest_pairs_first = false;
    c.goal_hysteresis = 0.0;
    c.goal_hold_radius = 0.0;
    c.goal_hysteresis_share = 0.0;
    c.greedy_hold = false;
    return c;
  }
};

enum class GlobalPhase : int { kMap = 0, kFrontier = 1, kCosts = 2, kTsp = 3 };

struct GlobalOutput {
  bool have_goal = false;
  bool return_home = false;      // no frontier left to plan for: the mission goes home
  bool beyond_tether = false;    // ... because the tether cannot reach what is left
  Vec3 goal = Vec3::Zero();
  std::uint32_t goal_id = 0;     // stable viewpoint identity (Roadmap::slot_id)
  std::int32_t goal_cluster = -1;
  // The tour: drone, viewpoints in order, home.
  rt::FixedVector<Vec3, 258> tour;
  double tour_length = 0.0;
  std::uint32_t clusters = 0;
  // The frontier pass's capacities (FrontierLimits), reached this cycle: clusters beyond
  // max_clusters and voxels beyond max_frontier_voxels, left for a later cycle (FrontierStats).
  std::uint32_t clusters_dropped = 0;
  std::uint32_t frontier_overflowed = 0;
  std::uint32_t reachable = 0;
  std::uint32_t no_viewpoint = 0;     // no Ξ^E point near the cluster: kept aside, retried
  std::uint32_t estimated = 0;        // not yet joined to the roadmap: costs estimated (in the tour)
  std::uint32_t set_aside = 0;        // the local planner found no path there lately
  std::uint32_t abandoned = 0;        // … kMaxRetries times: not planned for again
  std::uint32_t aside_beyond_tether = 0;  // of set_aside and abandoned: set aside as beyond the tether
  std::uint64_t aside_forgotten = 0;  // abandoned places dropped to remember newer ones (since reset)
  std::uint32_t out_of_tether = 0;    // reachable but farther from home than the tether allows
  std::uint32_t map_changes = 0;      // applied this cycle
  bool idle = false;                  // an idle cycle: the last tour kept (GlobalConfig::idle_move)
  bool goal_held = false;             // the last goal kept first (GlobalConfig::goal_hysteresis)
  double goal_margin = 0.0;           // how much longer the tour with the last goal first may be, this
                                      // cycle (0: no last goal, or the hysteresis off)
  TspResult tsp;
};

class GlobalPlanner {
 public:
  static void plan(rt::MemoryPlan& plan, const GlobalLimits& l);
  bool init(rt::Carver& carver, const GlobalLimits& l);

  // A new mission from `home`. The filters (entrance frustum, no-go boxes) apply from now on.
  void reset(const Vec3& home, const FrontierFilters& filters);
  void set_config(const GlobalConfig& c) {
    if (c.selection != config_.selection) prev_goal_id_ = -1;  // a new rule picks afresh
    config_ = c;
    roadmap_.set_check_budget(c.visibility_checks, c.nearest_pairs_first);
    dirty_ = true;  // the next cycle solves again
  }
  const GlobalConfig& config() const { return config_; }

  // Keeps the roadmap's breadcrumbs in step with the flight (call every local cycle).
  void observe_drone(const PlannerMap& map, const Vec3& drone) { roadmap_.observe_drone(map.xi(), drone); }

  // One global cycle; `changes` are map updates (at most max_changes are applied, the count is in
  // the output). The map's scratch marks are left clear.
  const GlobalOutput& cycle(PlannerMap& map, const Vec3& drone, std::span<const VoxelChange> changes,
                            std::size_t max_changes, const rt::PhaseProbe& probe = {});

  // Skips viewpoints within kAsideRadius of `viewpoint` for `cycles` global cycles (the local
  // planner found no path there); the kMaxRetries-th time for the same place, for good (counted as
  // abandoned in every later output, never silently). At most kMaxAside places; when full, the
  // oldest temporary one is replaced, and with none, the oldest abandoned one (it may come back:
  // counted in GlobalOutput::aside_forgotten). `beyond_tether`: the reason was the tether (every
  // path there needed more than l_max); a place keeps it once given (GlobalOutput::
  // aside_beyond_tether). O(kMaxAside).
  void set_aside(const Vec3& viewpoint, int cycles, bool beyond_tether = false);
  // Whether set_aside(viewpoint, …) now would abandon the place (its kMaxRetries-th time).
  // O(kMaxAside).
  bool last_try(const Vec3& viewpoint) const;
  // Forgets every place set aside (a new sortie from home: with the tether home, places beyond
  // its reach before may not be now). O(1).
  void forget_asides() {
    aside_.clear();
    dirty_ = true;
  }
  static constexpr std::size_t kMaxAside = 256;
  static constexpr int kMaxRetries = 3;
  static constexpr double kAsideRadius = 1.0;

  const GlobalOutput& output() const { return out_; }
  const FrontierProcessor& frontiers() const { return frontier_; }
  const Roadmap& roadmap() const { return roadmap_; }
  const FrontierFilters& filters() const { return filters_; }

 private:
  bool idle(const Vec3& drone, bool map_changed) const;
  // GlobalConfig::goal_hysteresis: a second solve with the last goal first, kept if not much longer.
  void hold_goal(int n, std::span<const Cluster> clusters, const TspWarmStart& warm, const TspBudget& budget);
  // The last goal's node (its identity, else GlobalConfig::goal_hold_radius), or n if it is gone.
  int last_goal_node(int n, std::span<const Cluster> clusters) const;

  GlobalLimits limits_{};
  GlobalConfig config_{};
  FrontierFilters filters_{};
  FrontierProcessor frontier_;
  Roadmap roadmap_;
  TspSolver tsp_;
  rt::BoundedVector<Vec3> viewpoints_;            // clusters that have one, in cluster order
  rt::BoundedVector<std::int32_t> vp_cluster_;    // … and their cluster
  rt::BoundedVector<std::int32_t> vp_slot_;       // … and their roadmap slot
  rt::BoundedVector<std::int32_t> slot_of_;       // per cluster: roadmap slot or -1
  rt::BoundedVector<std::int32_t> node_cluster_;  // TSP node → cluster (−1 drone, −2 home)
  rt::BoundedVector<std::int32_t> node_id_;       // TSP node → stable ID
  rt::BoundedVector<std::int32_t> order_;
  rt::BoundedVector<std::int32_t> prev_order_ids_;
  rt::BoundedVector<std::int32_t> held_;           // hold_goal()'s order
  std::int32_t prev_goal_id_ = -1;          // node ID of the last goal (−1: none)
  Vec3 prev_goal_pos_ = Vec3::Zero();       // … and its viewpoint
  std::uint64_t aside_forgotten_ = 0;
  int goal_switches_ = 0;                   // switches away from goals still in the tour, since
                                            // the last goal left it (hold_goal()'s margin)
  float* cost_ = nullptr;                   // max_nodes²
  float* drone_row_ = nullptr;              // max_nodes: hold_goal()'s copy of the drone's costs
  std::uint64_t cycle_index_ = 0;
  std::uint64_t solved_cycle_ = 0;  // the last full cycle
  Vec3 solved_at_ = Vec3::Zero();   // … and the drone's position then
  bool dirty_ = true;               // something the map does not show changed (set aside, reset)
  struct Aside {
    Vec3 where;
    std::uint64_t until;  // UINT64_MAX: abandoned
    int count;
    bool beyond_tether;   // set aside as beyond the tether, this time or an earlier one
  };
  rt::FixedVector<Aside, kMaxAside> aside_;
  GlobalOutput out_{};
  Vec3 home_ = Vec3::Zero();
};

}  // namespace tape::planner
