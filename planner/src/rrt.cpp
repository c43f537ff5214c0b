#include "tape/planner/rrt.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tape::planner {

const char* to_string(RrtStatus s) {
  switch (s) {
    case RrtStatus::kOk:
      return "ok";
    case RrtStatus::kStartBlocked:
      return "start blocked";
    case RrtStatus::kGoalBlocked:
      return "goal blocked";
    case RrtStatus::kIterationLimit:
      return "iteration limit";
    case RrtStatus::kNodeLimit:
      return "node limit";
    case RrtStatus::kPathOverflow:
      return "path overflow";
    case RrtStatus::kBadBounds:
      return "bad bounds";
  }
  return "?";
}

void RrtRope::plan(rt::MemoryPlan& plan, const RrtLimits& l) {
  plan.add<Node>("rrt.nodes", l.max_nodes);
  plan.add<std::int32_t>("rrt.index", 2 * static_cast<std::size_t>(l.max_nodes));
  plan.add<std::int32_t>("rrt.grid", 2 * static_cast<std::size_t>(l.grid_cells));
  plan.add<std::uint64_t>("rrt.bits", 2 * bit_words(l.grid_cells));
  plan.add<Vec3>("rrt.path_a", l.max_path_points);
  plan.add<Vec3>("rrt.path_b", l.max_path_points);
  plan.add<Vec3>("rrt.path_c", l.max_path_points);
  if (l.grid_visited > 0) GridSearch::plan(plan, GridSearchLimits{l.grid_visited});
}

bool RrtRope::init(rt::Carver& carver, const RrtLimits& l) {
  limits_ = l;
  nodes_ = carver.take<Node>("rrt.nodes", l.max_nodes);
  std::int32_t* idx =
      carver.take<std::int32_t>("rrt.index", 2 * static_cast<std::size_t>(l.max_nodes));
  std::int32_t* heads = carver.take<std::int32_t>("rrt.grid", 2 * static_cast<std::size_t>(l.grid_cells));
  std::uint64_t* bits = carver.take<std::uint64_t>("rrt.bits", 2 * bit_words(l.grid_cells));
  path_a_ = carver.take<Vec3>("rrt.path_a", l.max_path_points);
  path_b_ = carver.take<Vec3>("rrt.path_b", l.max_path_points);
  path_c_ = carver.take<Vec3>("rrt.path_c", l.max_path_points);
  if (!nodes_ || !idx || !heads || !bits || !path_a_ || !path_b_ || !path_c_ || l.max_nodes < 2 ||
      l.grid_cells < 1 || l.max_path_points < 2) {
    nodes_ = nullptr;
    return false;
  }
  if (l.grid_visited > 0 && !grid_search_.init(carver, GridSearchLimits{l.grid_visited})) {
    nodes_ = nullptr;
    return false;
  }
  index_[0] = idx;
  index_[1] = idx + l.max_nodes;
  head_[0] = heads;
  head_[1] = heads + l.grid_cells;
  bits_[0] = bits;
  bits_[1] = bits + bit_words(l.grid_cells);
  return true;
}

// A grid of cubic cells over the bounds, as fine as the cell budget allows but not finer than a
// step (finer cells only make the shells emptier).
void RrtRope::reset_trees(const Aabb& bounds, double step) {
  bounds_ = bounds;
  const Vec3 size = bounds.size();
  const double volume = size.x() * size.y() * size.z();
  cell_ = std::max(step, std::cbrt(volume / static_cast<double>(limits_.grid_cells)));
  // Coarser by 5 % until the cells fit: a long or thin box can take many steps, and each
  // dimension keeps at least one cell, so a cell as large as the box fits (bounds are finite:
  // at most log(size / cell) / log(1.05) steps). Counted in doubles: no int overflow on the way.
  for (;;) {
    double n = 1.0, d[3];
    for (int a = 0; a < 3; ++a) {
      d[a] = std::max(1.0, std::ceil(size[a] / cell_));
      n *= d[a];
    }
    if (n <= static_cast<double>(limits_.grid_cells)) {
      for (int a = 0; a < 3; ++a) dims_[a] = static_cast<std::int32_t>(d[a]);
      break;
    }
    cell_ *= 1.05;
  }
  node_count_ = 0;
  tree_count_[0] = tree_count_[1] = 0;
  // The heads need no clearing: a cell's head is read only when its bit is set.
  const std::size_t words = bit_words(static_cast<std::uint32_t>(grid_cells_used()));
  for (int t = 0; t < 2; ++t) std::fill(bits_[t], bits_[t] + words, std::uint64_t{0});
}

