// The exact test world against independent methods: segments against dense sampling and the
// entry point, triangles (SAT) against Sutherland–Hodgman clipping of the triangle by the box's
// six slabs, and the sweep primitive against sampling of its quadrilateral.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <vector>

#include "box_world.h"
#include "random_world.h"
#include "tape/planner/sweep.h"
#include "tape/rt/prng.h"

using namespace tape;
using planner::Aabb;
using planner::Vec3;
using test::Box;
using test::BoxWorld;

namespace {

Vec3 rand_vec(rt::Rng& r, double lo, double hi) {
  return test::uniform_in(r, Vec3::Constant(lo), Vec3::Constant(hi));
}

Box random_box(rt::Rng& r, bool oriented) {
  BoxWorld w(Aabb{Vec3::Constant(-10), Vec3::Constant(10)}, 0.1);
  const Vec3 c = rand_vec(r, -1.0, 1.0);
  const Vec3 h = test::uniform_in(r, Vec3::Constant(0.2), Vec3::Constant(1.5));
  if (oriented) {
    const double yaw = r.uniform(0, 3);
    const double pitch = r.uniform(0, 3);
    const Eigen::Matrix3d rot =
        (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()))
            .toRotationMatrix();
    w.add_obb(c, h, rot);
  } else {
    w.add_box(c - h, c + h);
  }
  return w.boxes()[0];
}

// Clips a convex polygon (box frame) by the six faces of [−h, h]; non-empty iff they intersect.
bool clip_intersects(std::vector<Vec3> poly, const Vec3& h) {
  for (int k = 0; k < 3; ++k) {
    for (int s = -1; s <= 1; s += 2) {
      std::vector<Vec3> out;
      auto inside = [&](const Vec3& p) { return s * p[k] <= h[k]; };
      for (std::size_t i = 0; i < poly.size(); ++i) {
        const Vec3& a = poly[i];
        const Vec3& b = poly[(i + 1) % poly.size()];
        const bool ia = inside(a), ib = inside(b);
        if (ia) out.push_back(a);
        if (ia != ib) {
          const double t = (s * h[k] - a[k]) / (b[k] - a[k]);
          out.push_back(a + t * (b - a));
        }
      }
      poly.swap(out);
      if (poly.empty()) return false;
    }
  }
  return true;
}

Vec3 to_frame(const Box& b, const Vec3& p) { return b.axes.transpose() * (p - b.center); }

}  // namespace

TEST(BoxWorld, SegmentSlabMatchesSamplingAndEntryPoint) {
  rt::Rng rng(11);
  int hits = 0;
  for (int n = 0; n < 4000; ++n) {
    const Box box = random_box(rng, n % 2 == 1);
    const Vec3 a = rand_vec(rng, -3, 3), b = rand_vec(rng, -3, 3);
    double t0 = 0, t1 = 0;
    const bool hit = BoxWorld::segment_box(box, a, b, &t0, &t1);
    bool sampled = false;
    for (int i = 0; i <= 2000 && !sampled; ++i) sampled = box.contains(a + (i / 2000.0) * (b - a));
    if (sampled) {
      EXPECT_TRUE(hit) << n;
    }
    if (hit) {
      ++hits;
      ASSERT_LE(t0, t1);
      EXPECT_TRUE(box.contains(a + (0.5 * (t0 + t1)) * (b - a))) << n;
      // Just before the entry is outside (unless the segment starts inside).
      if (t0 > 1e-6) {
        EXPECT_FALSE(box.contains(a + (t0 - 1e-6) * (b - a))) << n;
      }
      if (t1 < 1 - 1e-6) {
        EXPECT_FALSE(box.contains(a + (t1 + 1e-6) * (b - a))) << n;
      }
    }
  }
  EXPECT_GT(hits, 500);  // the sample is not trivially all-miss
}

