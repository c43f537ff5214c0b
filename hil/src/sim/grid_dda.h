// 3D DDA (Amanatides & Woo) over a planner::GridGeometry, the planner's own walk
// (planner/grid_walk.h): the voxels a segment crosses, in order, each stepping to a face
// neighbour; and the LiDAR's ray cast over a dense byte grid (fixed-point crossing times, passing
// over bricks known and free). Used by the truth's collision views, the LiDAR and the
// observability analysis. Header-only, no heap.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>

#include "tape/planner/grid_walk.h"
#include "tape/planner/map.h"

namespace tape::hil::dda {

using planner::GridGeometry;
using planner::Vec3;

// Walks the voxels of segment a-b in order (planner/grid_walk.h: cells). visit(x, y, z, t_enter,
// t_exit) returns false to stop; t is the segment parameter in [0, 1]. Returns false if stopped.
// Voxel coordinates may be out of bounds (the visitor decides). Time: O(|b - a| / resolution).
template <typename Visit>
bool walk(const GridGeometry& g, const Vec3& a, const Vec3& b, Visit&& visit) {
  return planner::grid_walk::cells(g.origin, g.resolution, a, b, visit);
}

// Whether every voxel of segment a-b has (cells[i] & mask) == value: walk()'s voxels in walk()'s
// order, by the same arithmetic (so the same answer to the bit), on the linear index and with the
// crossings in scalars (the truth's checks on the default mission: 5.1 → 2.2 G instructions,
// with cells() in scalars too). It reads no bounds: when a's or b's voxel
// is on or outside the grid's outer layer it falls back to walk() with a bounds check (a voxel
// outside the grid does not match). Time: O(|b - a| / resolution).
inline bool segment_matches(const GridGeometry& g, const unsigned char* cells, unsigned char mask, unsigned char value,
                            const Vec3& a, const Vec3& b) {
  const Vec3 qa = planner::grid_walk::in_cells(a - g.origin, g.resolution);
  const Vec3 qb = planner::grid_walk::in_cells(b - g.origin, g.resolution);
  const int v[3] = {static_cast<int>(std::floor(qa.x())), static_cast<int>(std::floor(qa.y())),
                    static_cast<int>(std::floor(qa.z()))};
  const int end[3] = {static_cast<int>(std::floor(qb.x())), static_cast<int>(std::floor(qb.y())),
                      static_cast<int>(std::floor(qb.z()))};
  const int n[3] = {g.nx, g.ny, g.nz};
  bool inner = true;  // both ends off the outer layer: a walk that overshoots an end by one stays inside
  for (int k = 0; k < 3; ++k) inner = inner && v[k] >= 1 && end[k] >= 1 && v[k] <= n[k] - 2 && end[k] <= n[k] - 2;
  if (!inner || !qa.allFinite() || !qb.allFinite())
    return walk(g, a, b, [&](int x, int y, int z, double, double) {
      return g.in_bounds(x, y, z) && (cells[g.index(x, y, z)] & mask) == value;
    });
  const Vec3 d = qb - qa;
  const long stride[3] = {1, g.nx, static_cast<long>(g.nx) * g.ny};
  long idx = v[0] + stride[1] * v[1] + stride[2] * v[2];
  int dir[3];
  double t_max[3], t_delta[3];
  planner::grid_walk::crossings(qa, d, dir, t_max, t_delta);  // as cells() does
  const long step[3] = {dir[0] * stride[0], dir[1] * stride[1], dir[2] * stride[2]};
  const int max_steps = std::abs(end[0] - v[0]) + std::abs(end[1] - v[1]) + std::abs(end[2] - v[2]) + 1;
  double tx = t_max[0], ty = t_max[1], tz = t_max[2];
  for (int s = 0; s < max_steps; ++s) {
    if ((cells[idx] & mask) != value) return false;
    // The axis of the next crossing, ties as in cells(): x only if strictly first, else y only if
    // strictly before z, else z.
    if (tx < ty && tx < tz) {
      if (tx >= 1.0) break;
      idx += step[0];
      tx += t_delta[0];
    } else if (!(tx < ty) && ty < tz) {
      if (ty >= 1.0) break;
      idx += step[1];
      ty += t_delta[1];
    } else {
      if (tz >= 1.0) break;
      idx += step[2];
      tz += t_delta[2];
    }
  }
  return true;
}

// Bricks of 4 × 4 × 4 voxels over a grid (brick (bx, by, bz) holds voxels 4bx … 4bx + 3, …), and
// super bricks of 4 × 4 × 4 bricks, with a count for each: cast() passes over a brick or a super
// brick whose count is 0 without looking inside. The mapper counts, per brick, its voxels that
// are solid or not known yet, and per super brick, its bricks not at 0: a brick at 0 is known and
// free, so a ray in it has nothing to visit and nothing to stop it. Bricks and super bricks partly
// outside the grid never reach 0 (their outside parts are never counted off).
struct Bricks {
  static constexpr int kShift = 2, kEdge = 1 << kShift;  // the same ratio between both levels
  const std::uint8_t* count = nullptr;                  // per brick; nullptr: nothing passed over
  const std::uint8_t* super_count = nullptr;            // per super brick
  int nx = 0, ny = 0, nz = 0;                           // bricks per axis: ceil(voxels / 4)
  int snx = 0, sny = 0, snz = 0;                        // super bricks per axis: ceil(bricks / 4)
  static int over(int n) { return (n + kEdge - 1) >> kShift; }
  // Brick of a voxel, and super brick of a brick.
  std::size_t brick_of(int x, int y, int z) const { return index(x >> kShift, y >> kShift, z >> kShift, nx, ny); }
  std::size_t super_of(int bx, int by, int bz) const { return index(bx >> kShift, by >> kShift, bz >> kShift, snx, sny); }
  static std::size_t index(int x, int y, int z, int nx, int ny) {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(nx) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * static_cast<std::size_t>(z));
  }
};

