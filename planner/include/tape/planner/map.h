// The planner map (DESIGN.md §5): a dense voxel store of the bounded exploration volume V at a fixed
// resolution, allocated once from its limits. Per voxel: unknown / free / occupied, membership of
// the explored collision-free set Ξ^E (free voxels whose robot-radius ball holds only free voxels:
// free space eroded against occupied *and* unknown), and the frontier flag (a free voxel with an
// unknown face neighbour inside V).
//
// Updates come as batches of changed voxels (from OctoMap change detection, through the ingest in
// firmware_iface) and are applied with bounded work: apply() takes at most `max_changes` per call
// and leaves the rest to the caller's queue. Each changed voxel costs O(ball) for Ξ^E (a per-voxel
// count of non-free voxels in the ball is kept, so no rescans) and O(1) for the frontier flags of it
// and its 6 neighbours; frontier voxels are indexed by 8³ blocks so extraction visits only blocks
// that hold frontiers, never the whole map.
//
// Queries (3D DDA, Amanatides & Woo) go through two CollisionSpace views: obstacles() treats every
// non-free voxel as blocked (what the tether can rest against; unknown space may be rock), xi()
// treats every voxel outside Ξ^E as blocked (where the drone may fly). Segment checks cost
// O(length / resolution) and skip 8³ blocks that are wholly free in the view in one step;
// triangle checks are a fan of segments, O(area / resolution²).
//
// Memory: 3 bytes per voxel (state byte + 16-bit ball count, the counts padded to whole 8³
// blocks) + 146 bytes per 8³ block (counts, and the frontier and scratch bits), carved from the
// memory plan. A 100 × 60 × 40 m volume at 0.25 m is 15.4 M voxels: 50 MB.
#pragma once

#include <cstddef>
#include <cstdint>

#include "tape/planner/collision.h"
#include "tape/planner/geometry.h"
#include "tape/rt/fixed_vector.h"
#include "tape/rt/memory_plan.h"

namespace tape::planner {

enum class Occupancy : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

struct MapLimits {
  Aabb volume;                  // V in metres; its corner is snapped down to the voxel grid
  double resolution = 0.25;     // voxel edge, metres
  double robot_radius = 0.5;    // Ξ^E erosion radius, metres
  std::size_t max_voxels = std::size_t{1} << 28;  // refuse volumes larger than this
};

// Why a MapLimits is refused (the field is named in the message).
struct LimitsCheck {
  bool ok;
  const char* message;  // static text: "map.resolution must be > 0" …
};
LimitsCheck check_limits(const MapLimits& l);

// The voxel grid's placement: voxel (x, y, z) spans origin + [x, x+1) * res, …
struct GridGeometry {
  Vec3 origin = Vec3::Zero();
  double resolution = 0.25;
  int nx = 0, ny = 0, nz = 0;

  std::size_t voxel_count() const {
    return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
  }
  bool in_bounds(int x, int y, int z) const {
    return x >= 0 && y >= 0 && z >= 0 && x < nx && y < ny && z < nz;
  }
  std::uint32_t index(int x, int y, int z) const {
    return static_cast<std::uint32_t>(x + nx * (y + ny * z));
  }
  void coords(std::uint32_t i, int* x, int* y, int* z) const {
    *x = static_cast<int>(i % static_cast<std::uint32_t>(nx));
    const std::uint32_t r = i / static_cast<std::uint32_t>(nx);
    *y = static_cast<int>(r % static_cast<std::uint32_t>(ny));
    *z = static_cast<int>(r / static_cast<std::uint32_t>(ny));
  }
  // Voxel coordinates of a point (may be out of bounds). Inline: the RRT's and grid search's
  // point tests call it millions of times per mission.
  void voxel_of(const Vec3& p, int* x, int* y, int* z) const {
    const Vec3 q = (p - origin) / resolution;
    *x = static_cast<int>(std::floor(q.x()));
    *y = static_cast<int>(std::floor(q.y()));
    *z = static_cast<int>(std::floor(q.z()));
  }
  Vec3 center(int x, int y, int z) const {
    return origin + resolution * Vec3(x + 0.5, y + 0.5, z + 0.5);
  }
  Vec3 center(std::uint32_t i) const {
    int x, y, z;
    coords(i, &x, &y, &z);
    return center(x, y, z);
  }
  Aabb bounds() const {
    return {origin, origin + resolution * Vec3(nx, ny, nz)};
  }
};

// One voxel's new state, addressed by grid coordinates.
struct VoxelChange {
  std::int32_t x, y, z;
  Occupancy state;
};

struct MapStats {
  std::uint64_t changes_applied = 0;
  std::uint64_t changes_ignored = 0;   // out of V, or no change of state
  std::uint64_t free_voxels = 0;
  std::uint64_t occupied_voxels = 0;
  std::uint64_t xi_voxels = 0;
  std::uint64_t frontier_voxels = 0;
  std::uint64_t xi_losses = 0;         // voxels that left Ξ^E (monotonic: consumers re-validate)
  std::uint32_t frontier_blocks = 0;
};

class PlannerMap {
 public:
  static constexpr int kBlockShift = 3;  // 8³-voxel blocks index the frontiers
  static constexpr int kMaxBallOffsets = 4096;

