// The simulator's ground truth: a dense solid/free voxel grid on a planner::GridGeometry, with the
// quantities the missions are judged by (paper §II-B, Fig. 3):
//
//   free space   the free region 6-connected to home (flood fill; a DDA ray or a tether can only
//                pass between face neighbours); every other voxel is solid, and so is the grid's
//                outer layer (an artificial closure), so a ray always ends inside the grid;
//   Ξ            the collision-free configurations: free voxels whose robot-radius ball (the same
//                ball of voxel offsets as the planner's Ξ^E) holds only free voxels, restricted to
//                the component 6-connected to home;
//   V            the exploration volume handed to the planner's MapLimits: it contains every free
//                voxel in front of the entrance cut, plus one voxel of wall;
//   entrance     (optional) a point on the entrance slice and the direction into the cavity, for
//                the planner's entrance frustum (EntranceFrustum::from_map); the tunnel behind it
//                is not to be explored;
//   L_MAX        the largest geodesic distance from home over Ξ (Fig. 3's dotted line);
//   observable   the free voxels of V, in front of the entrance, that the sensor can see from some
//                configuration of Ξ within its range; the rest is the residual volume V_res.
//
// Worlds come from make_world(): one of the four built-in procedural worlds (world_builtin.cpp,
// modelled on the paper's Fig. 2), an OctoMap file (.bt/.ot) or a triangle mesh (STL/OBJ/PLY, via
// assimp), or from a WorldBuilder (tests). Every failure is one line in *error naming the file or
// the field; nothing throws out of this API.
//
// Memory: 1 byte per grid voxel, plus the observable index list (4 bytes per observable voxel)
// and the geodesic path. Building is O(voxels) (see WorldTimings for the measured phases).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sim/big_buffer.h"
#include "sim/noise.h"
#include "tape/planner/collision.h"
#include "tape/planner/geometry.h"
#include "tape/planner/map.h"

namespace tape::hil {

using planner::Aabb;
using planner::Vec3;

struct Entrance {
  bool enabled = false;
  Vec3 center = Vec3::Zero();    // a point on the entrance slice
  Vec3 forward = Vec3::UnitX();  // unit, from the entrance into the cavity
  // Behind the entrance plane (the tunnel side): not part of the volume to explore.
  bool behind(const Vec3& p) const { return enabled && (p - center).dot(forward) < 0.0; }
};

struct WorldOptions {
  // Voxel edge, metres; 0: the world's own (default_resolution(): a built-in world's native
  // voxel, an OctoMap file's tree, 0.25 m for a mesh), as `tape sim` and `tape world info` ask by
  // default. Negative for an OctoMap file: the tree's own as well.
  double resolution = 0.25;
  std::uint64_t seed = 1;        // built-in worlds: varies the details, not the character
  std::optional<Vec3> home;      // required for file worlds; overrides a built-in world's home
  std::optional<Entrance> entrance;  // file worlds; a built-in world has its own
  double robot_radius = 0.5;     // metres, the Ξ erosion (as the planner's MapLimits::robot_radius)
  double sensor_range = 20.0;    // metres, d_max for the observable volume
  double margin = 1.0;           // file worlds: metres of free space around the geometry's box
  std::size_t max_voxels = 200'000'000;  // refuse grids larger than this
};

// Seconds spent in each phase of the build.
struct WorldTimings {
  double generate = 0, connect = 0, erode = 0, l_max = 0, observable = 0, total = 0;
};

struct LMaxInfo {
  double l_max = 0;          // metres: max over the candidates of min(grid, refined)
  double grid_max = 0;       // the 26-connected Dijkstra's largest distance (1, √2, √3 weights)
  double cell = 0;           // Dijkstra cell edge (the world resolution, or twice it)
  std::size_t cells = 0;     // cells settled by the Dijkstra
  int candidates = 0;        // far points refined by shortcutting their paths in Ξ
  Vec3 farthest = Vec3::Zero();
  std::vector<Vec3> path;    // home → farthest, shortcut in Ξ (its length is l_max)
};

class World {
 public:
  // Bits of cell(i).
  static constexpr std::uint8_t kSolid = 1;       // truth: rock/structure (or disconnected)
  static constexpr std::uint8_t kXi = 2;          // in Ξ (home's component)
  static constexpr std::uint8_t kObservable = 4;  // observable free voxel of V
  static constexpr std::uint8_t kSurface = 8;     // solid with a free face neighbour (the walls)

  World(const World&) = delete;
  World& operator=(const World&) = delete;
  ~World();

