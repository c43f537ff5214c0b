// World: building (shapes → grid → connected free space → Ξ → V), the truth's collision views, the
// hash and the explored fraction. L_MAX and the observable set are in world_analysis.cpp.
#include "sim/world.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "sim/grid_dda.h"
#include "sim/noise.h"

namespace tape::hil {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string fmt_vec(const Vec3& v) {
  char b[96];
  std::snprintf(b, sizeof b, "%.2f,%.2f,%.2f", v.x(), v.y(), v.z());
  return b;
}

// A CollisionSpace over the world's bytes: a voxel is free when (cell & mask) == value; outside
// the grid is blocked. Triangles: a fan of DDA rays from the vertex opposite the shortest edge, the
// rays ending at most half a voxel apart on that edge (the same guarantee as the planner's fan from
// the longest edge, with far fewer rays for the long thin triangles a tether sweeps).
class GridView final : public planner::CollisionSpace {
 public:
  GridView(const World& w, std::uint8_t mask, std::uint8_t value) : w_(w), mask_(mask), value_(value) {}

  bool point_free(const Vec3& p) const override {
    int x, y, z;
    w_.grid().voxel_of(p, &x, &y, &z);
    return free_cell(x, y, z);
  }
  bool segment_free(const Vec3& a, const Vec3& b) const override {
    return dda::segment_matches(w_.grid(), w_.cells(), mask_, value_, a, b);
  }
  bool first_blocked(const Vec3& a, const Vec3& b, Vec3* free_end, Vec3* blocked) const override {
    double t_in = 0.0, t_out = 0.0;
    const bool all_free = dda::walk(w_.grid(), a, b, [&](int x, int y, int z, double t0, double t1) {
      if (free_cell(x, y, z)) return true;
      t_in = t0;
      t_out = t1;
      return false;
    });
    if (all_free) return false;
    const Vec3 d = b - a;
    const double len = d.norm();
    const double back = len > 0 ? 0.01 * w_.grid().resolution / len : 0.0;
    if (free_end) *free_end = a + std::fmax(0.0, t_in - back) * d;
    if (blocked) *blocked = a + 0.5 * (t_in + t_out) * d;
    return true;
  }
  bool triangle_free(const Vec3& a, const Vec3& b, const Vec3& c) const override {
    const double lab = (b - a).squaredNorm(), lbc = (c - b).squaredNorm(), lca = (a - c).squaredNorm();
    const Vec3 *apex, *u, *v;
    double shortest;
    if (lab <= lbc && lab <= lca) {
      apex = &c; u = &a; v = &b; shortest = lab;
    } else if (lbc <= lca) {
      apex = &a; u = &b; v = &c; shortest = lbc;
    } else {
      apex = &b; u = &c; v = &a; shortest = lca;
    }
    if (!segment_free(*u, *v) || !segment_free(*apex, *u) || !segment_free(*apex, *v)) return false;
    const int n = static_cast<int>(std::ceil(std::sqrt(shortest) / (0.5 * w_.grid().resolution)));
    return planner::coarse_to_fine(n, [&](int k) {
      return segment_free(*apex, *u + (*v - *u) * (static_cast<double>(k) / n));
    });
  }
  Aabb bounds() const override { return w_.grid().bounds(); }
  double resolution() const override { return w_.grid().resolution; }

 private:
  bool free_cell(int x, int y, int z) const {
    const auto& g = w_.grid();
    return g.in_bounds(x, y, z) && (w_.cell(g.index(x, y, z)) & mask_) == value_;
  }
  const World& w_;
  std::uint8_t mask_, value_;
};

}  // namespace

struct World::Views {
  GridView truth, xi;
  explicit Views(const World& w) : truth(w, World::kSolid, 0), xi(w, World::kXi, World::kXi) {}
};

World::World() = default;
World::~World() = default;

void World::make_views() { views_ = std::make_unique<World::Views>(*this); }

const planner::CollisionSpace& World::truth() const { return views_->truth; }
const planner::CollisionSpace& World::xi() const { return views_->xi; }

bool World::solid_at(const Vec3& p) const {
  int x, y, z;
  grid_.voxel_of(p, &x, &y, &z);
  return solid(x, y, z);
}

