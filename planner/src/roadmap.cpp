#include "tape/planner/roadmap.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace tape::planner {

namespace {
constexpr std::uint32_t kNoParent = UINT32_MAX;
}

void Roadmap::plan(rt::MemoryPlan& plan, const RoadmapLimits& l) {
  const std::size_t deg = static_cast<std::size_t>(l.max_degree);
  plan.add<Vec3>("roadmap.nodes", l.max_nodes);
  plan.add<std::uint8_t>("roadmap.degree", l.max_nodes);
  plan.add<std::uint32_t>("roadmap.neighbours", l.max_nodes * deg);
  plan.add<float>("roadmap.weights", l.max_nodes * deg);
  plan.add<Slot>("roadmap.slots", l.max_slots);
  plan.add<float>("roadmap.rows", l.max_slots * l.max_nodes);
  plan.add<std::int8_t>("roadmap.visibility", l.max_slots * l.max_slots);
  plan.add<float>("roadmap.pair_costs", l.max_slots * l.max_slots);
  plan.add<float>("roadmap.home_row", l.max_nodes);
  plan.add<std::uint32_t>("roadmap.home_parent", l.max_nodes);
  plan.add<float>("roadmap.drone_row", l.max_nodes);
  plan.add<std::int8_t>("roadmap.drone_visibility", l.max_slots);
  plan.add<HeapItem>("roadmap.heap", l.max_nodes * deg + 16);
  plan.add<std::uint64_t>("roadmap.pairs", l.max_slots * (l.max_slots - 1) / 2 + 1);
}

bool Roadmap::init(rt::Carver& c, const RoadmapLimits& l) {
  if (l.max_nodes < 2 || l.max_slots < 1 || l.max_slots > 65536 || l.max_degree < 2 || l.max_degree > 255 ||
      l.max_attachments < 1 || l.max_attachments > 8)
    return false;
  limits_ = l;
  stride_ = static_cast<std::size_t>(l.max_degree);
  pos_ = c.take<Vec3>("roadmap.nodes", l.max_nodes);
  deg_ = c.take<std::uint8_t>("roadmap.degree", l.max_nodes);
  nbr_ = c.take<std::uint32_t>("roadmap.neighbours", l.max_nodes * stride_);
  w_ = c.take<float>("roadmap.weights", l.max_nodes * stride_);
  slots_ = c.take<Slot>("roadmap.slots", l.max_slots);
  rows_ = c.take<float>("roadmap.rows", l.max_slots * l.max_nodes);
  vis_ = c.take<std::int8_t>("roadmap.visibility", l.max_slots * l.max_slots);
  pair_cost_ = c.take<float>("roadmap.pair_costs", l.max_slots * l.max_slots);
  home_row_ = c.take<float>("roadmap.home_row", l.max_nodes);
  home_parent_ = c.take<std::uint32_t>("roadmap.home_parent", l.max_nodes);
  drone_row_ = c.take<float>("roadmap.drone_row", l.max_nodes);
  drone_vis_ = c.take<std::int8_t>("roadmap.drone_visibility", l.max_slots);
  HeapItem* heap = c.take<HeapItem>("roadmap.heap", l.max_nodes * stride_ + 16);
  auto* pairs = c.take<std::uint64_t>("roadmap.pairs", l.max_slots * (l.max_slots - 1) / 2 + 1);
  if (!c.ok()) return false;
  pairs_.init(pairs, l.max_slots * (l.max_slots - 1) / 2 + 1);
  heap_.init(heap, l.max_nodes * stride_ + 16);
  reset(Vec3::Zero());
  return true;
}

void Roadmap::reset(const Vec3& home) {
  n_nodes_ = 1;
  pos_[0] = home;
  std::fill(deg_, deg_ + limits_.max_nodes, std::uint8_t{0});
  for (std::size_t s = 0; s < limits_.max_slots; ++s) slots_[s] = Slot{};
  std::fill(rows_, rows_ + limits_.max_slots * limits_.max_nodes, kUnreachable);
  std::fill(home_row_, home_row_ + limits_.max_nodes, kUnreachable);
  std::fill(drone_row_, drone_row_ + limits_.max_nodes, kUnreachable);
  drone_ = Slot{};
  graph_version_ = 1;
  home_version_ = 0;
  cycle_ = 0;
  revalidate_cursor_ = 0;
  last_drone_ = home;
  flown_since_ = 0.0;
  stats_ = RoadmapStats{};
  stats_.nodes = 1;
}

