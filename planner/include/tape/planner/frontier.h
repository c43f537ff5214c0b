// Frontier processing (paper §IV-B; Alg. 2 lines 1, 2, 6, 7): extract the frontier voxels the map
// maintains, filter them (the entrance frustum, no-go boxes; the volume V itself is the box filter),
// cluster them (Euclidean clustering: 26-connected components on the voxel grid, which is the
// grid's equivalent of a kd-tree radius search with a tolerance of √3 voxels), split clusters that
// are too large, and represent each cluster by one viewpoint: the Ξ^E point closest to m_c, the
// cluster voxel closest to the centroid, with a free line of sight to it.
//
// Degradation is defined and counted: more frontier voxels than max_frontier_voxels → the rest are
// left for the next cycle; more clusters than max_clusters → the smallest are dropped; clusters
// below min_cluster_voxels are ignored (sensor speckle); clusters with no viewpoint within
// viewpoint_search_radius are kept aside (returned with has_viewpoint = false) and retried every
// cycle, never silently dropped.
//
// Time: O(frontier blocks * 8 + frontier voxels * 9) for extraction and clustering (the map keeps
// the frontier flags as per-block bit masks: extraction visits set bits only, and clustering
// tests three x-neighbours with one mask row), plus O(clusters * (radius / res)³) for viewpoints.
// Memory: ~24 bytes per frontier voxel of capacity.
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
  std::uint32_t overflowed = 0;       // frontier voxels beyond capacity, left for later
  std::uint32_t components = 0;
  std::uint32_t small_ignored = 0;    // components below min_cluster_voxels
  std::uint32_t splits = 0;
  std::uint32_t clusters = 0;
  std::uint32_t without_viewpoint = 0;
  std::uint32_t dropped = 0;          // smallest clusters beyond max_clusters
};

class FrontierProcessor {
 public:
  static void plan(rt::MemoryPlan& plan, const FrontierLimits& l);
  bool init(rt::Carver& carver, const FrontierLimits& l);

  // One pass of extract → filter → cluster → represent. The map is non-const only for its scratch
  // bits, which are all clear again on return.
  const FrontierStats& process(PlannerMap& map, const FrontierFilters& filters);

  std::span<const Cluster> clusters() const { return clusters_.span(); }
  std::span<const FrontierVoxel> voxels(const Cluster& c) const {
    return {order_.data() + c.first, c.count};
  }
  const FrontierStats& stats() const { return stats_; }
  const FrontierLimits& limits() const { return limits_; }

 private:
  void split_and_emit(PlannerMap& map, std::uint32_t first, std::uint32_t count);
  void finish_cluster(PlannerMap& map, Cluster& c);

  FrontierLimits limits_{};
  rt::BoundedVector<FrontierVoxel> collected_;
  rt::BoundedVector<FrontierVoxel> order_;  // collected voxels grouped by cluster
  rt::BoundedVector<Cluster> clusters_;
  rt::BoundedVector<Cluster> candidates_;   // before the capacity cut
  struct Range {
    std::uint32_t first, count;
    int lo[3], hi[3];      // voxel bounds of the range
    std::int64_t sum[3];   // and the sum of its coordinates
  };
  rt::BoundedVector<Range> stack_;
  FrontierStats stats_{};
};

}  // namespace tape::planner