bool World::in_xi_at(const Vec3& p) const {
  int x, y, z;
  grid_.voxel_of(p, &x, &y, &z);
  return grid_.in_bounds(x, y, z) && (cells_[grid_.index(x, y, z)] & kXi) != 0;
}

planner::MapLimits World::map_limits(double map_resolution) const {
  planner::MapLimits l;
  l.volume = volume_;
  l.resolution = map_resolution > 0 ? map_resolution : grid_.resolution;
  l.robot_radius = robot_radius_;
  return l;
}

std::uint64_t World::hash() const {
  std::uint64_t h = 0xcbf29ce484222325ull;
  auto eat = [&h](std::uint64_t v) {
    for (int k = 0; k < 8; ++k) {
      h ^= (v >> (8 * k)) & 0xff;
      h *= 0x100000001b3ull;
    }
  };
  eat(static_cast<std::uint64_t>(grid_.nx));
  eat(static_cast<std::uint64_t>(grid_.ny));
  eat(static_cast<std::uint64_t>(grid_.nz));
  for (int k = 0; k < 3; ++k) eat(static_cast<std::uint64_t>(std::llround(grid_.origin[k] * 1e6)));
  eat(static_cast<std::uint64_t>(std::llround(grid_.resolution * 1e9)));
  // Solid bits, packed 64 to a word.
  const std::size_t n = cells_.size();
  for (std::size_t i = 0; i < n; i += 64) {
    std::uint64_t w = 0;
    const std::size_t m = std::min<std::size_t>(64, n - i);
    for (std::size_t k = 0; k < m; ++k) w |= static_cast<std::uint64_t>(cells_[i + k] & kSolid) << k;
    eat(w);
  }
  return h;
}

// ---------------------------------------------------------------------------------------------
// Shapes

Shape Shape::box(const Aabb& bx, double rough) {
  Shape s;
  s.kind = Kind::kBox;
  s.center = bx.center();
  s.half = 0.5 * bx.size();
  s.rough = rough;
  return s;
}

Shape Shape::obox(const Vec3& c, const Vec3 axes[3], const Vec3& half, double rounding, double rough) {
  Shape s;
  s.kind = Kind::kBox;
  s.center = c;
  for (int k = 0; k < 3; ++k) s.axes[k] = axes[k].normalized();
  s.half = half;
  s.rounding = std::min(rounding, half.minCoeff());
  s.rough = rough;
  return s;
}

Shape Shape::capsule(const Vec3& a, const Vec3& b, double r, double rough) {
  Shape s;
  s.kind = Kind::kCapsule;
  s.a = a;
  s.b = b;
  s.radius = r;
  s.rough = rough;
  return s;
}

Shape Shape::ellipsoid(const Vec3& c, const Vec3& radii, double rough) {
  Shape s;
  s.kind = Kind::kEllipsoid;
  s.center = c;
  s.half = radii;
  s.rough = rough;
  return s;
}

double Shape::sdf(const Vec3& p) const {
  switch (kind) {
    case Kind::kCapsule:
      return (p - planner::closest_on_segment(p, a, b)).norm() - radius;
    case Kind::kEllipsoid: {
      const Vec3 d = p - center;
      const Vec3 l(d.dot(axes[0]) / half.x(), d.dot(axes[1]) / half.y(), d.dot(axes[2]) / half.z());
      return (l.norm() - 1.0) * half.minCoeff();
    }
    case Kind::kBox:
    default: {
      const Vec3 d = p - center;
      const Vec3 l(std::abs(d.dot(axes[0])), std::abs(d.dot(axes[1])), std::abs(d.dot(axes[2])));
      const Vec3 q = l - (half - Vec3::Constant(rounding));
      const Vec3 qp = q.cwiseMax(0.0);
      return qp.norm() + std::min(q.maxCoeff(), 0.0) - rounding;
    }
  }
}

Aabb Shape::bounds() const {
  if (kind == Kind::kCapsule) {
    return {a.cwiseMin(b) - Vec3::Constant(radius), a.cwiseMax(b) + Vec3::Constant(radius)};
  }
  Vec3 e = Vec3::Zero();
  for (int k = 0; k < 3; ++k) e += axes[k].cwiseAbs() * half[k];
  return {center - e, center + e};
}

// ---------------------------------------------------------------------------------------------
// Builder

