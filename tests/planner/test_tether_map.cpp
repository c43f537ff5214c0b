// The tether model on the planner map (voxel obstacles), not only on exact boxes: wrapping a
// pillar and unwrapping it by flying back must bring the tether back to the straight line.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "map_fixture.h"
#include "tape/planner/tether.h"
#include "tape/rt/prng.h"

using namespace tape;
using namespace tape::planner;
using tape::test::MapFixture;

namespace {

using Hall = tape::test::PillarHall;

struct Model {
  rt::MemoryPlan plan;
  rt::MemoryBlock block;
  TetherModel t;
  Model() {
    TetherModel::plan(plan, {});
    block = rt::MemoryBlock::allocate(plan.total_bytes());
    rt::Carver c(plan, block);
    EXPECT_TRUE(t.init(c, {}));
  }
};

void fly(TetherModel& t, const CollisionSpace& s, const Vec3& a, const Vec3& b, double step = 0.1) {
  const int n = static_cast<int>(std::ceil((b - a).norm() / step));
  for (int k = 1; k <= n; ++k) t.update(s, a + (b - a) * (static_cast<double>(k) / n));
}

}  // namespace

TEST(TetherOnMap, WrapAPillarThenRetraceToStraight) {
  Hall h;
  Model m;
  const Vec3 home(2, 6, 2);
  m.t.reset(home);
  const auto& obs = h.map.obstacles();
  // Out below the pillar, round its far side, back above it: the tether wraps two corners.
  const Vec3 a(10, 3, 2), b(15, 6, 2), c(10, 9, 2);
  fly(m.t, obs, home, a);
  fly(m.t, obs, a, b);
  fly(m.t, obs, b, c);
  const double wrapped = m.t.length();
  EXPECT_GT(m.t.contact_count(), 2u);
  // The taut length round the pillar's corners (11, 5) and (11, 7) from home to c.
  const Vec3 k1(11, 5, 2), k2(11, 7, 2);
  const double expect = (k1 - home).norm() + (k2 - k1).norm() + (c - k2).norm();
  EXPECT_NEAR(wrapped, expect, 0.3);
  // Retrace: back the same way. The tether must come off the pillar again.
  fly(m.t, obs, c, b);
  fly(m.t, obs, b, a);
  fly(m.t, obs, a, home + Vec3(1, 0, 0));
  EXPECT_EQ(m.t.contact_count(), 1u);
  EXPECT_NEAR(m.t.length(), 1.0, 0.05);
}

TEST(TetherOnMap, PredictAlongTheWayBackUnwinds) {
  Hall h;
  Model m, scratch;
  const Vec3 home(2, 6, 2);
  m.t.reset(home);
  const auto& obs = h.map.obstacles();
  const Vec3 a(10, 3, 2), b(15, 6, 2), c(10, 9, 2);
  fly(m.t, obs, home, a);
  fly(m.t, obs, a, b);
  fly(m.t, obs, b, c);
  // A path back the way it came (coarse points: predict must sweep between them).
  const Vec3 back[] = {b, a, home + Vec3(1, 0, 0)};
  const TetherPrediction p = m.t.predict(obs, back, scratch.t);
  ASSERT_TRUE(p.ok);
  EXPECT_EQ(p.end_contacts, 1u);
  EXPECT_NEAR(p.end_length, 1.0, 0.05);
  // Straight home from c, above the pillar: the tether stays wrapped.
  const Vec3 direct[] = {home + Vec3(1, 0, 0)};
  const TetherPrediction q = m.t.predict(obs, direct, scratch.t);
  EXPECT_GT(q.end_contacts, 1u);
  EXPECT_GT(q.end_length, 5.0);
}

