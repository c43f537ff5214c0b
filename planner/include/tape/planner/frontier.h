// Frontier processing (paper §IV-B; Alg. 2 lines 1, 2, 6, 7): extract the frontier voxels the map
// maintains, filter them (the entrance frustum, no-go boxes; the volume V itself is the box filter),
// cluster them (Euclidean clustering: 26-connected components on the voxel grid, which is the
// grid's equivalent of a kd-tree radius search with a tolerance of √3 voxels), split clusters that
// are too large, and represent each cluster by one viewpoint: the Ξ^E point closest to m_c, the
// cluster voxel closest to the centroid, with a free line of sight to it.
//
// Incremental: a scan changes the frontier in a fraction of the map, so a pass clusters afresh only
// the frontier voxels of the 4³-voxel cells where a frontier voxel appeared or vanished, of the
// clusters of the last pass within one voxel of such a cell, of the clusters sharing a cell with
// those (one ring), and those the last pass left out (speckle, filtered); every other cluster is
// kept with its voxels, centroid and m_c, and its viewpoint unless a map change lies within reach
// of the viewpoint search (given the changes; without them every viewpoint is searched again). So
// the partition depends on the order the frontier grew in, not only on the frontier itself (in
// bench_global ~15 % more clusters than clustering afresh, as many voxels in the largest ones); the
// first pass, and any pass after invalidate() or with other filters or another map, clusters all.
//
// Degradation is defined and counted: more frontier voxels than max_frontier_voxels → the rest are
// left for the next cycle; more clusters than max_clusters → the smallest are not returned (kept for
// later passes); clusters below min_cluster_voxels are ignored (sensor speckle); clusters with no
// viewpoint within viewpoint_search_radius are kept aside (returned with has_viewpoint = false) and
// searched again whenever the map changes within reach, never silently dropped.
//
// Time: O(frontier blocks * 8 + frontier voxels) to find what changed; O(voxels clustered afresh)
// word steps to cluster them (the map keeps the frontier flags as per-block bit masks of 8 × 8
// voxels a word: extraction visits set bits only, and clustering floods whole words, each reaching
// its 26 neighbour words with a few shifts and ANDs); O(voxels · depth) to split the large ones (one
// pass per level of cuts, without branches); plus O((radius / res)³) per viewpoint searched. A
// cluster whose m_c was a returned cluster's m_c in the last pass, with no map change within reach
// of its search, takes that viewpoint instead: O(1) (a table look-up; with clustering afresh the
// same clusters come back, so on bench_global 145 of 252 searches a cycle are saved).
// Memory: 52 bytes per frontier voxel of capacity, 164 bytes per candidate
// cluster of capacity (max_frontier_voxels / min_cluster_voxels), 40 kB of change marks, and
// two viewpoint tables of 40-byte slots (the next power of two ≥ 2 · max_clusters each: 40 KiB).
// The frontier set is global and persistent in the map, so clusters exist whether or not the drone
// moves (FUEL's "no clusters when the drone is still").
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "tape/planner/geometry.h"
#include "tape/planner/map.h"
#include "tape/rt/fixed_vector.h"
#include "tape/rt/memory_plan.h"

namespace tape::planner {

struct FrontierLimits {
  std::size_t max_frontier_voxels = std::size_t{1} << 18;
  std::size_t max_clusters = 254;        // the TSP holds 256 nodes: clusters + drone + home
  std::size_t min_cluster_voxels = 4;
  std::size_t max_cluster_voxels = 1500;
  double max_cluster_extent = 4.0;       // metres: larger clusters are split
  double viewpoint_search_radius = 3.0;  // metres around m_c
};

// The entrance filter of §IV-B: a viewing frustum looking back through the entrance. Voxels behind
// the near plane (the entrance slice) and inside the frustum are filtered.
struct EntranceFrustum {
  bool enabled = false;
  Vec3 center = Vec3::Zero();   // centre of the near plane (the entrance slice)
  Vec3 forward = Vec3::UnitX(); // unit, pointing from the entrance into the cavity
  Vec3 up = Vec3::UnitZ();      // unit, orthogonal to forward
  double half_width = 1.0;      // near-plane half extents, metres
  double half_height = 1.0;
  double apex_distance = 1.0;   // the camera sits this far in front of the near plane, looking back

