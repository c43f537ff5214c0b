// The global cycle's travelling-salesman solver (paper §IV-C, DESIGN.md §6 "Open-path TSP").
//
// Open path: from the drone (start, fixed) through every viewpoint once to home (end, fixed).
// Closed tour: every node once and back (TSPLIB). The caller hands in a symmetric cost matrix
// (double or float, row-major n×n, read in place, never copied; the diagonal is ignored).
//
// Method (TspSolver): candidate lists of the k cheapest partners per node; a start tour (nearest
// neighbour, or the previous tour with vanished nodes dropped and new ones put in by cheapest
// insertion); then an Or-3opt local search — every sequential 3-opt move (2-opt, segment
// insertion with and without reversal, segment exchange, node insertion) whose first added edge
// is among t2's k candidates and second among t4's 5 cheapest, LK's positive-gain rule, first
// improvement, don't-look bits kept as a FIFO of active nodes — and iterated local search: a
// double-bridge kick on two neighbouring segments of up to 50 nodes, local re-optimisation from
// the kick's six endpoints only, the result kept when it is not longer (equal tours are kept, so
// the search walks across plateaus). The open path is solved natively as a closed tour whose edge
// end–start is fixed: no move or kick may remove it, and cutting the tour there gives the path.
//
// TspBaseline is the comparison: nearest neighbour + 2-opt (same candidate lists and don't-look
// bits), no kicks.
//
// Real time: all memory is carved at init (plan() → MemoryPlan, init() → Carver) for up to
// limits.max_nodes nodes; solve_*() never allocates, never reads a clock, throws nothing. The
// work bound is deterministic (kicks, and a cap on move evaluations); a caller-supplied deadline
// check may stop the solve early, and the result says so. Same inputs and seed → the same tour,
// bit for bit (no clock, seeded rt::Rng, -ffp-contract=off), unless the deadline check fired.
//
// Usage from the global cycle:
//   TspSolver::plan(plan, limits);  …  tsp.init(carver, limits);           // once, at start-up
//   TspWarmStart warm{ids, prev_order_ids, prev_n};                         // every cycle
//   TspResult r = tsp.solve_open(cost, n, drone, home, warm, budget, order);
//   if (r.ok()) … order[0] == drone, order[n-1] == home; keep ids[order[i]] for the next cycle.
//
// Memory (carved, per solver): per node 5 int32 + 2 bytes + an 8-byte ID slot + k × (int32 +
// double), i.e. 30 + 12k bytes; for the defaults (256 nodes, k = 10) 38.4 kB plus cache-line
// padding. Stack: a few hundred bytes (std::sort of the warm-start IDs recurses O(log n) deep).
#pragma once

#include <cstddef>
#include <cstdint>

#include "tape/rt/memory_plan.h"