bool Roadmap::add_edge(std::uint32_t a, std::uint32_t b, float w) {
  for (int k = 0; k < deg_[a]; ++k)
    if (nbr_[a * stride_ + static_cast<std::size_t>(k)] == b) return false;
  auto make_room = [&](std::uint32_t n) -> bool {
    if (deg_[n] < limits_.max_degree) return true;
    // Full: drop the longest edge if the new one is shorter, but never a chain edge (consecutive
    // breadcrumbs): the chain keeps the graph connected.
    int worst = -1;
    float worst_w = w;
    for (int k = 0; k < deg_[n]; ++k) {
      const std::uint32_t m = nbr_[n * stride_ + static_cast<std::size_t>(k)];
      const bool chain = m + 1 == n || n + 1 == m;
      if (!chain && w_[n * stride_ + static_cast<std::size_t>(k)] > worst_w) {
        worst_w = w_[n * stride_ + static_cast<std::size_t>(k)];
        worst = k;
      }
    }
    if (worst < 0) return false;
    remove_edge(n, nbr_[n * stride_ + static_cast<std::size_t>(worst)]);
    return true;
  };
  const bool chain = a + 1 == b || b + 1 == a;
  if (!make_room(a) || !make_room(b)) {
    if (!chain) return false;
  }
  if (deg_[a] >= limits_.max_degree || deg_[b] >= limits_.max_degree) return false;
  nbr_[a * stride_ + deg_[a]] = b;
  w_[a * stride_ + deg_[a]] = w;
  ++deg_[a];
  nbr_[b * stride_ + deg_[b]] = a;
  w_[b * stride_ + deg_[b]] = w;
  ++deg_[b];
  ++stats_.edges;
  ++graph_version_;
  return true;
}

void Roadmap::remove_edge(std::uint32_t a, std::uint32_t b) {
  auto drop = [&](std::uint32_t n, std::uint32_t m) {
    for (int k = 0; k < deg_[n]; ++k) {
      const std::size_t at = n * stride_ + static_cast<std::size_t>(k);
      if (nbr_[at] != m) continue;
      const std::size_t last = n * stride_ + static_cast<std::size_t>(deg_[n] - 1);
      nbr_[at] = nbr_[last];
      w_[at] = w_[last];
      --deg_[n];
      return;
    }
  };
  drop(a, b);
  drop(b, a);
  --stats_.edges;
  ++graph_version_;
}

int Roadmap::nearest_nodes(const Vec3& p, double radius, double* beyond2, std::uint32_t* out,
                           int cap) const {
  // The `cap` nearest nodes with beyond < distance <= radius, nearest first (insertion into a small
  // sorted array: cap is a few dozen). *beyond2 (a squared distance) becomes the last one's, so
  // the next call continues where this one stopped; the comparison is on the same squared values,
  // so no node comes back twice.
  double d_out[64];
  int n = 0;
  cap = std::min(cap, 64);
  const double r2 = radius * radius, b2 = *beyond2;
  for (std::size_t i = 0; i < n_nodes_; ++i) {
    const double d2 = (pos_[i] - p).squaredNorm();
    if (d2 > r2 || d2 <= b2) continue;
    const double d = d2;
    if (n == cap && d >= d_out[n - 1]) continue;
    int k = n < cap ? n++ : cap - 1;
    while (k > 0 && d_out[k - 1] > d) {
      d_out[k] = d_out[k - 1];
      out[k] = out[k - 1];
      --k;
    }
    d_out[k] = d;
    out[k] = static_cast<std::uint32_t>(i);
  }
  if (n > 0) *beyond2 = d_out[n - 1];
  return n;
}

void Roadmap::connect_node(const CollisionSpace& xi, std::uint32_t n) {
  std::uint32_t cand[32];
  double beyond2 = -1.0;
  const int m = nearest_nodes(pos_[n], limits_.connect_radius, &beyond2, cand, 32);
  int made = 0;
  for (int k = 0; k < m && made < limits_.max_degree - 1; ++k) {
    const std::uint32_t c = cand[k];
    if (c == n || c + 1 == n) continue;  // the chain edge is added by the caller
    ++stats_.visibility_checks;
    if (!xi.segment_free(pos_[n], pos_[c])) continue;
    if (add_edge(n, c, static_cast<float>((pos_[n] - pos_[c]).norm()))) ++made;
  }
}

