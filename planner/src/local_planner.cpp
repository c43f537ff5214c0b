#include "tape/planner/local_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tape::planner {

namespace {
const char* kBufferNames[] = {"local.option_g", "local.option_hg", "local.option_hgt", "local.option_cpg",
                              "local.option_cpgt", "local.tau1", "local.tau2", "local.chain",
                              "local.piece", "local.assembled", "local.rope_scratch", "local.predict"};
constexpr int kBuffers = 12;
}  // namespace

const char* to_string(PathOption o) {
  switch (o) {
    case PathOption::kG: return "T_G";
    case PathOption::kHG: return "T_HG";
    case PathOption::kHGt: return "T^t_HG";
    case PathOption::kCPG: return "T_CPG";
    case PathOption::kCPGt: return "T^t_CPG";
  }
  return "?";
}

void LocalPlanner::plan(rt::MemoryPlan& plan, const LocalLimits& l) {
  RrtRope::plan(plan, l.rrt);
  for (int k = 0; k < kBuffers; ++k) plan.add<Vec3>(kBufferNames[k], l.max_path_points);
  plan.add<Vec3>("local.retrace", l.max_retrace_points);
  TetherModel::plan(plan, l.tether);  // predictions
  TetherModel::plan(plan, l.tether);  // tether shortcut
}

bool LocalPlanner::init(rt::Carver& c, const LocalLimits& l) {
  limits_ = l;
  if (!rrt_.init(c, l.rrt)) return false;
  Path* buffers[kBuffers] = {&paths_[0], &paths_[1], &paths_[2], &paths_[3], &paths_[4], &tau1_,
                             &tau2_, &chain_, &piece_, &assembled_, &rope_scratch_, &predict_path_};
  for (int k = 0; k < kBuffers; ++k) {
    Vec3* mem = c.take<Vec3>(kBufferNames[k], l.max_path_points);
    if (!mem) return false;
    buffers[k]->init(mem, l.max_path_points);
  }
  Vec3* rmem = c.take<Vec3>("local.retrace", l.max_retrace_points);
  if (!rmem) return false;
  retrace_.init(rmem, l.max_retrace_points);
  // The scratch models fly whole paths: no sliding per sub-step (settled once at the end) and
  // longer sub-steps; the sweeps between them are still checked whole.
  TetherConfig fast;
  fast.slide = false;
  fast.step_fraction = 4.0;
  return scratch_.init(c, l.tether, fast) && shortcut_model_.init(c, l.tether, fast) && c.ok();
}

bool LocalPlanner::rope_query(const PlannerMap& map, const Vec3& a, const Vec3& b, std::uint64_t seed,
                              std::uint64_t stream, Path& out, bool* no_path) {
  ++result_.rrt_queries;
  rt::Rng rng(seed, stream);
  const RrtResult r = rrt_.plan_path(map.xi(), a, b, rng, out, config_.rrt);
  if (no_path) *no_path = r.grid && r.grid_result.status == GridSearchStatus::kNoPath;
  if (!r.ok()) ++result_.rrt_failures;
  if (r.ok() && r.grid) ++result_.rrt_grid_paths;
  return r.ok();
}

// Appends src to dst, dropping src's first point when it repeats dst's last (the assembly point
// is kept only as a path vertex; the shortcuts that follow are free to cut it).
bool LocalPlanner::append(Path& dst, std::span<const Vec3> src) {
  std::size_t from = 0;
  if (!dst.empty() && !src.empty() && (dst.back() - src[0]).norm() < 1e-9) from = 1;
  for (std::size_t i = from; i < src.size(); ++i)
    if (!dst.push_back(src[i])) return false;
  return true;
}

bool LocalPlanner::snap(const PlannerMap& map, const Vec3& p, Vec3* out) const {
  if (map.in_xi_at(p)) {
    *out = p;
    return true;
  }
  return map.nearest_xi(p, config_.snap_radius, false, out);
}

void LocalPlanner::score(const PlannerMap& map, const TetherModel& tether, PathOption o) {
  ++result_.predictions;
  score_path(map, tether, paths_[static_cast<int>(o)].span(), result_.options[static_cast<int>(o)]);
}