namespace tape::planner {

struct TspLimits {
  int max_nodes = 256;  // capacity: solves with more nodes are refused (kTooManyNodes); 1..65536
  int neighbours = 10;  // candidate-list length per node (clamped to n - 1 in each solve); 1..64
};

enum class TspStatus : std::uint8_t {
  kOk = 0,
  kNotInitialised,  // init() was not called or failed
  kTooManyNodes,    // n > limits.max_nodes
  kBadArgument,     // n < 0, start/end out of range, a null pointer where data is needed
  kBadCost,         // a cost is NaN or infinite, or cost[i][j] != cost[j][i]
  kDuplicateId,     // two of this call's nodes share a stable ID (warm start)
};

enum class TspStop : std::uint8_t {
  kBudget,     // every kick of max_kicks done
  kDeadline,   // the caller's deadline check said stop (the result is valid, not reproducible)
  kConverged,  // nothing more to do: n ≤ 3, a local optimum (baseline), or stall_kicks reached
  kWorkCap,    // max_evaluations reached (the safety net; the tour is valid)
};

const char* to_string(TspStatus s);
const char* to_string(TspStop s);

// Returns true when the solve must stop now. Called with the caller's context every
// `deadline_every` kicks (and once after the first descent); the planner never reads a clock, the
// caller's function may.
using TspDeadlineFn = bool (*)(void* ctx);

struct TspBudget {
  // Iterated-local-search kicks: the deterministic work budget. TspBaseline ignores it.
  // 0: the first local optimum only. A kick costs about 3 µs here (x86-64, n ≤ 280, any n: the
  // repair is local); 500 kicks reach a mean gap of 0.07 % on TSPLIB (planner/README.md).
  std::int32_t max_kicks = 500;
  // With a warm start (TspWarmStart::order), the kicks scale with how much of the start tour is
  // new: warm_kicks + (max_kicks − warm_kicks) × (nodes inserted) / (nodes placed), at most
  // max_kicks. A warm tour is the last cycle's optimised tour, so a cycle in which little changed
  // needs little more search: with 5 of 100 viewpoints replaced, ¼ of the kicks come within
  // 0.05 % of a cold solve with all of them (planner/README.md). −1: max_kicks, warm or not.
  std::int32_t warm_kicks = -1;
  // Stop (kConverged) after this many kicks in a row that did not shorten the tour; 0: never.
  std::int32_t stall_kicks = 0;
  // Hard cap on move evaluations over the whole solve, the deterministic bound on the local
  // search (kWorkCap when reached; the tour is still valid). 0: 4000 × (n + max_kicks), 15–40×
  // what solves of TSPLIB and random instances need (150–350 per kick, ~25 per node to descend).
  std::int64_t max_evaluations = 0;
  std::uint64_t seed = 1;  // kicks are drawn from rt::Rng(seed)
  TspDeadlineFn deadline = nullptr;
  void* deadline_ctx = nullptr;
  std::int32_t deadline_every = 16;  // kicks between deadline checks (≥ 1)
};

// The previous visiting order, by stable node IDs (cluster/viewpoint IDs that survive from one
// cycle to the next; the matrix indices do not). Previous nodes that are gone are dropped, new
// nodes are inserted by cheapest insertion, then the tour is improved. For the open path the
// previous order's start and end entries may be present or not: start and end are placed anyway.
struct TspWarmStart {
  const std::int32_t* ids = nullptr;    // ids[i]: stable ID of node i in this call (n entries);
                                        // nullptr: the ID of node i is i
  const std::int32_t* order = nullptr;  // previous order as IDs; nullptr or order_n == 0: cold start
  int order_n = 0;                      // unknown and repeated IDs in it are skipped
};

struct TspResult {
  TspStatus status = TspStatus::kOk;
  TspStop stopped_by = TspStop::kConverged;
  double length = 0.0;          // open: the path start→end; closed: the tour with its closing edge
  double initial_length = 0.0;  // of the start tour, before any local search (same convention)
  std::int32_t kicks = 0;         // kicks made
  std::int32_t kick_budget = 0;   // kicks allowed (max_kicks, or the warm-start share of it)
  std::int32_t improvements = 0;  // kicks after which the tour was shorter
  std::int64_t moves = 0;         // improving local-search moves applied
  std::int64_t evaluations = 0;   // candidate moves evaluated (the work counter)
  std::int32_t warm_kept = 0;     // nodes placed from the warm order (open: start/end excluded)
  std::int32_t warm_inserted = 0; // nodes that were not in the warm order (0 on a cold start)
  bool ok() const { return status == TspStatus::kOk; }
};

namespace detail {
struct TspIdSlot {
  std::int32_t id;
  std::int32_t index;
};
// The carved arrays, shared by both solvers (each solver owns one).
struct TspState {
  int cap = 0;
  int k = 0;
  bool ready = false;
  std::int32_t* tour = nullptr;     // cap: node at each position
  std::int32_t* pos = nullptr;      // cap: position of each node
  std::int32_t* saved = nullptr;    // cap: the tour before a kick
  std::int32_t* scratch = nullptr;  // cap: the kick's segment buffer
  std::int32_t* queue = nullptr;    // cap: FIFO of active nodes (don't-look bits off)
  std::uint8_t* queued = nullptr;   // cap
  std::uint8_t* mark = nullptr;     // cap: visited / placed flags
  std::int32_t* neigh = nullptr;    // cap × k: candidates of each node, cheapest first
  double* neigh_cost = nullptr;     // cap × k
  TspIdSlot* ids = nullptr;         // cap: (stable ID, index) sorted by ID