std::uint32_t RrtRope::cell_of(const Vec3& p, std::int32_t* ix, std::int32_t* iy,
                               std::int32_t* iz) const {
  std::int32_t c[3];
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor((p[a] - bounds_.lo[a]) / cell_);
    c[a] = static_cast<std::int32_t>(std::clamp(f, 0.0, static_cast<double>(dims_[a] - 1)));
  }
  *ix = c[0];
  *iy = c[1];
  *iz = c[2];
  return static_cast<std::uint32_t>((c[2] * dims_[1] + c[1]) * dims_[0] + c[0]);
}

std::int32_t RrtRope::add_node(int tree, const Vec3& p, std::int32_t parent) {
  if (node_count_ >= limits_.max_nodes) return -1;
  const std::int32_t id = static_cast<std::int32_t>(node_count_++);
  std::int32_t ix, iy, iz;
  const std::uint32_t k = cell_of(p, &ix, &iy, &iz);
  std::uint64_t& word = bits_[tree][k >> 6];
  const std::uint64_t bit = std::uint64_t{1} << (k & 63);
  nodes_[id] = Node{p, parent, (word & bit) ? head_[tree][k] : -1};
  word |= bit;
  head_[tree][k] = id;
  const std::int32_t c[3] = {ix, iy, iz};
  for (int a = 0; a < 3; ++a) {
    if (tree_count_[tree] == 0 || c[a] < box_lo_[tree][a]) box_lo_[tree][a] = c[a];
    if (tree_count_[tree] == 0 || c[a] > box_hi_[tree][a]) box_hi_[tree][a] = c[a];
  }
  index_[tree][tree_count_[tree]++] = id;
  return id;
}

namespace {
// The running minimum of (squared distance, id): the same node whatever order the candidates come
// in, so the grid's shells and brute force agree.
inline void keep_nearer(std::int32_t id, double d, std::int32_t* best, double* bd) {
  if (d < *bd || (d == *bd && id < *best)) {
    *bd = d;
    *best = id;
  }
}
}  // namespace

std::int32_t RrtRope::nearest_brute(int tree, const Vec3& q) const {
  std::int32_t best = -1;
  double bd = std::numeric_limits<double>::infinity();
  for (std::uint32_t k = 0; k < tree_count_[tree]; ++k) {
    const std::int32_t id = index_[tree][k];
    keep_nearer(id, (nodes_[id].p - q).squaredNorm(), &best, &bd);
  }
  return best;
}

std::int32_t RrtRope::nearest(int tree, const Vec3& q, bool brute) const {
  if (tree_count_[tree] == 0) return -1;
  if (brute || tree_count_[tree] <= kBruteNodes) return nearest_brute(tree, q);
  std::int32_t c[3];
  cell_of(q, &c[0], &c[1], &c[2]);
  const std::int32_t* lo = box_lo_[tree];
  const std::int32_t* hi = box_hi_[tree];
  // Shells nearer than r0 miss the tree's box; shells beyond r1 lie wholly outside it.
  std::int32_t r0 = 0, r1 = 0;
  for (int a = 0; a < 3; ++a) {
    r0 = std::max({r0, lo[a] - c[a], c[a] - hi[a]});
    r1 = std::max({r1, c[a] - lo[a], hi[a] - c[a]});
  }
  std::int32_t best = -1;
  double bd = std::numeric_limits<double>::infinity();
  const std::uint64_t* bits = bits_[tree];
  const auto scan = [&](std::uint32_t k) {
    for (std::int32_t id = head_[tree][k]; id >= 0; id = nodes_[id].next)
      keep_nearer(id, (nodes_[id].p - q).squaredNorm(), &best, &bd);
  };
  std::uint64_t visited = 0;
  const std::uint64_t budget = 2ull * tree_count_[tree] + 27;
  for (std::int32_t r = r0; r <= r1; ++r) {
    const std::int32_t z0 = std::max(c[2] - r, lo[2]), z1 = std::min(c[2] + r, hi[2]);
    const std::int32_t y0 = std::max(c[1] - r, lo[1]), y1 = std::min(c[1] + r, hi[1]);
    for (std::int32_t z = z0; z <= z1; ++z) {
      for (std::int32_t y = y0; y <= y1; ++y) {
        if (++visited > budget) {  // a row costs as much as a cell
          ++nn_brute_;
          return nearest_brute(tree, q);
        }
        const auto row = static_cast<std::uint32_t>((z * dims_[1] + y) * dims_[0]);
        if (std::abs(z - c[2]) == r || std::abs(y - c[1]) == r) {
          // On a face, the whole row of the shell: each cell counts, its bits are read by words.
          const std::int32_t x0 = std::max(c[0] - r, lo[0]), x1 = std::min(c[0] + r, hi[0]);
          if (x0 > x1) continue;
          visited += static_cast<std::uint64_t>(x1 - x0 + 1);
          if (visited > budget) {
            ++nn_brute_;
            return nearest_brute(tree, q);
          }
          const std::uint32_t b0 = row + static_cast<std::uint32_t>(x0), b1 = row + static_cast<std::uint32_t>(x1);
          for (std::uint32_t w = b0 >> 6; w <= b1 >> 6; ++w) {
            std::uint64_t m = bits[w];
            if (w == b0 >> 6) m &= ~std::uint64_t{0} << (b0 & 63);
            if (w == b1 >> 6) m &= ~std::uint64_t{0} >> (63 - (b1 & 63));
            for (; m != 0; m &= m - 1) scan(w << 6 | static_cast<std::uint32_t>(__builtin_ctzll(m)));
          }
        } else {
          // Off the faces, only the row's two ends (x = c ± r; the row's count covers them).
          for (const std::int32_t x : {c[0] - r, c[0] + r}) {
            if (x < lo[0] || x > hi[0]) continue;
            const std::uint32_t k = row + static_cast<std::uint32_t>(x);
            if (bits[k >> 6] >> (k & 63) & 1) scan(k);
          }
        }
      }
    }
    // Nodes in shells beyond r are at least r cells away (also for a query outside the grid,
    // whose cell is clamped: it is only farther from them).
    if (best >= 0 && std::sqrt(bd) <= static_cast<double>(r) * cell_) break;
  }
  return best;
}

