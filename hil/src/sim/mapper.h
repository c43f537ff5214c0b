// Mapping the LiDAR into an OctoMap OcTree as RTAB-Map would (hits occupied, the voxels the rays
// cross free, up to d_max for rays that hit nothing), with change detection enabled, so that
// fi::OctomapIngest::add_changes(tree) feeds the planner map through the same path as on the
// flight computer.
//
// Fast path (OctoMap's own insertPointCloud costs ~140 ms per 15 K-ray scan here): the rays are
// cast on the truth grid (Lidar), and a byte per world voxel mirrors what the tree already knows;
// a voxel's first visit marks it known and queues one tree update, later visits by other rays of
// the same scan or by later scans cost a byte test. The world is static and the sensor noise-free,
// so a re-observation would only add the same evidence again: it could not change the voxel's
// classification (occupied after one hit, free after one miss, at OctoMap's default hit/miss
// probabilities 0.7/0.4), and skipping it changes no map cell the planner sees. The queued updates
// go in, in depth-first (Morton) order, as tree.updateNode(key, occupied, lazy_eval = true); then
// the inner nodes above them are refreshed once each, bottom-up (what updateInnerOccupancy() does,
// restricted to the touched paths: the library call walks the whole tree every scan). The tree is
// not pruned (prune() it before writing it out if size matters).
//
// The tree's resolution is the world's (keys are the world's voxel indices shifted by the grid's
// origin, checked against coordToKey in the tests); the planner map may be a power-of-two
// multiple (the ingest handles it).
//
// The rays pass over explored space: a count per 4³ brick of its voxels not yet known (or solid),
// and per super brick (4³ bricks) of its bricks not at 0, let the cast step over a brick or super
// brick at 0 in one step (dda::Caster), exactly: the same voxels are marked as by a cast voxel by
// voxel (tested). In a mission most rays start in explored space: about 9 steps a ray instead of
// 34 voxels (hall-cluttered). And most rays see nothing new at all: a third count per brick, of
// its voxels a ray may visit (free, or a wall) not known yet, answers most of them with a walk
// over bricks only, or none (dda::Caster::quiet, exact: tested). On the default missions 84–92 %
// of the rays are answered so, and the cast's CPU time over a mission halves (stope-incline seed
// 1: 1.40 → 0.82 s; hall-cluttered 3.8 → 1.9 s). Memory: 1 byte per world voxel, 2/64 and
// 1/4096 of that for the counts, plus the tree.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "sim/big_buffer.h"
#include "sim/lidar.h"
#include "sim/world.h"

namespace octomap {
class OcTree;
}

namespace tape::hil {

struct ScanStats {
  std::size_t rays = 0;
  std::size_t quiet_rays = 0;       // rays not walked: their bricks say they would see nothing new
  std::size_t voxels_visited = 0;   // voxel entries by the rays walked (with repeats)
  std::size_t new_free = 0;         // tree updates made: newly known free voxels
  std::size_t new_occupied = 0;     // … and occupied ones
  double cast_ms = 0;               // thread CPU time: ray casting and the mirror
  double tree_ms = 0;               // thread CPU time: sorting and updateNode calls
  std::size_t updates() const { return new_free + new_occupied; }
};

class Mapper {
 public:
  Mapper(const World& world, const LidarConfig& lidar = {});
  ~Mapper();
  Mapper(const Mapper&) = delete;
  Mapper& operator=(const Mapper&) = delete;

  // One scan from `origin`, the ray pattern turned by `attitude` (the sensor's orientation: a
  // spinning LiDAR on a drone never repeats its pattern, so successive scans fill each other's
  // gaps). An origin outside the grid or in a solid voxel scans nothing (and returns zeros).
  // Returns this scan's figures.
  const ScanStats& scan(const Vec3& origin, const Eigen::Matrix3d& attitude = Eigen::Matrix3d::Identity());

  // The map: change detection on; the changed keys accumulate until the ingest resets them.
  octomap::OcTree& tree() { return *tree_; }
  const octomap::OcTree& tree() const { return *tree_; }
  const Lidar& lidar() const { return lidar_; }
  const World& world() const { return world_; }

  // The mirror: has the tree been told about this world voxel?
  bool known(std::uint32_t world_index) const { return (mirror_[world_index] & kKnown) != 0; }
  std::size_t known_voxels() const { return known_; }
  // Share of the world's observable voxels the tree knows (from the mirror, O(1)).
  double explored_fraction() const;

  const ScanStats& last() const { return last_; }
  const ScanStats& total() const { return total_; }
  std::size_t scans() const { return scans_; }

 private:
  static constexpr std::uint8_t kKnown = 2;  // bit 0 is the world's solid bit

  const World& world_;
  Lidar lidar_;
  std::unique_ptr<octomap::OcTree> tree_;
  BigBuffer<std::uint8_t> mirror_;
  // Per 4³ brick, its voxels that are solid or not known yet, and per super brick (4³ bricks), its
  // bricks not at 0 (64 each at the start): the cast passes over those at 0 (dda::Bricks).
  BigBuffer<std::uint8_t> brick_count_, super_count_;
  // Per brick, its voxels a ray may visit that are not known yet, | kAllSolid if it is all solid:
  // a ray whose bricks are all at 0 is not walked (dda::Caster::quiet).
  BigBuffer<std::uint8_t> unknown_;
  dda::Bricks bricks_;
  std::vector<std::uint32_t> pending_;  // world index | occupied << 31
  std::vector<std::pair<std::uint64_t, std::uint32_t>> sorted_;  // (Morton code of the key, entry)
  int key_offset_[3] = {0, 0, 0};       // tree key of world voxel (0, 0, 0)
  std::size_t known_ = 0, known_observable_ = 0, scans_ = 0;
  ScanStats last_{}, total_{};
};

}  // namespace tape::hil
