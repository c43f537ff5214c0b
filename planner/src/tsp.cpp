// TSP solvers of the global cycle; see tsp.h for the contract.
//
// The tour is an array (node at each position) with its inverse (position of each node): for the
// sizes we plan for (≤ a few hundred nodes) a segment reversal of at most n/2 elements is cheaper
// than any balanced-tree or two-level-list tour, and next/prev/between are O(1).
//
// Every k-opt move is applied as a sequence of 2-opt moves (move2), each valid on the tour as it is
// at that step; move2 looks at the current orientation itself, so the same sequences serve both
// search directions and it does not matter which side of the tour a reversal chose to flip.
#include "tape/planner/tsp.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "tape/rt/assert.h"
#include "tape/rt/prng.h"

namespace tape::planner {

const char* to_string(TspStatus s) {
  switch (s) {
    case TspStatus::kOk: return "ok";
    case TspStatus::kNotInitialised: return "not initialised";
    case TspStatus::kTooManyNodes: return "too many nodes";
    case TspStatus::kBadArgument: return "bad argument";
    case TspStatus::kBadCost: return "bad cost";
    case TspStatus::kDuplicateId: return "duplicate id";
  }
  return "?";
}

const char* to_string(TspStop s) {
  switch (s) {
    case TspStop::kBudget: return "budget";
    case TspStop::kDeadline: return "deadline";
    case TspStop::kConverged: return "converged";
    case TspStop::kWorkCap: return "work cap";
  }
  return "?";
}

namespace {
constexpr int kMaxNodesLimit = 65536;
constexpr int kMaxNeighbours = 64;
}  // namespace

bool TspSolver::valid(const TspLimits& l) {
  return l.max_nodes >= 1 && l.max_nodes <= kMaxNodesLimit && l.neighbours >= 1 &&
         l.neighbours <= kMaxNeighbours;
}

namespace detail {

void TspState::plan(rt::MemoryPlan& plan, const TspLimits& l) {
  if (!TspSolver::valid(l)) return;
  const auto cap = static_cast<std::size_t>(l.max_nodes);
  const auto ck = cap * static_cast<std::size_t>(l.neighbours);
  plan.add<std::int32_t>("tsp.tour", cap);
  plan.add<std::int32_t>("tsp.pos", cap);
  plan.add<std::int32_t>("tsp.saved", cap);
  plan.add<std::int32_t>("tsp.scratch", cap);
  plan.add<std::int32_t>("tsp.queue", cap);
  plan.add<std::uint8_t>("tsp.queued", cap);
  plan.add<std::uint8_t>("tsp.mark", cap);
  plan.add<std::int32_t>("tsp.neigh", ck);
  plan.add<double>("tsp.neigh_cost", ck);
  plan.add<TspIdSlot>("tsp.ids", cap);
}

bool TspState::init(rt::Carver& carver, const TspLimits& l) {
  ready = false;
  if (!TspSolver::valid(l)) return false;
  const auto cap_z = static_cast<std::size_t>(l.max_nodes);
  const auto ck = cap_z * static_cast<std::size_t>(l.neighbours);
  tour = carver.take<std::int32_t>("tsp.tour", cap_z);
  pos = carver.take<std::int32_t>("tsp.pos", cap_z);
  saved = carver.take<std::int32_t>("tsp.saved", cap_z);
  scratch = carver.take<std::int32_t>("tsp.scratch", cap_z);
  queue = carver.take<std::int32_t>("tsp.queue", cap_z);
  queued = carver.take<std::uint8_t>("tsp.queued", cap_z);
  mark = carver.take<std::uint8_t>("tsp.mark", cap_z);
  neigh = carver.take<std::int32_t>("tsp.neigh", ck);
  neigh_cost = carver.take<double>("tsp.neigh_cost", ck);
  ids = carver.take<TspIdSlot>("tsp.ids", cap_z);
  if (!carver.ok()) return false;
  cap = l.max_nodes;
  k = l.neighbours;
  ready = true;
  return true;
}

}  // namespace detail

namespace {

// Longest segment a kick moves, and how many of t4's candidates the third level tries (LKH uses 5).
// Measured on the 13 TSPLIB instances (tests/bench/bench_tsp, 4 seeds): segments of 10/20/30/50/80
// gave mean gaps of 0.20/0.11/0.07/0.04/0.04 % at 1000 kicks; a third-level breadth of 5 was as
// good as 8 or 10 and faster, 3 was worse. Short segments make a kick cheap to repair but too
// weak to leave a 3-opt optimum.
constexpr int kKickSegment = 50;
constexpr int kBreadth5 = 5;
// Draws for a kick that does not cut the open path's fixed edge; then the kick is skipped.
constexpr int kKickTries = 16;

enum class Method { kIls3Opt, kNn2Opt };

template <typename T>
class Engine {
 public:
  Engine(detail::TspState& st, const T* cost, int n, Method method, const TspBudget& budget)
      : st_(st),
        cost_(cost),
        n_(n),
        method_(method),
        budget_(budget),
        max_evals_(budget.max_evaluations > 0
                       ? budget.max_evaluations
                       : 4000 * (static_cast<std::int64_t>(n) + std::max<std::int32_t>(budget.max_kicks, 0))),
        rng_(budget.seed),
        tour_(st.tour),
        pos_(st.pos),
        neigh_(st.neigh),
        ncost_(st.neigh_cost) {}