  static void plan(rt::MemoryPlan& plan, const TspLimits& limits);
  bool init(rt::Carver& carver, const TspLimits& limits);
};
}  // namespace detail

// The solver of the global cycle. Not thread-safe (one object per thread); solves reuse its
// memory and leave nothing behind, so every solve depends only on its arguments.
//
// Time of one solve, n nodes, k candidates, K kicks: O(n²) to read the matrix (candidate lists,
// finiteness and symmetry check) + O(n·k) start tour (O(n²) worst case; warm: O(n log n) to
// match IDs and O(n·m) to insert m new nodes) + the local search, at most max_evaluations
// evaluations, each improving move O(n) (at most three reversals of at most n/2) + per kick O(n)
// (tour snapshot, restore) and a descent from six nodes. Measured: planner/README.md.
class TspSolver {
 public:
  static bool valid(const TspLimits& limits);
  // Declares the memory for `limits` (nothing when the limits are invalid). O(1).
  static void plan(rt::MemoryPlan& plan, const TspLimits& limits);
  // Takes the pieces declared by plan(); false if the limits are invalid or the carver refuses.
  bool init(rt::Carver& carver, const TspLimits& limits);
  bool initialised() const { return st_.ready; }
  int capacity() const { return st_.cap; }

  // Open path from `start` to `end` (0-based node indices; start == end: the closed tour, rotated
  // to begin at start). On kOk order_out[0..n-1] holds every node once, order_out[0] = start and
  // order_out[n-1] = end; on an error it is untouched. n = 0 is kOk with nothing written; with
  // n ≤ 3 there is only one order (up to direction) and it is returned without any search (and
  // the warm start is not looked at).
  TspResult solve_open(const double* cost, int n, int start, int end, const TspWarmStart& warm,
                       const TspBudget& budget, std::int32_t* order_out);
  TspResult solve_open(const float* cost, int n, int start, int end, const TspWarmStart& warm,
                       const TspBudget& budget, std::int32_t* order_out);
  // Closed tour; order_out[0] = 0.
  TspResult solve_closed(const double* cost, int n, const TspWarmStart& warm,
                         const TspBudget& budget, std::int32_t* order_out);
  TspResult solve_closed(const float* cost, int n, const TspWarmStart& warm,
                         const TspBudget& budget, std::int32_t* order_out);

 private:
  detail::TspState st_;
};

// Nearest neighbour + 2-opt: the baseline for the side-by-side comparison. Same API, memory and
// guarantees; budget.max_kicks, stall_kicks and the deadline are ignored (it stops at its 2-opt
// local optimum, kConverged, or at max_evaluations). The closed tour's nearest-neighbour start is
// drawn from the seed. Time: as TspSolver without kicks; 2-opt moves only.
class TspBaseline {
 public:
  static void plan(rt::MemoryPlan& plan, const TspLimits& limits) { detail::TspState::plan(plan, limits); }
  bool init(rt::Carver& carver, const TspLimits& limits) { return st_.init(carver, limits); }
  bool initialised() const { return st_.ready; }
  int capacity() const { return st_.cap; }

  TspResult solve_open(const double* cost, int n, int start, int end, const TspWarmStart& warm,
                       const TspBudget& budget, std::int32_t* order_out);
  TspResult solve_open(const float* cost, int n, int start, int end, const TspWarmStart& warm,
                       const TspBudget& budget, std::int32_t* order_out);
  TspResult solve_closed(const double* cost, int n, const TspWarmStart& warm,
                         const TspBudget& budget, std::int32_t* order_out);
  TspResult solve_closed(const float* cost, int n, const TspWarmStart& warm,
                         const TspBudget& budget, std::int32_t* order_out);

 private:
  detail::TspState st_;
};

}  // namespace tape::planner