namespace {

// A round pillar (voxelised: a staircase of corners), floor to ceiling, radius 2 m at (10, 6).
struct RoundHall : MapFixture {
  RoundHall() : MapFixture(tape::test::box_limits(20, 12, 4, 0.25, 0.5)) {
    fill(Vec3(0, 0, 0), Vec3(20, 12, 4), Occupancy::kOccupied);
    fill(Vec3(0.3, 0.3, 0.3), Vec3(19.7, 11.7, 3.7), Occupancy::kFree);
    const auto& g = map.grid();
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x) {
          const Vec3 c = g.center(x, y, z);
          if (std::hypot(c.x() - 10, c.y() - 6) <= 2.0) map.set(x, y, z, Occupancy::kOccupied);
        }
  }
};

// Points on a circle of radius r round (10, 6) at height z, from angle a0 to a1 (radians).
std::vector<Vec3> arc(double r, double a0, double a1, double z, int n) {
  std::vector<Vec3> v;
  for (int k = 0; k <= n; ++k) {
    const double a = a0 + (a1 - a0) * k / n;
    v.emplace_back(10 + r * std::cos(a), 6 + r * std::sin(a), z);
  }
  return v;
}

}  // namespace

// The local planner's way back (T^t_CPG) does not retrace the flight: it runs at the robot radius
// from the obstacle, round the far side of the pillar the tether wraps. Predicting it must unwind.
TEST(TetherOnMap, PredictAnOffsetRetraceRoundARoundPillarUnwinds) {
  RoundHall h;
  Model m, scratch;
  const Vec3 home(2, 6, 2);
  m.t.reset(home);
  const auto& obs = h.map.obstacles();
  // Out below the pillar, round its far side at 3 m, back above it.
  const auto out = arc(3.0, -M_PI / 2, M_PI / 2, 2.0, 40);
  fly(m.t, obs, home, out.front());
  for (std::size_t i = 1; i < out.size(); ++i) fly(m.t, obs, out[i - 1], out[i]);
  fly(m.t, obs, out.back(), Vec3(6, 9, 2));
  ASSERT_GT(m.t.contact_count(), 2u);
  const double wrapped = m.t.length();
  // Back round the far side, 0.6 m off the pillar, in coarse points (predict sweeps between them).
  std::vector<Vec3> back = arc(2.6, M_PI * 0.75, -M_PI / 2, 2.0, 12);
  back.push_back(home + Vec3(1, 0, 0));
  const TetherPrediction p = m.t.predict(obs, back, scratch.t);
  ASSERT_TRUE(p.ok);
  EXPECT_EQ(p.end_contacts, 1u) << "wrapped " << wrapped;
  EXPECT_NEAR(p.end_length, 1.0, 0.05);
  // The same with the local planner's scratch settings (no sliding per sub-step, long sub-steps).
  TetherConfig fast;
  fast.slide = false;
  fast.step_fraction = 4.0;
  scratch.t.set_config(fast);
  const TetherPrediction f = m.t.predict(obs, back, scratch.t);
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.end_contacts, 1u);
  EXPECT_NEAR(f.end_length, 1.0, 0.05);
}

namespace {

// Two walls floor to ceiling: A (x 6–7, y 4–8) and B (x 9.5–10.5, y 3–7.5).
struct TwoWalls : MapFixture {
  TwoWalls() : MapFixture(tape::test::box_limits(20, 12, 4, 0.25, 0.5)) {
    fill(Vec3(0, 0, 0), Vec3(20, 12, 4), Occupancy::kOccupied);
    fill(Vec3(0.3, 0.3, 0.3), Vec3(19.7, 11.7, 3.7), Occupancy::kFree);
    fill(Vec3(6, 4, 0), Vec3(7, 8, 4), Occupancy::kOccupied);
    fill(Vec3(9.5, 3, 0), Vec3(10.5, 7.5, 4), Occupancy::kOccupied);
  }
};

void hover(TetherModel& t, const CollisionSpace& s, const Vec3& at, int updates) {
  for (int k = 0; k < updates; ++k) t.update(s, at + Vec3(0.02 * (k % 2), 0, 0));
}

}  // namespace