  TspResult run(bool open, int start, int end, const TspWarmStart& warm, std::int32_t* out);

 private:
  double c(int i, int j) const {
    return static_cast<double>(cost_[static_cast<std::size_t>(i) * static_cast<std::size_t>(n_) +
                                     static_cast<std::size_t>(j)]);
  }
  int next(int x) const {
    int p = pos_[x] + 1;
    if (p == n_) p = 0;
    return tour_[p];
  }
  int prev(int x) const {
    int p = pos_[x] - 1;
    if (p < 0) p = n_ - 1;
    return tour_[p];
  }
  // x lies on the path from a to b that follows next().
  bool between(int a, int x, int b) const {
    int px = pos_[x] - pos_[a];
    int pb = pos_[b] - pos_[a];
    if (px < 0) px += n_;
    if (pb < 0) pb += n_;
    return px <= pb;
  }
  template <bool F>
  int nx(int x) const {
    return F ? next(x) : prev(x);
  }
  template <bool F>
  int pv(int x) const {
    return F ? prev(x) : next(x);
  }
  template <bool F>
  bool btw(int a, int x, int b) const {
    return F ? between(a, x, b) : between(b, x, a);
  }
  bool fixed(int a, int b) const { return (a == fa_ && b == fb_) || (a == fb_ && b == fa_); }

  // Reverses the path a..b (following next()), or the rest of the tour when that is shorter: the
  // same undirected tour either way. O(min(len, n - len)).
  void reverse_path(int a, int b) {
    int i = pos_[a];
    int j = pos_[b];
    int len = j - i;
    if (len < 0) len += n_;
    len += 1;
    if (2 * len > n_) {
      const int ni = j + 1 == n_ ? 0 : j + 1;
      const int nj = i == 0 ? n_ - 1 : i - 1;
      i = ni;
      j = nj;
      len = n_ - len;
    }
    for (int s = 0; s < len / 2; ++s) {
      const int x = tour_[i];
      const int y = tour_[j];
      tour_[i] = y;
      pos_[y] = i;
      tour_[j] = x;
      pos_[x] = j;
      if (++i == n_) i = 0;
      if (--j < 0) j = n_ - 1;
    }
  }
  // The 2-opt move that removes (a,b), (x,d) and adds (b,x), (d,a); b follows a and d precedes x
  // in one of the two orientations.
  void move2(int a, int b, [[maybe_unused]] int x, int d) {
    if (next(a) == b) {
      TAPE_DASSERT(prev(x) == d);
      reverse_path(b, d);
    } else {
      TAPE_DASSERT(prev(a) == b && next(x) == d);
      reverse_path(d, b);
    }
  }

  void push(int x) {
    if (st_.queued[x]) return;
    st_.queued[x] = 1;
    st_.queue[qtail_] = x;
    if (++qtail_ == n_) qtail_ = 0;
    ++qcount_;
  }
  int pop() {
    const int x = st_.queue[qhead_];
    if (++qhead_ == n_) qhead_ = 0;
    --qcount_;
    st_.queued[x] = 0;
    return x;
  }
  void clear_queue() {
    while (qcount_ > 0) pop();
  }