void Roadmap::observe_drone(const CollisionSpace& xi, const Vec3& drone) {
  const Vec3 prev = last_drone_;
  last_drone_ = drone;
  // The chain must stay homotopic to the flight (the way home retraces it, and the tether with
  // it): while the triangle from the last breadcrumb over the last move is free, the chord to the
  // drone sweeps continuously from the flight; where it is not (the drone went round something
  // within a spacing), the last position becomes a breadcrumb.
  if (limits_.homotopic_chain && (prev - pos_[n_nodes_ - 1]).norm() > 1e-6 && (drone - prev).norm() > 1e-9 &&
      !xi.triangle_free(pos_[n_nodes_ - 1], prev, drone)) {
    ++stats_.homotopy_breadcrumbs;
    add_breadcrumb(xi, prev);
  }
  flown_since_ += (drone - prev).norm();
  if ((drone - pos_[n_nodes_ - 1]).norm() < limits_.breadcrumb_spacing) return;
  add_breadcrumb(xi, drone);
}

void Roadmap::add_breadcrumb(const CollisionSpace& xi, const Vec3& drone) {
  if (n_nodes_ == limits_.max_nodes) {
    ++stats_.nodes_refused;
    return;
  }
  const auto n = static_cast<std::uint32_t>(n_nodes_++);
  pos_[n] = drone;
  deg_[n] = 0;
  stats_.nodes = static_cast<std::uint32_t>(n_nodes_);
  // The chain edge weighs what was flown: always feasible, even where the chord is not in Ξ^E.
  const double chord = (drone - pos_[n - 1]).norm();
  add_edge(n - 1, n, static_cast<float>(xi.segment_free(pos_[n - 1], drone) ? chord : std::max(chord, flown_since_)));
  flown_since_ = 0.0;
  connect_node(xi, n);
  // Viewpoint slots near the new breadcrumb may see it: better attachments, fresher rows.
  for (std::size_t s = 0; s < limits_.max_slots; ++s) {
    Slot& sl = slots_[s];
    if (!sl.alive) continue;
    const double d = (sl.pos - drone).norm();
    if (d > limits_.connect_radius) continue;
    int worst = -1;
    if (sl.n_attach == limits_.max_attachments) {
      float wd = static_cast<float>(d);
      for (int k = 0; k < sl.n_attach; ++k)
        if (sl.attach_d[k] > wd) {
          wd = sl.attach_d[k];
          worst = k;
        }
      if (worst < 0) continue;
    }
    ++stats_.visibility_checks;
    if (!xi.segment_free(sl.pos, drone)) continue;
    const int k = worst >= 0 ? worst : sl.n_attach++;
    sl.attach[k] = n;
    sl.attach_d[k] = static_cast<float>(d);
    sl.row_version = std::min<std::uint64_t>(sl.row_version, 1);  // stale; the row stays a bound
    sl.dirty = true;
  }
}

void Roadmap::revalidate(const CollisionSpace& xi, int budget) {
  bool removed = false;
  for (int b = 0; b < budget && n_nodes_ > 1; ++b) {
    const std::size_t i = revalidate_cursor_ % n_nodes_;
    for (int k = 0; k < deg_[i]; ++k) {
      const std::uint32_t j = nbr_[i * stride_ + static_cast<std::size_t>(k)];
      if (j < i || j == i + 1) continue;  // each edge once; chain edges were flown
      ++stats_.visibility_checks;
      if (!xi.segment_free(pos_[i], pos_[j])) {
        remove_edge(static_cast<std::uint32_t>(i), j);
        ++stats_.edges_removed;
        removed = true;
        --k;
      }
    }
    ++revalidate_cursor_;
  }
  if (removed)  // rows may have used the edge: recompute all (they are no longer bounds)
    for (std::size_t s = 0; s < limits_.max_slots; ++s) {
      slots_[s].row_version = 0;
      slots_[s].dirty = true;
    }
}

void Roadmap::attach(const CollisionSpace& xi, Slot& s, int* checks_left, bool drone) {
  std::uint32_t cand[24];
  double beyond2 = -1.0;
  while (s.n_attach < limits_.max_attachments && *checks_left > 0) {
    const int m = nearest_nodes(s.pos, limits_.connect_radius, &beyond2, cand, 24);
    if (m == 0) break;
    for (int k = 0; k < m && s.n_attach < limits_.max_attachments && *checks_left > 0; ++k) {
      bool dup = false;
      for (int a = 0; a < s.n_attach; ++a) dup |= s.attach[a] == cand[k];
      if (dup) continue;
      --*checks_left;
      ++stats_.visibility_checks;
      if (!xi.segment_free(s.pos, pos_[cand[k]])) continue;
      s.attach[s.n_attach] = cand[k];
      s.attach_d[s.n_attach] = static_cast<float>((s.pos - pos_[cand[k]]).norm());
      ++s.n_attach;
    }
    if (drone) break;  // the drone has the chain attachment; one batch is enough
  }
}