WorldBuilder::WorldBuilder(const std::string& name, const Aabb& bounds, const WorldOptions& options)
    : name_(name), opt_(options) {
  const double res = options.resolution;
  if (!(res > 0) || !std::isfinite(res)) {
    error_ = name + ": field 'resolution' must be a positive number of metres";
    return;
  }
  if (!bounds.lo.allFinite() || !bounds.hi.allFinite() || !bounds.valid()) {
    error_ = name + ": the world's box is degenerate (needs hi > lo on every axis)";
    return;
  }
  grid_.resolution = res;
  grid_.origin = (bounds.lo / res).array().floor().matrix() * res;
  const Vec3 n = ((bounds.hi - grid_.origin) / res).array().ceil().matrix();
  const double voxels = n.x() * n.y() * n.z();
  const double cap = static_cast<double>(std::min<std::size_t>(options.max_voxels, 0xFFFFFFF0u));
  if (n.minCoeff() < 3 || voxels > cap || n.maxCoeff() > 65535.0) {
    char b[256];
    if (n.minCoeff() < 3) {
      std::snprintf(b, sizeof b, "%s: field 'resolution': %.3g m leaves fewer than 3 voxels on an axis of the %.3g x %.3g x %.3g m box",
                    name.c_str(), res, bounds.size().x(), bounds.size().y(), bounds.size().z());
    } else {
      std::snprintf(b, sizeof b, "%s: field 'resolution': %.3g m makes a grid of %.0f x %.0f x %.0f = %.1f M voxels, more than the cap of %.1f M (max_voxels)",
                    name.c_str(), res, n.x(), n.y(), n.z(), voxels / 1e6, cap / 1e6);
    }
    error_ = b;
    return;
  }
  grid_.nx = static_cast<int>(n.x());
  grid_.ny = static_cast<int>(n.y());
  grid_.nz = static_cast<int>(n.z());
  cells_.assign(grid_.voxel_count(), World::kSolid);
}

void WorldBuilder::apply(const Shape& s, bool solid) {
  if (!ok()) return;
  if (s.rough > 0 && !noise_) noise_ = std::make_unique<ValueNoise>(opt_.seed);
  const Aabb b = s.bounds();
  const double pad = s.rough + grid_.resolution;
  int lo[3], hi[3];
  grid_.voxel_of(b.lo - Vec3::Constant(pad), &lo[0], &lo[1], &lo[2]);
  grid_.voxel_of(b.hi + Vec3::Constant(pad), &hi[0], &hi[1], &hi[2]);
  const int n[3] = {grid_.nx, grid_.ny, grid_.nz};
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::max(lo[k], 0);
    hi[k] = std::min(hi[k], n[k] - 1);
    if (lo[k] > hi[k]) return;
  }
  const std::uint8_t value = solid ? World::kSolid : 0;
  // 8³-voxel blocks: every sdf here is 1-Lipschitz (the ellipsoid's (|p/r| - 1)·min r too), so a
  // block whose centre is farther than its half diagonal plus the noise amplitude from the
  // surface is uniform: skipped, or set without evaluating voxels.
  constexpr int B = 8;
  const double half_diag = std::sqrt(3.0) * 0.5 * B * grid_.resolution;
  for (int bz = lo[2]; bz <= hi[2]; bz += B)
    for (int by = lo[1]; by <= hi[1]; by += B)
      for (int bx = lo[0]; bx <= hi[0]; bx += B) {
        const int ex = std::min(bx + B, hi[0] + 1), ey = std::min(by + B, hi[1] + 1), ez = std::min(bz + B, hi[2] + 1);
        const Vec3 bc = grid_.origin + grid_.resolution * Vec3(0.5 * (bx + ex), 0.5 * (by + ey), 0.5 * (bz + ez));
        const double db = s.sdf(bc);
        if (db - half_diag > s.rough) continue;
        const bool inside = db + half_diag < -s.rough;
        for (int z = bz; z < ez; ++z)
          for (int y = by; y < ey; ++y) {
            std::uint8_t* row = &cells_[grid_.index(0, y, z)];
            for (int x = bx; x < ex; ++x) {
              if (inside) {
                row[x] = value;
                continue;
              }
              const Vec3 p = grid_.center(x, y, z);
              double d = s.sdf(p);
              if (d > s.rough) continue;
              if (s.rough > 0 && d >= -s.rough) d += s.rough * noise_->rock(p, s.rough_scale);
              if (d < 0) row[x] = value;
            }
          }
      }
}