// A ray from `o` (inside the grid) along the unit direction `u` up to `range` metres, over a dense
// byte grid whose outer layer is solid, so the walk needs no bounds checks: it must stop at a solid
// voxel before it could leave the grid. The walk enters voxels at t <= range and stops at the first
// solid one; visit(index, solid) is called for each voxel entered whose byte has no bit of
// `quiet_mask` (0: every one; the mapper passes its "known" bit, so a ray through known space
// costs a byte test per voxel). Returns the voxels entered, those passed over included.
//
// The crossing times are in fixed point (integers, 2^-24 voxel edges along the ray): the k-th
// crossing of an axis is at exactly T0 + k·Δ, and every fourth crossing is a brick face, every
// sixteenth a super brick face. So with `bricks` the walk can step brick by brick (or super brick
// by super brick) over those at count 0 and come back down to the voxels, in the state the
// voxel-by-voxel walk reaches, to the bit: the visits and the return value are the same as
// without `bricks` (tested), provided a brick at 0 holds only voxels with a `quiet_mask` bit and
// no solid one (as the mapper's counts guarantee). Ties go to z, then y, then x. Time:
// O(range / resolution) voxel steps without bricks; with them, one step per brick or super brick
// passed over, and a few dozen operations to go up or down a level. A Caster holds what the rays
// of one scan share (the origin); cast() is one ray.
class Caster {
 public:
  // The rays' common part: the origin's voxel and its place in it, the range, the strides.
  Caster(const GridGeometry& g, const unsigned char* cells, unsigned char solid_mask, const Vec3& o, double range,
         unsigned char quiet_mask = 0, const Bricks* bricks = nullptr)
      : cells_(cells), solid_mask_(solid_mask), quiet_mask_(quiet_mask), bricks_(bricks) {
    const Vec3 q = (o - g.origin) / g.resolution;
    for (int k = 0; k < 3; ++k) {
      const double f = std::floor(q[k]);
      v0_[k] = static_cast<int>(f);
      below_[k] = q[k] - f;
      above_[k] = f + 1.0 - q[k];
    }
    end_ = fixed(range / g.resolution);
    stride_[0] = 1, stride_[1] = g.nx, stride_[2] = static_cast<long>(g.nx) * g.ny;
    idx0_ = v0_[0] * stride_[0] + v0_[1] * stride_[1] + v0_[2] * stride_[2];
    if (bricks) {
      bstride_[1] = bricks->nx, bstride_[2] = static_cast<long>(bricks->nx) * bricks->ny;
      sstride_[1] = bricks->snx, sstride_[2] = static_cast<long>(bricks->snx) * bricks->sny;
      bidx0_ = static_cast<long>(bricks->brick_of(v0_[0], v0_[1], v0_[2]));
      sidx0_ = static_cast<long>(bricks->super_of(v0_[0] >> Bricks::kShift, v0_[1] >> Bricks::kShift, v0_[2] >> Bricks::kShift));
    }
  }