// The string pull skips vertices at rest (nothing near them changed since a slide found nothing
// to do). A map change can free them: when wall A is mapped away, the string must come off it,
// although wall B, nearer the drone, still holds the string's end.
TEST(TetherOnMap, VerticesAtRestSlideAgainWhenTheMapChanges) {
  TwoWalls h;
  Model m;
  const Vec3 home(2, 6, 2);
  m.t.reset(home);
  const auto& obs = h.map.obstacles();
  // Over A's top, down its right side, under B, up B's right side.
  const Vec3 path[] = {Vec3(4, 10, 2), Vec3(8, 10, 2), Vec3(8, 2, 2), Vec3(12, 2, 2), Vec3(12, 6, 2)};
  Vec3 at = home;
  for (const Vec3& p : path) {
    fly(m.t, obs, at, p);
    at = p;
  }
  hover(m.t, obs, at, 400);
  const double wrapped = m.t.length();
  auto near_a = [&]() {
    int n = 0;
    for (const Contact& c : m.t.contacts()) n += c.p.y() > 7.5 && c.p.x() > 5.5 && c.p.x() < 7.5;
    return n;
  };
  ASSERT_GT(near_a(), 0) << "the string should rest on A's top";
  h.fill(Vec3(6, 4, 0), Vec3(7, 8, 4), Occupancy::kFree);
  hover(m.t, obs, at, 400);
  EXPECT_EQ(near_a(), 0);
  // Home straight to B's lower left corner instead of over A: about 3 m shorter.
  EXPECT_LT(m.t.length(), wrapped - 2.5);
  EXPECT_GT(m.t.contact_count(), 1u);  // B still holds it
}

namespace {

// Interior vertices lying on a voxel face's plane: within 1e-4 voxel of it, the obstacle on one
// side and free space on the other (one count per such axis).
int on_face_planes(const TetherModel& t, const CollisionSpace& s) {
  const double d = 1e-4 * s.resolution();
  int n = 0;
  const auto c = t.contacts();
  for (std::size_t i = 1; i < c.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const Vec3 e = d * Vec3::Unit(k);
      n += s.point_free(c[i].p + e) != s.point_free(c[i].p - e);
    }
  return n;
}

// 60 random flights of up to 12 straight legs round the two walls, then a hover: the string's
// vertices on face planes (summed) and its vertices.
std::pair<int, int> random_flights_on_face_planes(double push_off) {
  int on_planes = 0, vertices = 0;
  for (int trial = 0; trial < 60; ++trial) {
    TwoWalls h;
    Model m;
    TetherConfig cfg;
    cfg.pull_push_off = push_off;
    m.t.set_config(cfg);
    const Vec3 home(2, 6, 2);
    m.t.reset(home);
    const auto& obs = h.map.obstacles();
    rt::Rng rng(static_cast<std::uint64_t>(trial), 7);
    Vec3 at = home;
    for (int k = 0; k < 12; ++k) {
      const Vec3 p(rng.uniform(1, 19), rng.uniform(1, 11), rng.uniform(0.5, 3.5));
      if (!obs.point_free(p) || !obs.segment_free(at, p)) continue;
      fly(m.t, obs, at, p);
      at = p;
    }
    hover(m.t, obs, at, 200);
    on_planes += on_face_planes(m.t, obs);
    vertices += static_cast<int>(m.t.contact_count()) - 1;
  }
  return {on_planes, vertices};
}

}  // namespace

// A slide ends where bisection leaves it: often on the plane of a face along which the string
// lies, where rounding decides whether its triangles' rays along that face are free (in
// hall-cluttered seed 16, a vertex at y = −8.5000 on a rack's face let go of the rack the true
// tether stayed over). After each slide a vertex steps pull_push_off voxels off such a plane.
TEST(TetherOnMap, SlidVerticesStepOffFacePlanes) {
  const int off_planes = random_flights_on_face_planes(0.0).first;
  EXPECT_GT(off_planes, 0) << "without the step, the flights should leave some on face planes";
  const auto [on_planes, on_vertices] = random_flights_on_face_planes(TetherConfig{}.pull_push_off);
  EXPECT_EQ(on_planes, 0) << "of " << on_vertices << " vertices";
  EXPECT_GT(on_vertices, 60);
}
