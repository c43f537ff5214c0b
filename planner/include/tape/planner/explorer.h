// The exploration loop (paper Alg. 2 + Alg. 3): the global cycle (10 Hz) and the local cycle
// (15 Hz) wired together around one planner map, with the mission's state machine:
//
//   kExplore ──(no frontier left / none the tether can reach / device or operator asks)──▶ kReturnHome
//   kReturnHome ──(at home, with the tether in or at the way home's end)──▶ kDone
//   any ──(device: hold)──▶ kHold ──(device clears)──▶ back;  (device: return home)──▶ kReturnHome
//
// Replanning follows the paper: the local planner runs on every map update, on a new goal, when
// the path ahead left Ξ^E, and when the path ran out; between those, the local cycle only
// updates the tether model and the breadcrumbs and hands out the rest of the current path. When
// no path can be found: while exploring, the goal is set aside (the global cycle picks another
// next time; a goal proved cut off, the last time before it would be abandoned, is first flown
// towards: ExplorerConfig::stand_in_cells); while returning home, the drone retraces its
// breadcrumbs — the way it came, which the tether followed too. A drone outside Ξ^E (in the
// robot-radius margin: the map found rock nearer than when its path was planned) is planned
// from the nearest Ξ^E point within LocalConfig::snap_radius in sight of it, and flies there
// first by a tight chord (checked in the obstacle view; counted in margin_starts): from the
// drone itself every RRT-Rope query fails.
//
// Inputs and outputs are plain structs: pose, time and map changes in; setpoints, the chosen
// option and diagnostics out. The two cycles share the map and are not to be called concurrently
// (the flight daemon runs both on one planner thread).
//
// Baselines (paper Fig. 3) by PlannerKind: kTape (TSP + local options), kTsp (TSP, T_G only),
// kNearest (nearest, T_G), kNearestLocal (nearest + local options: the paper's nearest*),
// kBiggest (largest cluster, T_G), kGtape (tether-charged TSP, T_G), kGtapeLocal (+ local options).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "tape/planner/global_planner.h"
#include "tape/planner/local_planner.h"
#include "tape/planner/map.h"
#include "tape/planner/tether.h"
#include "tape/rt/fixed_vector.h"
#include "tape/rt/histogram.h"
#include "tape/rt/memory_plan.h"
#include "tape/rt/spsc_queue.h"
#include "tape/rt/time.h"

