#include "tape/planner/map.h"

#include <cmath>
#include <cstring>

namespace tape::planner {

namespace {

constexpr int kFace[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

struct Dims {
  int nx, ny, nz;
  Vec3 origin;
};

Dims dims_of(const MapLimits& l) {
  Dims d{};
  d.origin = (l.volume.lo / l.resolution).array().floor().matrix() * l.resolution;
  const Vec3 n = ((l.volume.hi - d.origin) / l.resolution).array().ceil().matrix();
  d.nx = static_cast<int>(n.x());
  d.ny = static_cast<int>(n.y());
  d.nz = static_cast<int>(n.z());
  return d;
}

int ball_radius_voxels(const MapLimits& l) {
  return static_cast<int>(std::floor(l.robot_radius / l.resolution + 1e-9));
}

int ball_count(int r) {
  int n = 0;
  for (int z = -r; z <= r; ++z)
    for (int y = -r; y <= r; ++y)
      for (int x = -r; x <= r; ++x)
        if (x * x + y * y + z * z <= r * r) ++n;
  return n;
}

}  // namespace

LimitsCheck check_limits(const MapLimits& l) {
  if (!(l.resolution > 0.0) || !std::isfinite(l.resolution))
    return {false, "map.resolution must be a positive number of metres"};
  if (!(l.robot_radius >= 0.0) || !std::isfinite(l.robot_radius))
    return {false, "map.robot_radius must be >= 0 metres"};
  if (!l.volume.lo.allFinite() || !l.volume.hi.allFinite() || !l.volume.valid())
    return {false, "map.volume must have hi > lo on every axis"};
  const int r = ball_radius_voxels(l);
  if (r > 9 || ball_count(r) > PlannerMap::kMaxBallOffsets)
    return {false, "map.robot_radius is more than 9 voxels: raise map.resolution"};
  const Vec3 n = (l.volume.size() / l.resolution).array().ceil().matrix();
  if (n.maxCoeff() > 65535.0) return {false, "map.volume spans more than 65535 voxels on an axis"};
  const double voxels = (n.x() + 1) * (n.y() + 1) * (n.z() + 1);
  if (voxels > static_cast<double>(l.max_voxels))
    return {false, "map.volume at map.resolution needs more voxels than map.max_voxels"};
  return {true, ""};
}

void PlannerMap::plan(rt::MemoryPlan& plan, const MapLimits& l) {
  const Dims d = dims_of(l);
  const std::size_t n = static_cast<std::size_t>(d.nx) * static_cast<std::size_t>(d.ny) *
                        static_cast<std::size_t>(d.nz);
  const std::size_t blocks = static_cast<std::size_t>(((d.nx + 7) >> 3) * ((d.ny + 7) >> 3)) *
                             static_cast<std::size_t>((d.nz + 7) >> 3);
  plan.add<std::uint8_t>("map.cells", n);
  plan.add<std::uint16_t>("map.ball_counts", blocks * 512);  // by 8³ block (count_index())
  plan.add<std::uint16_t>("map.block_frontiers", blocks);
  plan.add<std::uint32_t>("map.block_slot", blocks);
  plan.add<std::uint32_t>("map.active_blocks", blocks);
  plan.add<std::uint16_t>("map.block_size", blocks);
  plan.add<std::uint16_t>("map.block_free", blocks);
  plan.add<std::uint16_t>("map.block_xi", blocks);
  plan.add<std::uint64_t>("map.frontier_bits", blocks * 8);
  plan.add<std::uint64_t>("map.scratch_bits", blocks * 8);
}

bool PlannerMap::init(rt::Carver& carver, const MapLimits& l) {
  if (!check_limits(l).ok) return false;
  limits_ = l;
  const Dims d = dims_of(l);
  grid_.origin = d.origin;
  grid_.resolution = l.resolution;
  grid_.nx = d.nx;
  grid_.ny = d.ny;
  grid_.nz = d.nz;
  bnx_ = (d.nx + 7) >> 3;
  bny_ = (d.ny + 7) >> 3;
  bnz_ = (d.nz + 7) >> 3;
  const std::size_t n = grid_.voxel_count();
  const std::size_t blocks = static_cast<std::size_t>(bnx_ * bny_) * static_cast<std::size_t>(bnz_);
  cell_ = carver.take<std::uint8_t>("map.cells", n);
  blocked_ = carver.take<std::uint16_t>("map.ball_counts", blocks * 512);
  block_frontiers_ = carver.take<std::uint16_t>("map.block_frontiers", blocks);
  block_slot_ = carver.take<std::uint32_t>("map.block_slot", blocks);
  std::uint32_t* active = carver.take<std::uint32_t>("map.active_blocks", blocks);
  block_size_ = carver.take<std::uint16_t>("map.block_size", blocks);
  block_count_[0] = carver.take<std::uint16_t>("map.block_free", blocks);
  block_count_[1] = carver.take<std::uint16_t>("map.block_xi", blocks);
  frontier_bits_ = carver.take<std::uint64_t>("map.frontier_bits", blocks * 8);
  scratch_bits_ = carver.take<std::uint64_t>("map.scratch_bits", blocks * 8);
  if (!carver.ok()) return false;
  active_blocks_.init(active, blocks);

  const int r = ball_radius_voxels(l);
  ball_r_ = r;
  ball_n_ = 0;
  for (int z = -r; z <= r; ++z)
    for (int y = -r; y <= r; ++y)
      for (int x = -r; x <= r; ++x)
        if (x * x + y * y + z * z <= r * r) {
          ball_[ball_n_][0] = static_cast<std::int16_t>(x);
          ball_[ball_n_][1] = static_cast<std::int16_t>(y);
          ball_[ball_n_][2] = static_cast<std::int16_t>(z);
          ++ball_n_;
        }
  reset();
  return true;
}

void PlannerMap::reset() {
  const std::size_t n = grid_.voxel_count();
  const std::size_t blocks = static_cast<std::size_t>(bnx_ * bny_) * static_cast<std::size_t>(bnz_);
  // Everything starts unknown: every ball is full of non-free voxels.
  std::memset(cell_, 0, n);
  for (std::size_t i = 0; i < blocks * 512; ++i) blocked_[i] = static_cast<std::uint16_t>(ball_n_);
  for (std::size_t b = 0; b < blocks; ++b) {
    block_slot_[b] = UINT32_MAX;
    block_count_[0][b] = 0;
    block_count_[1][b] = 0;
    int lo[3], hi[3];
    block_bounds(static_cast<std::uint32_t>(b), lo, hi);
    block_size_[b] = static_cast<std::uint16_t>((hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]));
    block_frontiers_[b] = 0;
  }
  std::memset(frontier_bits_, 0, blocks * 8 * sizeof(std::uint64_t));
  std::memset(scratch_bits_, 0, blocks * 8 * sizeof(std::uint64_t));
  active_blocks_.clear();
  stats_ = MapStats{};
}

bool PlannerMap::index_of(const Vec3& p, std::uint32_t* i) const {
  int x, y, z;
  grid_.voxel_of(p, &x, &y, &z);
  if (!grid_.in_bounds(x, y, z)) return false;
  *i = grid_.index(x, y, z);
  return true;
}

Occupancy PlannerMap::state_at(const Vec3& p) const {
  std::uint32_t i;
  return index_of(p, &i) ? state(i) : Occupancy::kUnknown;
}

bool PlannerMap::in_xi_at(const Vec3& p) const {
  std::uint32_t i;
  return index_of(p, &i) && in_xi(i);
}

void PlannerMap::block_bounds(std::uint32_t block, int lo[3], int hi[3]) const {
  const int bx = static_cast<int>(block % static_cast<std::uint32_t>(bnx_));
  const int by = static_cast<int>((block / static_cast<std::uint32_t>(bnx_)) % static_cast<std::uint32_t>(bny_));
  const int bz = static_cast<int>(block / static_cast<std::uint32_t>(bnx_ * bny_));
  lo[0] = bx << kBlockShift;
  lo[1] = by << kBlockShift;
  lo[2] = bz << kBlockShift;
  hi[0] = lo[0] + (1 << kBlockShift) < grid_.nx ? lo[0] + (1 << kBlockShift) : grid_.nx;
  hi[1] = lo[1] + (1 << kBlockShift) < grid_.ny ? lo[1] + (1 << kBlockShift) : grid_.ny;
  hi[2] = lo[2] + (1 << kBlockShift) < grid_.nz ? lo[2] + (1 << kBlockShift) : grid_.nz;
}

void PlannerMap::set_frontier(std::uint32_t i, int x, int y, int z, bool f) {
  const bool was = (cell_[i] & kFrontierBit) != 0;
  if (was == f) return;
  const std::uint32_t b = block_of(x, y, z);
  frontier_bits_[b * 8 + static_cast<std::uint32_t>(z & 7)] ^= std::uint64_t{1} << ((y & 7) << 3 | (x & 7));
  if (f) {
    cell_[i] = static_cast<std::uint8_t>(cell_[i] | kFrontierBit);
    ++stats_.frontier_voxels;
    if (block_frontiers_[b]++ == 0) {
      block_slot_[b] = static_cast<std::uint32_t>(active_blocks_.size());
      active_blocks_.push_back(b);  // capacity = block count: cannot overflow
    }
  } else {
    cell_[i] = static_cast<std::uint8_t>(cell_[i] & ~kFrontierBit);
    --stats_.frontier_voxels;
    if (--block_frontiers_[b] == 0) {
      const std::uint32_t slot = block_slot_[b];
      const std::uint32_t last = active_blocks_.back();
      active_blocks_.swap_remove(slot);
      if (last != b) block_slot_[last] = slot;
      block_slot_[b] = UINT32_MAX;
    }
  }
  stats_.frontier_blocks = static_cast<std::uint32_t>(active_blocks_.size());
}

void PlannerMap::refresh_frontier(std::uint32_t i, int x, int y, int z) {
  bool f = false;
  if ((cell_[i] & kStateMask) == static_cast<std::uint8_t>(Occupancy::kFree)) {
    for (const auto& d : kFace) {
      const int ax = x + d[0], ay = y + d[1], az = z + d[2];
      // Outside V is not unknown: the box filter of §IV-B is the volume itself.
      if (grid_.in_bounds(ax, ay, az) &&
          (cell_[grid_.index(ax, ay, az)] & kStateMask) == static_cast<std::uint8_t>(Occupancy::kUnknown)) {
        f = true;
        break;
      }
    }
  }
  set_frontier(i, x, y, z, f);
}

void PlannerMap::xi_changed(int x, int y, int z, std::uint32_t j, bool xi) {
  cell_[j] = static_cast<std::uint8_t>(xi ? (cell_[j] | kXiBit) : (cell_[j] & ~kXiBit));
  std::uint16_t& bc = block_count_[1][block_of(x, y, z)];
  bc = static_cast<std::uint16_t>(xi ? bc + 1 : bc - 1);
  if (xi) {
    ++stats_.xi_voxels;
  } else {
    --stats_.xi_voxels;
    ++stats_.xi_losses;
  }
}

void PlannerMap::change_blocked_count(int x, int y, int z, int delta) {
  // A voxel is in Ξ^E exactly when its count is 0: only the 0 <-> 1 transitions change a flag.
  const int r = ball_r_;
  if (x >= r && y >= r && z >= r && x < grid_.nx - r && y < grid_.ny - r && z < grid_.nz - r) {
    // Interior: the whole ball is inside V, no bounds checks.
    if (delta < 0) {
      for (int k = 0; k < ball_n_; ++k) {
        const int ax = x + ball_[k][0], ay = y + ball_[k][1], az = z + ball_[k][2];
        if (--blocked_[count_index(ax, ay, az)] == 0) xi_changed(ax, ay, az, grid_.index(ax, ay, az), true);
      }
    } else {
      for (int k = 0; k < ball_n_; ++k) {
        const int ax = x + ball_[k][0], ay = y + ball_[k][1], az = z + ball_[k][2];
        if (blocked_[count_index(ax, ay, az)]++ == 0) xi_changed(ax, ay, az, grid_.index(ax, ay, az), false);
      }
    }
    return;
  }
  for (int k = 0; k < ball_n_; ++k) {
    const int ax = x + ball_[k][0], ay = y + ball_[k][1], az = z + ball_[k][2];
    if (!grid_.in_bounds(ax, ay, az)) continue;
    std::uint16_t& b = blocked_[count_index(ax, ay, az)];
    const int c = b + delta;
    b = static_cast<std::uint16_t>(c);
    if (delta < 0 && c == 0) xi_changed(ax, ay, az, grid_.index(ax, ay, az), true);
    if (delta > 0 && c == 1) xi_changed(ax, ay, az, grid_.index(ax, ay, az), false);
  }
}

bool PlannerMap::set(int x, int y, int z, Occupancy s) {
  if (!grid_.in_bounds(x, y, z) || static_cast<std::uint8_t>(s) > 2) {
    ++stats_.changes_ignored;
    return false;
  }
  const std::uint32_t i = grid_.index(x, y, z);
  const Occupancy old = state(i);
  if (old == s) {
    ++stats_.changes_ignored;
    return false;
  }
  cell_[i] = static_cast<std::uint8_t>((cell_[i] & ~kStateMask) | static_cast<std::uint8_t>(s));
  if (old == Occupancy::kFree) --stats_.free_voxels;
  if (old == Occupancy::kOccupied) --stats_.occupied_voxels;
  if (s == Occupancy::kFree) ++stats_.free_voxels;
  if (s == Occupancy::kOccupied) ++stats_.occupied_voxels;
  const bool was_free = old == Occupancy::kFree, now_free = s == Occupancy::kFree;
  if (was_free != now_free) {
    std::uint16_t& bc = block_count_[0][block_of(x, y, z)];
    bc = static_cast<std::uint16_t>(now_free ? bc + 1 : bc - 1);
    change_blocked_count(x, y, z, now_free ? -1 : +1);
  }
  refresh_frontier(i, x, y, z);
  // A face neighbour's flag depends on this voxel only through whether it is unknown.
  const bool was_unknown = old == Occupancy::kUnknown, now_unknown = s == Occupancy::kUnknown;
  if (was_unknown != now_unknown) {
    for (const auto& d : kFace) {
      const int ax = x + d[0], ay = y + d[1], az = z + d[2];
      if (!grid_.in_bounds(ax, ay, az)) continue;
      const std::uint32_t j = grid_.index(ax, ay, az);
      if (now_unknown) {
        // A free neighbour now has an unknown neighbour: a frontier, no scan needed.
        if ((cell_[j] & kStateMask) == static_cast<std::uint8_t>(Occupancy::kFree)) set_frontier(j, ax, ay, az, true);
      } else if (cell_[j] & kFrontierBit) {
        refresh_frontier(j, ax, ay, az);  // it lost one unknown neighbour; it may have others
      }
    }
  }
  ++stats_.changes_applied;
  return true;
}

std::size_t PlannerMap::apply(const VoxelChange* changes, std::size_t n, std::size_t max_changes) {
  const std::size_t m = n < max_changes ? n : max_changes;
  for (std::size_t k = 0; k < m; ++k) set(changes[k].x, changes[k].y, changes[k].z, changes[k].state);
  return m;
}

bool PlannerMap::nearest_xi(const Vec3& p, double max_dist, bool need_sight, Vec3* out) const {
  int cx, cy, cz;
  grid_.voxel_of(p, &cx, &cy, &cz);
  const int rmax = static_cast<int>(std::ceil(max_dist / grid_.resolution));
  // Shells of growing Chebyshev radius; within a shell keep the Euclidean-nearest candidate, and
  // stop once no farther shell can hold a nearer one.
  double best = max_dist * max_dist;
  bool found = false;
  for (int r = 0; r <= rmax; ++r) {
    const double shell_min = (r - 1) * grid_.resolution;
    if (found && shell_min > 0 && shell_min * shell_min > best) break;
    for (int z = cz - r; z <= cz + r; ++z)
      for (int y = cy - r; y <= cy + r; ++y) {
        // On the shell: the whole row on its z or y faces, else only its two ends (same order
        // as a scan of the cube, so ties go the same way).
        const bool face = std::abs(z - cz) == r || std::abs(y - cy) == r;
        const int step = face || r == 0 ? 1 : 2 * r;
        for (int x = cx - r; x <= cx + r; x += step) {
          if (!grid_.in_bounds(x, y, z)) continue;
          const std::uint32_t i = grid_.index(x, y, z);
          if (!(cell_[i] & kXiBit)) continue;
          const Vec3 c = grid_.center(x, y, z);
          const double d2 = (c - p).squaredNorm();
          if (d2 >= best) continue;
          if (need_sight && !obstacle_view_.segment_free(c, p)) continue;
          best = d2;
          *out = c;
          found = true;
        }
      }
  }
  return found;
}

}  // namespace tape::planner
