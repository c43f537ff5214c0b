// The 3D taut-tether model (paper Alg. 1, with the swept-triangle check of DESIGN.md §6), in two
// methods (TetherConfig::method) behind one interface.
//
// kStringPull (the default, what flies). The stack holds the string's vertices: home, then points
// the string passed through, then the drone. Each sub-step of a move pushes the drone's previous
// position (a free point the string really went through: Alg. 1's "new contact on a blocked
// segment", placed where the string was rather than where a ray hit rock), then multi-relaxation
// pops vertices from the drone back while the triangle (CP(i−1), CP(i), CP(i+1)) is free (the area
// the string sweeps when it straightens), and the vertex next to the drone, plus one more by round
// robin, slides towards its neighbours' chord and along its two segments as far as both swept
// triangles stay free (bisection to pull_precision, at most pull_bisections halvings; the smallest
// move is checked first, so a vertex resting on its corner costs one check; a vertex whose whole
// slide moved nothing rests, not slid again until it, a neighbour or the space's revision()
// changes). A fold that holds nothing comes off (geometry.h: fold_probe), and so does a fold
// spread over a run of up to kFoldRunMax vertices when its loop bounds a free disk (geometry.h:
// fold_run_holds_nothing). After each slide a vertex left on a voxel face's plane steps
// pull_push_off voxels off it (rounding would decide its rays along that face: the simulator's
// true tether does the same). Every change sweeps only free area, so the homotopy of the flown
// path is kept; vertices stay in free space, so the string always comes off a corner it no
// longer bends on. Intermediate relaxation is what the slides do continuously. Work: at most
// pull_checks_per_step triangle checks per sub-step (what is left waits: counted in
// stats().pull_budget_hits); settle() runs whole passes. Measured: never shorter than the taut
// string; on exact box pillars a few per cent long (vertices resting in pairs on the faces next
// to a corner: mean 2.5 %, tests/planner/test_tether_reference.cpp); on the voxel maps of the
// missions it tracks the simulator's independent truth, where kContacts kept stuck contacts
// (flown on the truth's own voxels: 90 m at the end of a mission whose taut string was 0.45 m).
//
// kContacts (Alg. 1's contacts on the obstacles, for comparison and its own tests). The tether
// runs from home through a stack of contact points to the drone: CP(1) = home, CP(n)
// the contact nearest the drone, each with its cumulative length along the tether
// ("CP(n).cost()"), and L = CP(n).cost() + |CP(n) − drone|. Every new waypoint is reached in
// sub-steps no longer than step_fraction × resolution; each sub-step
//
//  1. sweeps the last segment: the triangle (CP(n), previous drone, new drone) is the area the
//     string crosses. Where it is not free, a bisection on the sweep parameter finds where the
//     string first touches, and a contact is pushed there, at the wrapped edge or corner (the
//     drone-side end of where the nearly-touching segment is blocked), and the sweep goes on from
//     it. A chord-only check (Alg. 1 line 13) lets the string jump across a bar lying in the swept
//     area and change homotopy. A last segment that already clips next to its contact (the contact
//     had slid off its corner while the drone was on the other side) is re-wrapped the same way;
//  2. multi-relaxation (lines 4–11): pops CP(n) while the triangle (CP(n−1), CP(n), drone) is
//     free — the string slides off that contact;
//  3. intermediate relaxation (lines 15–18): when CP(n) cannot be popped but the string can start
//     to slip towards the drone (the triangle (CP(n−1), CP(n), RC(1)) with RC(1) one ray step
//     from CP(n) towards the drone is free), CP(n) is popped and the drone is flown virtually
//     along the ray CP(n) → drone, which re-wraps the obstacle where the string now rests. It
//     recurses (the virtual flight may relax again) to max_relax_depth; the result is kept only
//     if it is shorter;
//  4. sliding (beyond Alg. 1, on by default): a frictionless string slides along the edges it
//     wraps, while Alg. 1's contacts stay where they were first touched (a 3D contact then sits at
//     the wrong height of a pillar's edge: metres of error over a flight, see the report in
//     tests/planner/test_tether_reference.cpp). slide_passes Gauss–Seidel passes from the drone
//     back move each contact to the length-minimising point along the world axes (the edges of
//     voxels and of axis-aligned boxes) and towards its chord, as far as the swept triangles of
//     both adjacent segments stay free; where a slid segment meets an edge a contact is inserted
//     there (as the sweep does for the drone's segment); a contact the string no longer bends on
//     is dropped, and two contacts closer than the apex tolerance are merged.
// Every change of the string sweeps only areas that were tested free, so the modelled tether
// stays homotopic to the flown trajectory, up to the tolerances left around contacts (sweep.h): a
// ball of apex_fraction × resolution around a pivot and a band of band_fraction × resolution
// along a moved side. Contacts keep a standoff of standoff_fraction × resolution from the faces
// (axis probes), so that strings lying along a face are strictly outside it.
//
// Bounded work: an update runs at most max_steps_per_update sub-steps (longer moves take longer
// sub-steps, counted in stats().step_limit_hits); a sub-step at most max_wraps_per_step wraps of
// at most max_bisections triangle pairs each, at most n pops, one intermediate relaxation per
// recursion level, and slide_passes passes over at most max_slide_contacts contacts of 4
// directions × (2 + max_bisections) moves each (a move is 5 queries; directions with nothing to
// gain cost no query). A sub-step therefore costs O(max_wraps·max_bisections + slide_passes ·
// max_slide_contacts · max_bisections) collision queries at worst, typically a few per contact.
//
// Capacity: the stack holds limits.max_contacts contacts. When it is full, a new contact replaces
// CP(n) and the replaced contact's share of the length is folded into the new one
// (Contact::absorbed), so L stays right while the geometry of the dropped point is forgotten; a
// folded length is never dropped later (it moves to a neighbour when its contact goes), so L is
// conservative from then on. Insertions by slides are refused when full. Counted in
// stats().contact_overflows and flagged by degraded().
//
// Limits of the model (measured in tests/planner/test_tether_reference.cpp): where the truth is
// unique (pillars floor to ceiling) it is never shorter than the taut string and within 1 cm in
// 289/300 flights of 100 m, but a few flights end metres too long (a contact slid along a face
// away from its corner and stays there); slides follow axis-aligned edges only, so around rotated
// boxes contacts converge only through the moves towards the chord; the tether does not collide
// with itself (paper §VI); an obstacle that appears across the modelled tether (a map update) is
// not repaired: a blocked last segment is wrapped where it leaves the obstacle on the drone's side
// (counted in stats().rewraps), older segments stay as they are.
//
// Memory: (1 + max_relax_depth) × max_contacts × sizeof(Contact) bytes from the memory plan (the
// stack and one snapshot per relaxation level: 9 kB with the defaults), no allocation after init.
// Not thread-safe; one model per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "tape/planner/collision.h"
#include "tape/planner/geometry.h"
#include "tape/rt/memory_plan.h"