  bool build_neighbours();
  void build_nearest_neighbour(int first, int last);
  TspStatus build_warm(bool open, int s, int e, const TspWarmStart& warm);
  void insert_cheapest(int x, int m, bool open_path);
  void index_positions() {
    for (int i = 0; i < n_; ++i) pos_[tour_[i]] = i;
  }
  double cycle_length() const {
    double sum = 0.0;
    for (int i = 0; i + 1 < n_; ++i) sum += c(tour_[i], tour_[i + 1]);
    return sum + c(tour_[n_ - 1], tour_[0]);
  }
  double abs_cycle_length() const {
    double sum = 0.0;
    for (int i = 0; i + 1 < n_; ++i) sum += std::fabs(c(tour_[i], tour_[i + 1]));
    return sum + std::fabs(c(tour_[n_ - 1], tour_[0]));
  }
  void verify() const {
#ifndef NDEBUG
    // Debug builds check every move's bookkeeping against the tour itself.
    const double len = cycle_length();
    TAPE_ASSERT(std::fabs(len - cur_) <= 1e-7 * (scale_ + 1.0));
    for (int i = 0; i < n_; ++i) TAPE_ASSERT(pos_[tour_[i]] == i);
#endif
  }

  template <bool F>
  double improve3(int t1);
  template <bool F>
  double improve2(int t1);
  // Descends until no node is active; false when max_evaluations stopped it.
  bool local_search();
  bool kick();

