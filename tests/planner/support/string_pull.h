// The slow, high-fidelity reference for the tether model: the taut string homotopic to a flown
// polyline, by shortening the polyline itself (tests only; heap and time are no concern here).
//
// Starting from the flown polyline (home, waypoints…), it alternates
//  - vertex removal: drop p_i when the triangle (p_{i−1}, p_i, p_{i+1}) is free — the string can
//    sweep across it, so the shortening keeps the homotopy class;
//  - moves: p_i along the world axes, the boxes' own axes and towards its chord, to the
//    one-dimensional length optimum or as far as both swept triangles stay free (this is what
//    lets a vertex settle at the right point of a 3D edge: removal alone cannot slide), and a
//    vertex inserted where a swept triangle touches an obstacle (removal alone leaves segments
//    resting on an edge with no vertex to bend at, and gets stuck);
// until a whole round changes nothing. Every move sweeps only area tested free (with a tolerance
// `tol` around vertices, far below the model's), so the result is homotopic to the input and no
// longer than it. In worlds whose obstacles are attached to the walls (pillars floor to ceiling,
// beams wall to wall) the taut string of a homotopy class is unique and this is the truth; among
// floating boxes a string has several local minima and the reference is one of them.
#pragma once

#include <vector>

#include "box_world.h"

namespace tape::test {

struct PullConfig {
  double tol = 1e-5;  // tolerance around vertices and along segments, metres
  int max_rounds = 5000;
  double min_gain = 1e-10;
};

struct PullResult {
  std::vector<Vec3> path;  // home … drone
  double length = 0.0;
  int rounds = 0;
  bool converged = false;  // the last scale ended with a round that changed nothing
};

PullResult string_pull(const BoxWorld& world, const std::vector<Vec3>& flown,
                       const PullConfig& config = {});

double polyline_length(const std::vector<Vec3>& p);

// Interior vertices where the path turns by more than min_angle (radians), after merging vertices
// closer than `merge` metres: the number of contact points besides home.
int count_bends(const std::vector<Vec3>& path, double min_angle, double merge);

}  // namespace tape::test

namespace tape::test {

// The exact taut string in a pillar hall: every box an axis-aligned pillar from floor to ceiling
// (solid outside), pairwise disjoint. The free space is then (plane minus rectangles) × [floor,
// ceiling], so the taut string is the 2D homotopic shortest path of the projected flight, lifted
// with z linear in its arc length: L = sqrt(L_xy² + Δz²). In 2D, a convex obstacle can meet the
// triangle (p_{i−1}, p_i, p_{i+1}) of a free path only through the chord or at p_i, so the
// shortest path from p_{i−1} to p_{i+1} homotopic to the path through p_i is the convex-hull
// chain of the obstacle corners inside that triangle (and p_i if it is a corner); replacing every
// vertex by its chain until nothing changes gives the taut string, bending only at corners.
struct Taut2D {
  std::vector<Eigen::Vector2d> path;  // home … drone, projected
  double length_xy = 0.0;
  double length = 0.0;  // 3D
  int bends = 0;        // interior vertices (contacts besides home)
  bool ok = false;      // the world is a pillar hall and the iteration finished
};
Taut2D taut_pillars(const BoxWorld& world, const std::vector<Vec3>& flown);

}  // namespace tape::test
