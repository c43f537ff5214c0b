// The slow, high-fidelity reference for the tether model: the taut string homotopic to a flown
// polyline, by shortening the polyline itself (tests only; heap and time are no concern here).
//
// Starting from the flown polyline (home, waypoints…), it alternates
//  - vertex removal: drop p_i when the triangle (p_{i−1}, p_i, p_{i+1}) is free — the string can
//    sweep across it, so the shortening keeps the homotopy class;
//  - sliding: move p_i along the world axes, the boxes' own axes and towards its chord, to the
//    one-dimensional length optimum, as far as both swept triangles stay free (this is what lets
//    a vertex settle at the right point of a 3D edge: removal alone cannot slide along an edge);
//  - corner refinement: insert points at distance h from every bend, h halving from h0 to h_min,
//    so bends can be cut at ever finer scales and vertices converge onto edges and corners;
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
  double tol = 1e-6;     // tolerance around vertices and along segments, metres
  double h0 = 1.0;       // first corner-refinement scale, metres
  double h_min = 0.005;  // last one
  int max_rounds = 300;  // per scale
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