namespace tape::planner {

// Map changes from the ingest side (OctoMap change detection, the vehicle link) to the planner.
using MapChangeQueue = rt::SpscQueue<VoxelChange, std::size_t{1} << 16>;

enum class PlannerKind : std::uint8_t { kTape, kTsp, kNearest, kNearestLocal, kBiggest, kGtape, kGtapeLocal };
const char* to_string(PlannerKind k);
// Parses "tape", "tsp", "nearest", "nearest-local", "biggest", "gtape", "gtape-local".
bool parse_planner_kind(const char* s, PlannerKind* out);

enum class MissionState : std::uint8_t { kExplore, kReturnHome, kDone, kHold };
// Why the drone returns: nothing left to explore; what is left is beyond the tether (by the
// global cycle's estimate, or only goals set aside are left and this sortie set some aside as
// beyond it); no path home but the retrace; a device or operator.
enum class ReturnReason : std::uint8_t { kNone, kExplored, kTether, kNoPath, kDevice };
const char* to_string(MissionState s);
const char* to_string(ReturnReason r);

// What the devices ask of the planner (fi::DeviceHealth's action, decoupled from the CAN layer).
enum class DeviceRequest : std::uint8_t { kNone, kHold, kReturnHome };

struct ExplorerLimits {
  MapLimits map;
  GlobalLimits global;
  LocalLimits local;
  TetherLimits tether;
  std::size_t max_changes_per_cycle = 20000;  // map changes applied per global cycle
};

struct ExplorerConfig {
  PlannerKind kind = PlannerKind::kTape;
  double k1 = 1.0, k2 = 7.0, k3 = 1.0, k4 = 10.0;
  double l_max = 1e9;
  // The share of l_max the plans keep in reserve, for the model's error against the real string
  // (up to ~1 % of L_MAX here, hil/STUDY_LOG.md stop 32): paths, goals and viewpoints are judged
  // against plan_limit() = (1 − reserve) · l_max, while the return for the tether (objective (2)
  // broken) stays at l_max. 0 (the default): the paper's planner, which plans up to l_max. (A 2 %
  // reserve was not better in the study: 30 of 32 TAPE runs within L_MAX; hil/STUDY_LOG.md stop 32.)
  double tether_reserve = 0.0;
  std::uint64_t seed = 1;
  double arrive_radius = 0.5;   // a goal counts as reached this close, metres
  double home_radius = 0.5;     // the mission is done this close to home while returning
  double lookahead = 3.0;       // metres of the path ahead re-checked in Ξ^E every local cycle
  int max_plan_age_cycles = 45; // replan at least this often (local cycles) even if nothing changed
  // A replan that only the map or the plan's age asked for (same target, the path ahead still
  // free) keeps the path being flown unless the new plan's f is lower by this fraction: without
  // it the drone can dither between two routes as scans flicker voxels (measured: stope-narrow
  // seed 4 flew 1.5 km, alternating every 0.6 s). 0: always take the new plan (the paper).
  // 0.10: one contact point more or less in a prediction is k4 = 10 in f (~3 % of a typical f),
  // and predictions of nearly the same path differ by that much; at 0.02 such noise flipped the
  // route every replan (stope-incline seed 8 hovered 40 s short of a pocket). On the 24 missions
  // (three worlds, seeds 1-8) 0.02 / 0.05 / 0.10 / 0.15 / 0.20 flew 8788 / 7718 / 7807 / 7774 /
  // 8092 m; 0.10 kept every tether below L_MAX and home with 23 of 24 explored ≥ 0.99 (0.15: 20).
  double keep_margin = 0.10;
  // On the way home, the retrace once taken (the flight reversed: LocalPlanner's T^t_HG there, or
  // the breadcrumb fallback) is kept by a replan that only the map or the plan's age asked for,
  // whatever the other options' f, while the rest of it is still predicted to bring the tether
  // home without going past l_max on the way (and its path ahead is free). Predictions of the
  // way home flip between 0 m and 75 m from one replan to the next; an option that said 0 m,
  // taken over the retrace for a 17 % lower f, left the tether wound round the racks
  // (planner/README.md, plan commitment).
  bool commit_retrace = true;
  bool incremental_clusters = false;  // GlobalConfig::incremental_clusters (off: see there)
  int aside_cycles = 20;        // a goal the local planner could not reach is skipped this long (global cycles)
  rt::Nanos linger = 1'500'000'000;  // after reaching a goal, wait this long for the scans to clear it
  int max_idle_global_cycles = 10;   // GlobalConfig::max_idle_cycles (0: solve every cycle)
  double goal_hold_radius = GlobalConfig{}.goal_hold_radius;            // GlobalConfig's
  double goal_hysteresis_share = GlobalConfig{}.goal_hysteresis_share;  // GlobalConfig's
  bool retrace_home = true;          // LocalConfig::retrace_home
  bool tight_chords = LocalConfig{}.tight_chords;  // LocalConfig's
  bool greedy_hold = GlobalConfig{}.greedy_hold;                        // GlobalConfig's
  std::uint32_t grid_pocket_cells = RrtConfig{}.grid_pocket_cells;      // LocalConfig::rrt's
  // A goal proved cut off (LocalPlan::goal_unreachable) for the last time before it would be
  // abandoned (GlobalPlanner::last_try) is first flown towards: to its stand-in, the nearest
  // point of the drone's side (LocalPlanner::stand_in), if that is farther than arrive_radius from
  // the drone; there the goal counts as reached (the scans may find the way in, or clear it from
  // there; else it is set aside after `linger`, as any goal not cleared, and so abandoned).
  // Set aside at once instead, a viewpoint sealed off by unknown space was tried three times
  // from wherever the drone was and abandoned: stope-narrow seed 8 at 2 m/s ended with 97.5 %
  // seen. Flown towards at every proof, stope-large's TAPE flights were 7 % longer (measured with
  // the TSP's stall rule on; most such places open up as the drone passes by later).
  // LocalConfig::stand_in_cells (0: never).
  std::uint32_t stand_in_cells = LocalConfig{}.stand_in_cells;
  // A mission that comes home with nothing left to explore, while goals were set aside this
  // sortie because every path there needed more than l_max (the tether was wound round the
  // clutter) though a path from home needs less (LocalPlan::from_home_length), goes out again
  // from home, the places set aside forgotten, if the tether came home too
  // (LocalConfig::rth_recover_length): up to this many sorties in all (1: the paper's single one).
  int max_sorties = 3;
  FrontierFilters filters;
};

struct PlannerInput {
  rt::Nanos now = 0;
  Vec3 position = Vec3::Zero();
  MapChangeQueue* changes = nullptr;  // drained by the global cycle (bounded)
  DeviceRequest device = DeviceRequest::kNone;
};

inline constexpr std::size_t kMaxSetpoints = 256;

struct ExplorerDiagnostics {
  std::uint64_t local_cycles = 0;
  std::uint64_t global_cycles = 0;
  std::uint64_t replans = 0;
  std::uint64_t plan_failures = 0;
  std::uint64_t retrace_fallbacks = 0;
  std::uint64_t plans_kept = 0;       // replans whose result lost to the path being flown
  std::uint64_t goals_set_aside = 0;   // no path found
  std::uint64_t goals_not_cleared = 0; // reached, but the cluster stayed
  std::uint64_t goals_beyond_tether = 0; // … of goals_set_aside: every path there needs more than l_max
  std::uint64_t goals_unreachable = 0;   // … of goals_set_aside: no chain of free cells there (LocalPlan)
  std::uint64_t way_home_overflows = 0;  // the way home's vias full: its progress given up (kMaxVias)
  // Retraces adopted with tight chords (LocalPlanner: free only in the obstacle view; the drone
  // flies them closer to rock than the robot radius)
  std::uint64_t tight_retraces = 0;
  // Plans made with the drone outside Ξ^E (in the robot-radius margin: the map found rock nearer
  // than when its path was planned): planned from the nearest Ξ^E point, reached by a tight chord.
  std::uint64_t margin_starts = 0;
  // Goals proved cut off that were flown towards, to their stand-in (ExplorerConfig::stand_in_cells).
  std::uint64_t stand_ins = 0;
  std::uint64_t sorties = 1;             // flights out from home (ExplorerConfig::max_sorties)
  std::uint64_t option_chosen[kPathOptions] = {};
  // The local planner's tether predictions (LocalPlan): run, reused from an identical option, and
  // left out because the option could not be chosen.
  std::uint64_t predictions = 0, predictions_shared = 0, predictions_pruned = 0;
  std::uint64_t map_changes = 0;
  std::uint64_t setpoints_truncated = 0;
  // Global cycles whose frontier pass reached a capacity (GlobalOutput::clusters_dropped,
  // frontier_overflowed: what did not fit waits for a later cycle), and the most left out by one.
  std::uint64_t frontier_capped_cycles = 0;
  std::uint32_t clusters_dropped_max = 0, frontier_overflow_max = 0;
  std::uint32_t contacts_max = 1;
};

struct PlannerOutput {
  MissionState state = MissionState::kExplore;
  ReturnReason reason = ReturnReason::kNone;
  rt::FixedVector<Vec3, kMaxSetpoints> setpoints;  // the path ahead, from the drone
  bool replanned = false;
  PathOption chosen = PathOption::kG;
  bool have_goal = false;
  Vec3 goal = Vec3::Zero();
  double tether_length = 0.0;
  double tether_max = 0.0;
  std::uint32_t contacts = 1;
};

enum class LocalPhase : int { kTether = 0, kFollow = 1, kPlan = 2 };

class Explorer {
 public:
  static void plan(rt::MemoryPlan& plan, const ExplorerLimits& l);
  bool init(rt::Carver& carver, const ExplorerLimits& l);

