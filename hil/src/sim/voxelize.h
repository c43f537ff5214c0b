// Conservative surface voxelization of triangles: every voxel whose cube the triangle touches
// (separating-axis test of Akenine-Möller, "Fast 3D triangle-box overlap testing", 2001, with the
// box grown by a millionth of a voxel so surfaces lying exactly on voxel faces mark both sides
// and a closed mesh gives a watertight shell).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "tape/planner/map.h"

namespace tape::hil {

// True if triangle (a, b, c) overlaps the axis-aligned box of centre `c0` and half size `h`.
bool triangle_box_overlap(const planner::Vec3& c0, const planner::Vec3& h, const planner::Vec3& a,
                          const planner::Vec3& b, const planner::Vec3& c);

// Sets cells[i] = value (cells: one byte per grid voxel) for every voxel of the grid that triangle (tris[3k], tris[3k+1],
// tris[3k+2]) overlaps. Returns the number of voxel tests made. Time: O(Σ triangle box volumes).
std::size_t voxelize_triangles(const planner::GridGeometry& g, const std::vector<planner::Vec3>& tris,
                               std::uint8_t* cells, std::uint8_t value);

}  // namespace tape::hil
