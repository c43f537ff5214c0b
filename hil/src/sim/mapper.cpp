#include "sim/mapper.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <ctime>

#include "tape/rt/assert.h"

namespace tape::hil {

namespace {
// Thread CPU time: the figures stay meaningful on a machine shared with other builds.
double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

std::uint64_t spread(std::uint64_t v) {  // 16 bits to every third of 48
  v &= 0xFFFF;
  v = (v | (v << 16)) & 0x0000FF0000FFull;
  v = (v | (v << 8)) & 0x00F00F00F00Full;
  v = (v | (v << 4)) & 0x0C30C30C30C3ull;
  v = (v | (v << 2)) & 0x249249249249ull;
  return v;
}
std::uint64_t morton(std::uint16_t x, std::uint16_t y, std::uint16_t z) {
  return spread(x) | (spread(y) << 1) | (spread(z) << 2);
}
}  // namespace

Mapper::Mapper(const World& world, const LidarConfig& lidar)
    : world_(world), lidar_(lidar), tree_(std::make_unique<octomap::OcTree>(world.grid().resolution)) {
  tree_->enableChangeDetection(true);
  const auto& g = world.grid();
  constexpr std::uint8_t kFull = 1 << (3 * dda::Bricks::kShift);
  bricks_.nx = dda::Bricks::over(g.nx), bricks_.ny = dda::Bricks::over(g.ny), bricks_.nz = dda::Bricks::over(g.nz);
  mirror_.assign(g.voxel_count(), 0);
  const std::uint8_t* c = world.cells();
  for (std::size_t i = 0; i < mirror_.size(); ++i) mirror_[i] = c[i] & World::kSolid;
  // Per brick, the voxels a ray may visit (free, or a wall: solid with a free face neighbour), all
  // unknown yet, and whether all of it is solid (the part of a brick outside the grid counts as
  // solid: the grid's solid outer layer stops every ray before it).
  const std::size_t n_bricks = static_cast<std::size_t>(bricks_.nx) * bricks_.ny * bricks_.nz;
  unknown_.assign(n_bricks, 0);
  std::vector<std::uint8_t> open(n_bricks, 0);  // voxels in the grid and free
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const std::uint8_t cell = c[g.index(x, y, z)];
        const std::size_t b = bricks_.brick_of(x, y, z);
        if (!(cell & World::kSolid) || (cell & World::kSurface)) ++unknown_[b];
        open[b] += !(cell & World::kSolid);
      }
  for (std::size_t b = 0; b < n_bricks; ++b)
    if (open[b] == 0) unknown_[b] |= dda::Caster::kAllSolid;
  bricks_.snx = dda::Bricks::over(bricks_.nx), bricks_.sny = dda::Bricks::over(bricks_.ny),
  bricks_.snz = dda::Bricks::over(bricks_.nz);
  brick_count_.assign(static_cast<std::size_t>(bricks_.nx) * static_cast<std::size_t>(bricks_.ny) *
                          static_cast<std::size_t>(bricks_.nz),
                      kFull);
  super_count_.assign(static_cast<std::size_t>(bricks_.snx) * static_cast<std::size_t>(bricks_.sny) *
                          static_cast<std::size_t>(bricks_.snz),
                      kFull);
  bricks_.count = brick_count_.data();
  bricks_.super_count = super_count_.data();
  // OctoMap's key of a coordinate is floor(coord / res) + 2^15; the grid's origin is a multiple of
  // the resolution, so world voxel (x, y, z) has key (x, y, z) + origin / res + 2^15.
  for (int k = 0; k < 3; ++k)
    key_offset_[k] = static_cast<int>(std::lround(g.origin[k] / g.resolution)) + 32768;
  pending_.reserve(1 << 16);
}

Mapper::~Mapper() = default;