  PlannerMap() = default;
  PlannerMap(const PlannerMap&) = delete;  // the views refer to this object
  PlannerMap& operator=(const PlannerMap&) = delete;

  // Declares the map's memory for these limits (check_limits(l).ok must hold).
  static void plan(rt::MemoryPlan& plan, const MapLimits& l);
  // Binds the carved memory and sets every voxel unknown. O(voxels). False if carving failed.
  bool init(rt::Carver& carver, const MapLimits& l);
  // Every voxel unknown again (a new mission on the same memory). O(voxels).
  void reset();

  const GridGeometry& grid() const { return grid_; }
  const MapLimits& limits() const { return limits_; }
  const MapStats& stats() const { return stats_; }

  // Applies up to max_changes of the n changes; returns how many it consumed (the caller keeps
  // the rest for the next cycle). Time: O(consumed * ball voxels).
  std::size_t apply(const VoxelChange* changes, std::size_t n, std::size_t max_changes);
  // Sets one voxel (tests, whole-map loads). False if out of V or unchanged.
  bool set(int x, int y, int z, Occupancy s);

  Occupancy state(std::uint32_t i) const { return static_cast<Occupancy>(cell_[i] & kStateMask); }
  Occupancy state_at(const Vec3& p) const;
  bool in_xi(std::uint32_t i) const { return (cell_[i] & kXiBit) != 0; }
  bool in_xi_at(const Vec3& p) const;
  bool is_frontier(std::uint32_t i) const { return (cell_[i] & kFrontierBit) != 0; }
  bool index_of(const Vec3& p, std::uint32_t* i) const;

  // Blocks (8³ voxels) currently holding at least one frontier voxel; order is unspecified but a
  // pure function of the update sequence. block_voxels() lists a block's voxel index range.
  std::size_t frontier_block_count() const { return active_blocks_.size(); }
  std::uint32_t frontier_block(std::size_t k) const { return active_blocks_[k]; }
  void block_bounds(std::uint32_t block, int lo[3], int hi[3]) const;

  // The frontier flags again as bits, per 8³ block: 8 words per block, word z & 7, bit
  // (y & 7) * 8 + (x & 7), so that a block's frontier voxels are found without visiting the others
  // (count trailing zeros). frontier_bits() + 8 * block is that block's first word.
  const std::uint64_t* frontier_bits() const { return frontier_bits_; }
  // Scratch bits in the same layout (clustering marks its pending voxels there); callers clear
  // what they set.
  std::uint64_t* scratch_bits() { return scratch_bits_; }
  // The 8³ block that holds voxel (x, y, z) (in V), and the block grid's dimensions.
  std::uint32_t block_of(int x, int y, int z) const {
    return static_cast<std::uint32_t>((x >> kBlockShift) +
                                      bnx_ * ((y >> kBlockShift) + bny_ * (z >> kBlockShift)));
  }
  int blocks_x() const { return bnx_; }
  int blocks_y() const { return bny_; }

  // Scratch mark bit for searches that visit voxels; callers clear what they set.
  bool marked(std::uint32_t i) const { return (cell_[i] & kMarkBit) != 0; }
  void set_mark(std::uint32_t i, bool m) {
    cell_[i] = static_cast<std::uint8_t>(m ? (cell_[i] | kMarkBit) : (cell_[i] & ~kMarkBit));
  }

  // The two collision views (see the file comment).
  const CollisionSpace& obstacles() const { return obstacle_view_; }
  const CollisionSpace& xi() const { return xi_view_; }