  // A new mission from `home` (must be in V). Clears the map.
  void start(const Vec3& home, const ExplorerConfig& config);

  // 10 Hz. Returns the global planner's output (the tour, clusters) for display.
  const GlobalOutput& global_cycle(const PlannerInput& in, const rt::PhaseProbe& probe = {});
  // 15 Hz.
  const PlannerOutput& local_cycle(const PlannerInput& in, const rt::PhaseProbe& probe = {});

  const PlannerMap& map() const { return map_; }
  PlannerMap& map() { return map_; }
  const TetherModel& tether() const { return tether_; }
  const GlobalPlanner& global() const { return global_; }
  const LocalPlanner& local() const { return local_; }
  const PlannerOutput& output() const { return out_; }
  const ExplorerDiagnostics& diagnostics() const { return diag_; }
  const ExplorerConfig& config() const { return config_; }
  // The tether the plans may use: (1 − tether_reserve) · l_max (a reserve outside [0, 0.5]: none).
  double plan_limit() const {
    const double r = config_.tether_reserve;
    return r > 0.0 && r <= 0.5 ? config_.l_max * (1.0 - r) : config_.l_max;
  }
  const Vec3& home() const { return home_; }
  std::span<const Vec3> path() const { return path_.span(); }
  // On the way home, the breadcrumbs (and vias) still ahead, home first: the retrace's input.
  std::span<const Vec3> way_home();