void Roadmap::dijkstra(const std::uint32_t* seeds, const float* seed_d, int n_seeds, float* row,
                       std::uint32_t* parent) {
  ++stats_.dijkstras;
  std::fill(row, row + n_nodes_, kUnreachable);
  if (parent) std::fill(parent, parent + n_nodes_, kNoParent);
  heap_.clear();
  for (int k = 0; k < n_seeds; ++k) {
    if (seed_d[k] < row[seeds[k]]) {
      row[seeds[k]] = seed_d[k];
      heap_.push({seed_d[k], seeds[k]});
    }
  }
  while (!heap_.empty()) {
    const HeapItem it = heap_.pop();
    if (it.d > row[it.node]) continue;
    for (int k = 0; k < deg_[it.node]; ++k) {
      const std::size_t e = it.node * stride_ + static_cast<std::size_t>(k);
      const std::uint32_t m = nbr_[e];
      const float d = it.d + w_[e];
      if (d < row[m]) {
        row[m] = d;
        if (parent) parent[m] = it.node;
        // Capacity is the edge count, so a push cannot fail: each relaxation of an edge in the
        // direction it improves pushes once at most per improvement, bounded by E per node pop.
        heap_.push({d, m});
      }
    }
  }
}

float Roadmap::via_row(const float* row, const Slot& t) const {
  float best = kUnreachable;
  for (int k = 0; k < t.n_attach; ++k) best = std::min(best, row[t.attach[k]] + t.attach_d[k]);
  return best;
}

