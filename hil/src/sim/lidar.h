// An omnidirectional LiDAR (a rotating Ouster after a full turn, paper §V-A) ray-cast against the
// truth grid with a 3D DDA: rays on an azimuth × elevation lattice, each walking the voxels it
// crosses up to the range d_max and stopping at the first solid one (its hit). Noise-free.
// Time per scan: O(rays × range / resolution); no heap.
#pragma once

#include <string>
#include <vector>

#include "sim/grid_dda.h"
#include "sim/world.h"

namespace tape::hil {

struct LidarConfig {
  double range = 20.0;        // d_max, metres
  double h_res_deg = 2.0;     // azimuth step
  double v_res_deg = 2.0;     // elevation step
  double v_min_deg = -90.0;   // vertical field of view
  double v_max_deg = 90.0;
};

class Lidar {
 public:
  // Empty if the configuration is usable, else one line naming the field.
  static std::string check(const LidarConfig& c);

  // The configuration must pass check() (it is clamped to something usable otherwise).
  explicit Lidar(const LidarConfig& c = {});
  const LidarConfig& config() const { return cfg_; }
  // Unit ray directions: azimuths 0, h_res, … < 360°; elevations v_min … v_max; a ring at ±90° is
  // one ray. 16,380 rays at the defaults (180 × 91, less 2 × 179 at the poles: 16,022).
  const std::vector<Vec3>& directions() const { return dirs_; }
  std::size_t ray_count() const { return dirs_.size(); }

  // Casts every ray from `origin` (which must be in a free voxel of the world's grid: the caller
  // checks) and calls visit(voxel index, solid) for each voxel a ray enters within range; a ray's
  // last visit is its hit when solid. A voxel may be visited by many rays.
  template <typename Visit>
  void cast(const World& w, const Vec3& origin, Visit&& visit) const {
    const dda::Caster caster(w.grid(), w.cells(), World::kSolid, origin, cfg_.range);
    for (const Vec3& u : dirs_) caster.ray(u, visit);
  }

  // The scan as a point cloud: hit points (on the hit voxel's entry face) and, for rays that reach
  // the range, their end points. For consumers of points (OctoMap's insertPointCloud baseline).
  void points(const World& w, const Vec3& origin, std::vector<Vec3>* hits, std::vector<Vec3>* max_range_ends) const;

 private:
  LidarConfig cfg_;
  std::vector<Vec3> dirs_;
};

}  // namespace tape::hil
