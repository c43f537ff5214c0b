#include "tape/planner/sweep.h"

#include <algorithm>
#include <cmath>

namespace tape::planner {

SweepQuad sweep_quad(const Vec3& pivot, const Vec3& p, const Vec3& q, double r_pivot,
                     double r_end) {
  Vec3 dp = p - pivot;
  Vec3 dq = q - pivot;
  double lp = dp.norm();
  double lq = dq.norm();
  // A point on the pivot has no ray of its own: it sweeps along the other one.
  Vec3 up = lp > 0.0 ? Vec3(dp / lp) : Vec3::Zero();
  Vec3 uq = lq > 0.0 ? Vec3(dq / lq) : Vec3::Zero();
  if (lp <= 0.0) up = uq;
  if (lq <= 0.0) uq = up;
  SweepQuad s;
  const double np = std::min(r_pivot, lp);
  const double nq = std::min(r_pivot, lq);
  s.v[0] = pivot + np * up;
  s.v[1] = p - std::min(r_end, lp - np) * up;
  s.v[2] = q - std::min(r_end, lq - nq) * uq;
  s.v[3] = pivot + nq * uq;
  return s;
}

bool sweep_free(const CollisionSpace& space, const Vec3& pivot, const Vec3& p, const Vec3& q,
                double r_pivot, double r_end) {
  if (r_pivot <= 0.0 && r_end <= 0.0) return space.triangle_free(pivot, p, q);
  const SweepQuad s = sweep_quad(pivot, p, q, r_pivot, r_end);
  return space.triangle_free(s.v[0], s.v[1], s.v[2]) && space.triangle_free(s.v[0], s.v[2], s.v[3]);
}

}  // namespace tape::planner
