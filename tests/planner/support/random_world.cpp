#include "random_world.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace tape::test {

Vec3 uniform_in(rt::Rng& rng, const Vec3& lo, const Vec3& hi) {
  const double x = rng.uniform(lo.x(), hi.x());
  const double y = rng.uniform(lo.y(), hi.y());
  const double z = rng.uniform(lo.z(), hi.z());
  return Vec3(x, y, z);
}

namespace {

Vec3 random_unit(rt::Rng& rng) {
  for (;;) {
    const Vec3 v = uniform_in(rng, Vec3::Constant(-1), Vec3::Constant(1));
    const double n = v.norm();
    if (n > 1e-3 && n <= 1.0) return v / n;
  }
}

bool near_home(const Vec3& lo, const Vec3& hi, const HallSpec& s) {
  const Vec3 c = s.home.cwiseMax(lo).cwiseMin(hi);
  return (c - s.home).norm() < s.home_clearance;
}

}  // namespace

BoxWorld make_hall(rt::Rng& rng, const HallSpec& s) {
  BoxWorld w(Aabb{Vec3::Zero(), s.size}, s.resolution);
  w.set_solid_outside(true);
  auto side = [&](double lo, double hi) { return rng.uniform(lo, hi); };
  for (int i = 0, tries = 0; i < s.pillars && tries < 1000; ++tries) {
    const double sx = side(s.min_side, s.max_side), sy = side(s.min_side, s.max_side);
    const double x = rng.uniform(0.0, s.size.x() - sx), y = rng.uniform(0.0, s.size.y() - sy);
    const Vec3 lo(x, y, 0.0), hi(x + sx, y + sy, s.size.z());
    if (near_home(lo, hi, s)) continue;
    if (s.pillar_gap >= 0.0) {
      bool clash = false;
      for (const Box& o : w.boxes())
        clash |= lo.x() - s.pillar_gap < o.aabb.hi.x() && o.aabb.lo.x() < hi.x() + s.pillar_gap &&
                 lo.y() - s.pillar_gap < o.aabb.hi.y() && o.aabb.lo.y() < hi.y() + s.pillar_gap;
      if (clash) continue;
    }
    w.add_box(lo, hi);
    ++i;
  }
  for (int i = 0, tries = 0; i < s.beams && tries < 1000; ++tries) {
    const double a = side(s.beam_min, s.beam_max), b = side(s.beam_min, s.beam_max);
    const double z = rng.uniform(0.5, s.size.z() - 0.5 - b);
    Vec3 lo, hi;
    if (rng.below(2) == 0) {
      const double y = rng.uniform(0.0, s.size.y() - a);
      lo = Vec3(0.0, y, z);
      hi = Vec3(s.size.x(), y + a, z + b);
    } else {
      const double x = rng.uniform(0.0, s.size.x() - a);
      lo = Vec3(x, 0.0, z);
      hi = Vec3(x + a, s.size.y(), z + b);
    }
    if (near_home(lo, hi, s)) continue;
    w.add_box(lo, hi);
    ++i;
  }
  for (int i = 0, tries = 0; i < s.floating && tries < 1000; ++tries) {
    const Vec3 half = 0.5 * uniform_in(rng, Vec3::Constant(s.min_side), Vec3::Constant(s.max_side));
    const Vec3 c =
        uniform_in(rng, Vec3(half.x(), half.y(), half.z() + 0.5),
                   Vec3(s.size.x() - half.x(), s.size.y() - half.y(), s.size.z() - half.z() - 0.5));
    if (near_home(c - half * 1.8, c + half * 1.8, s)) continue;
    if (i < s.oriented) {
      const double yaw = rng.uniform(0.0, std::numbers::pi), tilt = rng.uniform(-0.5, 0.5);
      const Eigen::Matrix3d r =
          (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(tilt, Vec3::UnitX()))
              .toRotationMatrix();
      w.add_obb(c, half, r);
    } else {
      w.add_box(c - half, c + half);
    }
    ++i;
  }
  return w;
}

std::vector<Vec3> random_flight(const BoxWorld& world, rt::Rng& rng, const Vec3& home,
                                const FlightSpec& spec) {
  const BoxWorld fat = world.inflated(spec.margin);
  const Aabb b = world.bounds();
  const Aabb inner{b.lo + Vec3::Constant(spec.margin), b.hi - Vec3::Constant(spec.margin)};
  auto ok = [&](const Vec3& p, const Vec3& q) {
    return inner.contains(q) && fat.segment_free(p, q);
  };
  auto random_target = [&]() {
    for (;;) {
      const Vec3 t = uniform_in(rng, inner.lo, inner.hi);
      if (fat.point_free(t)) return t;
    }
  };
  std::vector<Vec3> out{home};
  Vec3 p = home;
  Vec3 dir = random_unit(rng);
  Vec3 target = random_target();
  int since_target = 0;
  for (int i = 0; i < spec.steps; ++i) {
    if ((target - p).norm() < 1.0 || ++since_target > 150) {
      target = random_target();
      since_target = 0;
    }
    bool moved = false;
    for (int tries = 0; tries < 30 && !moved; ++tries) {
      const double turn = spec.turn * (1.0 + tries);
      Vec3 d = dir + 0.4 * (target - p).normalized() + turn * random_unit(rng);
      d.normalize();
      const Vec3 q = p + spec.step * d;
      if (ok(p, q)) {
        p = q;
        dir = d;
        moved = true;
      }
    }
    if (!moved) {
      dir = -dir;
      continue;
    }
    out.push_back(p);
  }
  return out;
}

}  // namespace tape::test