TEST(BoxWorld, TriangleSatMatchesClipping) {
  rt::Rng rng(12);
  int hits = 0, misses = 0;
  for (int n = 0; n < 20000; ++n) {
    const Box box = random_box(rng, n % 2 == 1);
    const Vec3 a = rand_vec(rng, -3, 3), b = rand_vec(rng, -3, 3), c = rand_vec(rng, -3, 3);
    const bool sat = BoxWorld::triangle_box(box, a, b, c);
    const bool clip =
        clip_intersects({to_frame(box, a), to_frame(box, b), to_frame(box, c)}, box.half);
    EXPECT_EQ(sat, clip) << n;
    (sat ? hits : misses)++;
  }
  EXPECT_GT(hits, 2000);
  EXPECT_GT(misses, 2000);
}

TEST(BoxWorld, DegenerateTrianglesAreSegmentsAndPoints) {
  rt::Rng rng(13);
  for (int n = 0; n < 3000; ++n) {
    const Box box = random_box(rng, n % 2 == 1);
    const Vec3 a = rand_vec(rng, -3, 3), b = rand_vec(rng, -3, 3);
    double t0, t1;
    const bool seg = BoxWorld::segment_box(box, a, b, &t0, &t1);
    EXPECT_EQ(BoxWorld::triangle_box(box, a, b, 0.5 * (a + b)), seg) << n;
    EXPECT_EQ(BoxWorld::triangle_box(box, a, a, b), seg) << n;
    EXPECT_EQ(BoxWorld::triangle_box(box, a, a, a), box.contains(a)) << n;
  }
}

TEST(BoxWorld, ClosedBoxesTouchingIsBlocked) {
  BoxWorld w(Aabb{Vec3::Constant(-10), Vec3::Constant(10)}, 0.1);
  w.add_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_FALSE(w.point_free(Vec3(1, 1, 1)));
  EXPECT_FALSE(w.segment_free(Vec3(-1, 1, 0.5), Vec3(2, 1, 0.5)));  // grazes the face y = 1
  EXPECT_TRUE(w.segment_free(Vec3(-1, 1 + 1e-9, 0.5), Vec3(2, 1 + 1e-9, 0.5)));
  EXPECT_FALSE(w.triangle_free(Vec3(2, 2, 2), Vec3(1, 1, 1), Vec3(3, 2, 2)));  // touches a corner
  EXPECT_TRUE(w.triangle_free(Vec3(2, 2, 2), Vec3(1 + 1e-9, 1, 1), Vec3(3, 2, 2)));
}

TEST(BoxWorld, FirstBlockedGivesTheExactEntry) {
  BoxWorld w(Aabb{Vec3::Constant(-10), Vec3::Constant(10)}, 0.1);
  w.add_box(Vec3(2, -1, -1), Vec3(3, 1, 1));
  w.add_box(Vec3(5, -1, -1), Vec3(6, 1, 1));
  Vec3 fe, bl;
  ASSERT_TRUE(w.first_blocked(Vec3(0, 0, 0), Vec3(10, 0, 0), &fe, &bl));
  EXPECT_NEAR(fe.x(), 2.0, 1e-9);
  EXPECT_LT(fe.x(), 2.0);
  EXPECT_TRUE(w.point_free(fe));
  EXPECT_FALSE(w.point_free(bl));
  EXPECT_NEAR(bl.x(), 2.5, 1e-12);
  ASSERT_TRUE(w.first_blocked(Vec3(10, 0, 0), Vec3(0, 0, 0), &fe, &bl));
  EXPECT_NEAR(fe.x(), 6.0, 1e-9);
  EXPECT_FALSE(w.first_blocked(Vec3(0, 2, 0), Vec3(10, 2, 0), &fe, &bl));
  ASSERT_TRUE(w.first_blocked(Vec3(2.5, 0, 0), Vec3(10, 0, 0), &fe, &bl));  // starts inside
  EXPECT_EQ(fe, Vec3(2.5, 0, 0));
}