  const std::string& name() const { return name_; }
  std::uint64_t seed() const { return seed_; }
  const planner::GridGeometry& grid() const { return grid_; }
  const std::uint8_t* cells() const { return cells_.data(); }
  std::uint8_t cell(std::uint32_t i) const { return cells_[i]; }
  // Outside the grid is solid.
  bool solid(int x, int y, int z) const {
    return !grid_.in_bounds(x, y, z) || (cells_[grid_.index(x, y, z)] & kSolid) != 0;
  }
  bool solid_at(const Vec3& p) const;
  bool in_xi_at(const Vec3& p) const;

  const Vec3& home() const { return home_; }
  const Aabb& volume() const { return volume_; }
  const Entrance& entrance() const { return entrance_; }
  double robot_radius() const { return robot_radius_; }
  double sensor_range() const { return sensor_range_; }
  // Limits for a planner map of V at this (or another, e.g. 2×) resolution.
  planner::MapLimits map_limits(double map_resolution = 0) const;

  // Collision views of the truth: truth() blocks solid voxels (what a tether rests against),
  // xi() blocks everything outside Ξ (where the drone may be). Exact voxel DDA, as the planner's.
  const planner::CollisionSpace& truth() const;
  const planner::CollisionSpace& xi() const;

  double l_max() const { return l_max_.l_max; }
  const LMaxInfo& l_max_info() const { return l_max_; }

  std::size_t free_voxels() const { return free_voxels_; }
  std::size_t xi_voxels() const { return xi_voxels_; }
  // Observable free voxels of V (grid indices, ascending).
  const std::vector<std::uint32_t>& observable() const { return observable_; }
  // Free voxels of V in front of the entrance that are not observable (V_res), in voxels.
  std::size_t residual_voxels() const { return residual_voxels_; }

  // FNV-1a over the grid placement and the solid bits: equal seeds give equal hashes.
  std::uint64_t hash() const;
  const WorldTimings& timings() const { return timings_; }
  // Human-readable notes from the build (e.g. "home is 0.3 m from Ξ").
  const std::vector<std::string>& notes() const { return notes_; }
  // Named points of a built-in world ("pocket": the centre of a chamber behind a narrow passage).
  const std::vector<std::pair<std::string, Vec3>>& landmarks() const { return landmarks_; }

  // The whole world as bytes, and back (world_cache.cpp): read() of write()'s bytes is the same
  // world to the bit, every field (the collision views are rebuilt). False / null with one line in
  // *error on a stream error, or bytes this build did not write: cut short, sizes out of range,
  // observable indices outside the grid, or solid bits that do not give the hash written with
  // them. Time and memory: O(voxels).
  bool write(std::ostream& out) const;
  static std::unique_ptr<World> read(std::istream& in, std::string* error);

 private:
  friend class WorldBuilder;
  World();  // out of line, as ~World: Views is complete only in world.cpp
  bool finish(const WorldOptions& o, const std::optional<Aabb>& design_volume, double cut_x,
              std::string* error);
  void flood_connected(std::uint32_t start);
  bool erode(std::string* error);
  void mark_surface();
  void compute_volume(const std::optional<Aabb>& design_volume, double cut_x);
  void compute_l_max();
  void compute_observable();
  void make_views();  // truth() and xi() over cells_
  static std::unique_ptr<World> read_checked(std::istream& in, std::string* error);  // read() but may throw bad_alloc

  std::string name_;
  std::uint64_t seed_ = 0;
  planner::GridGeometry grid_{};
  BigBuffer<std::uint8_t> cells_;
  Vec3 home_ = Vec3::Zero();
  Vec3 home_xi_ = Vec3::Zero();  // the Ξ voxel centre the geodesics start from
  Aabb volume_{};
  Entrance entrance_{};
  double robot_radius_ = 0.5;
  double sensor_range_ = 20.0;
  int ball_r_ = 0;  // voxels
  LMaxInfo l_max_{};
  std::size_t free_voxels_ = 0, xi_voxels_ = 0, residual_voxels_ = 0;
  std::vector<std::uint32_t> observable_;
  WorldTimings timings_{};
  std::vector<std::string> notes_;
  std::vector<std::pair<std::string, Vec3>> landmarks_;
  struct Views;
  std::unique_ptr<Views> views_;
};

// Builds a world from shapes on a grid that starts all solid: carve() makes a shape free,
// fill() makes it solid again, each with optional rough-rock displacement (seeded value noise of
// the given amplitude in metres). Later shapes win. The built-in worlds use it; so do tests.
struct Shape {
  enum class Kind { kBox, kCapsule, kEllipsoid };
  Kind kind = Kind::kBox;
  Vec3 center = Vec3::Zero();      // box, ellipsoid
  Vec3 axes[3] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};  // box/ellipsoid frame (orthonormal)
  Vec3 half = Vec3::Ones();        // box half extents / ellipsoid radii, metres
  double rounding = 0;             // box edge rounding radius
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();  // capsule segment
  double radius = 0;               // capsule radius
  double rough = 0;                // noise amplitude, metres
  double rough_scale = 2.5;        // noise lattice spacing, metres (a finer octave at /2.7)

