// The local path planner (paper Alg. 3, §IV-D). From the drone to the goal it builds up to five
// path options and keeps the one that minimises the decision function (5):
//
//   f = k1·c(T) + k2·max L along T + k3·L at the goal + k4·CP at the goal
//
//  T_G      RRT-Rope(current, goal)
//  T_HG     RopeShortcut(τ1 + τ2): τ1 = RRT-Rope(current, home), τ2 = RRT-Rope(home, goal)
//  T^t_HG   TetherShortcut(τ1 + τ2)
//  T_CPG    RopeShortcut(τ0 + τ1 … τn + τ2): back through the contact points CP_n … CP_1 = home
//  T^t_CPG  TetherShortcut(the same)
//
// with the paper's rules: with one contact point (the tether straight from home) and a return
// home, T_G alone; T_CPG and T^t_CPG need more than one contact; T_HG and T^t_HG are not built
// when the goal is home (T^t_HG's slot then holds the retrace, below). The tether terms come
// from the tether model flown along each option from its current state (TetherModel::predict),
// in the obstacle space. Contact points lie on obstacle corners, outside Ξ^E: each is replaced by
// the nearest Ξ^E point before it is used as a path-segment end.
//
// On the way home (the goal is home) T_HG and T^t_HG have nothing to do, and T^t_HG's slot holds
// the retrace: the flown path reversed (the drone, the breadcrumbs back to home) shortened by a
// fan: from an anchor, a point is skipped while the triangle from the anchor over the next edge is
// in Ξ^E, so the chord sweeps what it skips and the path goes round everything the flight went
// round. (The tether shortcut, a string pulled in Ξ^E, is tauter but was measured to cut across:
// stope-incline seed 2, 49 m left at home against 0 m for the chain it shortened.) A breadcrumb
// chord no longer in Ξ^E is bridged by RRT-Rope, a bridge kept only if it goes round the way the
// chord does (loop_contractible, up to kBridgeTries seeds). If none does, LocalConfig::
// tight_chords is on and the chord is still free in the obstacle view (no occupied or unknown
// voxel on it: only the robot-radius margin is lost), the chord is kept as it is: a tight chord,
// at most kMaxTightChords per retrace (counted in retrace_tight; the Explorer checks it in the
// obstacle view while it flies it). Else the option is not built (counted in retrace_failures). Why: the flight went through a gap that
// the map later found narrower than Ξ^E's margin; every Ξ^E bridge goes round the rock on the
// other side and no retrace could be built for a hundred replans, so T_G and T^t_CPG were flown
// and wound the tether past L_MAX (hall-cluttered seed 12 with goals held by place: 58 m of 53).
// T^t_CPG through the contacts competes only while the retrace is
// not predicted to bring the tether home: among shelves and pipes the tether slides off ends the
// flight went round, so the flight reversed can wind it the other way (hall-cluttered seeds 1
// and 6 came home with 71 m), while taking the two in turns sends the drone to and fro. When no
// option is predicted to bring the tether home, the retrace is taken, not the least f: its long
// predictions flicker (0 m, then 79 m at home for the same retrace), and the least f among
// options that all come home wound leads round the clutter the other way.
//
// An option is scored (its tether predicted) only if it could still be chosen. Before the
// prediction, f ≥ k1·c + k2·max(L_now, |end − home|) + k3·|end − home| + k4 (the prediction starts
// from the current length, a tether is never shorter than the chord from home, and home is a
// contact). If that bound is not below the f of the best option scored so far, and that option
// is within l_max (exploring) or brings the tether home (on the way home), the option could not
// rank before it, and is left unpredicted (pruned). The retrace is always scored: its own rules
// apply. The choice is the same as with every option scored; a 100–150 m detour home's
// prediction is the cycle's longest step while exploring (stope-large).
//
// Exploring, when T_G's RRT-Connect misses and its grid search then proves the goal cut off from
// the drone (no chain of free cells: kNoPath, not the search's bound), τ2 is not tried and the
// options that end with it fail: a way through home would join the drone's cell to the goal's.
// (In the grid's terms: RRT segments can join cells the 6-connected centres do not. Such a goal
// is set aside like any goal with no path, and comes back after its aside time.)
//
// A retrace predicted to leave the tether wound (a random bridge can cut a loop the flight went
// round) is built again with other bridge seeds, up to kRetraceRebuilds times; the first one
// predicted to bring the tether home takes its place (counted in retrace_rebuilt), else the first.
//
// Pure and deterministic: RRT randomness from rt::Rng(seed, option) streams. Memory: fixed path
// buffers from the plan. Time: up to 4 + contacts RRT-Rope queries, 2 rope shortcuts, 2 tether
// shortcuts and 5 tether predictions per call, and on the way home up to kRetraceRebuilds + 1
// more retraces (a tight chord: one more segment check) and kRetraceRebuilds more predictions;
// each bounded by its own limits.
#pragma once