OptionScore LocalPlanner::evaluate(const PlannerMap& map, const TetherModel& tether, std::span<const Vec3> path) {
  OptionScore s;
  s.built = true;
  score_path(map, tether, path, s);
  return s;
}

void LocalPlanner::score_path(const PlannerMap& map, const TetherModel& tether, std::span<const Vec3> p,
                              OptionScore& s) {
  s.ok = p.size() >= 2;
  if (!s.ok) return;
  s.cost = path_length(p);
  // The tether flown along the option, from the current state. The option starts at the drone,
  // so the prediction starts at its second point; coarse steps, swept whole.
  predict_path_.clear();
  densify(std::span<const Vec3>(p.data() + 1, p.size() - 1), config_.predict_step_voxels * map.grid().resolution,
          predict_path_);
  const TetherPrediction pr = tether.predict(map.obstacles(), predict_path_.span(), scratch_);
  s.max_length = pr.max_length;
  s.end_length = pr.end_length;
  s.end_contacts = pr.end_contacts;
  s.f = config_.k1 * s.cost + config_.k2 * s.max_length + config_.k3 * s.end_length +
        config_.k4 * static_cast<double>(s.end_contacts);
  s.over = config_.options && s.max_length > config_.l_max;
  if (!pr.ok) s.ok = false;
}

bool LocalPlanner::prunable(const TetherModel& tether, int o, bool rth, bool retrace) {
  const auto p = paths_[o].span();
  if (!config_.prune_predictions || p.size() < 2 || (retrace && o == static_cast<int>(PathOption::kHGt))) return false;
  if (config_.k1 < 0.0 || config_.k2 < 0.0 || config_.k3 < 0.0 || config_.k4 < 0.0) return false;  // no bound
  // The best scored so far, as the choice below ranks them (T^t_CPG, the one option the choice
  // may skip, is the last, so never the best before another).
  const OptionScore* best = nullptr;
  for (int e = 0; e < o; ++e) {
    const OptionScore& s = result_.options[e];
    if (s.built && s.ok && (!best || ranks_before(s, *best, rth))) best = &s;
  }
  if (!best || (rth ? !recovers(*best, rth) : best->over)) return false;
  OptionScore& s = result_.options[o];
  s.cost = path_length(p);
  const double chord = (p[p.size() - 1] - tether.home()).norm();
  const double lb = config_.k1 * s.cost + config_.k2 * std::max(tether.length(), chord) + config_.k3 * chord +
                    config_.k4;
  // (A relative 1e-9 below the bound: the prediction's sums round differently.)
  if (lb * (1.0 - 1e-9) < best->f) return false;
  s.ok = false;
  s.pruned = true;
  s.f = lb;
  return true;
}

bool LocalPlanner::loop_contractible(const PlannerMap& map, std::span<const Vec3> bridge) {
  // A string from the bridge's start taut to its end, then carried back along the bridge: it
  // comes off (length ~0) exactly when the chord and the bridge go the same way round.
  if (bridge.size() < 2) return true;
  scratch_.reset(bridge.front());
  scratch_.update(map.obstacles(), bridge.back());
  for (std::size_t k = bridge.size() - 1; k-- > 0;) scratch_.update(map.obstacles(), bridge[k]);
  return !scratch_.degraded() && scratch_.length() <= map.grid().resolution;
}