  // Finds the voxel in Ξ^E nearest to p within max_dist, optionally requiring a free line of
  // sight (obstacle view) from it to p. False if none. Time: O((max_dist / res)³) worst case.
  bool nearest_xi(const Vec3& p, double max_dist, bool need_sight, Vec3* out) const;

  // Ball offsets (in voxels) of the robot radius, for tests.
  int ball_size() const { return ball_n_; }

 private:
  static constexpr std::uint8_t kStateMask = 0x03;
  static constexpr std::uint8_t kXiBit = 0x04;
  static constexpr std::uint8_t kFrontierBit = 0x08;
  static constexpr std::uint8_t kMarkBit = 0x10;

  class View : public CollisionSpace {
   public:
    View(const PlannerMap& m, std::uint8_t free_mask, std::uint8_t free_value, int counter)
        : m_(m), mask_(free_mask), value_(free_value), counter_(counter) {}
    bool point_free(const Vec3& p) const override;
    bool segment_free(const Vec3& a, const Vec3& b) const override;
    bool first_blocked(const Vec3& a, const Vec3& b, Vec3* free_end, Vec3* blocked) const override;
    bool triangle_free(const Vec3& a, const Vec3& b, const Vec3& c) const override;
    Aabb bounds() const override { return m_.grid_.bounds(); }
    double resolution() const override { return m_.grid_.resolution; }
    std::uint64_t revision() const override { return m_.stats_.changes_applied; }

   private:
    bool free_cell(int x, int y, int z) const {
      return m_.grid_.in_bounds(x, y, z) && (m_.cell_[m_.grid_.index(x, y, z)] & mask_) == value_;
    }
    // Every voxel of 8³ block (bx, by, bz) is free in this view (and inside V).
    bool free_block(int bx, int by, int bz) const;
    template <typename Visit>
    bool walk(const Vec3& a, const Vec3& b, Visit&& visit) const;
    const PlannerMap& m_;
    std::uint8_t mask_, value_;
    int counter_;  // which of the map's per-block counts says "all free": 0 free, 1 Ξ^E
  };

  void change_blocked_count(int x, int y, int z, int delta);
  void xi_changed(int x, int y, int z, std::uint32_t j, bool xi);
  void refresh_frontier(std::uint32_t i, int x, int y, int z);
  void set_frontier(std::uint32_t i, int x, int y, int z, bool f);

  MapLimits limits_{};
  GridGeometry grid_{};
  std::uint8_t* cell_ = nullptr;
  // Non-free voxels (or outside V) in each voxel's robot ball, stored by 8³ block (512 counts, a
  // block's voxels in z, y, x order; 1 KiB): a change's ball touches the cache lines of a few
  // blocks, mostly the same ones as the last change's (its neighbour along a ray or in index
  // order). In the map's linear order the ball's rows were 25 cache lines nx · 2 bytes apart, its
  // layers nx · ny · 2 bytes apart. bench_global's map phase: 11-21 % lower on a busy machine,
  // the same on a quiet one (planner/README.md, stop 20).
  std::uint16_t* blocked_ = nullptr;
  std::uint32_t count_index(int x, int y, int z) const {
    return block_of(x, y, z) << 9 | static_cast<std::uint32_t>((z & 7) << 6 | (y & 7) << 3 | (x & 7));
  }
  std::uint16_t* block_frontiers_ = nullptr;
  // Per 8³ block: voxels inside V, free voxels, Ξ^E voxels. A block whose free (Ξ^E) count equals
  // its size is skipped whole by the segment walks of the obstacle (Ξ^E) view.
  std::uint16_t* block_size_ = nullptr;
  std::uint16_t* block_count_[2] = {nullptr, nullptr};
  std::uint32_t* block_slot_ = nullptr;  // position in active_blocks_, or UINT32_MAX
  std::uint64_t* frontier_bits_ = nullptr;  // 8 words per block (see frontier_bits())
  std::uint64_t* scratch_bits_ = nullptr;
  rt::BoundedVector<std::uint32_t> active_blocks_;
  int bnx_ = 0, bny_ = 0, bnz_ = 0;
  std::int16_t ball_[kMaxBallOffsets][3]{};
  int ball_n_ = 0;
  int ball_r_ = 0;
  MapStats stats_{};
  View obstacle_view_{*this, kStateMask, static_cast<std::uint8_t>(Occupancy::kFree), 0};
  View xi_view_{*this, kXiBit, kXiBit, 1};
};

}  // namespace tape::planner
