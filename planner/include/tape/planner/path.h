// Paths and the two deterministic shortcuts of the local planner (paper §IV-D, Alg. 3).
//
// A Path is a bounded point sequence (buffer.h) whose capacity the caller chose; every function
// here writes into caller-provided paths and never allocates. `xi_e` is the flight space Ξ^E
// (free space eroded by the robot radius): segment_free(a, b) means the drone may fly a→b.
//
//  - rope_shortcut(): the rope shortcut of RRT-Rope (Petit & Lussier Desbiens, SMC 2021; OMPL ≥ 1.7
//    PathSimplifier::ropeShortcutPath(path, delta = 1.0, tol = 0.1)): densify the path to points
//    at most `delta` apart, then from each point i try the points j from the far end backwards;
//    the first collision-free chord i→j replaces the stretch between them. Repeated (densify,
//    shortcut) until a pass shortens the path by less than `tolerance` (at least two passes).
//    Beyond the published description, odd passes run from the goal backwards: one-way greedy
//    passes stall on paths whose vertices are visibility-tight from that end. It may change the
//    homotopy class (a chord can pass on the other side of an obstacle): that is its job.
//  - tether_shortcut(): the tether model (tether.h) flown along the path as if it were a past
//    trajectory, with collision tests in Ξ^E, so the result (start, the contacts it generates, the
//    end) is the shortest path homotopic to the input: it stays in the local minimum where the
//    tether would sit.
#pragma once

#include <cstdint>
#include <span>

#include "tape/planner/buffer.h"
#include "tape/planner/collision.h"
#include "tape/planner/geometry.h"

namespace tape::planner {

class TetherModel;

// Sum of segment lengths. O(n).
double path_length(std::span<const Vec3> p);
// Every segment segment_free. O(n) queries.
bool path_free(const CollisionSpace& space, std::span<const Vec3> p);
// Copies `in` into `out` with intermediate points so that consecutive points are at most `delta`
// apart. If that needs more than out.capacity() points, the spacing grows to fit (the spacing
// used is returned; 0 if `in` is empty or out cannot hold its two ends). in and out must not
// alias. O(n_out).
double densify(std::span<const Vec3> in, double delta, Path& out);

struct RopeConfig {
  double delta = 1.0;      // densification spacing, metres
  double tolerance = 0.1;  // a pass that shortens by less than this ends the loop, metres
  std::uint32_t max_passes = 8;
  std::uint32_t max_checks = 20000;  // chord checks over all passes (the work bound)
};

struct RopeStats {
  std::uint32_t passes = 0;
  std::uint32_t checks = 0;  // segment_free calls
  double length_in = 0.0;
  double length_out = 0.0;
  double delta_used = 0.0;   // > delta when the scratch capacity forced a wider spacing
  bool check_limit = false;  // max_checks reached: the rest of that pass kept as it was
  bool ok = false;           // false: `in` had fewer than 2 points or did not fit `out`
};

// The rope shortcut of `in` (a collision-free path) into `out`; `scratch` holds the densified
// path and bounds its resolution (capacity ≥ out's is sensible). in, out, scratch must be three
// distinct buffers. The output is collision-free if the input is: every new segment was checked.
// Time: at most max_checks segment_free calls plus O(max_passes · scratch.capacity()).
RopeStats rope_shortcut(const CollisionSpace& xi_e, std::span<const Vec3> in, Path& out,
                        Path& scratch, const RopeConfig& config = {});

struct TetherShortcutStats {
  bool ok = false;        // out holds the shortcut; false: out holds `in` unchanged
  bool degraded = false;  // the scratch model reached a capacity (result not used)
  bool verified = false;  // every output segment passed segment_free
  std::uint32_t contacts = 0;
  double length_in = 0.0;
  double length_out = 0.0;
};

// The taut path homotopic to `in` in Ξ^E: `scratch` (a TetherModel with the desired limits and
// config, its state is overwritten) is reset at in[0] and flown along in[1..]; out receives the
// start, the contacts and the end. Every output segment is checked with segment_free; if one
// fails, or a capacity was reached, out receives `in` unchanged and ok is false (counted by the
// caller). in and out must not alias.
// Time: one TetherModel::update per input point, plus one segment_free per output segment.
TetherShortcutStats tether_shortcut(const CollisionSpace& xi_e, std::span<const Vec3> in,
                                    TetherModel& scratch, Path& out);

}  // namespace tape::planner