bool RrtRope::finish(const CollisionSpace& xi_e, Path& raw, Path& out, const RrtConfig& cfg, RrtResult& res) {
  res.raw_length = path_length(raw.span());
  // Only the final path has to fit the caller's output.
  Path shortened;
  shortened.init(path_c_, limits_.max_path_points);
  if (cfg.shortcut) {
    Path scratch;
    scratch.init(path_b_, limits_.max_path_points);
    res.rope = rope_shortcut(xi_e, raw.span(), shortened, scratch, cfg.rope);
    if (!res.rope.ok) return false;
  } else {
    shortened.assign(raw.span());
  }
  return out.assign(shortened.span());
}

bool RrtRope::build_path(int tree_a, std::int32_t na, std::int32_t nb, Path& raw) const {
  // na (tree_a) and nb (the other tree) are at the same point. Chain from the start root.
  const std::int32_t from_start = tree_a == 0 ? na : nb;
  const std::int32_t from_goal = tree_a == 0 ? nb : na;
  raw.clear();
  std::size_t n = 0;
  for (std::int32_t id = from_start; id >= 0; id = nodes_[id].parent) ++n;
  if (n > raw.capacity()) return false;
  raw.resize(n);
  std::size_t k = n;
  for (std::int32_t id = from_start; id >= 0; id = nodes_[id].parent) raw[--k] = nodes_[id].p;
  for (std::int32_t id = nodes_[from_goal].parent; id >= 0; id = nodes_[id].parent)
    if (!raw.push_back(nodes_[id].p)) return false;
  return true;
}