const ScanStats& Mapper::scan(const Vec3& origin, const Eigen::Matrix3d& attitude) {
  last_ = ScanStats{};
  const auto& g = world_.grid();
  int ox, oy, oz;
  g.voxel_of(origin, &ox, &oy, &oz);
  if (!origin.allFinite() || !g.in_bounds(ox, oy, oz) || (mirror_[g.index(ox, oy, oz)] & World::kSolid)) return last_;
  const double t0 = cpu_ms();
  pending_.clear();
  std::uint8_t* m = mirror_.data();
  std::size_t visited = 0;
  const dda::Caster caster(g, m, World::kSolid, origin, lidar_.config().range, kKnown, &bricks_);
  std::uint8_t* unknown = unknown_.data();
  std::size_t quiet = 0;
  // Beyond the range, every ray is answered by the cube.
  const int radius = caster.clear_radius(
      unknown, static_cast<int>(lidar_.config().range / (g.resolution * dda::Bricks::kEdge)) + 2);
  for (const Vec3& d : lidar_.directions()) {
    const Vec3 u = attitude * d;
    if (caster.quiet(u, unknown, radius)) {  // it would see nothing new
      ++quiet;
      continue;
    }
    visited += caster.ray(u, [&](long idx, bool solid) {  // a voxel not known yet
      m[idx] |= kKnown;
      pending_.push_back(static_cast<std::uint32_t>(idx) | (solid ? 0x80000000u : 0u));
      int x, y, z;
      g.coords(static_cast<std::uint32_t>(idx), &x, &y, &z);
      const std::size_t brick = bricks_.brick_of(x, y, z);
      TAPE_DASSERT((unknown[brick] & ~dda::Caster::kAllSolid) != 0);  // rays visit only the voxels counted
      --unknown[brick];  // a voxel a ray may visit (the only kind one does), known now
      // One voxel fewer to know in its brick; a brick known and free, one fewer in its super brick.
      if (!solid && --brick_count_[brick] == 0)
        --super_count_[bricks_.super_of(x >> dda::Bricks::kShift, y >> dda::Bricks::kShift, z >> dda::Bricks::kShift)];
    });
  }
  last_.rays = lidar_.ray_count();
  last_.quiet_rays = quiet;
  last_.voxels_visited = visited;
  last_.cast_ms = cpu_ms() - t0;

  const double t1 = cpu_ms();
  const std::uint8_t* wc = world_.cells();
  // Depth-first (Morton) order: consecutive updates share the upper part of their tree paths.
  sorted_.clear();
  for (std::uint32_t e : pending_) {
    int x, y, z;
    g.coords(e & 0x7FFFFFFFu, &x, &y, &z);
    const auto kx = static_cast<std::uint16_t>(x + key_offset_[0]), ky = static_cast<std::uint16_t>(y + key_offset_[1]),
               kz = static_cast<std::uint16_t>(z + key_offset_[2]);
    sorted_.push_back({morton(kx, ky, kz), e});
  }
  std::sort(sorted_.begin(), sorted_.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  // Lazy updates (no per-level prune and parent refresh), then each inner node above them is
  // refreshed once, bottom-up, while walking the updates in depth-first order: path[d] is the
  // current key's node at depth d; when the next key leaves a subtree, the subtree's inner nodes
  // are closed. This is OcTree::updateInnerOccupancy restricted to the touched paths (that one
  // walks the whole tree: measured O(tree) per scan, 30 % of a mission).
  octomap::OcTreeNode* path[17] = {};
  std::uint64_t prev = 0;
  bool first = true;
  auto close = [&](int from, int to) {
    for (int d = from; d >= to; --d) path[d]->updateOccupancyChildren();
  };
  for (const auto& [code, e] : sorted_) {
    const std::uint32_t i = e & 0x7FFFFFFFu;
    const bool occ = (e & 0x80000000u) != 0;
    int x, y, z;
    g.coords(i, &x, &y, &z);
    const octomap::OcTreeKey key(static_cast<octomap::key_type>(x + key_offset_[0]),
                                 static_cast<octomap::key_type>(y + key_offset_[1]),
                                 static_cast<octomap::key_type>(z + key_offset_[2]));
    tree_->updateNode(key, occ, /*lazy_eval=*/true);
    int shared = 0;  // the deepest inner depth this key shares with the previous one
    if (first) {
      path[0] = tree_->getRoot();
      first = false;
    } else {
      const int level = (63 - __builtin_clzll(code ^ prev)) / 3;
      shared = 15 - level;
      close(15, shared + 1);
    }
    for (int d = shared; d < 16; ++d) path[d + 1] = tree_->getNodeChild(path[d], octomap::computeChildIdx(key, 15 - d));
    prev = code;
    (occ ? last_.new_occupied : last_.new_free) += 1;
    if (wc[i] & World::kObservable) ++known_observable_;
  }
  if (!first) close(15, 0);
  known_ += pending_.size();
  last_.tree_ms = cpu_ms() - t1;
  ++scans_;
  total_.rays += last_.rays;
  total_.quiet_rays += last_.quiet_rays;
  total_.voxels_visited += last_.voxels_visited;
  total_.new_free += last_.new_free;
  total_.new_occupied += last_.new_occupied;
  total_.cast_ms += last_.cast_ms;
  total_.tree_ms += last_.tree_ms;
  return last_;
}

double Mapper::explored_fraction() const {
  const std::size_t n = world_.observable().size();
  return n ? static_cast<double>(known_observable_) / static_cast<double>(n) : 0.0;
}

}  // namespace tape::hil
