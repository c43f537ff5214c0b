// The four built-in procedural worlds, modelled on the paper's Fig. 2 and §V-A. Coordinates: x
// forward from the access tunnel into the cavity, z up, metres; the tunnel floor is z = 0 and home
// (the base station) sits in the tunnel at x = 0. The tunnel continues 6–8 m behind home inside V
// (the entrance slice is 2 m behind home: the frustum filter's job) and on out of V to the grid's
// closed end. Each world has rough rock (seeded value noise; the hall is smooth), and the features
// a tether wraps around: pillars, outgrowths, pockets behind passages at least ~2.4 m wide (the
// planner's Ξ^E at 0.25 m and a 0.5 m robot radius keeps ≥ 1.4 m of them), and cracks too narrow
// to enter (the residual volume). The seed moves pillars, pockets and the noise; the sizes and
// the character stay.
#include <cmath>
#include <cstdio>
#include <vector>

#include "sim/world.h"
#include "tape/rt/prng.h"

namespace tape::hil {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Layout {
  Aabb grid;
  Aabb volume;       // designed V (grown to hold the cavity)
  double cut_x = 0;  // V starts here: the tunnel behind it is outside V
  Vec3 home = Vec3::Zero();
  Entrance entrance;
};

Layout tunnel_layout(const Aabb& grid, const Aabb& volume, double tunnel_height) {
  Layout l;
  l.grid = grid;
  l.volume = volume;
  l.cut_x = volume.lo.x();
  l.home = Vec3(0, 0, 0.5 * tunnel_height);
  l.entrance.enabled = true;
  l.entrance.center = Vec3(-2, 0, 0.5 * tunnel_height);
  l.entrance.forward = Vec3::UnitX();
  return l;
}

Shape tunnel(double x0, double x1, double half_w, double h, double rough) {
  const Vec3 axes[3] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  Shape s = Shape::obox(Vec3(0.5 * (x0 + x1), 0, 0.5 * h), axes, Vec3(0.5 * (x1 - x0), half_w, 0.5 * h),
                        std::min(0.9, 0.45 * h), rough);
  s.rough_scale = 1.5;
  return s;
}

// Shapes carved again after every fill, so no pillar or outgrowth (placed later, at random) can
// plug a pocket's passage: pockets stay reachable for every seed.
thread_local std::vector<Shape> g_keep_open;

// A pocket: a chamber reached through a passage (a capsule from `from` to the chamber's centre).
void pocket(WorldBuilder& b, const Vec3& from, const Vec3& center, const Vec3& radii, double passage_r,
            double rough) {
  Shape room = Shape::ellipsoid(center, radii, rough);
  room.rough_scale = 2.0;
  const Shape passage = Shape::capsule(from, center, passage_r, 0.08);
  b.carve(room);
  b.carve(passage);
  g_keep_open.push_back(passage);
  g_keep_open.push_back(Shape::ellipsoid(center, radii - Vec3::Constant(0.5), 0.0));
  b.add_landmark("pocket", center);
}

// A crack: a slot 0.6–0.7 m wide, too narrow for the drone, going `depth` into the rock and then
// turning along `along` for `length`: its mouth is visible, its bent end is not (residual volume).
void crack(WorldBuilder& b, const Vec3& mouth, const Vec3& into, const Vec3& along, double depth,
           double length, double width) {
  const Vec3 n = into.normalized();
  const Vec3 t = (along - along.dot(n) * n).normalized();
  const Vec3 m = n.cross(t);
  const Vec3 axes[3] = {n, t, m};
  b.carve(Shape::obox(mouth + 0.5 * depth * n, axes, Vec3(0.5 * depth, 1.5, 0.5 * width), 0.05, 0.0));
  const Vec3 bend = mouth + (depth - 0.5 * width) * n;
  const Vec3 axes2[3] = {t, n, m};
  b.carve(Shape::obox(bend + (0.5 * length + 1.0) * t, axes2, Vec3(0.5 * length + 1.0, 0.5 * width, 0.5 * width), 0.05, 0.0));
}

std::unique_ptr<World> finish(WorldBuilder& b, const Layout& l, const WorldOptions& o, std::string* error) {
  for (const Shape& s : g_keep_open) b.carve(s);
  g_keep_open.clear();
  return b.build(o.home ? *o.home : l.home, l.volume, l.entrance, l.cut_x, error);
}

// Env. 1: an access tunnel opening onto a stope that extends up an inclined plane, with a rock
// pillar and a stump, an outgrowth from a side wall, two side pockets and an upper pocket behind
// narrow passages, and a crack.
std::unique_ptr<World> stope_incline(const WorldOptions& o, std::string* error) {
  rt::Rng rng(o.seed, 1);
  Layout l = tunnel_layout({Vec3(-14, -20, -4), Vec3(54, 20, 34)}, {Vec3(-8, -12, -1), Vec3(48, 12, 26)}, 4.0);
  WorldBuilder b("stope-incline", l.grid, o);
  if (!b.ok()) {
    *error = b.error();
    return nullptr;
  }
  b.carve(tunnel(-14, 15, 2.0, 4.0, 0.25));
  const double th = (28.0 + rng.uniform(-4, 4)) * kPi / 180.0;
  const Vec3 u(std::cos(th), 0, std::sin(th)), v = Vec3::UnitY(), w(-std::sin(th), 0, std::cos(th));
  const Vec3 s0(11, 0, -0.5);
  const double len = 36, half_v = 9, half_w = 3.6;
  const Vec3 c = s0 + 0.5 * len * u + half_w * w;
  const Vec3 axes[3] = {u, v, w};
  Shape slab = Shape::obox(c, axes, Vec3(0.5 * len, half_v, half_w), 3.0, 0.9);
  slab.rough_scale = 3.0;
  b.carve(slab);
  auto on_slab = [&](double su, double sv, double sw) { return c + su * u + sv * v + sw * w; };
  // Pockets: one off each side wall, one beyond the upper end.
  for (int side = -1; side <= 1; side += 2) {
    const double su = rng.uniform(-12, 10);
    const double depth = rng.uniform(4.0, 5.5);
    const Vec3 from = on_slab(su, side * (half_v - 3), 0);
    const Vec3 room = on_slab(su, side * (half_v + depth), rng.uniform(-0.5, 1.0));
    pocket(b, from, room, Vec3(rng.uniform(2.8, 3.6), 2.8, 2.4), 1.3, 0.35);
  }
  {
    const double room_v = rng.uniform(-4, 4);
    const double from_v = rng.uniform(-3, 3);
    pocket(b, on_slab(0.5 * len - 3, from_v, 0), on_slab(0.5 * len + 5, room_v, 0.5), Vec3(3.2, 3.5, 2.6), 1.3, 0.35);
  }
  // A crack into the lower side wall.
  {
    const int side = rng.uniform01() < 0.5 ? -1 : 1;
    crack(b, on_slab(rng.uniform(-14, -6), side * (half_v - 2.5), 0), side * v, u, 5.5, 3.0, 0.65);
  }
  // A rock pillar from floor to roof, anywhere across the slab (near a side wall it leaves the
  // drone no way round, so the tether none either), and a stump rising 35–55 % of the slab's thickness, at
  // least 7 m apart. Calibration: with three free-standing pillars the TSP baseline wrapped one in
  // every run (0 of 16 below L_MAX); with these, 13 of 32 (the paper: 53 % over its worlds).
  Vec3 placed[2];
  int np = 0;
  for (int tries = 0; np < 2 && tries < 200; ++tries) {
    const double su = rng.uniform(-11, 12), sv = np == 0 ? rng.uniform(-7.5, 7.5) : rng.uniform(-4.5, 4.5);
    const Vec3 p = on_slab(su, sv, 0);
    bool ok = true;
    for (int k = 0; k < np; ++k) ok = ok && (placed[k] - p).norm() > 7.0;
    if (!ok) continue;
    const bool stump = np == 1;  // the first placed is the pillar
    placed[np++] = p;
    const double r = rng.uniform(1.5, 2.1);
    const double top = stump ? -half_w + rng.uniform(0.35, 0.55) * 2 * half_w - r : 6.0;
    Shape pillar = Shape::capsule(p - 6 * w, p + top * w, r, 0.35);
    pillar.rough_scale = 1.5;
    b.fill(pillar);
  }
  // An outgrowth: a rock bulge from a side wall, 3–4 m into the stope.
  {
    const int side = rng.uniform01() < 0.5 ? -1 : 1;
    const double ry = rng.uniform(3.5, 4.3);
    const double su = rng.uniform(0, 10);
    Shape bulge = Shape::ellipsoid(on_slab(su, side * (half_v + 0.5), -0.5), Vec3(3.5, ry, 3.0), 0.5);
    b.fill(bulge);
  }
  return finish(b, l, o, error);
}

// Env. 2: a narrower, tall stope: 6.4 m wide, with a rock column standing up from the floor, an
// outgrowth that pinches it, a floor-level and a high pocket behind narrow passages, and a crack.
std::unique_ptr<World> stope_narrow(const WorldOptions& o, std::string* error) {
  rt::Rng rng(o.seed, 2);
  Layout l = tunnel_layout({Vec3(-14, -13, -3), Vec3(50, 13, 22)}, {Vec3(-8, -4, -1), Vec3(44, 4, 18)}, 3.5);
  WorldBuilder b("stope-narrow", l.grid, o);
  if (!b.ok()) {
    *error = b.error();
    return nullptr;
  }
  b.carve(tunnel(-14, 12.5, 1.75, 3.5, 0.2));
  const Vec3 axes[3] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  const double x0 = 11, x1 = 43, half_y = 3.2, z0 = -0.5, z1 = 16.0;
  Shape stope = Shape::obox(Vec3(0.5 * (x0 + x1), 0, 0.5 * (z0 + z1)), axes,
                            Vec3(0.5 * (x1 - x0), half_y, 0.5 * (z1 - z0)), 2.0, 0.6);
  stope.rough_scale = 2.5;
  b.carve(stope);
  // Pockets: a floor-level one on one side, a high one on the other.
  const int side = rng.uniform01() < 0.5 ? -1 : 1;
  {
    const double x = rng.uniform(16, 26);
    pocket(b, Vec3(x, side * 1.0, 2.2), Vec3(x + rng.uniform(-1, 1), side * 7.6, 2.4), Vec3(3.0, 2.8, 2.2), 1.2, 0.3);
  }
  {
    const double x = rng.uniform(28, 38);
    const double z = rng.uniform(10, 12.5);
    pocket(b, Vec3(x, -side * 1.0, z), Vec3(x + rng.uniform(-1, 1), -side * 7.6, z + 0.5), Vec3(3.0, 2.8, 2.4), 1.2, 0.3);
  }
  {
    const double z = rng.uniform(3, 6);
    const double x = rng.uniform(34, 40);
    crack(b, Vec3(x, side * (half_y - 1.5), z), side * Vec3::UnitY(), Vec3::UnitZ(), 4.5, 3.0, 0.6);
  }
  // A rock column from the floor to a third of the height, off the stope's axis (a ~2 m passage
  // beside it and open space above), and an outgrowth pinching the stope higher up. Calibration:
  // a column up to 8–10.5 m held the TSP baseline's tether in 13 of 16 runs; up to 5–7 m, in 8.
  {
    const double x = rng.uniform(20, 32);
    const double y = rng.uniform(-0.4, 0.4);
    Shape col = Shape::capsule(Vec3(x, y, -1), Vec3(x, y, rng.uniform(5, 7)), 0.9, 0.15);
    b.fill(col);
  }
  {
    const double z = rng.uniform(6, 9);
    const double x = rng.uniform(14, 40);
    Shape bulge = Shape::ellipsoid(Vec3(x, -side * (half_y + 1.2), z), Vec3(2.8, 2.7, 2.2), 0.3);
    b.fill(bulge);
  }
  return finish(b, l, o, error);
}

// Env. 3: a much larger stope (V is at least 104 × 62 × 42 m) with a muck pile, outgrowths and
// pockets in the walls (some behind necks, two cracks).
std::unique_ptr<World> stope_large(const WorldOptions& o, std::string* error) {
  rt::Rng rng(o.seed, 3);
  Layout l = tunnel_layout({Vec3(-12, -34, -2), Vec3(110, 34, 46)}, {Vec3(-6, -31, -1), Vec3(104, 31, 41)}, 5.0);
  WorldBuilder b("stope-large", l.grid, o);
  if (!b.ok()) {
    *error = b.error();
    return nullptr;
  }
  b.carve(tunnel(-12, 27, 2.5, 5.0, 0.3));
  const Vec3 axes[3] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  const Vec3 cc(62, 0, 19);
  const Vec3 half(40, 24.5, 17.5);
  Shape chamber = Shape::obox(cc, axes, half, 10.0, 1.5);
  chamber.rough_scale = 4.0;
  b.carve(chamber);
  Shape dome = Shape::ellipsoid(Vec3(62, 0, 29), Vec3(30, 19, 10.5), 1.2);
  dome.rough_scale = 4.0;
  b.carve(dome);
  // Pockets in the walls: two on each long side, one at the far end, one in the ceiling.
  struct P { Vec3 mouth, dir; };
  P ps[6];
  for (int k = 0; k < 4; ++k) {
    const int side = k % 2 ? 1 : -1;
    const double x = k < 2 ? rng.uniform(34, 58) : rng.uniform(64, 90);
    ps[k] = {Vec3(x, side * (half.y() - 4), rng.uniform(4, 16)), side * Vec3::UnitY()};
  }
  {
    const double z4 = rng.uniform(5, 14);
    const double y4 = rng.uniform(-12, 12);
    ps[4] = {Vec3(cc.x() + half.x() - 4, y4, z4), Vec3::UnitX()};
    const double y5 = rng.uniform(-10, 10);
    const double x5 = rng.uniform(45, 80);
    ps[5] = {Vec3(x5, y5, 36.5), Vec3::UnitZ()};
  }
  for (int k = 0; k < 6; ++k) {
    const double depth = k == 5 ? 3.5 : k == 4 ? rng.uniform(4.0, 5.0) : rng.uniform(6.0, 7.0);
    const Vec3 room = ps[k].mouth + depth * ps[k].dir;
    Vec3 radii;
    radii.z() = rng.uniform(2.5, 3.2);
    radii.y() = rng.uniform(3.0, 4.5);
    radii.x() = rng.uniform(3.0, 4.5);
    if (k == 5) radii.z() = 2.4;  // the ceiling pocket: about V's top
    if (k == 4) radii.x() = 3.0;  // the far-end pocket: about V's end
    if (k < 4) radii.y() = 2.6;   // the side pockets: about V's sides
    pocket(b, ps[k].mouth - 2.0 * ps[k].dir, room, radii, rng.uniform(1.25, 1.7), 0.4);
  }
  for (int side = -1; side <= 1; side += 2) {
    const double z = rng.uniform(4, 8);
    const double x = rng.uniform(30, 90);
    crack(b, Vec3(x, side * (half.y() - 3.5), z), side * Vec3::UnitY(), side < 0 ? Vec3::UnitX() : Vec3::UnitZ(), 6.0,
          4.0, 0.65);
  }
  // A muck pile near the entrance. No pillars: the paper's Env. 3 is "much larger, with some
  // pockets in the walls". Calibration: with four free-standing pillars (or even one) the TSP
  // baseline wound its tether round them in every run, to 1.6–5 L_MAX; without, 6 of 16 stay below.
  {
    const double y = rng.uniform(-10, 10);
    const double x = rng.uniform(34, 40);
    Shape pile = Shape::ellipsoid(Vec3(x, y, 1.0), Vec3(7, 9, 4.5), 0.8);
    pile.rough_scale = 3.0;
    b.fill(pile);
  }
  // Outgrowths from the walls.
  for (int k = 0; k < 3; ++k) {
    const int side = k % 2 ? 1 : -1;
    Vec3 radii;
    radii.z() = rng.uniform(4, 5);
    radii.y() = rng.uniform(5, 7);
    radii.x() = rng.uniform(4, 6);
    const double z = rng.uniform(8, 26);
    const double x = rng.uniform(30, 95);
    Shape bulge = Shape::ellipsoid(Vec3(x, side * (half.y() + 1), z), radii, 0.8);
    bulge.rough_scale = 3.0;
    b.fill(bulge);
  }
  return finish(b, l, o, error);
}

// Env. 4: a cluttered indoor hall (40 × 24 × 10 m, smooth walls) reached by a corridor: rows of
// racks with gaps, columns, pipes across the hall below the ceiling (too low to fly over the
// racks' tops between), vertical pipes, and a side room behind a 2.4 m door.
std::unique_ptr<World> hall_cluttered(const WorldOptions& o, std::string* error) {
  rt::Rng rng(o.seed, 4);
  Layout l = tunnel_layout({Vec3(-14, -14, -2), Vec3(52, 22, 12)}, {Vec3(-8, -13, -1), Vec3(50, 21, 11)}, 3.2);
  WorldBuilder b("hall-cluttered", l.grid, o);
  if (!b.ok()) {
    *error = b.error();
    return nullptr;
  }
  const double hx0 = 9, hx1 = 49, hy = 12, hz = 10;
  b.carve(Shape::box({Vec3(-14, -1.6, 0), Vec3(10, 1.6, 3.2)}));
  b.carve(Shape::box({Vec3(hx0, -hy, 0), Vec3(hx1, hy, hz)}));
  // The side room behind its door.
  {
    const double dx = rng.uniform(20, 38);
    b.carve(Shape::box({Vec3(dx, hy - 0.5, 0), Vec3(dx + 2.4, hy + 1.0, 2.6)}));
    b.carve(Shape::box({Vec3(dx - 2.5, hy + 1.0, 0), Vec3(dx + 4.5, hy + 7.5, 3.2)}));
    // A shelf inside it.
    b.fill(Shape::box({Vec3(dx - 1.5, hy + 5.5, 0), Vec3(dx + 2.5, hy + 6.5, 2.0)}));
    b.add_landmark("pocket", Vec3(dx + 1.0, hy + 3.5, 1.6));
  }
  // Racks: three rows of blocks with gaps.
  const double rows[3] = {-8.0, 0.0, 8.0};
  for (double ry : rows) {
    double x = hx0 + rng.uniform(5, 8);
    while (x < hx1 - 6) {
      const double len = rng.uniform(5, 9);
      const double x_end = std::min(x + len, hx1 - 4);
      const double h = rng.uniform(3.8, 5.2);
      b.fill(Shape::box({Vec3(x, ry - 0.6, 0), Vec3(x_end, ry + 0.6, h)}));
      x = x_end + rng.uniform(2.6, 3.4);
    }
  }
  // Columns between the rows.
  for (int k = 0; k < 4; ++k) {
    const double x = hx0 + 6 + 9 * k + rng.uniform(-1, 1);
    for (double y : {-4.0, 4.0}) {
      const double yy = y + rng.uniform(-0.4, 0.4);
      b.fill(Shape::box({Vec3(x - 0.35, yy - 0.35, 0), Vec3(x + 0.35, yy + 0.35, hz)}));
    }
  }
  // Pipes across the hall (along y) and along it, below the ceiling; vertical pipes.
  for (int k = 0; k < 3; ++k) {
    const double x = hx0 + 7 + 12 * k + rng.uniform(-2, 2);
    const double z = rng.uniform(6.3, 7.6);
    b.fill(Shape::capsule(Vec3(x, -hy - 1, z), Vec3(x, hy + 1, z), 0.3));
  }
  for (double y : {-10.5, 10.5}) {
    const double z = rng.uniform(7.8, 8.8);
    b.fill(Shape::capsule(Vec3(hx0 - 1, y, z), Vec3(hx1 + 1, y, z), 0.25));
  }
  for (int k = 0; k < 3; ++k) {
    const double y = rng.uniform(-hy + 1, hy - 1);
    const double x = rng.uniform(hx0 + 4, hx1 - 4);
    const Vec3 p(x, y, 0);
    const Vec3 q = p + Vec3(0, 0, hz + 1);
    b.fill(Shape::capsule(p - Vec3(0, 0, 1), q, 0.2));
  }
  return finish(b, l, o, error);
}

// A small room behind a short tunnel, with one pillar to wrap the tether around: the HIL rig's
// world (a mission of about a minute, cheap enough to simulate inside an emulated guest).
std::unique_ptr<World> room_small(const WorldOptions& o, std::string* error) {
  rt::Rng rng(o.seed, 5);
  Layout l = tunnel_layout({Vec3(-10, -7, -2), Vec3(18, 7, 6)}, {Vec3(-6, -5, -1), Vec3(16, 5, 5)}, 3.0);
  WorldBuilder b("room-small", l.grid, o);
  if (!b.ok()) {
    *error = b.error();
    return nullptr;
  }
  b.carve(tunnel(-10, 5, 1.5, 3.0, 0.1));
  b.carve(Shape::box({Vec3(4, -4, 0), Vec3(14, 4, 3.5)}));
  const double y = rng.uniform(-1.5, 1.5);
  const double x = rng.uniform(8, 10);
  const Vec3 p(x, y, 0);
  b.fill(Shape::capsule(p - Vec3(0, 0, 1), p + Vec3(0, 0, 5), rng.uniform(0.6, 0.9), 0.0));
  return finish(b, l, o, error);
}

struct Builtin {
  const char* name;
  const char* what;
  std::unique_ptr<World> (*make)(const WorldOptions&, std::string*);
  bool paper;  // one of the paper's four environments (Fig. 2): the study's default worlds
  // Native voxel edge, m. stope-large is 100 m across with passages of 2.5 m and more: at 0.5 m
  // its grid has 8 times fewer voxels and a mission costs about a fifth of the CPU (seed 1:
  // 78.9 → 13.8 s), as a real stope of that size would be mapped.
  double resolution;
};

const Builtin kBuiltins[] = {
    {"stope-incline", "Env. 1: access tunnel, a stope on an inclined plane, a pillar, pockets behind narrow passages",
     stope_incline, true, 0.25},
    {"stope-narrow", "Env. 2: a narrower, tall stope with a rock column, an outgrowth and two pockets", stope_narrow,
     true, 0.25},
    {"stope-large", "Env. 3: a much larger stope (V >= 100 x 60 x 40 m) with a muck pile, outgrowths and pockets in the walls",
     stope_large, true, 0.5},
    {"hall-cluttered", "Env. 4: an indoor hall with racks, pipes and columns (high entanglement risk)", hall_cluttered,
     true, 0.25},
    {"room-small", "a 10 x 8 x 3.5 m room with a pillar behind a short tunnel (the HIL rig's one-minute mission)",
     room_small, false, 0.25},
};

}  // namespace

