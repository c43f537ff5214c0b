// What path planning and the tether model ask of space. The planner map answers for two views of
// the same voxels (planner/map.h): the obstacles the tether can touch (occupied voxels) and the
// explored collision-free set Ξ^E that the drone may fly through (free space eroded by the robot
// radius against occupied and unknown voxels). Tests also implement it exactly for boxes.
//
// Every query is bounded by the length (segments) or the area (triangles) of its argument over the
// resolution; none allocates.
#pragma once

#include <cstdint>

#include "tape/planner/geometry.h"

namespace tape::planner {

class CollisionSpace {
 public:
  virtual ~CollisionSpace() = default;

  virtual bool point_free(const Vec3& p) const = 0;
  // The closed segment a-b lies in free space.
  virtual bool segment_free(const Vec3& a, const Vec3& b) const = 0;
  // Walks from a towards b. Returns false if the whole segment is free. Otherwise true, with
  // `free_end` the last free point before the first blocked one (a itself if a is blocked) and
  // `blocked` a point inside the first blocked region.
  virtual bool first_blocked(const Vec3& a, const Vec3& b, Vec3* free_end, Vec3* blocked) const = 0;
  // The closed triangle a-b-c (the area a tether sweeps when one end moves from b to c while the
  // other stays at a) lies in free space.
  virtual bool triangle_free(const Vec3& a, const Vec3& b, const Vec3& c) const = 0;
  // Where sampling may look.
  virtual Aabb bounds() const = 0;
  // Length scale below which answers are not meaningful (the voxel size for the map).
  virtual double resolution() const = 0;
  // Changes whenever an answer may have changed (the map counts the voxel changes it applied); a
  // space that never changes keeps 0. Lets a caller keep what it learnt from earlier queries.
  virtual std::uint64_t revision() const { return 0; }
};

}  // namespace tape::planner