  // One ray along the unit direction u (see cast()).
  template <typename Visit>
  std::size_t ray(const Vec3& u, Visit&& visit) const;

  // Whether ray(u) would visit nothing, from a byte per brick (`bricks` must be given): the count
  // of its voxels that a ray may visit (free, or solid with a free face neighbour: a ray stops at
  // the first solid voxel it enters, from a free face neighbour) and that have no quiet bit, plus
  // kAllSolid if every voxel of the brick is solid. True when every brick the ray crosses, up to
  // the range, the grid's edge or a brick at exactly kAllSolid (the ray stops in it, at a voxel
  // with a quiet bit), is at 0: the ray's voxels are then all quiet, wherever it stops. The bricks
  // are those the voxel walk crosses (the same fixed-point crossings and ties), so a true answer
  // is exact; false only says the ray must be walked. `radius` (clear_radius()): the bricks within
  // that many of the origin's (Chebyshev) are all at 0 or kAllSolid, so every ray's first steps
  // are quiet: it jumps to where it leaves them (exact: the crossings are integers). Time: one
  // step per brick crossed beyond `radius`, no voxel read. In a mission, 99 % of the rays visit
  // nothing (stope-incline); most rays are answered here.
  static constexpr std::uint8_t kAllSolid = 0x80;
  bool quiet(const Vec3& u, const std::uint8_t* unknown, int radius) const;
  // The radius for quiet(): the largest r ≤ max_radius such that every brick of the grid within r
  // bricks of the origin's is at 0 or kAllSolid; −1 if the origin's is not at 0. Time: O(r³).
  int clear_radius(const std::uint8_t* unknown, int max_radius) const;

 private:
  using T = std::int64_t;
  // A ray's start along each axis: its sign, between crossings, the first crossing.
  void start(const Vec3& u, int* dir, T* t, T* d) const {
    for (int k = 0; k < 3; ++k) {  // without branches on the direction's signs (random per ray)
      const double a = std::fabs(u[k]);
      const double inv = a > 0 ? 1.0 / a : 1e300;
      dir[k] = (u[k] > 0) - (u[k] < 0);
      d[k] = fixed(inv);
      t[k] = a > 0 ? fixed((u[k] > 0 ? above_[k] : below_[k]) * inv) : d[k];
    }
  }
  static constexpr double kOne = 16777216.0;  // 2^24
  // Capped at 2^33 voxel edges, so that no sum below overflows; a range is below 2^15 of them.
  static T fixed(double t) { return static_cast<T>((t < 8589934592.0 ? t : 8589934592.0) * kOne + 0.5); }

  const unsigned char* cells_;
  unsigned char solid_mask_, quiet_mask_;
  const Bricks* bricks_;
  int v0_[3];
  double below_[3], above_[3];  // the origin's distance to its voxel's lower and upper faces, in voxels
  T end_;
  long stride_[3], bstride_[3] = {1, 0, 0}, sstride_[3] = {1, 0, 0};
  long idx0_ = 0, bidx0_ = 0, sidx0_ = 0;
};

inline int Caster::clear_radius(const std::uint8_t* unknown, int max_radius) const {
  if (unknown[bidx0_] != 0) return -1;
  const int b0[3] = {v0_[0] >> Bricks::kShift, v0_[1] >> Bricks::kShift, v0_[2] >> Bricks::kShift};
  const int nb[3] = {bricks_->nx, bricks_->ny, bricks_->nz};
  for (int r = 1; r <= max_radius; ++r) {  // the shell at r
    int lo[3], hi[3];
    for (int k = 0; k < 3; ++k) lo[k] = std::max(0, b0[k] - r), hi[k] = std::min(nb[k] - 1, b0[k] + r);
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y) {
        const bool inner = std::abs(z - b0[2]) < r && std::abs(y - b0[1]) < r;
        const int step = inner ? std::max(1, 2 * r) : 1;  // inside the shell's faces: its two x ends only
        for (int x = inner ? b0[0] - r : lo[0]; x <= hi[0]; x += step) {
          if (x < lo[0]) continue;
          if (unknown[Bricks::index(x, y, z, nb[0], nb[1])] & ~kAllSolid) return r - 1;
        }
      }
  }
  return max_radius;
}

