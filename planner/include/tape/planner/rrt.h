// RRT-Rope (Petit & Lussier Desbiens, SMC 2021): RRT-Connect, then the deterministic rope
// shortcut (path.h). Used for every path portion of the local planner (Alg. 3: RRT-Rope(a, b)).
//
//  - fast path: if the straight segment start→goal is free, the path is that segment (no tree);
//  - RRT-Connect (Kuffner & LaValle 2000): two trees rooted at start and goal; each iteration
//    samples a point (the other tree's root with probability goal_bias, else uniform in
//    xi_e.bounds()), EXTENDs one tree one `step` towards it, then CONNECTs the other tree towards
//    the new node (repeated steps until reached or trapped); the trees swap roles every iteration;
//  - nearest neighbour: a uniform grid over the bounds (one cell list per tree, and a bit per
//    cell saying it holds a node: 4 KiB per tree, in L1, so that the shells' empty cells cost a
//    bit and not a cache miss), searched in shells of growing Chebyshev radius until the best
//    distance found is within the searched radius; the shells are clipped to the box of the
//    tree's occupied cells (a sample far from a small tree skips the empty shells between); a
//    tree of at most kBruteNodes nodes, or shells that would visit more cells than the tree has
//    nodes, go to brute force. All give the same node (ties: lowest index), so results do not
//    depend on the switch.
// Randomness only from the caller's rt::Rng (seed it from, e.g., (mission seed, cycle, query)):
// same inputs and seed, same path, bit for bit.
//
//  - fallback (grid_fallback): when the trees do not connect within max_iterations or
//    max_nodes, a bounded A* over the voxels of xi_e (grid_search.h) looks for the path sampling
//    missed, in thin sheets of Ξ^E beside frontiers; its path gets the same rope shortcut. Counted
//    in RrtResult::grid (and grid_status when it fails too). A short search from the goal's side
//    comes first (grid_pocket_cells): it proves a goal sealed in a pocket unreachable cheaply.
// Bounds: max_iterations iterations, max_nodes nodes over both trees, grid_pocket_cells cells
// from the goal's side and then the grid search's max_visited cells, the rope shortcut's own
// bound. Failure is reported (RrtStatus), never a crash; `out` then holds just the start.
// Memory (from the memory plan): max_nodes × 40 B (nodes and per-tree index lists)
// + grid_cells × 8.25 B (two trees' heads and bits) + 3 × max_path_points × 24 B (about 0.5 MB
// with the default limits) + the grid search's (7 MB for its default 131072 cells; 0 cells: none). No allocation after init. Time per iteration: O(1) collision checks per
// step plus the nearest-neighbour search (typically O(1) cells, at worst O(nodes)).
#pragma once

#include <cstdint>

#include "tape/planner/buffer.h"
#include "tape/planner/collision.h"
#include "tape/planner/grid_search.h"
#include "tape/planner/path.h"
#include "tape/rt/memory_plan.h"
#include "tape/rt/prng.h"

namespace tape::planner {

struct RrtLimits {
  std::uint32_t max_nodes = 4096;        // both trees together
  std::uint32_t grid_cells = 32768;      // nearest-neighbour grid over the bounds
  std::uint32_t max_path_points = 1024;  // raw path and rope scratch (densified path)
  std::uint32_t grid_visited = 131072;   // the fallback grid search's cells (0: no fallback)
};

struct RrtConfig {
  double step = 1.0;        // extension step, metres
  double goal_bias = 0.05;  // probability of steering at the other tree's root
  std::uint32_t max_iterations = 5000;
  std::uint32_t free_sample_tries = 16;  // samples drawn per iteration until one is in Ξ^E
  bool straight_first = true;  // try start→goal before growing trees
  bool shortcut = true;        // apply the rope shortcut (false: raw RRT-Connect path)
  bool grid_fallback = true;   // A* over the voxels when the trees do not connect
  // … after a search from the goal towards the start on this many cells (0: none): if the goal's
  // side runs dry first, the two are not joined, and the fallback answers kNoPath without
  // flooding the start's side to its limit. stope-narrow seed 1: five goals in sealed pockets of
  // 1–50 cells, each a 66–70 ms local cycle of two floods of 131072 cells (T_G and τ2); with the
  // search from the goal's side the mission's slowest local cycle is 6.3 ms, the flight the same.
  // Small, as it is spent in vain when the goal is reachable (fallbacks that found a path: the
  // goal's side held 460–1250 cells before meeting the start).
  std::uint32_t grid_pocket_cells = 256;
  RopeConfig rope;
};

enum class RrtStatus : std::uint8_t {
  kOk,
  kStartBlocked,    // start not in Ξ^E
  kGoalBlocked,     // goal not in Ξ^E
  kIterationLimit,  // no connection within max_iterations
  kNodeLimit,       // the node capacity was reached first
  kPathOverflow,    // the path does not fit max_path_points or the output
  kBadBounds,       // xi_e.bounds() empty or not finite, or no memory
};
const char* to_string(RrtStatus s);

struct RrtResult {
  RrtStatus status = RrtStatus::kBadBounds;
  bool straight = false;  // the fast path was taken
  std::uint32_t iterations = 0;
  std::uint32_t nodes = 0;
  std::uint32_t segment_checks = 0;  // RRT's own (the rope shortcut's are in rope.checks)
  std::uint32_t nn_brute = 0;        // nearest-neighbour queries that fell back to brute force
  bool grid = false;                 // the trees did not connect; the grid search was run
  GridSearchResult grid_result;      // … and what it did (status kOk: the path is its)
  double raw_length = 0.0;
  double length = 0.0;
  RopeStats rope;
  bool ok() const { return status == RrtStatus::kOk; }
};

class RrtRope {
 public:
  // Declares "rrt.nodes", "rrt.index", "rrt.grid", "rrt.bits", "rrt.path_a/b/c" (raw path, rope
  // scratch, shortened path). O(1).
  static void plan(rt::MemoryPlan& plan, const RrtLimits& limits);
  bool init(rt::Carver& carver, const RrtLimits& limits);
  bool initialised() const { return nodes_ != nullptr; }
  const RrtLimits& limits() const { return limits_; }