bool LocalPlanner::build_retrace(const PlannerMap& map, const Vec3& current, const Vec3& home,
                                 std::span<const Vec3> flight, std::uint64_t seed, Path& out) {
  retrace_.clear();
  tight_in_.clear();
  tight_.clear();
  retrace_.push_back(current);
  // Back along the breadcrumbs (the last one is at most a breadcrumb spacing of flight away).
  for (std::size_t i = flight.size(); i-- > 0;) {
    const Vec3& q = flight[i];
    if ((q - retrace_.back()).norm() < 1e-9) continue;
    if (!map.xi().segment_free(retrace_.back(), q)) {
      // Ξ^E lost voxels along this chord since it was flown: bridged by a short query, on the
      // chord's side of whatever is there (else the tether stays wrapped round it).
      bool bridged = false;
      for (std::uint64_t t = 0; t < kBridgeTries && !bridged; ++t)
        bridged = rope_query(map, retrace_.back(), q, seed,
                             (static_cast<std::uint64_t>(PathOption::kCPGt) << 32) + 0x100000 + 4 * i + t, piece_) &&
                  loop_contractible(map, piece_.span());
      if (bridged) {
        if (!append(retrace_, piece_.span())) return false;
        continue;
      }
      // No bridge goes round as the chord does: the chord itself, if only the margin is lost.
      if (!config_.tight_chords || !map.obstacles().segment_free(retrace_.back(), q) ||
          !tight_in_.push_back(static_cast<std::uint32_t>(retrace_.size() - 1)))
        return false;
    }
    if (!retrace_.push_back(q)) return false;
  }
  if ((retrace_.back() - home).norm() > 1e-9 &&
      (!map.xi().segment_free(retrace_.back(), home) || !retrace_.push_back(home)))
    return false;
  // Shortened by a fan, not the tether shortcut: the string pull in Ξ^E cut across what the
  // flight went round (stope-incline seed 2: the raw chain brought the tether home, its tether
  // shortcut predicted 49 m left). From an anchor, a vertex is skipped while the triangle from
  // the anchor over the next edge is in Ξ^E: the chord then sweeps the skipped stretch, so the
  // result goes round everything the flight went round. One triangle check per vertex. Both
  // ends of a tight chord stay (its triangles are not in Ξ^E; kept without asking).
  const auto r = retrace_.span();
  out.clear();
  if (!out.push_back(r[0])) return false;
  Vec3 anchor = r[0];
  const auto starts_tight = [&](std::size_t k) {  // r[k] → r[k + 1] is a tight chord (ascending list)
    return std::binary_search(tight_in_.span().begin(), tight_in_.span().end(), k);
  };
  if (starts_tight(0)) tight_.push_back(0);  // from the drone itself (the list is empty: fits)
  for (std::size_t j = 1; j + 1 < r.size(); ++j) {
    const bool tight_start = starts_tight(j);
    if (!tight_start && !starts_tight(j - 1) && (r[j + 1] - anchor).norm() <= kFanReach &&
        map.xi().triangle_free(anchor, r[j], r[j + 1]))
      continue;
    if (tight_start && !tight_.push_back(static_cast<std::uint32_t>(out.size()))) return false;
    if (!out.push_back(r[j])) return false;
    anchor = r[j];
  }
  return out.push_back(r[r.size() - 1]);
}

bool LocalPlanner::stand_in(const PlannerMap& map, const Vec3& current, const Vec3& goal, Vec3* out) {
  if (config_.stand_in_cells == 0) return false;
  const GridSearchResult near = rrt_.reach_towards(map.xi(), current, goal, config_.stand_in_cells);
  if (near.status != GridSearchStatus::kNoPath && near.status != GridSearchStatus::kVisitLimit) return false;
  *out = near.closest;
  return true;
}