namespace tape::planner {

struct Contact {
  Vec3 p = Vec3::Zero();
  double cost = 0.0;       // tether length from home to p ("CP(n).cost()")
  double absorbed = 0.0;   // length of contacts folded into this one when the stack was full
  std::uint8_t stuck = 0;  // slide directions blocked at once by its own obstacle (until it moves)
  bool rest = false;       // kStringPull: a whole slide found nothing to do, and neither this vertex,
                           // its neighbours nor the space (revision()) has changed since
};

struct TetherLimits {
  std::uint32_t max_contacts = 64;    // including home
  std::uint32_t max_relax_depth = 2;  // intermediate-relaxation recursion (0 disables it)
};

// How the string is kept taut (see the file comment).
enum class TetherMethod : std::uint8_t {
  kStringPull,  // vertices from the flown waypoints, pulled taut through free space (default)
  kContacts,    // Alg. 1's contacts placed on the obstacles by bisection, with slides
};

struct TetherConfig {
  TetherMethod method = TetherMethod::kStringPull;
  // kStringPull: triangle checks per sub-step (what is left waits for the next sub-step or
  // settle()), the precision of a slide move (× resolution) and the most bisection steps for it
  // (1/2^n of the move), and whether a fold that holds nothing (geometry.h: fold_probe) comes off.
  std::uint32_t pull_checks_per_step = 96;
  double pull_precision = 1.0 / 32.0;
  std::uint32_t pull_bisections = 8;
  bool pull_release_folds = true;
  // kStringPull: after each slide, a vertex left on a face's plane steps this far (× resolution)
  // off it, where rounding would decide its triangles' rays along that face (0: off; the true
  // tether's kPushOff).
  double pull_push_off = 0.004;
  // The rest configures kContacts (step_fraction, max_steps_per_update and slide both).
  // false: Alg. 1 as printed (a contact only where the chord CP(n)→WP is blocked). For comparison
  // only: it lets the tether jump across obstacles.
  bool swept_check = true;
  bool intermediate_relaxation = true;
  bool slide = true;
  bool slide_wraps = true;     // a slide whose swept triangle meets an edge inserts a contact
  double step_fraction = 0.5;  // sub-step length, × resolution
  std::uint32_t max_steps_per_update = 512;
  // Tolerances (sweep.h), × resolution. The ball left out around a pivot contact must exceed how
  // far a fan from a contact placed at the bisection precision can clip its own obstacle; the band
  // left out along a moved side must be much smaller than that ball, or a slide may cut a corner by
  // the band and the next sweep from the contact hits the face beyond the ball (micro-contacts).
  // A map whose triangle test is conservative by a margin needs apex_fraction above that margin.
  double apex_fraction = 1e-4;
  double band_fraction = 1e-6;
  // A contact is kept this far from the faces along the axes once placed or moved, so that a
  // string lying along a face (contacts on two of its edges) is strictly outside it: contacts
  // placed at the bisection precision sit on either side of the face plane, and a slide would
  // then be blocked by that noise. Must exceed the placement precision and stay well below
  // apex_fraction.
  double standoff_fraction = 1e-5;
  double bisection_precision = 1e-9;  // sweep bisection stops at this drone-end gap, × resolution
  std::uint32_t max_bisections = 48;
  std::uint32_t max_wraps_per_step = 8;
  double ray_step_fraction = 1.0;     // RC(1) distance for intermediate relaxation, × resolution
  std::uint32_t ray_points = 4;       // virtual waypoints along the ray (each a full sweep)
  double slide_gain_fraction = 1e-7;  // a slide must shorten the tether by this, × resolution
  std::uint32_t max_slide_contacts = 64;  // contacts (from the drone backwards) slid per pass
  std::uint32_t slide_passes = 2;         // Gauss–Seidel passes per sub-step (stops when idle)
  // Slides drop a contact where the string folds back on itself (turns by more than 150°) with
  // nothing inside the fold (geometry.h: fold_probe). Off by default: on the voxel stopes it
  // released real wraps as often as it freed stuck folds (measured, see planner/README.md).
  bool release_folds = false;
};

// What one update() did.
struct TetherUpdate {
  double length = 0.0;       // L after the update
  double max_length = 0.0;   // running maximum since reset()
  double peak_length = 0.0;  // maximum of L over this update's sub-steps
  std::uint32_t contacts = 1;
  std::uint32_t steps = 0;
  std::uint32_t pushed = 0;
  std::uint32_t popped = 0;
  std::uint32_t slid = 0;
};

// Counters since reset() (copied by copy_state_from()).
struct TetherStats {
  std::uint64_t updates = 0;
  std::uint64_t steps = 0;
  std::uint64_t wraps = 0;               // contacts pushed by the sweep
  std::uint64_t relaxations = 0;         // contacts popped by multi-relaxation
  std::uint64_t intermediate_tries = 0;  // Alg. 1 line 17 fired
  std::uint64_t intermediate_kept = 0;   // ... and made the tether shorter
  std::uint64_t slides = 0;
  std::uint64_t removals = 0;           // interior contacts dropped after a slide
  std::uint64_t folds_released = 0;     // … of which folds that held nothing (geometry.h)
  std::uint64_t contact_overflows = 0;  // stack full: new contact replaced CP(n)
  std::uint64_t wrap_limit_hits = 0;    // sub-step ended with wraps left to do
  std::uint64_t step_limit_hits = 0;    // update needed more than max_steps_per_update
  std::uint64_t rewraps = 0;            // the last segment already clipped next to its contact
                                        // (it had slid off its corner): wrapped there
  std::uint64_t invalid_sweeps = 0;     // nothing sensible to wrap (a waypoint path or the
                                        // tether itself inside an obstacle: map changed under it)
  std::uint64_t queries = 0;            // collision queries issued
  std::uint64_t pushes = 0;             // kStringPull: vertices stepped off a face's plane
  std::uint64_t pull_budget_hits = 0;   // kStringPull: a sub-step used its whole check budget
                                        // (the rest of the work waits for the next sub-steps)
};

// The tether along a planned path, from the model's current state (predict()).
struct TetherPrediction {
  double max_length = 0.0;         // max L from the current position to the end of the path
  double end_length = 0.0;         // L at the end
  std::uint32_t end_contacts = 1;  // CP count at the end (home included)
  bool degraded = false;           // a capacity was reached on the way
  bool ok = false;                 // false if the scratch model could not hold the state
};

class TetherModel {
 public:
  // Declares the model's memory ("tether.contacts", "tether.snapshots"). O(1).
  static void plan(rt::MemoryPlan& plan, const TetherLimits& limits);
  // Carves the declared memory; false if the carver fails. The model starts reset at the origin.
  bool init(rt::Carver& carver, const TetherLimits& limits, const TetherConfig& config = {});
  // Binds memory handed in directly: contacts must hold max_contacts and snapshots
  // max_relax_depth × max_contacts Contacts. For tests and scratch copies. O(1).
  void init(Contact* contacts, Contact* snapshots, const TetherLimits& limits,
            const TetherConfig& config = {});
  bool initialised() const { return contacts_ != nullptr; }

