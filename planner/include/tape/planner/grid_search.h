// A bounded A* over the voxels of a collision space: the fallback of RRT-Rope (rrt.h) when its
// trees do not connect, and complete within its bound where sampling is weakest, in thin passages.
//
// Why: Ξ^E is eroded against unknown space, so beside a frontier it is often a sheet one or two
// voxels thick (hall-cluttered: along a wall up to the ceiling). RRT-Connect, sampling the whole
// volume with a 1 m step, hits its iteration limit there from the drone and from home while a
// voxel path exists (seed 6 of that world: every one of 56 failed goals was 6-connected to the
// drone in Ξ^E).
//
//  - Graph: the cells of a grid over space.bounds() with the space's resolution; a cell is a node
//    when point_free(its centre); edges join face neighbours (6-connected), unit cost.
//  - Search: weighted A*, f = g + 2·h with h the Manhattan distance in cells (exact in open space,
//    so with ties going to the deeper node a clear line costs O(length) expansions). The weight
//    trades optimality for the flood a detour costs: plain A* visits every cell whose g + h is
//    below the detour's length (a wall with one slit 8 m off the line: the whole half-space, more
//    than 131072 cells); weighted, mostly the wall's face. The path is at most twice the shortest,
//    and the rope shortcut takes the staircase out of it. Visited cells
//    live in an open-addressed table with a generation stamp (cleared in O(1) per query); the open
//    list is an rt::BinaryHeap with lazy deletion.
//  - Output: start, then the chain of cell centres thinned by line of sight (a centre is skipped
//    while the chord from the last kept point to the next one is free and at most `los_reach`
//    long), then goal. Every output segment passed segment_free, so the path is collision-free in
//    any space, not only in voxel ones.
//
// Bounds: at most max_visited cells enter the table (the search then stops: kVisitLimit), the heap
// holds 2·max_visited entries (kVisitLimit too), the thinning makes O(chain · los_reach / res)
// voxel steps. Memory: max_visited · 2 · 16 B (table) + max_visited · 2 · 12 B (heap): 7 MB for
// the default 131072 cells. Time per expansion: 6 point_free calls and O(log heap) heap work.
// Deterministic: no randomness, ties broken by (f, −g, table slot).
#pragma once

#include <cstdint>

#include "tape/planner/buffer.h"
#include "tape/planner/collision.h"
#include "tape/rt/binary_heap.h"
#include "tape/rt/memory_plan.h"

namespace tape::planner {

struct GridSearchLimits {
  std::uint32_t max_visited = 131072;  // cells entered in the table per query
};

enum class GridSearchStatus : std::uint8_t {
  kOk,
  kNoPath,        // the open list ran dry: start and goal are not connected through free cells
  kVisitLimit,    // max_visited cells (or the heap) filled first
  kBlocked,       // start or goal not free, or not joined to its cell's centre
  kPathOverflow,  // the thinned path does not fit `out`
  kBadBounds,     // no memory, or the bounds hold no cells / more than 2^32
};
const char* to_string(GridSearchStatus s);

struct GridSearchResult {
  GridSearchStatus status = GridSearchStatus::kBadBounds;
  std::uint32_t expanded = 0;
  std::uint32_t visited = 0;
  std::uint32_t chain = 0;           // cells on the path found
  std::uint32_t segment_checks = 0;  // of the thinning
  // The expanded cell nearest the goal (Manhattan, in cells; the first such in expansion order),
  // its centre: where the start's side comes closest to the goal when they are not joined.
  Vec3 closest = Vec3::Zero();
  std::uint32_t closest_cells = 0xffffffffu;  // its distance to the goal's cell, in cells
  bool ok() const { return status == GridSearchStatus::kOk; }
};

class GridSearch {
 public:
  // Declares "grid_search.table" and "grid_search.heap". O(1).
  static void plan(rt::MemoryPlan& plan, const GridSearchLimits& limits);
  bool init(rt::Carver& carver, const GridSearchLimits& limits);
  bool initialised() const { return table_ != nullptr; }

  // A path from start to goal through free cells of `space` into `out` (start first, goal last);
  // on failure `out` holds just the start. los_reach: longest chord the thinning tries, metres.
  // Time and memory: see above.
  GridSearchResult find(const CollisionSpace& space, const Vec3& start, const Vec3& goal, Path& out,
                        double los_reach = 8.0);
  // The same search without the path, with at most max_visited cells (≤ the limit): kOk if goal
  // is reached, kNoPath if start's side ran dry first (the two are not joined), kVisitLimit if
  // the budget did. Time: O(max_visited) expansions at most, no thinning. Either way `closest`
  // says where the search came nearest the goal.
  GridSearchResult reaches(const CollisionSpace& space, const Vec3& start, const Vec3& goal, std::uint32_t max_visited);

 private:
  struct Entry {
    std::uint32_t key;     // cell index
    std::uint32_t parent;  // table slot of the parent; kNone for the start
    std::uint32_t stamp;   // == stamp_: this slot is used by the current query
    std::uint32_t g;       // steps from the start; bit 31: closed
  };
  struct Open {
    std::uint32_t f, g, slot;
  };
  struct OpenLess {
    bool operator()(const Open& a, const Open& b) const {
      if (a.f != b.f) return a.f < b.f;
      if (a.g != b.g) return a.g > b.g;
      return a.slot < b.slot;
    }
  };
  static constexpr std::uint32_t kNone = 0xffffffffu;
  static constexpr std::uint32_t kWeight = 2;  // of the heuristic (see above)
  static constexpr std::uint32_t kClosed = 0x80000000u;

  // find() (path != nullptr, thinned into it) and reaches() (path == nullptr).
  GridSearchResult run(const CollisionSpace& space, const Vec3& start, const Vec3& goal, Path* path,
                       double los_reach, std::uint32_t max_visited);
  // The slot holding `key` in this query, or the free slot where it would go.
  std::uint32_t probe(std::uint32_t key) const;

  GridSearchLimits limits_{};
  Entry* table_ = nullptr;
  std::uint32_t mask_ = 0;  // table size − 1 (a power of two ≥ 2 · max_visited)
  std::uint32_t stamp_ = 0;
  std::uint32_t used_ = 0;
  rt::BinaryHeap<Open, OpenLess> open_;
};

}  // namespace tape::planner