std::unique_ptr<World> WorldBuilder::build(const Vec3& home, const std::optional<Aabb>& design_volume,
                                           const Entrance& entrance, double cut_x, std::string* error) {
  if (!ok()) {
    *error = error_;
    return nullptr;
  }
  std::unique_ptr<World> w(new World());
  w->name_ = name_;
  w->seed_ = opt_.seed;
  w->grid_ = grid_;
  w->cells_ = std::move(cells_);
  w->home_ = home;
  w->entrance_ = entrance;
  w->landmarks_ = std::move(landmarks_);
  if (w->entrance_.enabled) w->entrance_.forward.normalize();
  w->robot_radius_ = opt_.robot_radius;
  w->sensor_range_ = opt_.sensor_range;
  w->make_views();
  w->timings_.generate = seconds_since(start_);
  if (!w->finish(opt_, design_volume, cut_x, error)) return nullptr;
  return w;
}

// ---------------------------------------------------------------------------------------------
// Finishing

bool World::finish(const WorldOptions& o, const std::optional<Aabb>& design_volume, double cut_x,
                   std::string* error) {
  const auto t0 = Clock::now();
  if (!(o.robot_radius >= 0) || !std::isfinite(o.robot_radius)) {
    *error = name_ + ": field 'robot_radius' must be >= 0 metres";
    return false;
  }
  if (!(o.sensor_range > 0) || !std::isfinite(o.sensor_range)) {
    *error = name_ + ": field 'sensor_range' must be a positive number of metres";
    return false;
  }
  ball_r_ = static_cast<int>(std::floor(o.robot_radius / grid_.resolution + 1e-9));
  if (ball_r_ > 9) {
    *error = name_ + ": field 'robot_radius': more than 9 voxels (as the planner's map refuses): raise the resolution";
    return false;
  }
  // The outer layer is solid: an artificial closure, and every ray ends inside the grid.
  const int nx = grid_.nx, ny = grid_.ny, nz = grid_.nz;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
        if (x == 0 || y == 0 || z == 0 || x == nx - 1 || y == ny - 1 || z == nz - 1)
          cells_[grid_.index(x, y, z)] = kSolid;

  int hx, hy, hz;
  grid_.voxel_of(home_, &hx, &hy, &hz);
  if (!home_.allFinite() || !grid_.in_bounds(hx, hy, hz)) {
    const Aabb b = grid_.bounds();
    *error = name_ + ": home " + fmt_vec(home_) + " is outside the world's grid (" + fmt_vec(b.lo) +
             " to " + fmt_vec(b.hi) + ")";
    return false;
  }
  if (cells_[grid_.index(hx, hy, hz)] & kSolid) {
    *error = name_ + ": home " + fmt_vec(home_) + " is not in free space (the voxel is solid" +
             (hx == 0 || hy == 0 || hz == 0 || hx == nx - 1 || hy == ny - 1 || hz == nz - 1
                  ? ", on the grid's closed outer layer)"
                  : ")");
    return false;
  }
  flood_connected(grid_.index(hx, hy, hz));
  timings_.connect = seconds_since(t0);

  const auto t1 = Clock::now();
  if (!erode(error)) return false;
  mark_surface();
  timings_.erode = seconds_since(t1);

  compute_volume(design_volume, cut_x);

  const auto t2 = Clock::now();
  compute_l_max();
  timings_.l_max = seconds_since(t2);

  const auto t3 = Clock::now();
  compute_observable();
  timings_.observable = seconds_since(t3);
  timings_.total = timings_.generate + seconds_since(t0);
  return true;
}

