// Seeded random box worlds and flights through them (tests and benchmarks).
#pragma once

#include <vector>

#include "box_world.h"
#include "tape/rt/prng.h"

namespace tape::test {

struct HallSpec {
  Vec3 size = Vec3(20.0, 16.0, 6.0);  // bounds [0, size]
  int pillars = 8;                    // vertical, floor to ceiling
  int beams = 2;                      // horizontal, wall to wall (along x or y)
  int floating = 0;                   // free-standing boxes
  int oriented = 0;       // of the floating ones, how many are rotated about z (and tilted)
  double min_side = 0.6;  // pillar / box footprint sides
  double max_side = 2.5;
  double beam_min = 0.3;  // beam cross-section sides
  double beam_max = 0.8;
  double resolution = 0.1;
  Vec3 home = Vec3(1.0, 1.0, 1.0);
  double home_clearance = 1.5;  // no obstacle within this of home
  double pillar_gap = -1.0;     // >= 0: pillars at least this far apart (disjoint footprints)
};

// A point uniform in the box [lo, hi], drawing x, then y, then z. Never draw several numbers in one
// argument list: their order is unspecified (GCC orders them differently on x86-64 and aarch64).
Vec3 uniform_in(rt::Rng& rng, const Vec3& lo, const Vec3& hi);

// A hall with the outside solid, so pillars and beams are attached to floor, ceiling and walls.
BoxWorld make_hall(rt::Rng& rng, const HallSpec& spec);

struct FlightSpec {
  int steps = 400;
  double step = 0.25;   // metres per waypoint
  double margin = 0.3;  // clearance kept from every obstacle and wall
  double turn = 0.35;   // weight of the random turn per step
};

// A smooth-ish random flight from `home` that seeks random targets, every segment free in the
// world inflated by the margin. Starts with home.
std::vector<Vec3> random_flight(const BoxWorld& world, rt::Rng& rng, const Vec3& home,
                                const FlightSpec& spec);

}  // namespace tape::test