  detail::TspState& st_;
  const T* cost_;
  const int n_;
  const Method method_;
  const TspBudget& budget_;
  const std::int64_t max_evals_;
  rt::Rng rng_;
  std::int32_t* tour_;
  std::int32_t* pos_;
  const std::int32_t* neigh_;
  double* ncost_;
  int k_ = 0;
  int fa_ = -1;  // the fixed edge (open path: end, start); -1: none
  int fb_ = -1;
  double eps_ = 0.0;    // smallest gain that counts: rounding noise cannot make moves cycle
  double scale_ = 0.0;  // sum of |edge costs| of the start tour
  double cur_ = 0.0;    // current cycle length (including a fixed edge)
  int qhead_ = 0;
  int qtail_ = 0;
  int qcount_ = 0;
  std::int64_t evals_ = 0;
  std::int64_t moves_ = 0;
  int kept_ = 0;  // nodes placed from the warm order
};

template <typename T>
bool Engine<T>::build_neighbours() {
  // First the check that every cost is finite and symmetric, or the gains below would be wrong
  // and the search could cycle until the work cap. By 16 × 16 tiles: the transposed reads of a
  // tile stay in cache (read down whole columns they cost about as much as the row scans; the
  // lists and the check were ~5 % of bench_global's cycle, two solves a cycle).
  constexpr int kTile = 16;
  const T big = std::numeric_limits<T>::max();
  for (int bi = 0; bi < n_; bi += kTile)
    for (int bj = 0; bj <= bi; bj += kTile) {
      bool ok = true;
      const int ei = std::min(bi + kTile, n_), ej = std::min(bj + kTile, n_);
      for (int i = bi; i < ei; ++i) {
        const T* row = cost_ + static_cast<std::ptrdiff_t>(i) * n_;
        for (int j = bj; j < std::min(ej, i); ++j) {
          const T d = row[j];
          ok &= (d == cost_[static_cast<std::ptrdiff_t>(j) * n_ + i]) & (std::abs(d) <= big);  // NaN fails both
        }
      }
      if (!ok) return false;
    }
  // For each node the k cheapest others, by (cost, index): insertion into a sorted list, O(n²)
  // reads plus O(k) per insertion.
  // The scan compares in T against the list's last cost held in T (T to double is exact and
  // keeps the order, so the lists are the same as by comparing doubles).
  for (int i = 0; i < n_; ++i) {
    std::int32_t* nb = st_.neigh + static_cast<std::ptrdiff_t>(i) * k_;
    double* nc = ncost_ + static_cast<std::ptrdiff_t>(i) * k_;
    const T* row = cost_ + static_cast<std::ptrdiff_t>(i) * n_;
    int size = 0;
    T worst = big;  // nc[k_ - 1] once the list is full
    for (int j = 0; j < n_; ++j) {
      const T dt = row[j];
      if (size == k_ && !(dt < worst)) continue;
      if (j == i) continue;
      const double d = static_cast<double>(dt);
      int p = size < k_ ? size++ : k_ - 1;
      while (p > 0 && d < nc[p - 1]) {
        nc[p] = nc[p - 1];
        nb[p] = nb[p - 1];
        --p;
      }
      nc[p] = d;
      nb[p] = j;
      if (size == k_) worst = static_cast<T>(nc[k_ - 1]);
    }
  }
  return true;
}

template <typename T>
void Engine<T>::build_nearest_neighbour(int first, int last) {
  std::memset(st_.mark, 0, static_cast<std::size_t>(n_));
  int m = 0;
  int cur = first;
  st_.mark[cur] = 1;
  tour_[m++] = cur;
  if (last >= 0) st_.mark[last] = 1;
  const int fill = last >= 0 ? n_ - 1 : n_;
  while (m < fill) {
    // The first unvisited candidate is the nearest unvisited node overall; when all k candidates
    // are visited, scan (ties: lowest index).
    int best = -1;
    const std::int32_t* nb = neigh_ + static_cast<std::ptrdiff_t>(cur) * k_;
    for (int r = 0; r < k_; ++r) {
      if (!st_.mark[nb[r]]) {
        best = nb[r];
        break;
      }
    }
    if (best < 0) {
      double bc = 0.0;
      for (int j = 0; j < n_; ++j) {
        if (st_.mark[j]) continue;
        const double d = c(cur, j);
        if (best < 0 || d < bc) {
          bc = d;
          best = j;
        }
      }
    }
    st_.mark[best] = 1;
    tour_[m++] = best;
    cur = best;
  }
  if (last >= 0) tour_[m++] = last;
  TAPE_DASSERT(m == n_);
}

template <typename T>
void Engine<T>::insert_cheapest(int x, int m, bool open_path) {
  // tour_[0..m) is a cycle; in an open path its closing edge (tour_[m-1], tour_[0]) is the fixed
  // one and is not a place to insert. Ties: the first edge.
  int at = m;  // insert before position `at`
  if (m >= 2) {
    double best = 0.0;
    const int edges = open_path ? m - 1 : m;
    for (int i = 0; i < edges; ++i) {
      const int a = tour_[i];
      const int b = tour_[i + 1 == m ? 0 : i + 1];
      const double d = c(a, x) + c(x, b) - c(a, b);
      if (at == m || d < best) {
        best = d;
        at = i + 1;
      }
    }
  }
  for (int i = m; i > at; --i) tour_[i] = tour_[i - 1];
  tour_[at] = x;
}

template <typename T>
TspStatus Engine<T>::build_warm(bool open, int s, int e, const TspWarmStart& warm) {
  int slots = 0;
  if (warm.ids) {
    for (int i = 0; i < n_; ++i) st_.ids[i] = detail::TspIdSlot{warm.ids[i], i};
    std::sort(st_.ids, st_.ids + n_, [](const detail::TspIdSlot& a, const detail::TspIdSlot& b) {
      return a.id < b.id;
    });
    for (int i = 1; i < n_; ++i)
      if (st_.ids[i].id == st_.ids[i - 1].id) return TspStatus::kDuplicateId;
    slots = n_;
  }
  auto lookup = [&](std::int32_t id) -> int {
    if (!warm.ids) return id >= 0 && id < n_ ? id : -1;
    const detail::TspIdSlot* it = std::lower_bound(
        st_.ids, st_.ids + slots, id,
        [](const detail::TspIdSlot& a, std::int32_t v) { return a.id < v; });
    return it != st_.ids + slots && it->id == id ? it->index : -1;
  };
  std::memset(st_.mark, 0, static_cast<std::size_t>(n_));
  int m = 0;
  if (open) {
    tour_[m++] = s;
    st_.mark[s] = 1;
    st_.mark[e] = 1;
  }
  for (int i = 0; i < warm.order_n; ++i) {
    const int x = lookup(warm.order[i]);
    if (x < 0 || st_.mark[x]) continue;
    st_.mark[x] = 1;
    tour_[m++] = x;
  }
  kept_ = open ? m - 1 : m;
  if (open) tour_[m++] = e;
  for (int x = 0; x < n_; ++x) {
    if (st_.mark[x]) continue;
    insert_cheapest(x, m, open);
    ++m;
  }
  TAPE_DASSERT(m == n_);
  return TspStatus::kOk;
}

template <typename T>
template <bool F>
double Engine<T>::improve3(int t1) {
  // Sequential 3-opt from t1 (LK's gain criterion: every partial sum g_i > 0). With t2 = nx(t1):
  //   x1 = (t1,t2) out, y1 = (t2,t3) in, x2 = (t3,t4) out, then either close y2 = (t4,t1) (2-opt,
  //   t4 = pv(t3)) or y2 = (t4,t5) in, x3 = (t5,t6) out, y3 = (t6,t1) in. With t4 = pv(t3), t6 is
  //   the one neighbour of t5 that closes a tour (nx on t2..t4, pv on t3..t1); with t4 = nx(t3)
  //   (not a 2-opt move on its own) t5 must lie on t2..t3 and both neighbours close it: the
  //   segment exchange (t6 = nx(t5)) or the double reversal (t6 = pv(t5)).
  const int t2 = nx<F>(t1);
  if (fixed(t1, t2)) return 0.0;
  const double g0 = c(t1, t2);
  const std::int32_t* n2 = neigh_ + static_cast<std::ptrdiff_t>(t2) * k_;
  const double* c2 = ncost_ + static_cast<std::ptrdiff_t>(t2) * k_;
  const int t2n = nx<F>(t2);
  for (int i = 0; i < k_; ++i) {
    const double g1 = g0 - c2[i];
    if (g1 <= eps_) break;  // candidates are sorted: no later t3 can help
    const int t3 = n2[i];
    ++evals_;
    if (t3 == t2n || t3 == t1) continue;
    for (int cs = 0; cs < 2; ++cs) {
      const int t4 = cs == 0 ? pv<F>(t3) : nx<F>(t3);
      if (fixed(t3, t4)) continue;
      const double g2 = g1 + c(t3, t4);
      if (cs == 0) {
        const double gain = g2 - c(t4, t1);
        if (gain > eps_) {
          move2(t1, t2, t3, t4);
          push(t1), push(t2), push(t3), push(t4);
          return gain;
        }
      }
      const std::int32_t* n4 = neigh_ + static_cast<std::ptrdiff_t>(t4) * k_;
      const double* c4 = ncost_ + static_cast<std::ptrdiff_t>(t4) * k_;
      const int t4n = nx<F>(t4);
      const int t4p = pv<F>(t4);
      const int k5 = std::min(k_, kBreadth5);
      for (int j = 0; j < k5; ++j) {
        const double g3 = g2 - c4[j];
        if (g3 <= eps_) break;
        const int t5 = n4[j];
        ++evals_;
        if (t5 == t4n || t5 == t4p || t5 == t1) continue;
        if (cs == 0) {
          const int t6 = btw<F>(t2, t5, t4) ? nx<F>(t5) : pv<F>(t5);
          if (fixed(t5, t6)) continue;
          const double gain = g3 + c(t5, t6) - c(t6, t1);
          if (gain > eps_) {
            move2(t1, t2, t3, t4);
            move2(t1, t4, t5, t6);
            push(t1), push(t2), push(t3), push(t4), push(t5), push(t6);
            return gain;
          }
        } else {
          if (!btw<F>(t2, t5, t3)) continue;
          {
            const int t6 = nx<F>(t5);  // t5 != t3: t3 is t4's neighbour
            if (!fixed(t5, t6)) {
              const double gain = g3 + c(t5, t6) - c(t6, t1);
              if (gain > eps_) {
                // t1 [t2..t5] [t6..t3] t4  →  t1 [t6..t3] [t2..t5] t4: three reversals.
                move2(t1, t2, t4, t3);
                move2(t1, t3, t5, t6);
                move2(t3, t5, t4, t2);
                push(t1), push(t2), push(t3), push(t4), push(t5), push(t6);
                return gain;
              }
            }
          }
          if (t5 != t2) {
            const int t6 = pv<F>(t5);
            if (!fixed(t5, t6)) {
              const double gain = g3 + c(t5, t6) - c(t6, t1);
              if (gain > eps_) {
                // t1 [t2..t6] [t5..t3] t4  →  t1 [t6..t2] [t3..t5] t4: two reversals.
                move2(t1, t2, t5, t6);
                move2(t2, t5, t4, t3);
                push(t1), push(t2), push(t3), push(t4), push(t5), push(t6);
                return gain;
              }
            }
          }
        }
      }
    }
  }
  return 0.0;
}

template <typename T>
template <bool F>
double Engine<T>::improve2(int t1) {
  const int t2 = nx<F>(t1);
  if (fixed(t1, t2)) return 0.0;
  const double g0 = c(t1, t2);
  const std::int32_t* n2 = neigh_ + static_cast<std::ptrdiff_t>(t2) * k_;
  const double* c2 = ncost_ + static_cast<std::ptrdiff_t>(t2) * k_;
  const int t2n = nx<F>(t2);
  for (int i = 0; i < k_; ++i) {
    const double g1 = g0 - c2[i];
    if (g1 <= eps_) break;
    const int t3 = n2[i];
    ++evals_;
    if (t3 == t2n || t3 == t1) continue;
    const int t4 = pv<F>(t3);
    if (fixed(t3, t4)) continue;
    const double gain = g1 + c(t3, t4) - c(t4, t1);
    if (gain > eps_) {
      move2(t1, t2, t3, t4);
      push(t1), push(t2), push(t3), push(t4);
      return gain;
    }
  }
  return 0.0;
}

template <typename T>
bool Engine<T>::local_search() {
  while (qcount_ > 0) {
    if (evals_ >= max_evals_) {
      clear_queue();
      return false;
    }
    const int t1 = pop();
    double gain;
    if (method_ == Method::kIls3Opt) {
      gain = improve3<true>(t1);
      if (gain <= 0.0) gain = improve3<false>(t1);
    } else {
      gain = improve2<true>(t1);
      if (gain <= 0.0) gain = improve2<false>(t1);
    }
    if (gain > 0.0) {
      cur_ -= gain;
      ++moves_;
      verify();
    }
  }
  return true;
}

template <typename T>
bool Engine<T>::kick() {
  // Double bridge on two short adjacent segments: A B C D → A C B D. O(|B| + |C|).
  const int lmax = std::min(kKickSegment, (n_ - 2) / 2);
  for (int attempt = 0; attempt < kKickTries; ++attempt) {
    const int p = static_cast<int>(rng_.below(static_cast<std::uint32_t>(n_)));
    const int l1 = 1 + static_cast<int>(rng_.below(static_cast<std::uint32_t>(lmax)));
    const int l2 = 1 + static_cast<int>(rng_.below(static_cast<std::uint32_t>(lmax)));
    // Positions wrap by one subtraction, not a division per element: p < n and every offset
    // here is at most l1 + l2 + 1 < n (a division each was ~1 % of a mission's CPU).
    const auto wrap = [this](int q) { return q >= n_ ? q - n_ : q; };
    auto at = [&](int off) { return tour_[wrap(p + off)]; };
    const int a = at(0), b1 = at(1), bl = at(l1), c1 = at(l1 + 1), cl = at(l1 + l2),
              d = at(l1 + l2 + 1);
    if (fixed(a, b1) || fixed(bl, c1) || fixed(cl, d)) continue;
    const double delta = c(a, c1) + c(cl, b1) + c(bl, d) - c(a, b1) - c(bl, c1) - c(cl, d);
    std::int32_t* buf = st_.scratch;
    for (int i = 0; i < l2; ++i) buf[i] = at(l1 + 1 + i);
    for (int i = 0; i < l1; ++i) buf[l2 + i] = at(1 + i);
    int q = wrap(p + 1);
    for (int i = 0; i < l1 + l2; ++i) {
      tour_[q] = buf[i];
      pos_[buf[i]] = q;
      if (++q == n_) q = 0;
    }
    cur_ += delta;
    push(a), push(b1), push(bl), push(c1), push(cl), push(d);
    verify();
    return true;
  }
  return false;
}

template <typename T>
TspResult Engine<T>::run(bool open, int s, int e, const TspWarmStart& warm, std::int32_t* out) {
  TspResult r;
  if (open && s == e) open = false;  // a round trip from start: the closed tour, rotated

  if (n_ <= 3) {
    // One order up to direction: start, the others by index, end.
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j)
        if (i != j && (!std::isfinite(c(i, j)) || c(i, j) != c(j, i))) {
          r.status = TspStatus::kBadCost;
          return r;
        }
    int m = 0;
    const int first = s >= 0 ? s : 0;
    out[m++] = first;
    for (int x = 0; x < n_; ++x)
      if (x != first && !(open && x == e)) out[m++] = x;
    if (open) out[m++] = e;
    double len = 0.0;
    for (int i = 0; i + 1 < n_; ++i) len += c(out[i], out[i + 1]);
    if (!open && n_ >= 2) len += c(out[n_ - 1], out[0]);
    r.length = r.initial_length = len;
    r.stopped_by = TspStop::kConverged;
    return r;
  }