void World::flood_connected(std::uint32_t start) {
  // Mark reached voxels with the (otherwise unused here) observable bit, then make the rest solid.
  // A depth-first stack that cannot overflow (at most every voxel once); only its touched pages
  // are ever backed.
  BigBuffer<std::uint32_t> stack(cells_.size());
  std::size_t top = 0;
  cells_[start] |= kObservable;
  stack[top++] = start;
  const long sx = 1, sy = grid_.nx, sz = static_cast<long>(grid_.nx) * grid_.ny;
  const long step[6] = {sx, -sx, sy, -sy, sz, -sz};
  while (top > 0) {
    const std::uint32_t i = stack[--top];
    for (long d : step) {
      // The outer layer is solid, so a free voxel's neighbours are all inside the grid.
      const auto j = static_cast<std::uint32_t>(static_cast<long>(i) + d);
      std::uint8_t& c = cells_[j];
      if (c & (kSolid | kObservable)) continue;
      c |= kObservable;
      stack[top++] = j;
    }
  }
  free_voxels_ = 0;
  for (std::uint8_t& c : cells_) {
    if (c & kObservable) {
      c = 0;
      ++free_voxels_;
    } else {
      c = kSolid;
    }
  }
}

bool World::erode(std::string* error) {
  const int nx = grid_.nx, ny = grid_.ny, nz = grid_.nz;
  const int r = ball_r_;
  if (r == 0) {
    for (std::uint8_t& c : cells_)
      if (!(c & kSolid)) c |= kXi;
  } else {
    // Truncated squared Euclidean distance to the nearest solid voxel, separably (exact below
    // (r+1)²): a free voxel is in Ξ iff no solid voxel lies in the ball x²+y²+z² <= r², the
    // planner's ball of offsets. Plane by plane: the x and y passes of plane z go into a ring of
    // 2r+1 planes, from which the z pass of plane z - r reads. Memory: 2r+2 planes.
    const int cap1 = r + 1;
    const auto cap2 = static_cast<std::uint16_t>(3 * (r + 1) * (r + 1));
    const std::size_t plane = static_cast<std::size_t>(nx) * ny;
    const int ring_n = 2 * r + 1;
    BigBuffer<std::uint16_t> ring(plane * static_cast<std::size_t>(ring_n));
    std::vector<std::uint8_t> g1(plane);
    std::vector<std::uint16_t> best(plane);
    auto xy_pass = [&](int z, std::uint16_t* out) {
      const std::uint8_t* c = &cells_[plane * static_cast<std::size_t>(z)];
      for (int y = 0; y < ny; ++y) {
        const std::size_t row = static_cast<std::size_t>(y) * nx;
        bool any_free = false;
        for (int x = 0; x < nx && !any_free; ++x) any_free = !(c[row + x] & kSolid);
        if (!any_free) {
          std::memset(&g1[row], 0, static_cast<std::size_t>(nx));
          continue;
        }
        int run = 0;  // the grid's edge counts as solid
        for (int x = 0; x < nx; ++x) {
          run = (c[row + x] & kSolid) ? 0 : std::min(run + 1, cap1);
          g1[row + x] = static_cast<std::uint8_t>(run);
        }
        run = 0;
        for (int x = nx - 1; x >= 0; --x) {
          run = (c[row + x] & kSolid) ? 0 : std::min(run + 1, cap1);
          g1[row + x] = static_cast<std::uint8_t>(std::min<int>(g1[row + x], run));
        }
      }
      // g1 is the distance along x to the nearest solid voxel (1 for a face neighbour).
      for (int y = 0; y < ny; ++y) {
        std::uint16_t* o = out + static_cast<std::size_t>(y) * nx;
        for (int x = 0; x < nx; ++x) o[x] = cap2;
        for (int dy = -r; dy <= r; ++dy) {
          const int yy = y + dy;
          const auto add = static_cast<std::uint16_t>(dy * dy);
          if (yy < 0 || yy >= ny) {
            for (int x = 0; x < nx; ++x) o[x] = std::min(o[x], add);
            continue;
          }
          const std::uint8_t* in = &g1[static_cast<std::size_t>(yy) * nx];
          for (int x = 0; x < nx; ++x)
            o[x] = std::min<std::uint16_t>(o[x], static_cast<std::uint16_t>(in[x] * in[x] + add));
        }
      }
    };
    const auto r2 = static_cast<std::uint16_t>(r * r);
    int next = 0;  // the next plane to run the x and y passes on
    for (int z = 0; z < nz; ++z) {
      for (; next <= std::min(z + r, nz - 1); ++next)
        xy_pass(next, ring.data() + plane * static_cast<std::size_t>(next % ring_n));
      std::fill(best.begin(), best.end(), cap2);
      for (int dz = -r; dz <= r; ++dz) {
        const int zz = z + dz;
        const auto add = static_cast<std::uint16_t>(dz * dz);
        if (zz < 0 || zz >= nz) {
          for (std::size_t k = 0; k < plane; ++k) best[k] = std::min(best[k], add);
          continue;
        }
        const std::uint16_t* in = ring.data() + plane * static_cast<std::size_t>(zz % ring_n);
        for (std::size_t k = 0; k < plane; ++k)
          best[k] = std::min<std::uint16_t>(best[k], static_cast<std::uint16_t>(in[k] + add));
      }
      std::uint8_t* c = &cells_[plane * static_cast<std::size_t>(z)];
      for (std::size_t k = 0; k < plane; ++k)
        if (!(c[k] & kSolid) && best[k] > r2) c[k] |= kXi;
    }
  }
  // Home's Ξ voxel: home itself, or the nearest Ξ voxel within 2 m with a free line of sight.
  int hx, hy, hz;
  grid_.voxel_of(home_, &hx, &hy, &hz);
  std::uint32_t start = UINT32_MAX;
  if (cells_[grid_.index(hx, hy, hz)] & kXi) {
    start = grid_.index(hx, hy, hz);
  } else {
    const int rm = static_cast<int>(std::ceil(2.0 / grid_.resolution));
    double best = std::numeric_limits<double>::infinity();
    for (int z = std::max(0, hz - rm); z <= std::min(nz - 1, hz + rm); ++z)
      for (int y = std::max(0, hy - rm); y <= std::min(ny - 1, hy + rm); ++y)
        for (int x = std::max(0, hx - rm); x <= std::min(nx - 1, hx + rm); ++x) {
          const std::uint32_t i = grid_.index(x, y, z);
          if (!(cells_[i] & kXi)) continue;
          const double d = (grid_.center(x, y, z) - home_).norm();
          if (d < best && d <= 2.0 && views_->truth.segment_free(home_, grid_.center(x, y, z))) {
            best = d;
            start = i;
          }
        }
    if (start == UINT32_MAX) {
      char b[200];
      std::snprintf(b, sizeof b, ": home %s has no collision-free configuration within 2 m (robot radius %.2f m): the space there is too narrow",
                    fmt_vec(home_).c_str(), robot_radius_);
      *error = name_ + b;
      return false;
    }
    char b[160];
    std::snprintf(b, sizeof b, "home is %.2f m from the collision-free space: geodesics start from %s", best,
                  fmt_vec(grid_.center(start)).c_str());
    notes_.push_back(b);
  }
  home_xi_ = grid_.center(start);
  // Keep home's Ξ component only (6-connected, as the planner's Ξ^E views walk).
  BigBuffer<std::uint32_t> stack(cells_.size());
  std::size_t top = 0;
  constexpr std::uint8_t kSeen = 0x80;
  cells_[start] |= kSeen;
  stack[top++] = start;
  const long sy = nx, sz = static_cast<long>(nx) * ny;
  const long step[6] = {1, -1, sy, -sy, sz, -sz};
  while (top > 0) {
    const std::uint32_t i = stack[--top];
    for (long d : step) {
      const auto j = static_cast<std::uint32_t>(static_cast<long>(i) + d);
      std::uint8_t& c = cells_[j];
      if ((c & (kXi | kSeen)) != kXi) continue;
      c |= kSeen;
      stack[top++] = j;
    }
  }
  xi_voxels_ = 0;
  for (std::uint8_t& c : cells_) {
    if (c & kSeen) {
      c = static_cast<std::uint8_t>(c & ~kSeen);
      ++xi_voxels_;
    } else {
      c = static_cast<std::uint8_t>(c & ~kXi);
    }
  }
  // Most of the free space out of the drone's reach: said, since a mission there explores little
  // and may end at once (geb079.bt at its own 0.08 m: 4 of 480 m³, the scan's gaps between free
  // voxels count as rock; the built-in worlds keep 75–94 %).
  if (xi_voxels_ * 4 < free_voxels_) {
    const double v3 = grid_.resolution * grid_.resolution * grid_.resolution;
    char b[320];
    std::snprintf(b, sizeof b,
                  "the drone (robot radius %.2f m) reaches only %.0f of the %.0f m3 of free space from home "
                  "(Xi, %.1f %%): the rest is narrower than the drone or cut off; a smaller --robot-radius or a "
                  "coarser --resolution may open it",
                  robot_radius_, static_cast<double>(xi_voxels_) * v3, static_cast<double>(free_voxels_) * v3,
                  100.0 * static_cast<double>(xi_voxels_) / static_cast<double>(free_voxels_));
    notes_.push_back(b);
  }
  return true;
}