  static Shape box(const Aabb& b, double rough = 0);
  static Shape obox(const Vec3& c, const Vec3 axes[3], const Vec3& half, double rounding, double rough);
  static Shape capsule(const Vec3& a, const Vec3& b, double r, double rough = 0);
  static Shape ellipsoid(const Vec3& c, const Vec3& radii, double rough = 0);
  // Signed distance (approximate for the ellipsoid), metres; negative inside.
  double sdf(const Vec3& p) const;
  Aabb bounds() const;  // without the noise
};

class WorldBuilder {
 public:
  // The grid covers `bounds` (its corner snapped down to a multiple of the resolution, as the
  // planner's grid and OctoMap's keys are). Check ok() before use: a grid above
  // options.max_voxels or a bad resolution is refused with the field named.
  WorldBuilder(const std::string& name, const Aabb& bounds, const WorldOptions& options);
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  const planner::GridGeometry& grid() const { return grid_; }

  void carve(const Shape& s) { apply(s, false); }
  void fill(const Shape& s) { apply(s, true); }
  void set_solid(std::uint32_t i, bool s) { cells_[i] = s ? World::kSolid : 0; }
  void add_landmark(const std::string& what, const Vec3& p) { landmarks_.emplace_back(what, p); }
  BigBuffer<std::uint8_t>& cells() { return cells_; }

  // Finishes the world: connects to home, erodes Ξ, fixes V (the given design volume grown to
  // hold every free voxel with x >= cut_x; without one, the box of all free voxels), L_MAX and
  // the observable set. Null with *error set if home is not free space of the grid, or has no Ξ
  // within 2 m.
  std::unique_ptr<World> build(const Vec3& home, const std::optional<Aabb>& design_volume,
                               const Entrance& entrance, double cut_x, std::string* error);

 private:
  void apply(const Shape& s, bool solid);

  std::string name_;
  WorldOptions opt_;
  planner::GridGeometry grid_{};
  BigBuffer<std::uint8_t> cells_;
  std::unique_ptr<ValueNoise> noise_;
  std::vector<std::pair<std::string, Vec3>> landmarks_;
  std::string error_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// Mesh worlds need the desk tools (assimp); OctoMap files and built-ins work everywhere.
bool mesh_worlds_available();

// The built-in worlds: stope-incline, stope-narrow, stope-large, hall-cluttered, room-small.
std::vector<std::string> builtin_world_names();
// The paper's four (Fig. 2: stope-incline, stope-narrow, stope-large, hall-cluttered), the
// default worlds of `tape study`; room-small is the HIL rig's world.
std::vector<std::string> paper_world_names();
// One line describing a built-in world.
std::string builtin_world_description(const std::string& name);
// A built-in world's native voxel edge (0.25 m; stope-large, 100 m across, 0.5 m); 0 if the name
// is not a built-in world's.
double builtin_world_resolution(const std::string& name);
// The voxel edge a world is built at when WorldOptions::resolution is 0: a built-in world's
// native one, 0.25 m for a mesh, and 0 for an OctoMap file (its tree's, known once it is read).
double default_resolution(const std::string& name_or_path);

// A built-in name, or a file: .bt/.ot (OctoMap), .stl/.obj/.ply (meshes; needs the desk tools).
std::unique_ptr<World> make_world(const std::string& name_or_path, const WorldOptions& options,
                                  std::string* error);
std::unique_ptr<World> make_builtin_world(const std::string& name, const WorldOptions& options,
                                          std::string* error);
std::unique_ptr<World> load_octomap_world(const std::string& path, const WorldOptions& options,
                                          std::string* error);
std::unique_ptr<World> load_mesh_world(const std::string& path, const WorldOptions& options,
                                       std::string* error);

// make_world() through a folder of built worlds, for `tape study`, whose seven planners fly each
// built-in world and seed: the first mission builds it and leaves it in `dir` (written to a
// temporary name, then renamed), the others read it back (World::read: the same world to the
// bit). The file's name holds every WorldOptions field, so other options build another world.
// File worlds, an empty `dir`, and a file that cannot be read or written fall back to building
// (the folder is only ever a saving). The folder must be the study's own: a world left by another
// build of tape would be taken as it is.
std::unique_ptr<World> make_world_cached(const std::string& name_or_path, const WorldOptions& options,
                                         const std::string& dir, std::string* error);

// Share of the world's observable free voxels that the planner map knows (free or occupied).
// Same resolution and aligned origin: voxel by voxel; otherwise each observable voxel's centre is
// looked up in the map. Time: O(observable voxels).
double explored_fraction(const World& world, const planner::PlannerMap& map);

}  // namespace tape::hil