void Roadmap::update_targets(const CollisionSpace& xi, const Vec3& drone,
                             std::span<const Vec3> viewpoints, std::int32_t* slot_of) {
  ++cycle_;
  for (std::size_t s = 0; s < limits_.max_slots; ++s) slots_[s].seen = false;
  // 1. Slots: keep the identity of viewpoints that moved less than match_distance.
  for (std::size_t v = 0; v < viewpoints.size(); ++v) {
    std::int32_t best = -1;
    double best_d2 = limits_.match_distance * limits_.match_distance;  // squared: no root per slot
    for (std::size_t s = 0; s < limits_.max_slots; ++s) {
      const Slot& sl = slots_[s];
      if (!sl.alive || sl.seen) continue;
      const double d2 = (sl.pos - viewpoints[v]).squaredNorm();
      if (d2 <= best_d2) {
        best_d2 = d2;
        best = static_cast<std::int32_t>(s);
      }
    }
    if (best < 0) {  // a new slot: a free one, else the one unseen for longest
      std::int32_t oldest = -1;
      for (std::size_t s = 0; s < limits_.max_slots && best < 0; ++s)
        if (!slots_[s].alive) best = static_cast<std::int32_t>(s);
      if (best < 0) {
        for (std::size_t s = 0; s < limits_.max_slots; ++s)
          if (!slots_[s].seen && (oldest < 0 || slots_[s].last_seen < slots_[oldest].last_seen))
            oldest = static_cast<std::int32_t>(s);
        best = oldest;
        if (best >= 0) ++stats_.slots_evicted;
      }
      if (best < 0) {  // more viewpoints than slots this cycle
        slot_of[v] = -1;
        continue;
      }
      Slot& sl = slots_[best];
      sl = Slot{};
      sl.alive = true;
      sl.id = next_id_++;
      sl.pos = viewpoints[v];
      for (std::size_t o = 0; o < limits_.max_slots; ++o) {
        visibility(static_cast<std::size_t>(best), o) = 0;
        visibility(o, static_cast<std::size_t>(best)) = 0;
      }
      // Its row is not cleared: with row_version 0 nothing reads it (row_of), and dijkstra()
      // writes every entry below n_nodes_ before it is read (those above were never written).
    }
    Slot& sl = slots_[best];
    sl.seen = true;
    sl.last_seen = cycle_;
    slot_of[v] = best;
  }
  stats_.slots_alive = 0;
  for (std::size_t s = 0; s < limits_.max_slots; ++s) {
    Slot& sl = slots_[s];
    if (sl.alive && !sl.seen && cycle_ - sl.last_seen > limits_.forget_after_cycles) sl.alive = false;
    stats_.slots_alive += sl.alive;
  }

  // 2. Attachments and slot-to-slot visibility, within the check budget.
  int checks = check_budget_ > 0 ? std::min(check_budget_, limits_.attach_checks_per_cycle) : limits_.attach_checks_per_cycle;
  for (std::size_t s = 0; s < limits_.max_slots && checks > 0; ++s) {
    Slot& sl = slots_[s];
    if (!sl.seen || sl.n_attach > 0) continue;
    attach(xi, sl, &checks, false);
    if (sl.n_attach > 0) {
      sl.row_version = 0;
      sl.dirty = true;
    }
  }
  // Slot pairs not checked yet, nearest first: a tour joins near viewpoints, and a short segment
  // costs less to walk, so the budget goes where it buys most. Pairs beyond connect_radius are
  // settled as blocked without a check; those beyond the budget wait for the next cycle.
  pairs_.clear();
  for (std::size_t a = 0; a < limits_.max_slots; ++a) {
    if (!slots_[a].seen) continue;
    for (std::size_t b = a + 1; b < limits_.max_slots; ++b) {
      if (!slots_[b].seen || visibility(a, b) != 0) continue;
      const double d2 = (slots_[a].pos - slots_[b].pos).squaredNorm();
      if (d2 <= limits_.connect_radius * limits_.connect_radius) {
        // Key: the distance's bits (a non-negative float orders as its bits), then a, then b:
        // one integer compare for the selection below. Fits: one entry per pair.
        std::uint32_t bits;
        const float d = static_cast<float>(std::sqrt(d2));
        std::memcpy(&bits, &d, sizeof bits);
        pairs_.push_back(static_cast<std::uint64_t>(bits) << 32 | a << 16 | b);
        continue;
      }
      visibility(a, b) = -1;
      visibility(b, a) = -1;
    }
  }
  const std::size_t n_check = std::min(pairs_.size(), static_cast<std::size_t>(std::max(checks, 0)));
  if (nearest_first_ && n_check < pairs_.size())  // keys are distinct: the same pairs every time
    std::nth_element(pairs_.begin(), pairs_.begin() + static_cast<std::ptrdiff_t>(n_check), pairs_.end());
  for (std::size_t k = 0; k < n_check; ++k) {
    const std::size_t a = pairs_[k] >> 16 & 0xFFFF, b = pairs_[k] & 0xFFFF;
    --checks;
    ++stats_.visibility_checks;
    const std::int8_t v = xi.segment_free(slots_[a].pos, slots_[b].pos) ? 1 : -1;
    visibility(a, b) = v;
    visibility(b, a) = v;
    if (v == 1) {  // a straight line: the pair's cost is known now
      const float d = static_cast<float>((slots_[a].pos - slots_[b].pos).norm());
      pair_cost_[a * limits_.max_slots + b] = d;
      pair_cost_[b * limits_.max_slots + a] = d;
    }
  }

  // 3. The drone: the chain attachment (what was flown since the last breadcrumb), what it sees,
  // direct sight of each viewpoint, and its row.
  drone_ = Slot{};
  drone_.pos = drone;
  drone_.attach[0] = static_cast<std::uint32_t>(n_nodes_ - 1);
  drone_.attach_d[0] = static_cast<float>(std::max((drone - pos_[n_nodes_ - 1]).norm(), flown_since_));
  drone_.n_attach = 1;
  int drone_checks = 4 * limits_.max_attachments;
  attach(xi, drone_, &drone_checks, true);
  dijkstra(drone_.attach, drone_.attach_d, drone_.n_attach, drone_row_, nullptr);
  for (std::size_t s = 0; s < limits_.max_slots; ++s) {
    drone_vis_[s] = 0;
    if (!slots_[s].seen) continue;
    if ((slots_[s].pos - drone).norm() <= limits_.connect_radius) {
      ++stats_.visibility_checks;
      drone_vis_[s] = xi.segment_free(drone, slots_[s].pos) ? 1 : -1;
    }
  }

  // 4. Home's row when the graph changed, then the stalest viewpoint rows within budget.
  if (home_version_ != graph_version_) {
    const std::uint32_t home = 0;
    const float zero = 0.0f;
    dijkstra(&home, &zero, 1, home_row_, home_parent_);
    home_version_ = graph_version_;
  }
  for (int r = 0; r < limits_.rows_per_cycle; ++r) {
    std::int32_t pick = -1;
    for (std::size_t s = 0; s < limits_.max_slots; ++s) {
      const Slot& sl = slots_[s];
      if (!sl.seen || sl.n_attach == 0 || sl.row_version == graph_version_) continue;
      if (pick < 0 || sl.row_version < slots_[pick].row_version) pick = static_cast<std::int32_t>(s);
    }
    if (pick < 0) break;
    Slot& sl = slots_[pick];
    dijkstra(sl.attach, sl.attach_d, sl.n_attach, rows_ + static_cast<std::size_t>(pick) * limits_.max_nodes, nullptr);
    sl.row_version = graph_version_;
    sl.dirty = true;
  }
  // Pair costs of the slots that changed, against every live slot.
  for (std::size_t a = 0; a < limits_.max_slots; ++a) {
    Slot& sa = slots_[a];
    if (!sa.alive || !sa.dirty) continue;
    for (std::size_t b = 0; b < limits_.max_slots; ++b) {
      if (!slots_[b].alive) continue;
      const float c = compute_cost(static_cast<std::int32_t>(a), static_cast<std::int32_t>(b));
      pair_cost_[a * limits_.max_slots + b] = c;
      pair_cost_[b * limits_.max_slots + a] = c;
    }
    sa.dirty = false;
  }
  stats_.stale_rows = 0;
  for (std::size_t s = 0; s < limits_.max_slots; ++s)
    stats_.stale_rows += slots_[s].seen && slots_[s].n_attach > 0 && slots_[s].row_version != graph_version_;
}