#include <cstddef>
#include <cstdint>

#include "tape/planner/map.h"
#include "tape/planner/buffer.h"
#include "tape/planner/path.h"
#include "tape/planner/rrt.h"
#include "tape/planner/tether.h"
#include "tape/rt/fixed_vector.h"
#include "tape/rt/memory_plan.h"

namespace tape::planner {

enum class PathOption : std::uint8_t { kG = 0, kHG = 1, kHGt = 2, kCPG = 3, kCPGt = 4 };
inline constexpr int kPathOptions = 5;
const char* to_string(PathOption o);

struct LocalLimits {
  std::size_t max_path_points = 2048;  // per option (and per assembly buffer)
  std::size_t max_retrace_points = 4098;  // the flight reversed (breadcrumbs + the drone + home)
  RrtLimits rrt;
  TetherLimits tether;                 // of the scratch models (predictions, tether shortcut)
};

struct LocalConfig {
  double k1 = 1.0, k2 = 7.0, k3 = 1.0, k4 = 10.0;  // the paper's comparison setting
  bool options = true;       // false: T_G only (the baselines without the local planner)
  bool retrace_home = true;  // on the way home T^t_HG is the flight reversed (false: not built)
  // A retrace chord whose bridges all go round the other way may be kept as it is, a tight chord
  // (the file comment). With goals held by place (GlobalConfig::goal_hold_radius) it is what
  // brings the drone home from far corners (hall-cluttered seeds 12 and 22). Off, the retrace
  // fails there as before.
  bool tight_chords = true;
  double snap_radius = 2.0;  // metres: a contact point's stand-in in Ξ^E must be this close
  // On the way home an option predicted to end with more tether out than this (metres: it comes
  // home wrapped round something) ranks after every option that brings the tether home, whatever
  // their f: the mission is drone and tether home. Paper: f alone (k3·L).
  double rth_recover_length = 2.0;
  // The paper's objective (2): while exploring, an option predicted to need more tether than
  // this on its way (max L) ranks after every option that does not, and if every option does,
  // there is no plan to the goal (LocalPlan::beyond_tether: the goal is out of the tether's
  // reach from here). Only with the options (the T_G-only baselines fly unconstrained, as in
  // the paper's comparison); never on the way home.
  double l_max = 1e9;
  RrtConfig rrt;
  RopeConfig rope;
  // Tether predictions fly each option in steps of this many voxels (the sweeps between steps are
  // still checked whole, so a coarser step costs precision of the contact positions, not homotopy).
  double predict_step_voxels = 4.0;
  // Options that could not be chosen are not predicted (the file comment). False: every option is
  // (the same choice, slower; for tests and measurement).
  bool prune_predictions = true;
  // Cells of stand_in()'s search (0: no stand-ins).
  std::uint32_t stand_in_cells = 16384;
};

struct OptionScore {
  bool built = false;       // the option was asked for (the skipping rules allow it)
  bool ok = false;          // and a path was found
  double cost = 0.0;        // path length, metres
  double max_length = 0.0;  // max tether along it
  double end_length = 0.0;  // tether at its end
  std::uint32_t end_contacts = 0;
  double f = 0.0;
  bool over = false;        // max_length > LocalConfig::l_max (with the options; counts only exploring)
  // Not predicted: a lower bound on its f (in f; ok false) already lost to an option scored
  // before it, so it could not be chosen (LocalPlanner::plan, "pruned").
  bool pruned = false;
};

struct LocalPlan {
  bool ok = false;
  PathOption chosen = PathOption::kG;
  OptionScore options[kPathOptions];
  std::uint32_t rrt_queries = 0;
  std::uint32_t rrt_failures = 0;
  std::uint32_t rrt_grid_paths = 0;  // queries the trees missed and the grid search answered
  std::uint32_t snap_failures = 0;  // contact points without a Ξ^E stand-in: T_CPG not built
  std::uint32_t predictions = 0;          // tether predictions run (one per option scored)
  std::uint32_t predictions_shared = 0;  // options identical to an earlier one: its score reused
  std::uint32_t predictions_pruned = 0;  // options whose f could not beat the best so far: not predicted
  std::uint32_t retrace_failures = 0;    // on the way home: the reversed flight could not be used
  std::uint32_t retrace_rebuilt = 0;     // … predicted to stay wound, built again with other bridges
  std::uint32_t retrace_tight = 0;       // tight chords in the retrace (free only in the obstacle view)
  bool beyond_tether = false;  // not ok because every option found needs more than l_max
  // Exploring: T_G's grid search found no chain of free cells to the goal (GridSearchStatus::
  // kNoPath, not its bound), so τ2 and the options that end with it were not tried (not ok).
  bool goal_unreachable = false;
  // Exploring: the length of τ2 = RRT-Rope(home, goal), the most tether a flight from home to
  // the goal needs (a string flown along a path from its end is never longer than the path);
  // infinite if τ2 was not built.
  double from_home_length = 1e300;
};

class LocalPlanner {
 public:
  static constexpr double kFanReach = 20.0;  // metres: longest chord of the retrace's fan
  static constexpr std::size_t kMaxTightChords = 32;  // per retrace; one more: the retrace fails