  // One contact (home), drone at home, L = max L = 0, counters cleared. O(1).
  void reset(const Vec3& home);
  // The drone moved (in a straight line) from drone() to wp. `obstacles` is the space the tether
  // can touch (occupied voxels; for TetherShortcut, the flight space Ξ^E). Time: see above.
  TetherUpdate update(const CollisionSpace& obstacles, const Vec3& wp);

  double length() const;
  double max_length() const { return max_length_; }
  // Home first, CP(n) last.
  std::span<const Contact> contacts() const { return {contacts_, size_}; }
  std::size_t contact_count() const { return size_; }
  const Vec3& home() const { return contacts_[0].p; }
  const Vec3& drone() const { return drone_; }
  bool degraded() const { return stats_.contact_overflows > 0 || stats_.wrap_limit_hits > 0; }
  const TetherStats& stats() const { return stats_; }
  const TetherConfig& config() const { return config_; }
  void set_config(const TetherConfig& c) { config_ = c; }
  std::uint32_t capacity() const { return max_contacts_; }

  // Slides the contacts towards the corners they wrap (the sliding of update(), without a move)
  // for up to `passes` Gauss–Seidel passes, stopping early when nothing moves. For models flown
  // with slide off (predictions, the tether shortcut): sliding after every sub-step costs most
  // of an update, sliding once at the end gives the taut path for a fraction of it.
  // Time: passes × O(contacts · max_bisections) collision queries at worst.
  void settle(const CollisionSpace& obstacles, std::uint32_t passes);

