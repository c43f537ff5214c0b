#include "tape/planner/explorer.h"

#include <algorithm>
#include <cstring>

namespace tape::planner {

namespace {

struct KindTraits {
  const char* name;
  GoalSelection selection;
  bool options;
};
constexpr KindTraits kKinds[] = {
    {"tape", GoalSelection::kTsp, true},          {"tsp", GoalSelection::kTsp, false},
    {"nearest", GoalSelection::kNearest, false},  {"nearest-local", GoalSelection::kNearest, true},
    {"biggest", GoalSelection::kBiggest, false},  {"gtape", GoalSelection::kTetherTsp, false},
    {"gtape-local", GoalSelection::kTetherTsp, true},
};
const KindTraits& traits(PlannerKind k) { return kKinds[static_cast<int>(k)]; }

}  // namespace

const char* to_string(PlannerKind k) { return traits(k).name; }

bool parse_planner_kind(const char* s, PlannerKind* out) {
  for (int i = 0; i < 7; ++i)
    if (std::strcmp(s, kKinds[i].name) == 0) {
      *out = static_cast<PlannerKind>(i);
      return true;
    }
  return false;
}

const char* to_string(MissionState s) {
  switch (s) {
    case MissionState::kExplore: return "explore";
    case MissionState::kReturnHome: return "return_home";
    case MissionState::kDone: return "done";
    case MissionState::kHold: return "hold";
  }
  return "?";
}

const char* to_string(ReturnReason r) {
  switch (r) {
    case ReturnReason::kNone: return "none";
    case ReturnReason::kExplored: return "explored";
    case ReturnReason::kTether: return "tether";
    case ReturnReason::kNoPath: return "no_path";
    case ReturnReason::kDevice: return "device";
  }
  return "?";
}

void Explorer::plan(rt::MemoryPlan& plan, const ExplorerLimits& l) {
  PlannerMap::plan(plan, l.map);
  GlobalPlanner::plan(plan, l.global);
  LocalPlanner::plan(plan, l.local);
  TetherModel::plan(plan, l.tether);
  plan.add<Vec3>("explorer.way_home", l.global.roadmap.max_nodes + kMaxVias);
  plan.add<VoxelChange>("explorer.batch", l.max_changes_per_cycle);
  plan.add<Vec3>("explorer.path", l.local.max_path_points + 1);  // + the drone in the margin (adopt)
}

bool Explorer::init(rt::Carver& c, const ExplorerLimits& l) {
  limits_ = l;
  if (!map_.init(c, l.map) || !global_.init(c, l.global) || !local_.init(c, l.local) ||
      !tether_.init(c, l.tether))
    return false;
  auto* wh = c.take<Vec3>("explorer.way_home", l.global.roadmap.max_nodes + kMaxVias);
  auto* b = c.take<VoxelChange>("explorer.batch", l.max_changes_per_cycle);
  auto* p = c.take<Vec3>("explorer.path", l.local.max_path_points + 1);
  if (!c.ok()) return false;
  way_home_.init(wh, l.global.roadmap.max_nodes + kMaxVias);
  batch_.init(b, l.max_changes_per_cycle);
  path_.init(p, l.local.max_path_points + 1);
  return true;
}

void Explorer::start(const Vec3& home, const ExplorerConfig& config) {
  config_ = config;
  home_ = home;
  map_.reset();  // every voxel unknown again
  GlobalConfig g = global_.config();
  g.selection = traits(config.kind).selection;
  const double l_plan = plan_limit();
  g.l_max = l_plan;
  g.max_idle_cycles = config.max_idle_global_cycles;
  g.incremental_clusters = config.incremental_clusters;
  g.goal_hold_radius = config.goal_hold_radius;
  g.goal_hysteresis_share = config.goal_hysteresis_share;
  g.greedy_hold = config.greedy_hold;
  global_.set_config(g);
  global_.reset(home, config.filters);
  LocalConfig lc = local_.config();
  lc.k1 = config.k1;
  lc.k2 = config.k2;
  lc.k3 = config.k3;
  lc.k4 = config.k4;
  lc.options = traits(config.kind).options;
  lc.l_max = l_plan;
  lc.retrace_home = config.retrace_home;
  lc.tight_chords = config.tight_chords;
  lc.rrt.grid_pocket_cells = config.grid_pocket_cells;
  lc.stand_in_cells = config.stand_in_cells;
  local_.set_config(lc);
  tether_.reset(home);
  rth_tracking_ = rth_given_up_ = on_retrace_ = false;
  rth_vias_.clear();
  last_pos_ = home;
  path_.clear();
  path_next_ = 0;
  state_ = MissionState::kExplore;
  reason_ = ReturnReason::kNone;
  have_goal_ = false;
  to_stand_in_ = false;
  goal_id_ = 0;
  need_plan_ = true;
  map_changed_ = false;
  plan_age_ = 0;
  reached_ = false;
  beyond_this_sortie_ = 0;
  sortie_crumb_ = 1;
  out_ = PlannerOutput{};
  diag_ = ExplorerDiagnostics{};
}

const GlobalOutput& Explorer::global_cycle(const PlannerInput& in, const rt::PhaseProbe& probe) {
  ++diag_.global_cycles;
  batch_.clear();
  if (in.changes) {
    VoxelChange c;
    while (!batch_.full() && in.changes->try_pop(c)) batch_.push_back(c);
  }
  const GlobalOutput& g = global_.cycle(map_, in.position, batch_.span(), batch_.size(), probe);
  diag_.map_changes += g.map_changes;
  if (!g.idle && (g.clusters_dropped > 0 || g.frontier_overflowed > 0)) {
    ++diag_.frontier_capped_cycles;
    diag_.clusters_dropped_max = std::max(diag_.clusters_dropped_max, g.clusters_dropped);
    diag_.frontier_overflow_max = std::max(diag_.frontier_overflow_max, g.frontier_overflowed);
  }
  if (g.map_changes > 0) map_changed_ = true;
  if (state_ == MissionState::kExplore) {
    if (g.return_home) {
      state_ = MissionState::kReturnHome;
      // What is left includes a goal the local planner set aside as beyond the tether: not
      // explored, the reason is the tether (the flight is the same). Goals left aside for
      // another reason (no path, not cleared from their viewpoint) do not make it the tether's.
      const bool left_beyond = g.aside_beyond_tether > 0;
      reason_ = g.beyond_tether || left_beyond ? ReturnReason::kTether : ReturnReason::kExplored;
      need_plan_ = true;
    } else if (g.have_goal && reached_ && (g.goal - reached_pos_).norm() <= GlobalPlanner::kAsideRadius) {
      // The goal just reached is still the best: its cluster has not been cleared yet. Give the
      // scans time; if it stays, it cannot be seen from there: set it aside.
      if (in.now - reached_at_ > config_.linger) {
        ++diag_.goals_not_cleared;
        global_.set_aside(g.goal, config_.aside_cycles);
        reached_ = false;
      }
    } else if (g.have_goal && (!have_goal_ || g.goal_id != goal_id_ || (g.goal - goal_).norm() > 0.5)) {
      have_goal_ = true;
      to_stand_in_ = false;
      goal_ = g.goal;
      goal_id_ = g.goal_id;
      need_plan_ = true;
      reached_ = false;
    }
  }
  return g;
}

void Explorer::follow_way_home(const Vec3& prev, const Vec3& pos) {
  if (state_ != MissionState::kReturnHome) {
    if (state_ == MissionState::kExplore) rth_tracking_ = rth_given_up_ = false;  // a hold keeps the progress
    return;
  }
  if (rth_given_up_) return;
  const auto crumbs = global_.roadmap().nodes();
  if (!rth_tracking_) {  // the way home begins here: the chain so far (homotopic to the flight)
    rth_tracking_ = true;
    rth_k_ = crumbs.size() - 1 >= sortie_crumb_ ? crumbs.size() - 1 : 0;
    rth_vias_.clear();
    return;
  }
  // Homotopy in the tether's space (obstacles(): every non-free voxel), not in Ξ^E: what must
  // stay is the way the tether goes round things, and a chord the drone cannot fly is bridged
  // when the retrace is built. In Ξ^E a breadcrumb that the map's erosion has since swallowed
  // (or a tiny triangle grazing a voxel corner) could never come off: the retrace led back to
  // it on every replan, and stope-incline seed 4 flew a 4 m loop for 260 s on its way home.
  const CollisionSpace& space = map_.obstacles();
  auto top = [&]() -> const Vec3& { return rth_vias_.empty() ? crumbs[rth_k_] : rth_vias_.back(); };
  // The chord from the drone to the next point stays homotopic to the way flown since while the
  // triangle over the last move is free; where it is not, the last position is kept as a via.
  // With the vias full, the progress is given up: the whole chain again (homotopic, but it
  // leads back along the breadcrumbs laid on the way home), counted in way_home_overflows.
  if ((pos - prev).norm() > 1e-9 && !space.triangle_free(top(), prev, pos)) {
    if (rth_vias_.full()) {
      ++diag_.way_home_overflows;
      rth_given_up_ = true;
      return;
    }
    rth_vias_.push_back(prev);
  }
  // Passed points come off while the triangle from the drone over them is free (the fan rule).
  for (int step = 0; step < 16; ++step) {
    const Vec3& t0 = top();
    const bool via = !rth_vias_.empty();
    if (!via && rth_k_ == 0) break;
    const Vec3& t1 =
        via ? (rth_vias_.size() > 1 ? rth_vias_[rth_vias_.size() - 2] : crumbs[rth_k_]) : crumbs[crumb_before(rth_k_)];
    if ((t1 - pos).norm() > LocalPlanner::kFanReach || !space.triangle_free(pos, t0, t1)) break;
    if (via) rth_vias_.pop_back();
    else rth_k_ = crumb_before(rth_k_);
  }
}

std::span<const Vec3> Explorer::way_home() {
  const auto crumbs = global_.roadmap().nodes();
  const bool whole = !rth_tracking_ || rth_given_up_;
  if (whole && sortie_crumb_ <= 1) return crumbs;
  way_home_.clear();
  if (crumbs.empty()) return way_home_.span();
  way_home_.push_back(crumbs[0]);
  const std::size_t last = whole ? crumbs.size() - 1 : rth_k_;
  for (std::size_t i = std::max<std::size_t>(sortie_crumb_, 1); i <= last && i < crumbs.size(); ++i)
    way_home_.push_back(crumbs[i]);
  if (!whole)
    for (const Vec3& v : rth_vias_) way_home_.push_back(v);
  return way_home_.span();
}

bool Explorer::path_ahead_free(const Vec3& pos) const {
  // The stretch the drone flies next, up to `lookahead` metres.
  double left = config_.lookahead;
  Vec3 a = pos;
  for (std::size_t i = path_next_; i < path_.size() && left > 0.0; ++i) {
    // path_[i - 1] → path_[i] is a tight chord: checked in the obstacle view
    const bool tight = i >= 1 && std::binary_search(tight_.span().begin(), tight_.span().end(), i - 1);
    if (!(tight ? map_.obstacles() : map_.xi()).segment_free(a, path_[i])) return false;
    left -= (path_[i] - a).norm();
    a = path_[i];
  }
  return true;
}

void Explorer::adopt(std::span<const Vec3> p, std::span<const std::uint32_t> tight, const Vec3* lead) {
  path_.clear();
  tight_.clear();
  const std::uint32_t shift = lead ? 1 : 0;
  if (lead) {
    path_.push_back(*lead);
    tight_.push_back(0);
  }
  for (const Vec3& q : p) path_.push_back(q);  // fits: one slot more than a local path
  for (std::uint32_t k : tight) tight_.push_back(k + shift);  // fits: one more than the local planner's
  if (!tight.empty()) ++diag_.tight_retraces;
  path_next_ = path_.size() > 1 ? 1 : 0;  // path_[0] is the drone's own position
}

void Explorer::retrace_home(const Vec3& pos) {
  ++diag_.retrace_fallbacks;
  on_retrace_ = true;
  path_.clear();
  tight_.clear();
  path_.push_back(pos);
  Vec3 crumbs[kMaxSetpoints];
  const std::size_t n = global_.roadmap().path_to_home(crumbs, kMaxSetpoints);
  for (std::size_t i = 0; i < n; ++i) path_.push_back(crumbs[i]);
  if (n == 0 || (path_.back() - home_).norm() > 1e-9) path_.push_back(home_);
  path_next_ = 1;
}

void Explorer::emit_setpoints(const Vec3& pos) {
  out_.setpoints.clear();
  out_.setpoints.push_back(pos);
  for (std::size_t i = path_next_; i < path_.size(); ++i)
    if (!out_.setpoints.push_back(path_[i])) {
      ++diag_.setpoints_truncated;
      break;
    }
}

const PlannerOutput& Explorer::local_cycle(const PlannerInput& in, const rt::PhaseProbe& probe) {
  ++diag_.local_cycles;
  const Vec3 pos = in.position;
  out_.replanned = false;

  // Alg. 1 with the newest pose, and the breadcrumbs of the flown path.
  tether_.update(map_.obstacles(), pos);
  global_.observe_drone(map_, pos);
  follow_way_home(last_pos_, pos);
  last_pos_ = pos;
  if (tether_.contact_count() > diag_.contacts_max)
    diag_.contacts_max = static_cast<std::uint32_t>(tether_.contact_count());
  probe.mark(static_cast<int>(LocalPhase::kTether));

  // Device requests come first.
  if (in.device == DeviceRequest::kHold && state_ != MissionState::kDone) {
    if (state_ != MissionState::kHold) before_hold_ = state_;
    state_ = MissionState::kHold;
  } else if (state_ == MissionState::kHold) {
    state_ = before_hold_;
    need_plan_ = true;
  }
  if (in.device == DeviceRequest::kReturnHome &&
      (state_ == MissionState::kExplore || (state_ == MissionState::kHold && before_hold_ == MissionState::kExplore))) {
    if (state_ == MissionState::kHold) before_hold_ = MissionState::kReturnHome;
    else state_ = MissionState::kReturnHome;
    reason_ = ReturnReason::kDevice;
    need_plan_ = true;
  }

  // Progress along the path: skip the points already reached.
  while (path_next_ < path_.size() && (path_[path_next_] - pos).norm() < 0.05) ++path_next_;
  // Passing home with the tether still wound round something, on a way home that goes on (the
  // retrace, out to unwind what the flight wound and back), is not the end: hall-cluttered seed 1
  // at 2 m/s turned for home 2.7 m past it, on its way to a goal behind home, and was done there
  // with 44 m out. The path's end at home is (and a path to home ends there).
  const bool unwinding = local_.config().options && tether_.length() > local_.config().rth_recover_length &&
                         path_next_ < path_.size();
  if (state_ == MissionState::kReturnHome && (pos - home_).norm() <= config_.home_radius && !unwinding) {
    state_ = MissionState::kDone;
    path_.clear();
    path_next_ = 0;
    if ((reason_ == ReturnReason::kExplored || reason_ == ReturnReason::kTether) && beyond_this_sortie_ > 0 &&
        tether_.length() <= local_.config().rth_recover_length &&
        diag_.sorties < static_cast<std::uint64_t>(std::max(config_.max_sorties, 1))) {
      // Out again with the tether home: what was beyond its reach wound round the clutter may not be.
      ++diag_.sorties;
      beyond_this_sortie_ = 0;
      sortie_crumb_ = global_.roadmap().nodes().size();
      global_.forget_asides();
      state_ = MissionState::kExplore;
      reason_ = ReturnReason::kNone;
      have_goal_ = false;
      to_stand_in_ = false;
      reached_ = false;
      need_plan_ = true;
    }
  }
  if (state_ == MissionState::kExplore && local_.config().options && tether_.length() > config_.l_max) {
    // Objective (2) broken all the same (the map changed under a plan): no goal is within reach.
    state_ = MissionState::kReturnHome;
    reason_ = ReturnReason::kTether;
    need_plan_ = true;
  }
  if (state_ == MissionState::kExplore && have_goal_ &&
      (pos - (to_stand_in_ ? stand_in_ : goal_)).norm() <= config_.arrive_radius) {
    // Reached (the goal, or the nearest the drone can come to it): the cluster will be seen and
    // replaced; hold here until the next goal.
    have_goal_ = false;
    to_stand_in_ = false;
    reached_ = true;
    reached_pos_ = goal_;
    reached_at_ = in.now;
    path_.clear();
    path_next_ = 0;
  }
  ++plan_age_;
  const bool finished = path_next_ >= path_.size();
  const bool blocked = !finished && !path_ahead_free(pos);
  probe.mark(static_cast<int>(LocalPhase::kFollow));

  const bool active = state_ == MissionState::kExplore ? have_goal_ : state_ == MissionState::kReturnHome;
  if (active && (need_plan_ || map_changed_ || blocked || finished || plan_age_ >= config_.max_plan_age_cycles)) {
    const bool rth = state_ == MissionState::kReturnHome;
    // The path being flown, from here, if only the map or its age asked for this replan.
    const bool may_keep = !need_plan_ && !blocked && !finished && config_.keep_margin > 0.0 && path_next_ >= 1 &&
                          path_next_ < path_.size();
    const Vec3 target = rth ? home_ : to_stand_in_ ? stand_in_ : goal_;
    // The drone in Ξ^E's margin (the map found the rock nearer than when the path was planned):
    // every RRT-Rope query from it fails ("start blocked"), and on the way home the fallback
    // retrace is blocked from there too: hall-cluttered seed 5 with L_MAX 78 m hovered 0.3 m
    // inside the margin at the tunnel's mouth for 3000 s, replanning each cycle. The plan
    // starts from the nearest Ξ^E point in sight instead, and the chord to it is flown tight.
    Vec3 from = pos;
    const bool margin = !map_.xi().point_free(pos) &&
                        map_.nearest_xi(pos, local_.config().snap_radius, true, &from);
    if (margin) ++diag_.margin_starts;
    const LocalPlan& lp = local_.plan(map_, tether_, from, target, rth, config_.seed ^ (diag_.local_cycles << 20),
                                      rth ? way_home() : global_.roadmap().nodes());
    ++diag_.replans;
    diag_.predictions += lp.predictions;
    diag_.predictions_shared += lp.predictions_shared;
    diag_.predictions_pruned += lp.predictions_pruned;
    out_.replanned = true;
    need_plan_ = false;
    map_changed_ = false;
    plan_age_ = 0;
    bool keep = false;
    if (lp.ok && may_keep) {
      const OptionScore& best = lp.options[static_cast<int>(lp.chosen)];
      path_[path_next_ - 1] = pos;  // (already passed: the rest of the path starts here)
      const std::span<const Vec3> rest(path_.data() + (path_next_ - 1), path_.size() - (path_next_ - 1));
      const OptionScore cur = local_.evaluate(map_, tether_, rest);
      const bool committed = rth && on_retrace_ && config_.commit_retrace && local_.recovers(cur, rth) && !cur.over;
      keep = cur.ok && (committed || !local_.ranks_before(best, cur, rth, config_.keep_margin));
    }
    if (keep) {
      ++diag_.plans_kept;
    } else if (lp.ok) {
      adopt(local_.path(), local_.tight_chords(), margin ? &pos : nullptr);
      on_retrace_ = rth && lp.chosen == PathOption::kHGt;
      out_.chosen = lp.chosen;
      ++diag_.option_chosen[static_cast<int>(lp.chosen)];
    } else {
      ++diag_.plan_failures;
      if (rth) {
        retrace_home(pos);
        reason_ = reason_ == ReturnReason::kNone ? ReturnReason::kNoPath : reason_;
      } else if (lp.goal_unreachable && !to_stand_in_ && global_.last_try(goal_) &&
                 local_.stand_in(map_, from, goal_, &stand_in_) && (stand_in_ - pos).norm() > config_.arrive_radius) {
        // Cut off from here, the last time before it is abandoned: fly to where the drone's side
        // comes nearest it (ExplorerConfig::stand_in_cells).
        ++diag_.stand_ins;
        to_stand_in_ = true;
        need_plan_ = true;
      } else {
        // Set the goal aside; the global cycle picks another one.
        ++diag_.goals_set_aside;
        to_stand_in_ = false;
        if (lp.goal_unreachable) ++diag_.goals_unreachable;
        if (lp.beyond_tether) {
          ++diag_.goals_beyond_tether;
          if (lp.from_home_length <= plan_limit()) ++beyond_this_sortie_;  // a new sortie could reach it
        }
        global_.set_aside(goal_, config_.aside_cycles, lp.beyond_tether);
        have_goal_ = false;
        path_.clear();
        path_next_ = 0;
      }
    }
  }
  probe.mark(static_cast<int>(LocalPhase::kPlan));

  out_.state = state_;
  out_.reason = reason_;
  out_.have_goal = state_ == MissionState::kExplore && have_goal_;
  out_.goal = state_ == MissionState::kReturnHome ? home_ : goal_;
  out_.tether_length = tether_.length();
  out_.tether_max = tether_.max_length();
  out_.contacts = static_cast<std::uint32_t>(tether_.contact_count());
  if (state_ == MissionState::kHold || state_ == MissionState::kDone) {
    out_.setpoints.clear();
    out_.setpoints.push_back(pos);
  } else {
    emit_setpoints(pos);
  }
  return out_;
}

}  // namespace tape::planner
