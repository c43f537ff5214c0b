// OctoMap ingest: how the planner map is fed from the OctoMap that SLAM publishes (RTAB-Map in the
// paper) or that the simulator builds. Runs off the real-time path (it walks OctoMap's heap-built
// tree, so it allocates): it turns a whole tree, or the change-detected keys of a live tree, into
// planner-voxel changes and pumps them into a bounded SPSC queue that the planner's cycle drains
// with bounded work (PlannerMap::apply).
//
// The planner voxel may be the tree's voxel or a power-of-two multiple of it (a 0.05 m SLAM map
// feeding a 0.2 m planner grid): a coarse voxel is occupied if any part of it is, free if all of it
// is known and free, unknown otherwise. The planner grid's origin is a multiple of its resolution,
// so both grids align.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "tape/planner/map.h"
#include "tape/rt/spsc_queue.h"

namespace octomap {
class OcTree;
}

namespace tape::fi {

// The queue between the ingest thread and the planner: 64 Ki changes (512 kB).
using MapChangeQueue = rt::SpscQueue<planner::VoxelChange, std::size_t{1} << 16>;

struct IngestStats {
  std::uint64_t leaves = 0;         // tree leaves or changed keys visited
  std::uint64_t changes = 0;        // planner-voxel changes produced
  std::uint64_t outside = 0;        // leaves outside the planner volume, skipped
  std::uint64_t pumped = 0;         // changes moved into the queue
};

// Loads a .bt (binary OcTree) or .ot (any OctoMap tree; it must be an OcTree). On failure returns
// null and sets `error` to one line naming the file and what is wrong.
std::unique_ptr<octomap::OcTree> load_octree(const std::string& path, std::string* error);

class OctomapIngest {
 public:
  explicit OctomapIngest(const planner::GridGeometry& grid) : grid_(grid) {}

  // Empty if the tree fits the grid, else one line saying why (resolution not grid / 2^k).
  std::string check(const octomap::OcTree& tree) const;

  // Queues the changes that make the planner map equal the tree inside V.
  void add_tree(const octomap::OcTree& tree);
  // Queues the changes of a live tree since its last resetChangeDetection(), then resets it.
  // The tree must have change detection enabled (OcTree::enableChangeDetection(true)).
  void add_changes(octomap::OcTree& tree);

  // Moves pending changes into the queue until it is full; returns how many are still pending.
  std::size_t pump(MapChangeQueue& q);
  // Applies pending changes straight to a map (single-threaded tools and tests).
  void apply_all(planner::PlannerMap& map);
  std::size_t pending() const { return pending_.size(); }
  const IngestStats& stats() const { return stats_; }

 private:
  planner::Occupancy classify(const octomap::OcTree& tree, int x, int y, int z) const;
  int level(const octomap::OcTree& tree) const;  // k: planner voxel = tree voxel * 2^k

  planner::GridGeometry grid_;
  std::deque<planner::VoxelChange> pending_;
  std::vector<std::uint32_t> touched_;
  IngestStats stats_{};
};

}  // namespace tape::fi