 private:
  bool path_ahead_free(const Vec3& pos) const;
  // Flies p (p[0]: where the plan started) with its tight chords; with `lead`, the drone's
  // position in the margin, flown first to p[0] by one more tight chord.
  void adopt(std::span<const Vec3> p, std::span<const std::uint32_t> tight = {}, const Vec3* lead = nullptr);
  void retrace_home(const Vec3& pos);
  void emit_setpoints(const Vec3& pos);
  void follow_way_home(const Vec3& prev, const Vec3& pos);

  ExplorerLimits limits_{};
  ExplorerConfig config_{};
  PlannerMap map_;
  GlobalPlanner global_;
  LocalPlanner local_;
  TetherModel tether_;
  // The way home (the retrace): the breadcrumbs up to rth_k_ (those laid before the way home
  // began, less the ones already passed), then rth_vias_, the drone's positions where the chord
  // to the next point would have cut across something on the way. Home first, drone side last:
  // flown reversed it goes round everything the flight went round (follow_way_home()). Only this
  // sortie's breadcrumbs count: home (crumb 0), then those from sortie_crumb_ on (the earlier
  // sorties came home: their loops are undone).
  static constexpr std::size_t kMaxVias = 64;
  std::size_t sortie_crumb_ = 1;
  // The breadcrumb before crumb k (> 0) on this sortie's chain.
  std::size_t crumb_before(std::size_t k) const { return k == sortie_crumb_ ? 0 : k - 1; }
  bool rth_tracking_ = false;
  bool on_retrace_ = false;    // the path being flown home is the retrace (commit_retrace)
  bool rth_given_up_ = false;  // the vias overflowed: the whole chain for the rest of the way home
  std::size_t rth_k_ = 0;
  rt::FixedVector<Vec3, kMaxVias> rth_vias_;
  Vec3 last_pos_ = Vec3::Zero();
  rt::BoundedVector<Vec3> way_home_;
  rt::BoundedVector<VoxelChange> batch_;
  rt::BoundedVector<Vec3> path_;
  std::size_t path_next_ = 0;
  // path_'s tight chords (LocalPlanner::tight_chords()): k where path_[k] → path_[k + 1] is checked
  // in the obstacle view, not Ξ^E, while it is flown.
  rt::FixedVector<std::uint32_t, LocalPlanner::kMaxTightChords + 1> tight_;  // + the margin's chord
  Vec3 home_ = Vec3::Zero();
  MissionState state_ = MissionState::kExplore;
  MissionState before_hold_ = MissionState::kExplore;
  ReturnReason reason_ = ReturnReason::kNone;
  bool have_goal_ = false;
  Vec3 goal_ = Vec3::Zero();
  bool to_stand_in_ = false;        // the path leads to stand_in_, the goal's stand-in
  Vec3 stand_in_ = Vec3::Zero();
  std::uint32_t goal_id_ = 0;
  bool need_plan_ = true;
  bool map_changed_ = false;
  int plan_age_ = 0;
  bool reached_ = false;        // the last goal was reached at reached_at_
  std::uint64_t beyond_this_sortie_ = 0;  // goals set aside as beyond the tether since home, within l_max of it
  Vec3 reached_pos_ = Vec3::Zero();
  rt::Nanos reached_at_ = 0;
  PlannerOutput out_{};
  ExplorerDiagnostics diag_{};
};

}  // namespace tape::planner