  k_ = std::min(st_.k, n_ - 1);
  if (!build_neighbours()) {
    r.status = TspStatus::kBadCost;
    return r;
  }
  if (open) {
    fa_ = e;
    fb_ = s;
  }
  if (warm.order != nullptr && warm.order_n > 0) {
    const TspStatus ws = build_warm(open, s, e, warm);
    if (ws != TspStatus::kOk) {
      r.status = ws;
      return r;
    }
    r.warm_kept = kept_;
    r.warm_inserted = (open ? n_ - 2 : n_) - kept_;
  } else if (open) {
    build_nearest_neighbour(s, e);
  } else {
    build_nearest_neighbour(static_cast<int>(rng_.below(static_cast<std::uint32_t>(n_))), -1);
  }
  index_positions();
  cur_ = cycle_length();
  scale_ = abs_cycle_length();
  eps_ = 1e-12 * scale_;
  r.initial_length = open ? cur_ - c(e, s) : cur_;

  std::memset(st_.queued, 0, static_cast<std::size_t>(n_));
  qhead_ = qtail_ = qcount_ = 0;
  for (int i = 0; i < n_; ++i) push(tour_[i]);

  TspStop stop = TspStop::kConverged;
  bool capped = !local_search();
  if (capped) {
    stop = TspStop::kWorkCap;
  } else if (method_ == Method::kNn2Opt) {
    stop = TspStop::kConverged;
  } else {
    std::int32_t max_kicks = std::max<std::int32_t>(budget_.max_kicks, 0);
    if (budget_.warm_kicks >= 0 && r.warm_kept > 0) {
      // Warm: the share of the budget that the new nodes call for (integer arithmetic, rounded up).
      const std::int64_t placed = r.warm_kept + r.warm_inserted;
      const std::int64_t base = std::min(budget_.warm_kicks, max_kicks);
      const std::int64_t extra = (static_cast<std::int64_t>(max_kicks - base) * r.warm_inserted + placed - 1) / placed;
      max_kicks = static_cast<std::int32_t>(std::min<std::int64_t>(max_kicks, base + extra));
    }
    r.kick_budget = max_kicks;
    const std::int32_t every = std::max<std::int32_t>(budget_.deadline_every, 1);
    std::int32_t stall = 0;
    for (;;) {
      if (budget_.deadline && r.kicks % every == 0 && budget_.deadline(budget_.deadline_ctx)) {
        stop = TspStop::kDeadline;
        break;
      }
      if (r.kicks >= max_kicks) {
        stop = TspStop::kBudget;
        break;
      }
      const double before = cur_;
      std::memcpy(st_.saved, tour_, sizeof(std::int32_t) * static_cast<std::size_t>(n_));
      ++r.kicks;
      if (kick()) capped = !local_search();
      if (cur_ < before - eps_) {
        ++r.improvements;
        stall = 0;
      } else {
        ++stall;
        if (cur_ > before + eps_) {  // worse: back to the tour before the kick
          std::memcpy(tour_, st_.saved, sizeof(std::int32_t) * static_cast<std::size_t>(n_));
          index_positions();
          cur_ = before;
        }  // not longer: kept, so the search can walk across plateaus
      }
      if (capped) {
        stop = TspStop::kWorkCap;
        break;
      }
      if (budget_.stall_kicks > 0 && stall >= budget_.stall_kicks) {
        stop = TspStop::kConverged;
        break;
      }
    }
  }