inline bool Caster::quiet(const Vec3& u, const std::uint8_t* unknown, int radius) const {
  constexpr int kM = Bricks::kEdge - 1;
  long bidx = bidx0_;
  if (unknown[bidx] != 0) return false;  // the origin's brick (free there, so not all solid)
  int dir[3];
  T t[3], d[3];
  start(u, dir, t, d);
  int b[3];
  T tb[3], bd[3];
  for (int k = 0; k < 3; ++k) {  // as ray()'s step up to the bricks
    b[k] = v0_[k] >> Bricks::kShift;
    const int r = dir[k] > 0 ? kM - (v0_[k] & kM) : (v0_[k] & kM);
    tb[k] = dir[k] != 0 ? t[k] + r * d[k] : t[k];
    bd[k] = Bricks::kEdge * d[k];
  }
  const long bstep[3] = {dir[0], dir[1] * bstride_[1], dir[2] * bstride_[2]};
  const unsigned nb[3] = {static_cast<unsigned>(bricks_->nx), static_cast<unsigned>(bricks_->ny),
                          static_cast<unsigned>(bricks_->nz)};
  const T end = end_;
  if (radius > 0) {
    // The ray leaves the clear cube at its (radius + 1)-th crossing along some axis; the
    // crossings before that are in it. Axes whose crossing is past the range are left out (and
    // their product could overflow).
    T exit = std::numeric_limits<T>::max();
    for (int k = 0; k < 3; ++k)
      if (tb[k] <= end && bd[k] <= (end - tb[k]) / radius) exit = std::min(exit, tb[k] + radius * bd[k]);
    if (exit > end) return true;
    for (int k = 0; k < 3; ++k) {
      if (tb[k] >= exit) continue;
      const T n = (exit - tb[k] + bd[k] - 1) / bd[k];
      b[k] += static_cast<int>(n) * dir[k];
      tb[k] += n * bd[k];
      if (static_cast<unsigned>(b[k]) >= nb[k]) return true;  // past the grid's solid outer layer
    }
    bidx = static_cast<long>(Bricks::index(b[0], b[1], b[2], bricks_->nx, bricks_->ny));
  }
  // In scalars, as ray()'s walks (an array indexed by the axis is a store and a load per step).
  T tx = tb[0], ty = tb[1], tz = tb[2];
  int bx = b[0], by = b[1], bz = b[2];
  for (;;) {
    const bool x_first = tx < ty;
    const T m = x_first ? tx : ty;
    if (tz <= m) {
      if (tz > end) return true;
      bz += dir[2];
      if (static_cast<unsigned>(bz) >= nb[2]) return true;  // past the grid's solid outer layer
      bidx += bstep[2];
      tz += bd[2];
    } else if (x_first) {
      if (tx > end) return true;
      bx += dir[0];
      if (static_cast<unsigned>(bx) >= nb[0]) return true;
      bidx += bstep[0];
      tx += bd[0];
    } else {
      if (ty > end) return true;
      by += dir[1];
      if (static_cast<unsigned>(by) >= nb[1]) return true;
      bidx += bstep[1];
      ty += bd[1];
    }
    const std::uint8_t c = unknown[bidx];
    if (c != 0) return c == kAllSolid;
  }
}

template <typename Visit>
inline std::size_t cast(const GridGeometry& g, const unsigned char* cells, unsigned char solid_mask, const Vec3& o,
                        const Vec3& u, double range, Visit&& visit, unsigned char quiet_mask = 0,
                        const Bricks* bricks = nullptr) {
  return Caster(g, cells, solid_mask, o, range, quiet_mask, bricks).ray(u, visit);
}