void World::mark_surface() {
  // From the free side: every solid face neighbour of a free voxel (free voxels are never on the
  // grid's outer layer, so their neighbours are all inside).
  const long sy = grid_.nx, sz = static_cast<long>(grid_.nx) * grid_.ny;
  const long step[6] = {1, -1, sy, -sy, sz, -sz};
  const std::size_t n = cells_.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (cells_[i] & kSolid) continue;
    for (long d : step) {
      std::uint8_t& c = cells_[static_cast<std::size_t>(static_cast<long>(i) + d)];
      if (c & kSolid) c |= kSurface;
    }
  }
}

void World::compute_volume(const std::optional<Aabb>& design_volume, double cut_x) {
  int lo[3] = {INT32_MAX, INT32_MAX, INT32_MAX}, hi[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
  const double res = grid_.resolution;
  for (int z = 0; z < grid_.nz; ++z)
    for (int y = 0; y < grid_.ny; ++y)
      for (int x = 0; x < grid_.nx; ++x) {
        if (cells_[grid_.index(x, y, z)] & kSolid) continue;
        if (design_volume && grid_.center(x, y, z).x() < cut_x) continue;
        const int v[3] = {x, y, z};
        for (int k = 0; k < 3; ++k) {
          lo[k] = std::min(lo[k], v[k]);
          hi[k] = std::max(hi[k], v[k]);
        }
      }
  // One voxel of wall on every side, as voxel corners (multiples of the resolution).
  Aabb v;
  const Aabb gb = grid_.bounds();
  for (int k = 0; k < 3; ++k) {
    v.lo[k] = grid_.origin[k] + res * (lo[k] - 1);
    v.hi[k] = grid_.origin[k] + res * (hi[k] + 2);
  }
  if (design_volume) {
    v.lo = v.lo.cwiseMin(design_volume->lo);
    v.hi = v.hi.cwiseMax(design_volume->hi);
    v.lo.x() = std::max(v.lo.x(), cut_x);
  }
  // Snap to voxel corners and clip to the grid.
  for (int k = 0; k < 3; ++k) {
    v.lo[k] = grid_.origin[k] + res * std::floor((v.lo[k] - grid_.origin[k]) / res + 1e-9);
    v.hi[k] = grid_.origin[k] + res * std::ceil((v.hi[k] - grid_.origin[k]) / res - 1e-9);
  }
  volume_.lo = v.lo.cwiseMax(gb.lo);
  volume_.hi = v.hi.cwiseMin(gb.hi);
}

// ---------------------------------------------------------------------------------------------

double explored_fraction(const World& world, const planner::PlannerMap& map) {
  const auto& obs = world.observable();
  if (obs.empty()) return 0.0;
  const auto& wg = world.grid();
  const auto& mg = map.grid();
  std::size_t known = 0;
  const double rel = std::abs(wg.resolution - mg.resolution) / wg.resolution;
  const Vec3 off = (wg.origin - mg.origin) / wg.resolution;
  const bool aligned = rel < 1e-9 && (off - off.array().round().matrix()).cwiseAbs().maxCoeff() < 1e-6;
  if (aligned) {
    const int ox = static_cast<int>(std::lround(off.x())), oy = static_cast<int>(std::lround(off.y())),
              oz = static_cast<int>(std::lround(off.z()));
    for (std::uint32_t i : obs) {
      int x, y, z;
      wg.coords(i, &x, &y, &z);
      x += ox;
      y += oy;
      z += oz;
      if (mg.in_bounds(x, y, z) && map.state(mg.index(x, y, z)) != planner::Occupancy::kUnknown) ++known;
    }
  } else {
    for (std::uint32_t i : obs)
      if (map.state_at(wg.center(i)) != planner::Occupancy::kUnknown) ++known;
  }
  return static_cast<double>(known) / static_cast<double>(obs.size());
}

}  // namespace tape::hil