float Roadmap::cost(std::int32_t a, std::int32_t b) const {
  if (a >= 0 && b >= 0) return a == b ? 0.0f : pair_cost_[static_cast<std::size_t>(a) * limits_.max_slots + static_cast<std::size_t>(b)];
  return compute_cost(a, b);
}

float Roadmap::compute_cost(std::int32_t a, std::int32_t b) const {
  if (a == b) return 0.0f;
  if (a > b) std::swap(a, b);  // symmetric; now a <= b: kHome < kDrone < slots
  const bool a_slot = a >= 0, b_slot = b >= 0;
  auto row_of = [&](std::int32_t t) -> const float* {
    if (t == kHome) return home_row_;
    if (t == kDrone) return drone_row_;
    return slots_[static_cast<std::size_t>(t)].row_version ? rows_ + static_cast<std::size_t>(t) * limits_.max_nodes : nullptr;
  };
  auto pos_of = [&](std::int32_t t) -> Vec3 {
    if (t == kHome) return pos_[0];
    if (t == kDrone) return drone_.pos;
    return slots_[static_cast<std::size_t>(t)].pos;
  };
  const float straight = static_cast<float>((pos_of(a) - pos_of(b)).norm());
  // Direct sight: the geodesic is the straight line.
  if (a_slot && b_slot && visibility(static_cast<std::size_t>(a), static_cast<std::size_t>(b)) == 1)
    return straight;
  if (a == kDrone && b_slot && drone_vis_[b] == 1) return straight;
  // Through the breadcrumb graph, from whichever side has a row.
  auto via = [&](const float* row, std::int32_t t) -> float {
    if (!row) return kUnreachable;
    if (t == kHome) return row[0];
    if (t == kDrone) return via_row(row, drone_);
    return via_row(row, slots_[static_cast<std::size_t>(t)]);
  };
  const float best = std::min(via(row_of(a), b), via(row_of(b), a));
  return std::max(best, straight);  // never below the straight line (stale rows are bounds)
}

std::size_t Roadmap::path_to_home(Vec3* out, std::size_t cap) const {
  // The drone attachment with the smallest home distance, then home's parents to node 0.
  std::uint32_t start = UINT32_MAX;
  float best = kUnreachable;
  for (int k = 0; k < drone_.n_attach; ++k) {
    const float d = home_row_[drone_.attach[k]] + drone_.attach_d[k];
    if (d < best) {
      best = d;
      start = drone_.attach[k];
    }
  }
  if (start == UINT32_MAX || home_version_ == 0) return 0;
  std::size_t n = 0;
  for (std::uint32_t v = start; v != kNoParent && n < cap; v = v == 0 ? kNoParent : home_parent_[v]) out[n++] = pos_[v];
  return n;
}

}  // namespace tape::planner