  static void plan(rt::MemoryPlan& plan, const LocalLimits& l);
  bool init(rt::Carver& carver, const LocalLimits& l);
  void set_config(const LocalConfig& c) { config_ = c; }
  const LocalConfig& config() const { return config_; }

  // Plans from `current` to `goal` (rth: the goal is home). `tether` is the model of the tether
  // flown so far (its home is CP_1). The chosen path starts at `current` and ends at `goal`.
  // `flight`: breadcrumbs of the flown path in flight order, home first (Roadmap::nodes(), or on
  // the way home Explorer's way home); on the way home T^t_HG is the flight reversed, shortened
  // by a fan (see the file comment).
  const LocalPlan& plan(const PlannerMap& map, const TetherModel& tether, const Vec3& current,
                        const Vec3& goal, bool rth, std::uint64_t seed,
                        std::span<const Vec3> flight = {});
  // For a goal proved cut off (LocalPlan::goal_unreachable): the point of the drone's side of Ξ^E
  // nearest it, by a grid search from `current` on LocalConfig::stand_in_cells cells
  // (GridSearchResult::closest): the closest look at a place that cannot be reached. False if
  // there is none (stand_in_cells 0, the search reached the goal after all, or `current` is not
  // free). Time: O(stand_in_cells) expansions, ~2 ms here for 16384.
  bool stand_in(const PlannerMap& map, const Vec3& current, const Vec3& goal, Vec3* out);

  // The decision function (5) of an arbitrary path (path[0] = the drone), e.g. the rest of the
  // path being flown. One tether prediction; uses the prediction scratch.
  OptionScore evaluate(const PlannerMap& map, const TetherModel& tether, std::span<const Vec3> path);

  // On the way home (rth), s is predicted to bring the tether home too (always true otherwise).
  bool recovers(const OptionScore& s, bool rth) const;
  // a is preferred to b: within l_max first (exploring), recovers() first (on the way home), then
  // f lower by more than the relative margin.
  bool ranks_before(const OptionScore& a, const OptionScore& b, bool rth, double margin = 0.0) const;

  std::span<const Vec3> path() const { return paths_[static_cast<int>(result_.chosen)].span(); }
  std::span<const Vec3> option_path(PathOption o) const { return paths_[static_cast<int>(o)].span(); }
  // The chosen path's tight chords: k where path()[k] → path()[k + 1] is free in the obstacle view
  // but not in Ξ^E (ascending; empty unless the retrace is chosen).
  std::span<const std::uint32_t> tight_chords() const {
    return result_.ok && result_.chosen == PathOption::kHGt ? tight_.span() : std::span<const std::uint32_t>{};
  }
  const LocalPlan& result() const { return result_; }

 private:
  bool rope_query(const PlannerMap& map, const Vec3& a, const Vec3& b, std::uint64_t seed,
                  std::uint64_t stream, Path& out,
                  bool* no_path = nullptr);  // *no_path: the grid search ran dry (kNoPath)
  bool append(Path& dst, std::span<const Vec3> src);
  void score(const PlannerMap& map, const TetherModel& tether, PathOption o);
  void score_path(const PlannerMap& map, const TetherModel& tether, std::span<const Vec3> p, OptionScore& s);
  // Option o cannot rank before the best of the options scored before it (see the file comment).
  bool prunable(const TetherModel& tether, int o, bool rth, bool retrace);
  bool snap(const PlannerMap& map, const Vec3& p, Vec3* out) const;
  // The bridge (a path from a to b) goes round obstacles the way the chord a→b does. Uses scratch_.
  bool loop_contractible(const PlannerMap& map, std::span<const Vec3> bridge);
  static constexpr std::uint64_t kBridgeTries = 4;  // RRT-Rope seeds per retrace bridge
  static constexpr std::uint64_t kRetraceRebuilds = 2;  // retraces built again when predicted wound
  // Builds the retrace into out and its tight chords into tight_.
  bool build_retrace(const PlannerMap& map, const Vec3& current, const Vec3& home,
                     std::span<const Vec3> flight, std::uint64_t seed, Path& out);
  using TightChords = rt::FixedVector<std::uint32_t, kMaxTightChords>;
  TightChords tight_, tight_first_, tight_in_;  // out's, the first retrace's (rebuilds), retrace_'s

  LocalLimits limits_{};
  LocalConfig config_{};
  Path paths_[kPathOptions];
  Path tau1_, tau2_, chain_, piece_, assembled_, rope_scratch_, predict_path_, retrace_;
  RrtRope rrt_;
  TetherModel scratch_;
  TetherModel shortcut_model_;
  LocalPlan result_{};
};

}  // namespace tape::planner