  // Output: the open path cut at its fixed edge, walking from start away from end; the closed
  // tour from node 0 (or from start) along next().
  const int first = s >= 0 ? s : 0;
  int p = pos_[first];
  const bool backwards = open && next(first) == e;
  for (int i = 0; i < n_; ++i) {
    out[i] = tour_[p];
    if (backwards) {
      if (--p < 0) p = n_ - 1;
    } else if (++p == n_) {
      p = 0;
    }
  }
  TAPE_DASSERT(!open || out[n_ - 1] == e);
  double len = 0.0;
  for (int i = 0; i + 1 < n_; ++i) len += c(out[i], out[i + 1]);
  if (!open) len += c(out[n_ - 1], out[0]);
  r.length = len;
  r.moves = moves_;
  r.evaluations = evals_;
  r.stopped_by = stop;
  return r;
}

template <typename T>
TspResult solve(detail::TspState& st, Method method, const T* cost, int n, bool open, int start,
                int end, const TspWarmStart& warm, const TspBudget& budget, std::int32_t* out) {
  TspResult r;
  if (!st.ready) {
    r.status = TspStatus::kNotInitialised;
    return r;
  }
  if (n < 0 || warm.order_n < 0 || (warm.order_n > 0 && warm.order == nullptr)) {
    r.status = TspStatus::kBadArgument;
    return r;
  }
  if (n > st.cap) {
    r.status = TspStatus::kTooManyNodes;
    return r;
  }
  if (n == 0) return r;
  if (cost == nullptr || out == nullptr ||
      (open && (start < 0 || start >= n || end < 0 || end >= n))) {
    r.status = TspStatus::kBadArgument;
    return r;
  }
  Engine<T> engine(st, cost, n, method, budget);
  return engine.run(open, open ? start : -1, open ? end : -1, warm, out);
}

}  // namespace