  bool contains(const Vec3& p) const;
  // Fixes the frustum from the map at t = 0 as the paper does: the occupied voxels of the slice
  // through `entrance` perpendicular to `forward` give the near plane; the camera is placed as far
  // forward as it can be while every occupied voxel behind the slice (within `reach`) stays inside.
  // False (and disabled) if the slice holds no occupied voxels.
  static EntranceFrustum from_map(const PlannerMap& map, const Vec3& entrance, const Vec3& forward,
                                  double reach);
};

struct FrontierFilters {
  EntranceFrustum entrance;
  rt::FixedVector<Aabb, 8> no_go;  // frontier voxels inside these boxes are filtered
  bool filtered(const Vec3& p) const;
};

// A frontier voxel: its index and grid coordinates (kept together so clustering and splitting
// never divide to recover coordinates).
struct FrontierVoxel {
  std::uint32_t index;
  std::int16_t x, y, z;
};

struct Cluster {
  std::uint32_t first = 0;  // voxel range in FrontierProcessor::voxels()
  std::uint32_t count = 0;
  Vec3 centroid = Vec3::Zero();
  Vec3 mc = Vec3::Zero();        // the cluster voxel closest to the centroid
  Vec3 viewpoint = Vec3::Zero(); // the Ξ^E point closest to mc (valid if has_viewpoint)
  bool has_viewpoint = false;
  Aabb box;
};

struct FrontierStats {
  std::uint32_t frontier_voxels = 0;  // collected after filtering
  std::uint32_t filtered = 0;
  std::uint32_t overflowed = 0;       // frontier voxels beyond capacity, left for later (also
                                      // left-out voxels not remembered: clustered again next pass)
  std::uint32_t components = 0;
  std::uint32_t small_ignored = 0;    // components below min_cluster_voxels
  std::uint32_t splits = 0;
  std::uint32_t clusters = 0;
  std::uint32_t without_viewpoint = 0;
  std::uint32_t dropped = 0;          // smallest clusters beyond max_clusters (kept for later)
  std::uint32_t kept = 0;             // clusters carried over unchanged from the last pass
  std::uint32_t reclustered = 0;      // frontier voxels clustered afresh in this pass
  std::uint32_t viewpoint_searches = 0;
  std::uint32_t viewpoints_reused = 0; // from the last pass, same m_c, no map change near it
  bool full = false;                  // everything clustered afresh (see the file comment)
};

class FrontierProcessor {
 public:
  static void plan(rt::MemoryPlan& plan, const FrontierLimits& l);
  bool init(rt::Carver& carver, const FrontierLimits& l);

  // One pass of extract → filter → cluster → represent. The map is non-const only for its scratch
  // bits, which are all clear again on return. `changes`: the map changes applied since the last
  // pass, so that kept clusters search for a viewpoint again only near them; checked against the
  // map's change counters (when they disagree, or without the argument, every returned cluster
  // searches again).
  const FrontierStats& process(PlannerMap& map, const FrontierFilters& filters);
  const FrontierStats& process(PlannerMap& map, const FrontierFilters& filters,
                               std::span<const VoxelChange> changes);
  // The next pass clusters everything afresh (what the global planner does every cycle unless
  // GlobalConfig::incremental_clusters). The viewpoints found in the last pass stay known: a
  // cluster found again with the same m_c and no map change within its search's reach takes its
  // viewpoint without a search (the same result).
  void invalidate() { valid_ = false; }
  // A new mission: nothing of the last pass is used again.
  void reset() {
    valid_ = false;
    map_ = nullptr;
  }

  std::span<const Cluster> clusters() const { return clusters_.span(); }
  std::span<const FrontierVoxel> voxels(const Cluster& c) const {
    return {order_.data() + c.first, c.count};
  }
  const FrontierStats& stats() const { return stats_; }
  const FrontierLimits& limits() const { return limits_; }