  // A collision-free path from start to goal in xi_e into `out` (start first, goal last; out's
  // capacity bounds the result). Time: see above.
  RrtResult plan_path(const CollisionSpace& xi_e, const Vec3& start, const Vec3& goal, rt::Rng& rng,
                      Path& out, const RrtConfig& config = {});

  // The grid fallback's search from start towards goal on at most max_cells cells, without a
  // path (GridSearch::reaches): where start's side of xi_e comes nearest goal (`closest`), for a
  // goal proved cut off. Time: O(max_cells) expansions.
  GridSearchResult reach_towards(const CollisionSpace& xi_e, const Vec3& start, const Vec3& goal,
                                 std::uint32_t max_cells) {
    return grid_search_.reaches(xi_e, start, goal, max_cells);
  }

  // The node of tree `tree` (0: start's, 1: goal's) of the last query nearest to q, by the grid
  // or by brute force; -1 if the tree is empty. For tests and benchmarks. O(cells searched) or
  // O(nodes).
  std::int32_t nearest(int tree, const Vec3& q, bool brute) const;
  std::uint32_t tree_size(int tree) const { return tree_count_[tree]; }
  // Cells of the last query's nearest-neighbour grid (at most limits().grid_cells). For tests.
  std::uint64_t grid_cells_used() const {
    return static_cast<std::uint64_t>(dims_[0]) * static_cast<std::uint64_t>(dims_[1]) *
           static_cast<std::uint64_t>(dims_[2]);
  }
  // Trees this small are searched by brute force: cheaper than a shell of cells.
  static constexpr std::uint32_t kBruteNodes = 16;

 private:
  struct Node {
    Vec3 p = Vec3::Zero();
    std::int32_t parent = -1;
    std::int32_t next = -1;  // next node in the same grid cell and tree
  };
  static std::size_t bit_words(std::uint32_t cells) { return (static_cast<std::size_t>(cells) + 63) / 64; }
  void reset_trees(const Aabb& bounds, double step);
  std::int32_t add_node(int tree, const Vec3& p, std::int32_t parent);
  std::uint32_t cell_of(const Vec3& p, std::int32_t* ix, std::int32_t* iy, std::int32_t* iz) const;
  std::int32_t nearest_brute(int tree, const Vec3& q) const;
  bool build_path(int tree_a, std::int32_t na, std::int32_t nb, Path& raw) const;
  // The rope shortcut of raw (in path_a_) into out; false: a buffer overflowed.
  bool finish(const CollisionSpace& xi_e, Path& raw, Path& out, const RrtConfig& cfg, RrtResult& res);

  RrtLimits limits_{};
  Node* nodes_ = nullptr;
  std::int32_t* index_[2] = {nullptr, nullptr};  // nodes of each tree, in insertion order
  std::int32_t* head_[2] = {nullptr, nullptr};  // per cell: its first node (valid if its bit is set)
  std::uint64_t* bits_[2] = {nullptr, nullptr};  // per cell: holds a node of this query's tree
  Vec3* path_a_ = nullptr;
  Vec3* path_b_ = nullptr;
  Vec3* path_c_ = nullptr;
  std::uint32_t node_count_ = 0;
  std::uint32_t tree_count_[2] = {0, 0};
  Aabb bounds_{};
  double cell_ = 1.0;
  std::int32_t dims_[3] = {1, 1, 1};
  std::int32_t box_lo_[2][3] = {};  // per tree: the box of its nodes' cells
  std::int32_t box_hi_[2][3] = {};
  mutable std::uint32_t nn_brute_ = 0;
  GridSearch grid_search_;
};

}  // namespace tape::planner
