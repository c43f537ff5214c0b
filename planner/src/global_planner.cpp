#include "tape/planner/global_planner.h"

#include <algorithm>
#include <cmath>

namespace tape::planner {

namespace {
constexpr std::int32_t kDroneNode = 0;
constexpr std::int32_t kHomeNode = 1;
// Stable TSP IDs: the drone and home are 0 and 1, viewpoints their slot ID + 2 (slot IDs start at 1).
constexpr std::int32_t kDroneId = 0;
constexpr std::int32_t kHomeId = 1;
}  // namespace

void GlobalPlanner::plan(rt::MemoryPlan& plan, const GlobalLimits& l) {
  FrontierProcessor::plan(plan, l.frontier);
  Roadmap::plan(plan, l.roadmap);
  TspSolver::plan(plan, l.tsp);
  const std::size_t nodes = static_cast<std::size_t>(l.tsp.max_nodes);
  plan.add<Vec3>("global.viewpoints", l.frontier.max_clusters);
  plan.add<std::int32_t>("global.slot_of", l.frontier.max_clusters);
  plan.add<std::int32_t>("global.vp_cluster", l.frontier.max_clusters);
  plan.add<std::int32_t>("global.vp_slot", l.frontier.max_clusters);
  plan.add<std::int32_t>("global.node_cluster", nodes);
  plan.add<std::int32_t>("global.node_id", nodes);
  plan.add<std::int32_t>("global.order", nodes);
  plan.add<std::int32_t>("global.prev_order", nodes);
  plan.add<std::int32_t>("global.held_order", nodes);
  plan.add<float>("global.drone_row", nodes);
  plan.add<float>("global.costs", nodes * nodes);
}

bool GlobalPlanner::init(rt::Carver& c, const GlobalLimits& l) {
  limits_ = l;
  if (l.frontier.max_clusters + 2 > static_cast<std::size_t>(l.tsp.max_nodes) ||
      l.frontier.max_clusters > l.roadmap.max_slots)
    return false;
  if (!frontier_.init(c, l.frontier) || !roadmap_.init(c, l.roadmap) || !tsp_.init(c, l.tsp)) return false;
  const std::size_t nodes = static_cast<std::size_t>(l.tsp.max_nodes);
  auto* vp = c.take<Vec3>("global.viewpoints", l.frontier.max_clusters);
  auto* so = c.take<std::int32_t>("global.slot_of", l.frontier.max_clusters);
  auto* vc = c.take<std::int32_t>("global.vp_cluster", l.frontier.max_clusters);
  auto* vs = c.take<std::int32_t>("global.vp_slot", l.frontier.max_clusters);
  auto* nc = c.take<std::int32_t>("global.node_cluster", nodes);
  auto* ni = c.take<std::int32_t>("global.node_id", nodes);
  auto* od = c.take<std::int32_t>("global.order", nodes);
  auto* po = c.take<std::int32_t>("global.prev_order", nodes);
  auto* ho = c.take<std::int32_t>("global.held_order", nodes);
  drone_row_ = c.take<float>("global.drone_row", nodes);
  cost_ = c.take<float>("global.costs", nodes * nodes);
  if (!c.ok()) return false;
  viewpoints_.init(vp, l.frontier.max_clusters);
  slot_of_.init(so, l.frontier.max_clusters);
  vp_cluster_.init(vc, l.frontier.max_clusters);
  vp_slot_.init(vs, l.frontier.max_clusters);
  node_cluster_.init(nc, nodes);
  node_id_.init(ni, nodes);
  order_.init(od, nodes);
  prev_order_ids_.init(po, nodes);
  held_.init(ho, nodes);
  return true;
}

void GlobalPlanner::set_aside(const Vec3& viewpoint, int cycles, bool beyond_tether) {
  dirty_ = true;
  const std::uint64_t until = cycle_index_ + static_cast<std::uint64_t>(cycles > 0 ? cycles : 1);
  for (Aside& a : aside_)
    if ((a.where - viewpoint).norm() <= kAsideRadius) {
      a.beyond_tether = a.beyond_tether || beyond_tether;
      if (a.until == UINT64_MAX) return;
      a.until = ++a.count >= kMaxRetries ? UINT64_MAX : until;
      return;
    }
  if (aside_.full()) {
    for (std::size_t i = 0; i < aside_.size(); ++i)
      if (aside_[i].until != UINT64_MAX) {
        aside_.erase_at(i);
        break;
      }
    // Every place abandoned: the oldest makes room. Before, nothing more was remembered, and the
    // new place came back every cycle, uncounted (hall-cluttered seed 1: 899 times, with 64).
    if (aside_.full()) {
      aside_.erase_at(0);
      ++aside_forgotten_;
    }
  }
  aside_.push_back({viewpoint, until, 1, beyond_tether});
}

bool GlobalPlanner::last_try(const Vec3& viewpoint) const {
  for (const Aside& a : aside_)
    if ((a.where - viewpoint).norm() <= kAsideRadius) return a.until != UINT64_MAX && a.count + 1 >= kMaxRetries;
  return kMaxRetries <= 1;
}

void GlobalPlanner::reset(const Vec3& home, const FrontierFilters& filters) {
  aside_.clear();
  aside_forgotten_ = 0;
  home_ = home;
  filters_ = filters;
  roadmap_.reset(home);
  frontier_.reset();
  prev_order_ids_.clear();
  prev_goal_id_ = -1;
  goal_switches_ = 0;
  cycle_index_ = 0;
  solved_cycle_ = 0;
  dirty_ = true;
  out_ = GlobalOutput{};
}

bool GlobalPlanner::idle(const Vec3& drone, bool map_changed) const {
  if (map_changed || dirty_ || cycle_index_ - solved_cycle_ >= static_cast<std::uint64_t>(config_.max_idle_cycles) ||
      (drone - solved_at_).norm() > config_.idle_move)
    return false;
  for (const Aside& a : aside_)
    if (a.until == cycle_index_) return false;  // a place comes back this cycle
  return true;
}

int GlobalPlanner::last_goal_node(int n, std::span<const Cluster> clusters) const {
  if (prev_goal_id_ < 0) return n;
  int g = 2;  // the last goal's node, if it is still in the set
  while (g < n && node_id_[static_cast<std::size_t>(g)] != prev_goal_id_) ++g;
  if (g >= n && config_.goal_hold_radius > 0.0) {
    // Else the viewpoint nearest to where the last goal was, within goal_hold_radius: the same
    // place, under a new identity (GlobalConfig::goal_hold_radius says why).
    double best = config_.goal_hold_radius * config_.goal_hold_radius;
    for (int j = 2; j < n; ++j) {
      const Vec3& vp = clusters[static_cast<std::size_t>(node_cluster_[static_cast<std::size_t>(j)])].viewpoint;
      const double d2 = (vp - prev_goal_pos_).squaredNorm();
      if (d2 <= best) {
        best = d2;
        g = j;
      }
    }
  }
  return g;
}

void GlobalPlanner::hold_goal(int n, std::span<const Cluster> clusters, const TspWarmStart& warm,
                              const TspBudget& budget) {
  if (config_.goal_hysteresis <= 0.0 || prev_goal_id_ < 0) return;
  const int g = last_goal_node(n, clusters);
  if (g >= n) goal_switches_ = 0;  // reached and cleared, or set aside: a fresh choice
  // The margin doubles with every switch away from a goal still in the tour (up to 2^5): the
  // local planner's detours for the tether are not in the estimates, so the drone can fly a
  // detour towards one goal, find the other cheaper from there, and the same back (measured:
  // stope-narrow seed 1, two goals 10 m apart in turns for 2000 s). A switch that saves more
  // than the margin still happens; each one makes the next one dearer.
  const double margin = std::max(config_.goal_hysteresis * static_cast<double>(1 << std::min(goal_switches_, 5)),
                                 config_.goal_hysteresis_share * out_.tsp.length);
  out_.goal_margin = margin;
  if (g >= n || order_[1] == g) return;
  // The best tour with the last goal first: the same solve with every other first leg made
  // prohibitively long (the drone's row and column; the edge to home is the path's fixed one).
  // (Saved and put back exactly: float sums would not undo.)
  constexpr float kBarred = 1e6f;
  for (int j = 0; j < n; ++j) drone_row_[j] = cost_[kDroneNode * n + j];
  for (int j = 2; j < n; ++j)
    if (j != g) {
      cost_[kDroneNode * n + j] += kBarred;
      cost_[j * n + kDroneNode] += kBarred;
    }
  // The warm tour had the last goal first: the warm-start kicks only, whatever is new.
  TspBudget b = budget;
  if (b.warm_kicks >= 0) {
    b.max_kicks = std::min(b.max_kicks, b.warm_kicks);
    b.warm_kicks = -1;
  }
  const TspResult held = tsp_.solve_open(cost_, n, kDroneNode, kHomeNode, warm, b, held_.data());
  for (int j = 0; j < n; ++j) {
    cost_[kDroneNode * n + j] = drone_row_[j];
    cost_[j * n + kDroneNode] = drone_row_[j];
  }
  if (!held.ok() || held_[1] != g || held.length > out_.tsp.length + margin) {
    ++goal_switches_;
    return;
  }
  for (int i = 0; i < n; ++i) order_[static_cast<std::size_t>(i)] = held_[static_cast<std::size_t>(i)];
  out_.tsp.length = held.length;
  out_.goal_held = true;
}

const GlobalOutput& GlobalPlanner::cycle(PlannerMap& map, const Vec3& drone,
                                         std::span<const VoxelChange> changes, std::size_t max_changes,
                                         const rt::PhaseProbe& probe) {
  ++cycle_index_;
  const std::uint64_t losses_before = map.stats().xi_losses;
  const auto applied = static_cast<std::uint32_t>(map.apply(changes.data(), changes.size(), max_changes));
  const bool lost = map.stats().xi_losses != losses_before;
  if (lost || config_.revalidate_budget > 0) roadmap_.revalidate(map.xi(), lost ? config_.revalidate_budget : 4);
  probe.mark(static_cast<int>(GlobalPhase::kMap));
  if (idle(drone, applied > 0 || lost)) {
    out_.map_changes = 0;
    out_.idle = true;
    if (!out_.tour.empty()) out_.tour[0] = drone;
    for (int ph = static_cast<int>(GlobalPhase::kFrontier); ph <= static_cast<int>(GlobalPhase::kTsp); ++ph) probe.mark(ph);
    return out_;
  }
  out_ = GlobalOutput{};
  out_.map_changes = applied;
  out_.aside_forgotten = aside_forgotten_;
  solved_cycle_ = cycle_index_;
  solved_at_ = drone;
  dirty_ = false;

  // Alg. 2 lines 1, 2, 6, 7.
  if (!config_.incremental_clusters) frontier_.invalidate();
  frontier_.process(map, filters_, changes.first(applied));
  const auto clusters = frontier_.clusters();
  out_.clusters = static_cast<std::uint32_t>(clusters.size());
  out_.clusters_dropped = frontier_.stats().dropped;
  out_.frontier_overflowed = frontier_.stats().overflowed;
  probe.mark(static_cast<int>(GlobalPhase::kFrontier));

  // Path costs for every cluster that has a viewpoint; the others are kept aside (slot -1) and
  // come back by themselves once a viewpoint appears.
  viewpoints_.clear();
  vp_cluster_.clear();
  slot_of_.resize(clusters.size());
  for (std::size_t k = 0; k < clusters.size(); ++k) {
    slot_of_[k] = -1;
    if (!clusters[k].has_viewpoint) continue;
    viewpoints_.push_back(clusters[k].viewpoint);
    vp_cluster_.push_back(static_cast<std::int32_t>(k));
  }
  vp_slot_.resize(viewpoints_.size());
  roadmap_.update_targets(map.xi(), drone, viewpoints_.span(), vp_slot_.data());
  for (std::size_t i = 0; i < viewpoints_.size(); ++i)
    slot_of_[static_cast<std::size_t>(vp_cluster_[i])] = vp_slot_[i];

  // TSP nodes: drone, home, then every reachable viewpoint within the tether.
  node_cluster_.clear();
  node_id_.clear();
  node_cluster_.push_back(-1);
  node_id_.push_back(kDroneId);
  node_cluster_.push_back(-2);
  node_id_.push_back(kHomeId);
  const double reach = config_.l_max * (1.0 - config_.tether_margin);
  for (std::size_t k = 0; k < clusters.size(); ++k) {
    const std::int32_t s = slot_of_[k];
    if (s < 0) {
      ++out_.no_viewpoint;
      continue;
    }
    const Vec3& vp = clusters[k].viewpoint;
    int aside = 0;  // 1: for now, 2: for good
    bool beyond = false;
    for (const Aside& a : aside_)
      if (a.until > cycle_index_ && (a.where - vp).norm() <= kAsideRadius) {
        aside = a.until == UINT64_MAX ? 2 : 1;
        beyond = beyond || a.beyond_tether;
      }
    if (aside) {
      ++(aside == 2 ? out_.abandoned : out_.set_aside);
      if (beyond) ++out_.aside_beyond_tether;
      continue;
    }
    // Not joined to the roadmap yet: the local planner may still find a way (RRT-Rope), so it
    // stays in the tour with an estimated cost.
    if (roadmap_.cost(Roadmap::kDrone, s) >= kUnreachable) ++out_.estimated;
    // Out of the tether's reach: the tether to a point is at least the straight line from home
    // (a lower bound, so nothing the tether could reach is given up; the roadmap's distances are
    // upper bounds and would give up too much).
    if ((vp - home_).norm() > reach) {
      ++out_.out_of_tether;
      continue;
    }
    node_cluster_.push_back(static_cast<std::int32_t>(k));
    node_id_.push_back(static_cast<std::int32_t>(roadmap_.slot_id(s)) + 2);
  }
  const int n = static_cast<int>(node_cluster_.size());
  out_.reachable = static_cast<std::uint32_t>(n - 2);  // in the tour (estimated included)
  auto target = [&](int node) -> std::int32_t {
    const std::int32_t c = node_cluster_[static_cast<std::size_t>(node)];
    return c == -1 ? Roadmap::kDrone : c == -2 ? Roadmap::kHome : slot_of_[static_cast<std::size_t>(c)];
  };
  auto pos_of = [&](int node) -> Vec3 {
    const std::int32_t c = node_cluster_[static_cast<std::size_t>(node)];
    return c == -1 ? drone : c == -2 ? home_ : clusters[static_cast<std::size_t>(c)].viewpoint;
  };
  for (int i = 0; i < n; ++i) {
    cost_[i * n + i] = 0.0f;
    for (int j = i + 1; j < n; ++j) {
      float c = roadmap_.cost(target(i), target(j));
      // Unjoined viewpoints: twice the straight line, so joined ones come first at equal distance.
      if (c >= kUnreachable) c = 2.0f * static_cast<float>((pos_of(i) - pos_of(j)).norm());
      if (config_.selection == GoalSelection::kTetherTsp) {
        // gTAPE: charge the tether a leg is likely to add. A leg that moves along the home
        // distance (outwards or inwards) unwinds or winds the tether radially; the rest of its
        // length is lateral motion, the kind that wraps the tether round obstacles.
        const float hi = roadmap_.cost(Roadmap::kHome, target(i));
        const float hj = roadmap_.cost(Roadmap::kHome, target(j));
        const float radial = std::fabs(hj - hi);
        c += static_cast<float>(config_.tether_weight) * std::max(0.0f, c - radial);
      }
      cost_[i * n + j] = c;
      cost_[j * n + i] = c;
    }
  }
  probe.mark(static_cast<int>(GlobalPhase::kCosts));

  if (n == 2) {  // Alg. 2 line 3: nothing left to explore (or to reach): go home.
    out_.return_home = true;
    out_.beyond_tether = out_.out_of_tether > 0;
    out_.tour.push_back(drone);
    out_.tour.push_back(home_);
    out_.tour_length = static_cast<double>(cost_[kDroneNode * n + kHomeNode]);
    prev_order_ids_.clear();
    prev_goal_id_ = -1;
    goal_switches_ = 0;
    probe.mark(static_cast<int>(GlobalPhase::kTsp));
    return out_;
  }

  order_.resize(static_cast<std::size_t>(n));
  held_.resize(static_cast<std::size_t>(n));
  std::int32_t goal_node = -1;
  if (config_.selection == GoalSelection::kTsp || config_.selection == GoalSelection::kTetherTsp) {
    TspBudget budget;
    budget.max_kicks = config_.tsp_kicks;
    budget.warm_kicks = config_.tsp_warm_kicks;
    budget.stall_kicks = config_.tsp_stall_kicks;
    budget.seed = cycle_index_;
    TspWarmStart warm;
    warm.ids = node_id_.data();
    warm.order = prev_order_ids_.data();
    warm.order_n = static_cast<int>(prev_order_ids_.size());
    out_.tsp = tsp_.solve_open(cost_, n, kDroneNode, kHomeNode, warm, budget, order_.data());
    if (out_.tsp.ok()) {
      hold_goal(n, clusters, warm, budget);
      goal_node = order_[1];
      prev_order_ids_.clear();
      for (int i = 0; i < n; ++i) prev_order_ids_.push_back(node_id_[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])]);
    }
  }
  if (goal_node < 0) {
    // kNearest, kBiggest (and the fallback if the TSP refused its input): one goal, then home.
    float best = kUnreachable;
    std::uint32_t biggest = 0;
    const int held = config_.selection == GoalSelection::kBiggest && config_.greedy_hold ? last_goal_node(n, clusters) : n;
    if (held < n) {
      goal_node = held;  // GlobalConfig::greedy_hold
    } else {
      for (int i = 2; i < n; ++i) {
        const Cluster& c = clusters[static_cast<std::size_t>(node_cluster_[static_cast<std::size_t>(i)])];
        if (config_.selection == GoalSelection::kBiggest) {
          if (c.count > biggest) {
            biggest = c.count;
            goal_node = i;
          }
        } else if (cost_[kDroneNode * n + i] < best) {
          best = cost_[kDroneNode * n + i];
          goal_node = i;
        }
      }
    }
    order_[0] = kDroneNode;
    order_[1] = goal_node;
    int k = 2;
    for (int i = 2; i < n; ++i)
      if (i != goal_node) order_[static_cast<std::size_t>(k++)] = i;
    order_[static_cast<std::size_t>(n - 1)] = kHomeNode;
  }
  probe.mark(static_cast<int>(GlobalPhase::kTsp));

  out_.have_goal = true;
  prev_goal_id_ = node_id_[static_cast<std::size_t>(goal_node)];
  const std::int32_t gc = node_cluster_[static_cast<std::size_t>(goal_node)];
  prev_goal_pos_ = clusters[static_cast<std::size_t>(gc)].viewpoint;
  out_.goal_cluster = gc;
  out_.goal = clusters[static_cast<std::size_t>(gc)].viewpoint;
  out_.goal_id = roadmap_.slot_id(slot_of_[static_cast<std::size_t>(gc)]);
  for (int i = 0; i < n; ++i) {
    const std::int32_t node = order_[static_cast<std::size_t>(i)];
    const std::int32_t c = node_cluster_[static_cast<std::size_t>(node)];
    out_.tour.push_back(c == -1 ? drone : c == -2 ? home_ : clusters[static_cast<std::size_t>(c)].viewpoint);
    if (i > 0) out_.tour_length += static_cast<double>(cost_[order_[static_cast<std::size_t>(i - 1)] * n + node]);
  }
  return out_;
}

}  // namespace tape::planner