TEST(BoxWorld, SolidOutsideAttachesToTheWalls) {
  BoxWorld w(Aabb{Vec3::Zero(), Vec3(10, 10, 4)}, 0.1);
  w.set_solid_outside(true);
  EXPECT_TRUE(w.point_free(Vec3(5, 5, 4)));  // the bounds are closed
  EXPECT_FALSE(w.point_free(Vec3(5, 5, 4.01)));
  EXPECT_FALSE(w.segment_free(Vec3(5, 5, 3), Vec3(5, 5, 5)));
  EXPECT_FALSE(w.triangle_free(Vec3(5, 5, 3), Vec3(6, 5, 3), Vec3(5, 5, 5)));
  Vec3 fe, bl;
  ASSERT_TRUE(w.first_blocked(Vec3(5, 5, 2), Vec3(5, 5, 6), &fe, &bl));
  EXPECT_NEAR(fe.z(), 4.0, 1e-9);
  EXPECT_GT(bl.z(), 4.0);
}

TEST(BoxWorld, InflationGrowsEveryFace) {
  BoxWorld w(Aabb{Vec3::Constant(-10), Vec3::Constant(10)}, 0.1);
  w.add_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  const BoxWorld f = w.inflated(0.25);
  EXPECT_TRUE(w.point_free(Vec3(1.2, 0.5, 0.5)));
  EXPECT_FALSE(f.point_free(Vec3(1.2, 0.5, 0.5)));
  EXPECT_TRUE(f.point_free(Vec3(1.3, 0.5, 0.5)));
  EXPECT_FALSE(f.point_free(Vec3(-0.2, -0.2, -0.2)));  // a cube, not a ball: corners grow too
}

// sweep_free with tolerances: when it says free, every sampled point of the triangle outside the
// tolerance regions is free; with zero tolerances it is the exact triangle.
TEST(Sweep, TolerancesLeaveOutOnlyTheirRegions) {
  rt::Rng rng(14);
  int free_count = 0;
  for (int n = 0; n < 3000; ++n) {
    BoxWorld w(Aabb{Vec3::Constant(-10), Vec3::Constant(10)}, 0.1);
    const Vec3 c = rand_vec(rng, -1, 1), h = rand_vec(rng, 0.1, 0.8);
    w.add_box(c - h, c + h);
    const Vec3 pv = rand_vec(rng, -3, 3), p = rand_vec(rng, -3, 3), q = rand_vec(rng, -3, 3);
    EXPECT_EQ(planner::sweep_free(w, pv, p, q, 0, 0), w.triangle_free(pv, p, q));
    const double rp = rng.uniform(0, 0.3), re = rng.uniform(0, 0.3);
    if (!planner::sweep_free(w, pv, p, q, rp, re)) continue;
    ++free_count;
    const planner::SweepQuad s = planner::sweep_quad(pv, p, q, rp, re);
    for (int i = 0; i < 200; ++i) {
      // A point of the quadrilateral (it is what was tested), sampled on segments n_x–f_x.
      const double u = rng.uniform01(), v = rng.uniform01();
      const Vec3 near = s.v[0] + u * (s.v[3] - s.v[0]);
      const Vec3 far = s.v[1] + u * (s.v[2] - s.v[1]);
      EXPECT_TRUE(w.point_free(near + v * (far - near))) << n;
    }
    // Outside the tolerance regions the full triangle is covered: points at more than rp from the
    // pivot and more than re from the far side are inside the quad, so free.
    for (int i = 0; i < 200; ++i) {
      double u = rng.uniform01(), v = rng.uniform01();
      if (u + v > 1) {
        u = 1 - u;
        v = 1 - v;
      }
      const Vec3 x = pv + u * (p - pv) + v * (q - pv);
      const double dist_far = (x - planner::closest_on_segment(x, p, q)).norm();
      if ((x - pv).norm() > rp + 1e-9 && dist_far > re + 1e-9) {
        EXPECT_TRUE(w.point_free(x)) << n;
      }
    }
  }
  EXPECT_GT(free_count, 300);
}