const LocalPlan& LocalPlanner::plan(const PlannerMap& map, const TetherModel& tether, const Vec3& current,
                                    const Vec3& goal, bool rth, std::uint64_t seed,
                                    std::span<const Vec3> flight) {
  result_ = LocalPlan{};
  for (Path& p : paths_) p.clear();
  tight_.clear();
  const Vec3& home = tether.home();
  const auto contacts = tether.contacts();  // CP_1 = home … CP_n
  const auto stream = [](PathOption o) { return static_cast<std::uint64_t>(o) << 32; };
  const bool retrace = rth && !flight.empty() && config_.retrace_home;  // T^t_HG: the flight reversed

  // Alg. 3 line 1.
  OptionScore& g = result_.options[static_cast<int>(PathOption::kG)];
  g.built = true;
  bool no_path = false;
  rope_query(map, current, goal, seed, stream(PathOption::kG), paths_[0], &no_path);
  // T_G's trees missed and its grid search ran dry: no chain of free cells joins the drone to the
  // goal, so none through home either, and τ2 (a full RRT and grid search from home, 40–60 ms on
  // stope-large) is not tried. The options through home and the contacts, which end with τ2, fail.
  result_.goal_unreachable = !rth && no_path;
  const bool one_contact = contacts.size() == 1;
  if (!config_.options || (one_contact && rth)) {  // lines 2-3 (and the baselines)
    score(map, tether, PathOption::kG);
  } else {
    // Line 4: τ2 = RRT-Rope(home, goal) (trivial when returning home).
    tau2_.clear();
    bool tau2_ok = true;
    if (rth) {
      tau2_.push_back(home);
    } else {
      tau2_ok = !result_.goal_unreachable && rope_query(map, home, goal, seed, stream(PathOption::kHG) + 1, tau2_);
      if (tau2_ok) result_.from_home_length = path_length(tau2_.span());
    }
    // Lines 5-8: T_HG and T^t_HG through home.
    if (!rth && tau2_ok) {
      OptionScore& hg = result_.options[static_cast<int>(PathOption::kHG)];
      OptionScore& hgt = result_.options[static_cast<int>(PathOption::kHGt)];
      hg.built = hgt.built = true;
      if (rope_query(map, current, home, seed, stream(PathOption::kHG), tau1_)) {
        assembled_.clear();
        if (append(assembled_, tau1_.span()) && append(assembled_, tau2_.span())) {
          rope_shortcut(map.xi(), assembled_.span(), paths_[static_cast<int>(PathOption::kHG)], rope_scratch_, config_.rope);
          tether_shortcut(map.xi(), assembled_.span(), shortcut_model_, paths_[static_cast<int>(PathOption::kHGt)]);
        }
      }
    }
    // Lines 9-14: T_CPG and T^t_CPG back through the contact points, CP_n first. They end with
    // τ2: without it they would end at home, not at the goal (and win on f, being shorter: the
    // drone flew home and back for 600 s on stope-narrow seed 1), so they fail with it.
    if (contacts.size() > 1) {
      OptionScore& cpg = result_.options[static_cast<int>(PathOption::kCPG)];
      OptionScore& cpgt = result_.options[static_cast<int>(PathOption::kCPGt)];
      cpg.built = cpgt.built = true;
      if (retrace) result_.options[static_cast<int>(PathOption::kHGt)].built = true;
    }
    if (contacts.size() > 1 && tau2_ok) {
      chain_.clear();
      chain_.push_back(current);
      bool ok = true;
      Vec3 from = current;
      for (std::size_t i = contacts.size(); i-- > 0 && ok;) {
        Vec3 to;
        if (i == 0) {
          to = home;
        } else if (!snap(map, contacts[i].p, &to)) {
          ++result_.snap_failures;
          continue;  // a contact with no Ξ^E stand-in nearby: go on to the next one
        }
        ok = rope_query(map, from, to, seed, stream(PathOption::kCPG) + i, piece_) && append(chain_, piece_.span());
        from = to;
      }
      if (ok && append(chain_, tau2_.span())) {
        rope_shortcut(map.xi(), chain_.span(), paths_[static_cast<int>(PathOption::kCPG)], rope_scratch_, config_.rope);
        tether_shortcut(map.xi(), chain_.span(), shortcut_model_, paths_[static_cast<int>(PathOption::kCPGt)]);
      }
      // On the way home the through-home options have nothing to do; T^t_HG's slot holds the
      // retrace, the tether's own way home (see the file comment).
      if (retrace && !build_retrace(map, current, home, flight, seed, paths_[static_cast<int>(PathOption::kHGt)])) {
        paths_[static_cast<int>(PathOption::kHGt)].clear();
        tight_.clear();
        ++result_.retrace_failures;
      }
    }
    for (int o = 0; o < kPathOptions; ++o) {
      if (!result_.options[o].built) continue;
      // Options often coincide (the rope shortcut of a detour through home or the contacts
      // can come back to T_G): an identical path has the same score, without a prediction.
      int same = -1;
      for (int e = 0; e < o && same < 0; ++e)
        if (result_.options[e].built && paths_[e].size() == paths_[o].size() &&
            std::equal(paths_[e].span().begin(), paths_[e].span().end(), paths_[o].span().begin()))
          same = e;
      if (same >= 0) {
        result_.options[o] = result_.options[same];
        ++result_.predictions_shared;
      } else if (prunable(tether, o, rth, retrace)) {
        ++result_.predictions_pruned;
      } else {
        score(map, tether, static_cast<PathOption>(o));
      }
    }
  }

  // The retrace predicted to leave the tether wound (its bridges are random, and one may cut a
  // loop the flight went round): built again with other bridge seeds, up to kRetraceRebuilds
  // times, and the first one predicted to bring the tether home takes its place, else the first
  // stays (kept meanwhile in assembled_, which the way home does not use). On the way home only;
  // one more retrace and prediction per try.
  if (retrace) {
    OptionScore& first = result_.options[static_cast<int>(PathOption::kHGt)];
    Path& p = paths_[static_cast<int>(PathOption::kHGt)];
    assembled_.clear();
    if (first.built && first.ok && !recovers(first, rth) && append(assembled_, p.span())) {
      tight_first_ = tight_;
      bool found = false;
      for (std::uint64_t t = 1; t <= kRetraceRebuilds && !found; ++t) {
        OptionScore again;
        again.built = true;
        if (!build_retrace(map, current, home, flight, seed ^ (t * 0x9E3779B97F4A7C15ull), p)) continue;
        ++result_.predictions;
        score_path(map, tether, p.span(), again);
        if (again.ok && recovers(again, rth)) {
          first = again;
          found = true;
          ++result_.retrace_rebuilt;
        }
      }
      if (!found) {
        p.clear();
        append(p, assembled_.span());  // fits: it came from p
        tight_ = tight_first_;
      }
    }
    result_.retrace_tight = static_cast<std::uint32_t>(tight_.size());
  }

  // Line 16: the option with the least f (ties: the earlier option, T_G first). On the way home
  // the options predicted to bring the tether home too come first (recovers()).
  // On the way home T^t_CPG competes only while the retrace does not bring the tether home: the
  // two lead different ways, and a drone taking one and then the other on alternate replans went
  // to and fro for 550 s (the way home's tracker keeps each excursion in the retrace).
  const OptionScore& back = result_.options[static_cast<int>(PathOption::kHGt)];
  const bool retrace_recovers = retrace && back.built && back.ok && recovers(back, rth);
  for (int o = 0; o < kPathOptions; ++o) {
    const OptionScore& s = result_.options[o];
    if (retrace_recovers && o == static_cast<int>(PathOption::kCPGt)) continue;
    if (s.built && s.ok && (!result_.ok || ranks_before(s, result_.options[static_cast<int>(result_.chosen)], rth))) {
      result_.chosen = static_cast<PathOption>(o);
      result_.ok = true;
    }
  }
  // On the way home with no option predicted to bring the tether home, the retrace: the flight
  // reversed is the one way home that unwinds what the flight wound, whatever a 200 m prediction
  // says. Predictions of the same retrace from one replan to the next said 0 m and then 79 m at
  // home (hall-cluttered seed 10); taking the lowest f among options none of which recovers sent
  // the drone round the racks the other way, and it came home with 77 m out.
  if (rth && retrace && back.built && back.ok && result_.ok &&
      !recovers(result_.options[static_cast<int>(result_.chosen)], rth))
    result_.chosen = PathOption::kHGt;
  if (!rth && result_.ok && result_.options[static_cast<int>(result_.chosen)].over) {
    result_.ok = false;
    result_.beyond_tether = true;
  }
  return result_;
}

bool LocalPlanner::recovers(const OptionScore& s, bool rth) const {
  return !rth || s.end_length <= config_.rth_recover_length;
}

bool LocalPlanner::ranks_before(const OptionScore& a, const OptionScore& b, bool rth, double margin) const {
  if (!rth && a.over != b.over) return b.over;
  const bool ra = recovers(a, rth), rb = recovers(b, rth);
  if (ra != rb) return ra;
  return a.f * (1.0 + margin) < b.f;
}

}  // namespace tape::planner