template <typename Visit>
std::size_t Caster::ray(const Vec3& u, Visit&& visit) const {
  constexpr int kE = Bricks::kEdge, kS = Bricks::kShift, kM = kE - 1;
  const unsigned char* cells = cells_;
  const unsigned char solid_mask = solid_mask_, quiet_mask = quiet_mask_;
  const Bricks* bricks = bricks_;
  const T end = end_;
  const long* stride = stride_;
  int v[3] = {v0_[0], v0_[1], v0_[2]}, dir[3];
  T t[3], d[3];
  start(u, dir, t, d);
  const int* v0 = v0_;
  auto entered = [&] {  // every crossing enters one voxel
    return static_cast<std::size_t>(1 + std::abs(v[0] - v0[0]) + std::abs(v[1] - v0[1]) + std::abs(v[2] - v0[2]));
  };
  const long step[3] = {dir[0] * stride[0], dir[1] * stride[1], dir[2] * stride[2]};
  // The coordinate (mod 4) at which the walk has just entered a new brick along an axis.
  const int first[3] = {dir[0] > 0 ? 0 : kM, dir[1] > 0 ? 0 : kM, dir[2] > 0 ? 0 : kM};
  const std::uint8_t* count = bricks ? bricks->count : nullptr;
  const std::uint8_t* super_count = bricks ? bricks->super_count : nullptr;
  const long bstep[3] = {dir[0], dir[1] * bstride_[1], dir[2] * bstride_[2]};
  const long sstep[3] = {dir[0], dir[1] * sstride_[1], dir[2] * sstride_[2]};
  const T bd[3] = {kE * d[0], kE * d[1], kE * d[2]};  // between brick faces
  const T sd[3] = {kE * bd[0], kE * bd[1], kE * bd[2]};
  // One level up: the next crossing of a face of the larger cell along each axis is the crossing
  // of the smaller cells that many cells on.
  auto up = [&](const int* c, const T* tc, const T* dc, int* cu, T* tu) {
    for (int k = 0; k < 3; ++k) {
      cu[k] = c[k] >> kS;
      const int r = dir[k] > 0 ? kM - (c[k] & kM) : (c[k] & kM);
      tu[k] = dir[k] != 0 ? tc[k] + r * dc[k] : tc[k];
    }
  };
  // One level down, in the larger cell cu, once the crossings up to (at, axis) in the walk's order
  // (by time, ties to z, then y, then x) are made (axis -1: those at or before `at`): along each
  // axis, the smaller cells' crossings still to come in it are those after.
  auto down = [&](const int* cu, const T* tu, const T* dc, T at, int axis, int* c, T* tc, int level) {
    for (int k = 0; k < 3; ++k) {
      if (dir[k] == 0) {
        c[k] = v0[k] >> (level * kS);
        tc[k] = tu[k];
        continue;
      }
      int pending = 0;
      for (int i = 1; i < kE; ++i) {
        const T x = tu[k] - i * dc[k];
        pending += x > at || (x == at && k < axis);
      }
      tc[k] = tu[k] - pending * dc[k];
      c[k] = dir[k] > 0 ? (cu[k] << kS) + kM - pending : (cu[k] << kS) + pending;
    }
  };
  // One cell along axis k at a level (the voxels, or the bricks): its coordinate c, index i and
  // next crossing tk move on; true if that entered a new cell of the level above (every fourth)
  // whose count is 0.
  auto advance = [&](int k, int& c, long& i, T& tk, const long* steps, const T* deltas, long& up_i,
                     const long* up_steps, const std::uint8_t* up_count) {
    c += dir[k];
    i += steps[k];
    tk += deltas[k];
    if ((c & kM) != first[k] || !up_count) return false;
    up_i += up_steps[k];
    return up_count[up_i] == 0;
  };
  long idx = idx0_;
  long bidx = bidx0_;
  int b[3], s[3];
  T tb[3], ts[3];
  long sidx = 0;
  // The walk starts at the highest level at 0 around the origin (most rays of a scan in explored
  // space start in a brick or super brick known and free).
  int level = 0;
  if (count && count[bidx] == 0) {
    up(v, t, d, b, tb);
    sidx = sidx0_;
    level = 1;
    if (super_count && super_count[sidx] == 0) {
      up(b, tb, bd, s, ts);
      level = 2;
    }
  }
  for (;;) {
    // Voxel by voxel, the three crossings in scalars (not an array indexed by the axis: half the
    // time per step).
    if (level == 0) {
      int x = v[0], y = v[1], z = v[2];
      T tx = t[0], ty = t[1], tz = t[2];
      bool clear = false;  // entered a brick at count 0
      for (;;) {
        const unsigned char c = cells[idx];
        const bool solid = (c & solid_mask) != 0;
        if (!(c & quiet_mask)) visit(idx, solid);
        if (solid) break;
        const bool x_first = tx < ty;
        const T m = x_first ? tx : ty;
        const bool z_first = tz <= m;
        if ((z_first ? tz : m) > end) break;
        if (z_first) {
          clear = advance(2, z, idx, tz, step, d, bidx, bstep, count);
        } else if (x_first) {
          clear = advance(0, x, idx, tx, step, d, bidx, bstep, count);
        } else {
          clear = advance(1, y, idx, ty, step, d, bidx, bstep, count);
        }
        if (clear) break;
      }
      v[0] = x, v[1] = y, v[2] = z;
      t[0] = tx, t[1] = ty, t[2] = tz;
      if (!clear) return entered();
    }
    if (level == 0) {
      up(v, t, d, b, tb);
      sidx = static_cast<long>(bricks->super_of(b[0], b[1], b[2]));
    }
    int axis = -1;
    T at = 0;
    for (;;) {
      // Brick by brick (in scalars, as the voxel walk), until a brick not at 0, a super brick at
      // 0, or the range.
      bool super_clear = level == 2;
      if (level != 2) {
        T tbx = tb[0], tby = tb[1], tbz = tb[2];
        int bx = b[0], by = b[1], bz = b[2];
        for (;;) {
          const bool x_first = tbx < tby;
          const T m = x_first ? tbx : tby;
          const bool z_first = tbz <= m;
          if (z_first) {
            axis = 2, at = tbz;
            if (at > end) break;
            super_clear = advance(2, bz, bidx, tbz, bstep, bd, sidx, sstep, super_count);
          } else if (x_first) {
            axis = 0, at = tbx;
            if (at > end) break;
            super_clear = advance(0, bx, bidx, tbx, bstep, bd, sidx, sstep, super_count);
          } else {
            axis = 1, at = tby;
            if (at > end) break;
            super_clear = advance(1, by, bidx, tby, bstep, bd, sidx, sstep, super_count);
          }
          if (super_clear || count[bidx] != 0) break;
        }
        b[0] = bx, b[1] = by, b[2] = bz;
        tb[0] = tbx, tb[1] = tby, tb[2] = tbz;
      }
      if (level != 2) {
        if (at > end) {  // the range ends in this brick: where the voxel walk would have stopped
          down(b, tb, d, end, -1, v, t, 0);
          return entered();
        }
        if (!super_clear) break;  // into the voxels of brick b
        up(b, tb, bd, s, ts);
      }
      level = 1;
      // Super brick by super brick, until one not at 0 or the range.
      for (;;) {
        const bool x_first = ts[0] < ts[1];
        const T m = x_first ? ts[0] : ts[1];
        axis = ts[2] <= m ? 2 : (x_first ? 0 : 1);
        at = ts[axis];
        if (at > end) break;
        s[axis] += dir[axis];
        sidx += sstep[axis];
        ts[axis] += sd[axis];
        if (super_count[sidx] != 0) break;
      }
      if (at > end) {
        down(s, ts, bd, end, -1, b, tb, 1);
        down(b, tb, d, end, -1, v, t, 0);
        return entered();
      }
      down(s, ts, bd, at, axis, b, tb, 1);
      bidx = static_cast<long>(Bricks::index(b[0], b[1], b[2], bricks->nx, bricks->ny));
      if (count[bidx] != 0) break;
    }
    // Into the voxels of brick b, entered by the crossing (at, axis).
    down(b, tb, d, at, axis, v, t, 0);
    idx = v[0] * stride[0] + v[1] * stride[1] + v[2] * stride[2];
    level = 0;
  }
}

}  // namespace tape::hil::dda