std::vector<std::string> builtin_world_names() {
  std::vector<std::string> v;
  for (const Builtin& b : kBuiltins) v.emplace_back(b.name);
  return v;
}

std::vector<std::string> paper_world_names() {
  std::vector<std::string> v;
  for (const Builtin& b : kBuiltins)
    if (b.paper) v.emplace_back(b.name);
  return v;
}

std::string builtin_world_description(const std::string& name) {
  for (const Builtin& b : kBuiltins)
    if (name == b.name) return b.what;
  return {};
}

double builtin_world_resolution(const std::string& name) {
  for (const Builtin& b : kBuiltins)
    if (name == b.name) return b.resolution;
  return 0;
}

std::unique_ptr<World> make_builtin_world(const std::string& name, const WorldOptions& o, std::string* error) {
  for (const Builtin& b : kBuiltins) {
    if (name != b.name) continue;
    if (o.resolution != 0) return b.make(o, error);
    WorldOptions own = o;
    own.resolution = b.resolution;
    return b.make(own, error);
  }
  std::string names;
  for (const Builtin& b : kBuiltins) names += std::string(names.empty() ? "" : ", ") + b.name;
  *error = "unknown world '" + name + "' (built-in worlds: " + names + "; or a .bt, .ot, .stl, .obj or .ply file)";
  return nullptr;
}

}  // namespace tape::hil