 private:
  // A cluster that lives across passes; `c` is what is returned.
  struct Candidate {
    Cluster c;
    std::int16_t lo[3], hi[3];      // voxel bounds
    std::uint32_t mc_index;         // the voxel index of c.mc
    bool stale;                     // this pass: clustered afresh
    std::uint64_t searched;         // pass of the last viewpoint search, or of its last check
  };
  // Bit marks over the map by a cell index, wrapping modulo their size: beyond that many cells a
  // mark also stands for others (more is clustered or searched again; never less).
  static constexpr std::uint32_t kCellMarkBits = 1u << 18;    // 4³-voxel cells: frontier changes
  static constexpr std::uint32_t kSearchMarkBits = 1u << 16;  // 8³ blocks: map changes

  const FrontierStats& run(PlannerMap& map, const FrontierFilters& filters, const VoxelChange* changes,
                           std::size_t n_changes, bool changes_known);
  void split_and_emit(PlannerMap& map, std::uint32_t first, std::uint32_t count);
  void shape(const GridGeometry& g, Candidate& k, const std::int64_t (&sum)[3]);
  bool stale(const PlannerMap& map, const Candidate& k) const;
  bool search_due(const PlannerMap& map, const Candidate& k) const;
  void keep_aside(std::uint32_t first, std::uint32_t count);
  std::uint32_t cell_key(int x, int y, int z) const {
    return static_cast<std::uint32_t>((x >> 2) + cnx_ * ((y >> 2) + cny_ * (z >> 2))) & (kCellMarkBits - 1);
  }

  FrontierLimits limits_{};
  rt::BoundedVector<FrontierVoxel> order_;  // the candidates' voxels, by candidate, in `first` order
  rt::BoundedVector<FrontierVoxel> rest_;   // last pass's frontier voxels in no candidate
  rt::BoundedVector<Cluster> clusters_;
  rt::BoundedVector<Candidate> candidates_; // every cluster, before the capacity cut
  rt::BoundedVector<std::uint32_t> pick_;   // candidate indices, for the capacity cut
  std::uint64_t* cell_marks_ = nullptr;     // kCellMarkBits
  std::uint64_t* search_marks_ = nullptr;   // kSearchMarkBits
  struct Range {
    std::uint32_t first, count;
    int lo[3], hi[3];      // voxel bounds of the range
    std::int64_t sum[3];   // and the sum of its coordinates
  };
  rt::BoundedVector<Range> stack_;
  struct Flood {
    std::uint64_t mask;  // the bits that joined the component in this word
    std::uint32_t word;  // index into the map's frontier / scratch bits
    std::uint32_t voxel; // the first of those bits in order_
  };
  rt::BoundedVector<Flood> flood_;  // clustering's queue: at most one entry per pending voxel
  // The viewpoints of the returned clusters by the voxel index of m_c: this pass's table and the
  // last pass's (open addressing, linear probing, 2^k >= 2 · max_clusters slots; an entry is in a
  // table only when its pass is that table's).
  struct Memo {
    std::uint64_t pass;
    std::uint32_t key;
    bool has_viewpoint;
    Vec3 viewpoint;
  };
  Memo* memo_[2] = {nullptr, nullptr};
  std::uint32_t memo_mask_ = 0;
  const Memo* memo_find(std::uint32_t key) const;  // in the last pass's table
  void memo_put(std::uint32_t key, bool has, const Vec3& vp);
  FrontierVoxel* split_tmp_ = nullptr;  // max_frontier_voxels: splitting's partition buffer
  FrontierStats stats_{};
  // What the kept state refers to.
  bool valid_ = false;
  const PlannerMap* map_ = nullptr;
  GridGeometry grid_{};
  FrontierFilters filters_{};
  std::uint64_t map_counter_ = 0;  // the map's changes applied + ignored at the last pass
  std::uint64_t pass_ = 0;
  int cnx_ = 0, cny_ = 0;          // cells per axis
};

}  // namespace tape::planner