TspResult TspSolver::solve_open(const double* cost, int n, int start, int end,
                                const TspWarmStart& warm, const TspBudget& budget,
                                std::int32_t* order_out) {
  return solve(st_, Method::kIls3Opt, cost, n, true, start, end, warm, budget, order_out);
}
TspResult TspSolver::solve_open(const float* cost, int n, int start, int end,
                                const TspWarmStart& warm, const TspBudget& budget,
                                std::int32_t* order_out) {
  return solve(st_, Method::kIls3Opt, cost, n, true, start, end, warm, budget, order_out);
}
TspResult TspSolver::solve_closed(const double* cost, int n, const TspWarmStart& warm,
                                  const TspBudget& budget, std::int32_t* order_out) {
  return solve(st_, Method::kIls3Opt, cost, n, false, -1, -1, warm, budget, order_out);
}
TspResult TspSolver::solve_closed(const float* cost, int n, const TspWarmStart& warm,
                                  const TspBudget& budget, std::int32_t* order_out) {
  return solve(st_, Method::kIls3Opt, cost, n, false, -1, -1, warm, budget, order_out);
}

void TspSolver::plan(rt::MemoryPlan& plan, const TspLimits& limits) {
  detail::TspState::plan(plan, limits);
}
bool TspSolver::init(rt::Carver& carver, const TspLimits& limits) {
  return st_.init(carver, limits);
}

TspResult TspBaseline::solve_open(const double* cost, int n, int start, int end,
                                  const TspWarmStart& warm, const TspBudget& budget,
                                  std::int32_t* order_out) {
  return solve(st_, Method::kNn2Opt, cost, n, true, start, end, warm, budget, order_out);
}
TspResult TspBaseline::solve_open(const float* cost, int n, int start, int end,
                                  const TspWarmStart& warm, const TspBudget& budget,
                                  std::int32_t* order_out) {
  return solve(st_, Method::kNn2Opt, cost, n, true, start, end, warm, budget, order_out);
}
TspResult TspBaseline::solve_closed(const double* cost, int n, const TspWarmStart& warm,
                                    const TspBudget& budget, std::int32_t* order_out) {
  return solve(st_, Method::kNn2Opt, cost, n, false, -1, -1, warm, budget, order_out);
}
TspResult TspBaseline::solve_closed(const float* cost, int n, const TspWarmStart& warm,
                                    const TspBudget& budget, std::int32_t* order_out) {
  return solve(st_, Method::kNn2Opt, cost, n, false, -1, -1, warm, budget, order_out);
}

}  // namespace tape::planner