RrtResult RrtRope::plan_path(const CollisionSpace& xi_e, const Vec3& start, const Vec3& goal,
                             rt::Rng& rng, Path& out, const RrtConfig& cfg) {
  RrtResult res;
  out.clear();
  out.push_back(start);
  const Aabb bounds = xi_e.bounds();
  if (!initialised() || !bounds.valid() || !bounds.lo.allFinite() || !bounds.hi.allFinite() || out.capacity() < 2) {
    res.status = RrtStatus::kBadBounds;
    return res;
  }
  if (!xi_e.point_free(start)) {
    res.status = RrtStatus::kStartBlocked;
    return res;
  }
  if (!xi_e.point_free(goal)) {
    res.status = RrtStatus::kGoalBlocked;
    return res;
  }
  if (cfg.straight_first) {
    ++res.segment_checks;
    if (xi_e.segment_free(start, goal)) {
      out.push_back(goal);
      res.status = RrtStatus::kOk;
      res.straight = true;
      res.raw_length = res.length = distance(start, goal);
      return res;
    }
  }

  const double step = std::max(cfg.step, 1e-6);
  reset_trees(bounds, step);
  const std::uint32_t brute_before = nn_brute_;
  add_node(0, start, -1);
  add_node(1, goal, -1);
  int a = 0;  // the tree that extends this iteration
  for (res.iterations = 0; res.iterations < cfg.max_iterations; ++res.iterations, a = 1 - a) {
    const int b = 1 - a;
    Vec3 target = Vec3::Zero();
    if (rng.uniform01() < cfg.goal_bias) {
      target = nodes_[index_[b][0]].p;
    } else {
      // One draw per statement: the order of evaluation of function arguments is unspecified
      // (GCC evaluates them differently on x86-64 and aarch64), which would break determinism.
      // Draws in the bounds until one is free (at most free_sample_tries): in a cavity most of
      // the box is rock, and a step towards rock is mostly blocked, an iteration wasted.
      for (std::uint32_t k = 0; k < std::max<std::uint32_t>(cfg.free_sample_tries, 1); ++k) {
        const double x = rng.uniform(bounds.lo.x(), bounds.hi.x());
        const double y = rng.uniform(bounds.lo.y(), bounds.hi.y());
        const double z = rng.uniform(bounds.lo.z(), bounds.hi.z());
        target = Vec3(x, y, z);
        if (xi_e.point_free(target)) break;
      }
    }
    // EXTEND tree a one step towards the target.
    const std::int32_t na = nearest(a, target, false);
    const Vec3 from = nodes_[na].p;
    const Vec3 d = target - from;
    const double dl = d.norm();
    if (dl <= 0.0) continue;
    const Vec3 q = dl <= step ? target : Vec3(from + (step / dl) * d);
    ++res.segment_checks;
    if (!xi_e.segment_free(from, q)) continue;
    const std::int32_t added = add_node(a, q, na);
    if (added < 0) {
      res.status = RrtStatus::kNodeLimit;
      break;
    }
    // CONNECT tree b towards it: steps from its nearest node until reached or trapped.
    std::int32_t nb = nearest(b, q, false);
    for (;;) {
      const Vec3 p = nodes_[nb].p;
      const Vec3 e = q - p;
      const double el = e.norm();
      const bool reach = el <= step;
      const Vec3 s = reach ? q : Vec3(p + (step / el) * e);
      ++res.segment_checks;
      if (!xi_e.segment_free(p, s)) break;
      const std::int32_t id = add_node(b, s, nb);
      if (id < 0) {
        res.status = RrtStatus::kNodeLimit;
        break;
      }
      nb = id;
      if (reach) {
        res.status = RrtStatus::kOk;
        break;
      }
    }
    if (res.status == RrtStatus::kNodeLimit) break;
    if (res.status == RrtStatus::kOk) {
      ++res.iterations;
      Path raw;
      raw.init(path_a_, limits_.max_path_points);
      if (!build_path(a, added, nb, raw) || !finish(xi_e, raw, out, cfg, res)) res.status = RrtStatus::kPathOverflow;
      break;
    }
  }
  if (res.status != RrtStatus::kOk && res.status != RrtStatus::kNodeLimit &&
      res.status != RrtStatus::kPathOverflow)
    res.status = RrtStatus::kIterationLimit;
  res.nodes = node_count_;
  res.nn_brute = nn_brute_ - brute_before;
  if ((res.status == RrtStatus::kIterationLimit || res.status == RrtStatus::kNodeLimit) && cfg.grid_fallback &&
      grid_search_.initialised()) {
    res.grid = true;
    Path raw;
    raw.init(path_a_, limits_.max_path_points);
    // The goal's side first, on a small budget (RrtConfig::grid_pocket_cells): a goal sealed in a
    // pocket is proved so in that many cells, where the search from the start floods all of the
    // start's side before its limit says nothing. Otherwise the search as it was.
    const GridSearchResult pocket = cfg.grid_pocket_cells > 0
                                        ? grid_search_.reaches(xi_e, goal, start, cfg.grid_pocket_cells)
                                        : GridSearchResult{};
    res.grid_result = pocket.status == GridSearchStatus::kNoPath ? pocket : grid_search_.find(xi_e, start, goal, raw);
    if (res.grid_result.ok()) res.status = finish(xi_e, raw, out, cfg, res) ? RrtStatus::kOk : RrtStatus::kPathOverflow;
  }
  if (res.status != RrtStatus::kOk) {
    out.clear();
    out.push_back(start);
  } else {
    res.length = path_length(out.span());
  }
  return res;
}

}  // namespace tape::planner