  // Makes this model a copy of `other`'s state (contacts, drone, max L, counters); its own limits
  // and config stay. False, leaving this model reset at other's home, if other holds more contacts
  // than this model can. O(contacts).
  bool copy_state_from(const TetherModel& other);

  // The tether along a planned path T from the current state, without changing this model: the
  // state is copied into `scratch` (initialised by the caller with at least this capacity), which
  // is then flown along `path` (path[0] is the first waypoint after drone()). Returns max L along
  // T (including the current L), L and the CP count at the end of T. Time: O(contacts) plus one
  // update() per path point. Memory: none beyond scratch.
  TetherPrediction predict(const CollisionSpace& obstacles, std::span<const Vec3> path,
                           TetherModel& scratch) const;

 private:
  struct StepCounts {
    std::uint32_t pushed = 0, popped = 0, slid = 0;
  };
  struct Slide {
    bool moved = false, inserted_left = false, inserted_right = false;
  };
  static std::size_t snapshot_levels(const TetherLimits& l) {
    return static_cast<std::size_t>(l.max_relax_depth);
  }
  void step(const CollisionSpace& s, const Vec3& target, std::uint32_t depth, StepCounts& c);
  // kStringPull.
  const Vec3& vertex(std::size_t k) const { return k < size_ ? contacts_[k].p : drone_; }
  bool pull_tri(const CollisionSpace& s, const Vec3& a, const Vec3& b, const Vec3& c, int* budget);
  void pull_step(const CollisionSpace& s, const Vec3& target, StepCounts& c);
  void pull_drop(std::size_t i, StepCounts& c);  // erase vertex i, costs recomputed from there
  void pull_unrest(std::size_t i);                // vertex i or its place changed: i−1..i+1 retried
  void pull_check_space(const CollisionSpace& s);  // clears every rest flag if s is new or changed
  // Drops vertices from i back while their triangle is free; returns the one found blocked (0:
  // none, or out of budget).
  std::size_t pull_relax_back(const CollisionSpace& s, std::size_t i, int* budget, StepCounts& c);
  // A fold over a run of vertices round i whose loop bounds a free disk comes off whole
  // (geometry.h: find_fold_run). At most 20 runs, O(run) each; triangle checks only for runs
  // that fold, within the sub-step's budget.
  bool pull_release_span(const CollisionSpace& s, std::size_t i, int* budget, StepCounts& c);
  // Slides vertex i; true if it was dropped. drop_blocked: its drop triangle was just found
  // blocked (not checked again if the slide moves nothing).
  bool pull_slide(const CollisionSpace& s, std::size_t i, int* budget, StepCounts& c,
                  bool drop_blocked = false);
  void pull_settle(const CollisionSpace& s, std::uint32_t passes);
  void sweep_to(const CollisionSpace& s, const Vec3& target, StepCounts& c);
  void chord_to(const CollisionSpace& s, const Vec3& target, StepCounts& c);
  bool relax(const CollisionSpace& s, StepCounts& c);
  bool intermediate(const CollisionSpace& s, std::uint32_t depth, StepCounts& c);
  void slide_chain(const CollisionSpace& s, StepCounts& c);
  Slide slide_one(const CollisionSpace& s, std::size_t i);
  bool slide_pass(const CollisionSpace& s, StepCounts& c);
  bool move_free(const CollisionSpace& s, const Vec3& a, const Vec3& x, const Vec3& y,
                 const Vec3& b, double rb);
  bool segment_clear(const CollisionSpace& s, const Vec3& p, const Vec3& q, double rp, double rq);
  bool touch(const CollisionSpace& s, const Vec3& pivot, double rp, const Vec3& ylo,
             const Vec3& yhi, Vec3* q);
  bool insert_contact(std::size_t at, const Vec3& p);
  void stand_off(const CollisionSpace& s, std::size_t i, const Vec3& next);
  void push_contact(const Vec3& p);
  void pop_contact();
  void erase_contact(std::size_t i);
  void recompute_costs(std::size_t from);
  bool sweep(const CollisionSpace& s, const Vec3& pivot, const Vec3& p, const Vec3& q, double rp,
             double re);

  Contact* contacts_ = nullptr;
  Contact* snapshots_ = nullptr;
  std::uint32_t max_contacts_ = 0;
  std::uint32_t max_depth_ = 0;
  std::size_t size_ = 0;
  Vec3 drone_ = Vec3::Zero();
  double max_length_ = 0.0;
  TetherConfig config_{};
  TetherStats stats_{};
  // Per-update scale, from obstacles.resolution().
  double res_ = 1.0;
  double r_ = 0.0;     // apex ball
  double band_ = 0.0;  // band along moved sides
  double standoff_ = 0.0;
  std::size_t cursor_ = 1;        // kStringPull: the next interior vertex slid by round robin
  std::size_t dirty_from_ = 0;    // kStringPull: lowest vertex moved since costs were computed
  // kStringPull: the space the vertices' rest flags were found in (any other, or a new revision,
  // clears them).
  const CollisionSpace* rest_space_ = nullptr;
  std::uint64_t rest_revision_ = 0;
};

}  // namespace tape::planner
