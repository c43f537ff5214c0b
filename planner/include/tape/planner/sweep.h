// The region a string segment sweeps, tested with tolerances at contacts.
//
// A tether contact sits on an obstacle's edge (within the model's placement precision, far below
// the map resolution). A triangle whose corner is that contact touches the obstacle there, so an
// exact "is this triangle free" answers "no" for reasons that say nothing about whether the string
// can move. sweep_free() therefore leaves out a ball of radius r_pivot around the pivot and a band
// of width up to r_end along the far side: both are regions the string already occupies or that
// lie within the tolerance of an obstacle it rests on.
//
//   pivot ──────────── p        the segment pivot→x, for every x on p→q, minus the two
//        ╲ ░░swept░░  │        tolerance regions, is free
//          ╲ ░░░░░░░  │
//            ╲ ░░░░░  q
//
// Time: two CollisionSpace::triangle_free calls. Memory: none.
#pragma once

#include "tape/planner/collision.h"
#include "tape/planner/geometry.h"

namespace tape::planner {

// The quadrilateral (n_p, f_p, f_q, n_q) that sweep_free tests, as two triangles: n_x is x pulled
// to within r_pivot of the pivot, f_x is x pulled towards the pivot by up to r_end (never past
// n_x). When p (or q) coincides with the pivot its ray takes the other point's direction.
struct SweepQuad {
  Vec3 v[4];
};
SweepQuad sweep_quad(const Vec3& pivot, const Vec3& p, const Vec3& q, double r_pivot, double r_end);

// True when the string pivot→x can move from x = p to x = q without touching an obstacle outside
// the tolerance regions. r_pivot = r_end = 0 is the exact closed triangle (pivot, p, q).
bool sweep_free(const CollisionSpace& space, const Vec3& pivot, const Vec3& p, const Vec3& q,
                double r_pivot, double r_end);

}  // namespace tape::planner
