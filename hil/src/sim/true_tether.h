// The true taut tether, for the metrics, tracked independently of the planner's tether model: the
// shortest path from home to the drone homotopic to the flown trajectory (the taut string), by
// incremental string pulling in the truth's free space.
//
// The tether is a polyline home = p[0], p[1], …, p[n] = drone. Each step appends the new drone
// position; then
//   1. multi-relaxation: from the drone backwards, vertex p[i] is removed while the triangle
//      (p[i-1], p[i], p[i+1]) is free: the string sweeps that triangle when it straightens, so the
//      homotopy class is kept;
//   2. sliding: the last interior vertex and one more (round robin over the others) slide, by
//      bounded bisection, towards the nearest point of their neighbours' chord and along each of
//      their two segments, as far as both triangles swept by the move (p[i-1], p[i], p') and
//      (p[i], p[i+1], p') stay free. Each move shortens the string and keeps its homotopy; repeated
//      over steps it pulls the vertices onto the obstacles' corners and edges, so the length
//      converges to the taut length within about a voxel (tests: analytic wraps around a box edge,
//      a pocket entered and left);
//   3. a vertex left on a face's plane, or a rounding error beside it, steps 1/250 voxel away,
//      checked as any move: otherwise rounding decides its triangles' rays along that face;
//   4. a vertex whose chord triangle became free is removed;
//   5. a fold over one vertex that holds nothing comes off (geometry.h: fold_probe), and so does
//      a fold over a run of up to planner::kFoldRunMax vertices whose loop bounds a free disk (geometry.h:
//      fold_run_holds_nothing): the string round a rock's edge that each vertex turns by less
//      than 150° and the run by more, with both legs back the same way;
//   6. a vertex, or a run of up to 3 within a metre, held only by the corner or knob it sits on
//      comes off (detour_release): if drawing the run to a point w 1, 2 or 4 voxels from its first
//      vertex along one of the 26 grid directions sweeps free area (the fan of triangles from w
//      over p[i-1], the run, p[j+1]) and leaves the chord triangle (p[i-1], w, p[j+1]) free, the
//      string straightens that way, homotopic all along. Steps 1–5 only move a vertex towards its
//      chord or along its legs: a vertex in a step of the rock whose chord direction points into
//      the rock stayed there (stope-large seed 3: 25 m more than the planner's model, which let go
//      of the same step), and so did a fold of three round a knob's tip (stope-incline seed 4).
//      Its own budget per step (detour_checks), one vertex at a time by a cursor through the
//      candidates; settle() tries every vertex.
// The interior vertices are the contact points. Work per step is bounded by max_checks triangle
// checks (each O(area / resolution²) with the truth's fan test); what is left over waits for the
// next step, or settle().
#pragma once

#include <cstdint>
#include <vector>

#include "tape/planner/collision.h"
#include "tape/planner/geometry.h"

namespace tape::hil {

using planner::Vec3;

struct TrueTetherConfig {
  int max_checks = 96;      // triangle checks per step
  int bisection_steps = 8;  // per slide direction (1/256 of the move's length)
  int detour_checks = 24;   // triangle checks per step for detour_release (0: off)
};

struct TrueTetherStats {
  std::uint64_t steps = 0;
  std::uint64_t checks = 0;        // triangle checks
  std::uint64_t removed = 0;       // vertices relaxed away
  std::uint64_t slides = 0;        // accepted vertex moves
  std::uint64_t pushes = 0;        // vertices stepped off a face (see slide())
  std::uint64_t span_folds = 0;    // folds over a run of vertices released (release_span())
  std::uint64_t detours = 0;       // vertices or folds released by a short move first (detour_release())
  std::uint64_t out_of_budget = 0; // steps that used their whole budget
};

class TrueTether {
 public:
  // `space` blocks what the tether cannot pass through (World::truth()); it must outlive this.
  TrueTether(const planner::CollisionSpace& space, const Vec3& home, const TrueTetherConfig& c = {});

  void reset(const Vec3& home);
  // A string already in place, home first and the drone last (tests and experiments: a state
  // read off a mission). Its vertices and segments are taken as free; nothing is checked.
  void assign(const std::vector<Vec3>& polyline);
  // The drone's new position (the straight move from the previous one is the flown trajectory).
  void step(const Vec3& drone);
  // Spends up to `checks` more triangle checks sliding and relaxing every vertex (e.g. once at the
  // end of a mission, for the final tether length).
  void settle(int checks);

  double length() const { return length_; }
  double max_length() const { return max_length_; }
  // home, contacts…, drone
  const std::vector<Vec3>& polyline() const { return p_; }
  std::vector<Vec3> contacts() const;
  std::size_t contact_count() const { return p_.size() > 2 ? p_.size() - 2 : 0; }
  const TrueTetherStats& stats() const { return stats_; }
  const TrueTetherConfig& config() const { return cfg_; }

 private:
  static constexpr double kPushOff = 0.004;  // voxels (1 mm at 0.25 m)
  bool release_span(std::size_t i, int* budget);  // geometry.h: find_fold_run
  bool tri(const Vec3& a, const Vec3& b, const Vec3& c, int* budget);
  void relax_back(std::size_t from, int* budget);
  bool slide(std::size_t i, int* budget);
  // Tries the candidate moves of the runs from vertex i, from candidate `*k` on while budget
  // lasts; true if a run came off. *k is where to go on next time (kDetours: all tried).
  bool detour_release(std::size_t i, int* k, int* budget);
  static constexpr int kDetours = 234;  // runs of 1–3 vertices × 1, 2, 4 voxels × 26 directions
  void update_length();

  const planner::CollisionSpace& space_;
  TrueTetherConfig cfg_;
  std::vector<Vec3> p_;
  std::size_t cursor_ = 1;
  std::size_t detour_i_ = 1;  // the vertex detour_release works on, and its next candidate
  int detour_k_ = 0;
  double length_ = 0, max_length_ = 0;
  TrueTetherStats stats_{};
};

}  // namespace tape::hil
