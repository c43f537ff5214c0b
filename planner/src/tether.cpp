#include "tape/planner/tether.h"

#include <algorithm>
#include <cmath>

#include "tape/planner/sweep.h"
#include "tape/rt/assert.h"

namespace tape::planner {

namespace {

// Minimiser t of |a − y| + |y − b| over the line y = x + t·d (|d| = 1): unfold a and b about the
// line; the optimum divides their projections in the ratio of their distances to it.
double line_optimum(const Vec3& a, const Vec3& b, const Vec3& x, const Vec3& d) {
  const Vec3 xa = a - x;
  const Vec3 xb = b - x;
  const double ta = xa.dot(d);
  const double tb = xb.dot(d);
  const double ra = (xa - ta * d).norm();
  const double rb = (xb - tb * d).norm();
  if (ra + rb <= 0.0) return std::clamp(0.0, std::min(ta, tb), std::max(ta, tb));
  return (ta * rb + tb * ra) / (ra + rb);
}

double bend(const Vec3& a, const Vec3& x, const Vec3& b) { return distance(a, x) + distance(x, b); }

}  // namespace

void TetherModel::plan(rt::MemoryPlan& plan, const TetherLimits& limits) {
  plan.add<Contact>("tether.contacts", limits.max_contacts);
  plan.add<Contact>("tether.snapshots", snapshot_levels(limits) * limits.max_contacts);
}

bool TetherModel::init(rt::Carver& carver, const TetherLimits& limits, const TetherConfig& config) {
  Contact* c = carver.take<Contact>("tether.contacts", limits.max_contacts);
  Contact* s =
      carver.take<Contact>("tether.snapshots", snapshot_levels(limits) * limits.max_contacts);
  if (c == nullptr || s == nullptr) return false;
  init(c, s, limits, config);
  return true;
}

void TetherModel::init(Contact* contacts, Contact* snapshots, const TetherLimits& limits,
                       const TetherConfig& config) {
  TAPE_ASSERT(contacts != nullptr && limits.max_contacts >= 2);
  TAPE_ASSERT(snapshots != nullptr || limits.max_relax_depth == 0);
  contacts_ = contacts;
  snapshots_ = snapshots;
  max_contacts_ = limits.max_contacts;
  max_depth_ = limits.max_relax_depth;
  config_ = config;
  reset(Vec3::Zero());
}

void TetherModel::reset(const Vec3& home) {
  contacts_[0] = Contact{home, 0.0, 0.0, 0};
  size_ = 1;
  drone_ = home;
  max_length_ = 0.0;
  stats_ = TetherStats{};
  cursor_ = 1;
  rest_space_ = nullptr;
}

double TetherModel::length() const {
  const Contact& t = contacts_[size_ - 1];
  return t.cost + distance(t.p, drone_);
}

bool TetherModel::copy_state_from(const TetherModel& other) {
  if (&other == this) return true;
  if (other.size_ > max_contacts_) {
    reset(other.home());
    return false;
  }
  for (std::size_t i = 0; i < other.size_; ++i) contacts_[i] = other.contacts_[i];
  size_ = other.size_;
  drone_ = other.drone_;
  max_length_ = other.max_length_;
  stats_ = other.stats_;
  cursor_ = other.cursor_;
  rest_space_ = other.rest_space_;
  rest_revision_ = other.rest_revision_;
  return true;
}

bool TetherModel::sweep(const CollisionSpace& s, const Vec3& pivot, const Vec3& p, const Vec3& q,
                        double rp, double re) {
  stats_.queries += 2;
  return sweep_free(s, pivot, p, q, rp, re);
}

TetherUpdate TetherModel::update(const CollisionSpace& obstacles, const Vec3& wp) {
  const double res = obstacles.resolution();
  res_ = res > 0.0 ? res : 1.0;
  r_ = config_.apex_fraction * res_;
  band_ = config_.band_fraction * res_;
  standoff_ = config_.standoff_fraction * res_;
  ++stats_.updates;

  const Vec3 start = drone_;
  const double d = distance(start, wp);
  const double step_len = std::max(config_.step_fraction * res_, 1e-9);
  double nd = std::ceil(d / step_len);
  std::uint32_t n = 1;
  if (nd > static_cast<double>(config_.max_steps_per_update)) {
    n = std::max<std::uint32_t>(config_.max_steps_per_update, 1);
    ++stats_.step_limit_hits;
  } else if (nd > 1.0) {
    n = static_cast<std::uint32_t>(nd);
  }

  StepCounts c;
  double peak = length();
  for (std::uint32_t j = 1; j <= n; ++j) {
    const Vec3 target =
        j == n ? wp
               : Vec3(start + (static_cast<double>(j) / static_cast<double>(n)) * (wp - start));
    step(obstacles, target, 0, c);
    peak = std::max(peak, length());
  }
  max_length_ = std::max(max_length_, peak);

  TetherUpdate u;
  u.length = length();
  u.max_length = max_length_;
  u.peak_length = peak;
  u.contacts = static_cast<std::uint32_t>(size_);
  u.steps = n;
  u.pushed = c.pushed;
  u.popped = c.popped;
  u.slid = c.slid;
  return u;
}

void TetherModel::step(const CollisionSpace& s, const Vec3& target, std::uint32_t depth,
                       StepCounts& c) {
  if (config_.method == TetherMethod::kStringPull) {
    pull_step(s, target, c);
    return;
  }
  ++stats_.steps;
  if (config_.swept_check) {
    sweep_to(s, target, c);
    const bool popped = relax(s, c);
    if (!popped && config_.intermediate_relaxation && depth < max_depth_ && size_ > 1)
      intermediate(s, depth, c);
  } else {
    chord_to(s, target, c);
  }
  if (depth == 0 && config_.slide && size_ > 1) slide_chain(s, c);
}

// Alg. 1 as printed: relax if the triangle (last, current, WP) is free, else a contact where the
// chord current→WP is first blocked, else intermediate relaxation. No sweep of (current, WP_prev,
// WP): kept to show what the swept check prevents.
void TetherModel::chord_to(const CollisionSpace& s, const Vec3& target, StepCounts& c) {
  drone_ = target;
  if (relax(s, c)) return;
  const Vec3 cur = contacts_[size_ - 1].p;
  const Vec3 ray = target - cur;
  const double len = ray.norm();
  if (len > r_) {
    const Vec3 a = cur + (r_ / len) * ray;
    Vec3 free_end, blocked;
    ++stats_.queries;
    if (s.first_blocked(a, target, &free_end, &blocked)) {
      push_contact(free_end);
      ++c.pushed;
      ++stats_.wraps;
      return;
    }
  }
  if (config_.intermediate_relaxation && max_depth_ > 0 && size_ > 1) intermediate(s, 0, c);
}

// Moves the drone end from drone_ to target with the string pivoting on CP(n), wrapping every
// obstacle the swept triangle meets.
void TetherModel::sweep_to(const CollisionSpace& s, const Vec3& target, StepCounts& c) {
  Vec3 d0 = drone_;
  const double gap_stop = config_.bisection_precision * res_;
  for (std::uint32_t w = 0;; ++w) {
    const Vec3 pv = contacts_[size_ - 1].p;
    if (sweep(s, pv, d0, target, r_, 0.0)) break;
    if (w == config_.max_wraps_per_step) {
      ++stats_.wrap_limit_hits;
      break;
    }
    // Largest free sweep parameter: [0, lo] is free, [0, hi] is not.
    const Vec3 dd = target - d0;
    const double len = dd.norm();
    double lo = 0.0;
    double hi = 1.0;
    for (std::uint32_t b = 0; b < config_.max_bisections && (hi - lo) * len > gap_stop; ++b) {
      const double mid = 0.5 * (lo + hi);
      if (sweep(s, pv, d0, d0 + mid * dd, r_, 0.0))
        lo = mid;
      else
        hi = mid;
    }
    // lo == 0 with the current segment already blocked: its contact had slid off the corner (the
    // string lifted off while the drone was on the other side) and the drone swung back, so the
    // segment clips the pivot's own obstacle just beyond the apex ball. Same treatment below.
    if (lo == 0.0 && !sweep(s, pv, d0, d0, r_, 0.0)) ++stats_.rewraps;
    const Vec3 dlo = d0 + lo * dd;
    Vec3 dhi = d0 + hi * dd;
    Vec3 fe, bl;
    stats_.queries += 1;
    bool found = s.first_blocked(dhi, pv, &fe, &bl);
    // A grazing touch can be blocked for the triangle test and free for the segment test at the
    // last bit; open the bracket until the segment itself is blocked.
    for (double gap = std::max(hi - lo, 1e-12); !found && hi < 1.0; gap *= 8.0) {
      hi = std::min(1.0, lo + gap);
      dhi = d0 + hi * dd;
      stats_.queries += 1;
      found = s.first_blocked(dhi, pv, &fe, &bl);
    }
    // Where the nearly-touching segment pv→dhi leaves the first obstacle met walking from the
    // drone's end to the pivot, carried over to the free segment pv→dlo (so the contact itself is
    // free). At a corner the blocked interval shrinks onto the corner with the bisection gap and
    // its drone-side end is the safe side for the next sweeps from the contact; when the string
    // comes to lie along a face (the pivot on the face's plane) the interval spans the face and
    // the string first touches its far end; when the pivot's own obstacle clips next to it (a
    // lifted contact swung back, or a clip right at the apex ball) its exit is the corner to
    // re-wrap.
    const Vec3 u = dhi - pv;
    const double ul = u.norm();
    if (ul <= 2.0 * band_ || !found) {
      // Blocked on the drone's own path only: nothing sensible to wrap.
      ++stats_.invalid_sweeps;
      break;
    }
    const double tau = distance(fe, pv) / ul;
    if (tau * ul <= band_) {
      ++stats_.invalid_sweeps;
      break;
    }
    push_contact(pv + tau * (dlo - pv));
    stand_off(s, size_ - 1, dlo);
    ++c.pushed;
    ++stats_.wraps;
    d0 = dlo;
  }
  drone_ = target;
}

// Multi-relaxation: pop CP(n) while the string can slide off it.
bool TetherModel::relax(const CollisionSpace& s, StepCounts& c) {
  bool any = false;
  while (size_ > 1) {
    if (!sweep(s, contacts_[size_ - 2].p, contacts_[size_ - 1].p, drone_, r_, band_)) break;
    pop_contact();
    ++c.popped;
    ++stats_.relaxations;
    any = true;
  }
  return any;
}

// Alg. 1 lines 15–18 with the ray RC = CP(n) → drone: when the string may start to slip along the
// ray, drop CP(n) and fly the drone virtually along the ray (RC(1) first), so the obstacle is
// re-wrapped where the string now rests. Kept only if the tether got shorter.
bool TetherModel::intermediate(const CollisionSpace& s, std::uint32_t depth, StepCounts& c) {
  const Vec3 cur = contacts_[size_ - 1].p;
  const Vec3 last = contacts_[size_ - 2].p;
  const Vec3 wp = drone_;
  const Vec3 ray = wp - cur;
  const double len = ray.norm();
  const double h = config_.ray_step_fraction * res_;
  if (len <= h + r_) return false;
  const Vec3 rc1 = cur + (h / len) * ray;
  if (!sweep(s, last, cur, rc1, r_, band_)) return false;
  ++stats_.intermediate_tries;

  Contact* snap = snapshots_ + static_cast<std::size_t>(depth) * max_contacts_;
  const std::size_t snap_size = size_;
  for (std::size_t i = 0; i < size_; ++i) snap[i] = contacts_[i];
  const double before = length();

  pop_contact();
  drone_ = rc1;
  StepCounts vc;
  vc.popped = 1;
  const std::uint32_t n = std::max<std::uint32_t>(config_.ray_points, 1);
  for (std::uint32_t j = 1; j <= n; ++j) {
    const Vec3 target =
        j == n ? wp : Vec3(rc1 + (static_cast<double>(j) / static_cast<double>(n)) * (wp - rc1));
    step(s, target, depth + 1, vc);
  }
  if (length() < before - config_.slide_gain_fraction * res_) {
    ++stats_.intermediate_kept;
    c.pushed += vc.pushed;
    c.popped += vc.popped;
    return true;
  }
  for (std::size_t i = 0; i < snap_size; ++i) contacts_[i] = snap[i];
  size_ = snap_size;
  drone_ = wp;
  return false;
}

// Sliding, after the sweep and relaxations of a sub-step: slide_passes Gauss–Seidel passes from
// the drone back, each contact dropped if the string no longer bends on it. The gain of a slide is
// computed in closed form before any collision query, so contacts with nothing to gain cost
// arithmetic only.
void TetherModel::slide_chain(const CollisionSpace& s, StepCounts& c) {
  for (std::uint32_t pass = 0; pass < config_.slide_passes && size_ > 1; ++pass)
    if (!slide_pass(s, c)) break;
}

bool TetherModel::slide_pass(const CollisionSpace& s, StepCounts& c) {
  std::size_t lowest = size_;
  std::size_t i = size_ - 1;
  for (std::uint32_t n = 0; i >= 1 && n < config_.max_slide_contacts; ++n) {
    // Coincident contacts (slides that converge onto one point of an edge the string came back
    // to, or a slide onto a neighbour) are one contact; a degenerate segment would also stop
    // every slide next to it.
    // Prefer keeping the newer of the two (nearer the drone, placed for the current geometry),
    // but only where the segment that replaces the pair is clear.
    if (distance(contacts_[i].p, contacts_[i - 1].p) < 2.0 * r_) {
      const Vec3 nx = i + 1 == size_ ? drone_ : contacts_[i + 1].p;
      const double rn = i + 1 == size_ ? 0.0 : r_;
      if (i >= 2 && segment_clear(s, contacts_[i - 2].p, contacts_[i].p, r_, band_)) {
        erase_contact(i - 1);
        ++c.popped;
        ++stats_.removals;
        lowest = std::min(lowest, i - 1);
        --i;
        continue;
      }
      if (segment_clear(s, contacts_[i - 1].p, nx, r_, rn)) {
        erase_contact(i);
        ++c.popped;
        ++stats_.removals;
        lowest = std::min(lowest, i);
        if (i >= size_) i = size_ - 1;
        continue;
      }
    }
    {
      // A fold that holds nothing comes off (geometry.h: fold_probe); slides towards the chord
      // cannot free it, as the chord runs back along a leg past the corner the string came round.
      const bool top = i + 1 == size_;
      const Vec3 nx = top ? drone_ : contacts_[i + 1].p;
      Vec3 q;
      if (config_.release_folds && fold_probe(contacts_[i - 1].p, contacts_[i].p, nx, 0.5 * res_, &q) && s.point_free(q) &&
          sweep(s, contacts_[i - 1].p, q, nx, r_, top ? 0.0 : r_)) {
        erase_contact(i);
        ++c.popped;
        ++stats_.removals;
        ++stats_.folds_released;
        lowest = std::min(lowest, i);
        if (i >= size_) i = size_ - 1;
        continue;
      }
    }
    const Slide r = slide_one(s, i);
    if (!r.moved && !r.inserted_left && !r.inserted_right) {
      --i;
      continue;
    }
    ++c.slid;
    ++stats_.slides;
    lowest = std::min(lowest, i);
    if (r.inserted_left || r.inserted_right) c.pushed += r.inserted_left + r.inserted_right;
    if (r.inserted_left) continue;  // the new contact is at i now: slide it next
    const Vec3 b = i + 1 == size_ ? drone_ : contacts_[i + 1].p;
    if (sweep(s, contacts_[i - 1].p, contacts_[i].p, b, r_, band_)) {
      erase_contact(i);
      ++c.popped;
      ++stats_.removals;
    }
    --i;
  }
  if (lowest < size_) recompute_costs(lowest);
  return lowest < size_;
}

// Moves contact i to shorten |CP(i−1) − CP(i)| + |CP(i) − next|: along each world axis (the edges
// of voxels and axis-aligned boxes) and towards its chord, to the one-dimensional optimum (closed
// form) or as far towards it as the swept triangles of both segments allow (bisection: the swept
// area only grows with the move). Where a swept triangle is blocked away from the contact's own
// obstacle, the neighbouring segment has come to rest on an edge: a contact is inserted where it
// touches, as the sweep does for the drone's segment. A direction blocked at once by the
// contact's own obstacle is remembered (Contact::stuck) until the contact moves.
TetherModel::Slide TetherModel::slide_one(const CollisionSpace& s, std::size_t i) {
  Slide out;
  const Vec3 a = contacts_[i - 1].p;
  const bool is_top = i + 1 == size_;
  const Vec3 b = is_top ? drone_ : contacts_[i + 1].p;
  const double rb = is_top ? 0.0 : r_;
  Vec3 x = contacts_[i].p;
  if (distance(a, x) < 2.0 * r_ || distance(x, b) < 2.0 * r_) return out;
  const double min_gain = config_.slide_gain_fraction * res_;
  double f0 = bend(a, x, b);
  for (int k = 0; k < 4; ++k) {
    Vec3 d = Vec3::Zero();
    if (k < 3) {
      d[k] = 1.0;
    } else {
      const Vec3 g = (x - a).normalized() + (x - b).normalized();
      const double gn = g.norm();
      if (gn < 1e-9) break;
      d = -g / gn;
    }
    const double t = line_optimum(a, b, x, d);
    if (f0 - bend(a, x + t * d, b) < min_gain) continue;
    const std::uint8_t bit = static_cast<std::uint8_t>(1u << (k < 3 ? 2 * k + (t < 0 ? 1 : 0) : 6));
    if (contacts_[i].stuck & bit) continue;
    if (move_free(s, a, x, x + t * d, b, rb)) {
      x += t * d;
      f0 = bend(a, x, b);
      out.moved = true;
      continue;
    }
    // Blocked somewhere: probe one apex radius first (the common case is the contact's own
    // obstacle, which needs no bisection), then bisect the largest free move.
    const double probe = t > 0 ? std::min(t, r_) : std::max(t, -r_);
    double lo = 0.0, hi = probe;
    ++stats_.queries;
    if (!s.segment_free(x, x + probe * d)) {
      // Into its own obstacle: remember, until the contact moves.
      contacts_[i].stuck |= bit;
      continue;
    }
    if (move_free(s, a, x, x + probe * d, b, rb)) {
      lo = probe;
      hi = t;
      for (std::uint32_t it = 0; it < config_.max_bisections && std::abs(hi - lo) > band_; ++it) {
        const double mid = 0.5 * (lo + hi);
        (move_free(s, a, x, x + mid * d, b, rb) ? lo : hi) = mid;
      }
    }
    const Vec3 xold = x;
    const Vec3 ylo = x + lo * d;
    const Vec3 yhi = x + hi * d;
    if (f0 - bend(a, ylo, b) >= min_gain) {
      x = ylo;
      f0 = bend(a, x, b);
      out.moved = true;
    }
    // A neighbouring segment touches an obstacle: insert the contact where.
    Vec3 q;
    bool ins = false;
    if (config_.slide_wraps && !sweep(s, b, xold, yhi, rb, band_) && touch(s, b, rb, x, yhi, &q)) {
      contacts_[i].p = x;
      if (insert_contact(i + 1, q)) {
        out.inserted_right = ins = true;
        stand_off(s, i + 1, i + 2 == size_ ? drone_ : contacts_[i + 2].p);
        ++stats_.wraps;
      }
    }
    if (config_.slide_wraps && !sweep(s, a, xold, yhi, r_, band_) && touch(s, a, r_, x, yhi, &q)) {
      contacts_[i].p = x;
      if (insert_contact(i, q)) {
        out.inserted_left = ins = true;
        stand_off(s, i, contacts_[i + 1].p);
        ++stats_.wraps;
      }
    }
    if (ins) {
      const std::size_t self = out.inserted_left ? i + 1 : i;
      contacts_[self].stuck = 0;
      recompute_costs(i);
      return out;
    }
  }
  if (out.moved) {
    contacts_[i].p = x;
    contacts_[i].stuck = 0;
    stand_off(s, i, b);  // a move towards a face ends at the bisection precision from it
  }
  return out;
}

// Where the swept triangle (pivot, x → yhi) first meets an obstacle: the last free point seen from
// the moving end, carried over to the free segment ylo → pivot. False if that is at the moving
// contact itself (its own obstacle) or within the pivot's ball.
bool TetherModel::touch(const CollisionSpace& s, const Vec3& pivot, double rp, const Vec3& ylo,
                        const Vec3& yhi, Vec3* q) {
  const Vec3 u = pivot - yhi;
  const double l = u.norm();
  if (l <= rp + 10.0 * r_) return false;
  Vec3 fe, bl;
  stats_.queries += 2;
  if (!s.first_blocked(yhi, pivot - (rp / l) * u, &fe, &bl)) return false;
  const double f = distance(fe, yhi) / l;
  *q = ylo + f * (pivot - ylo);
  return distance(*q, ylo) > 10.0 * r_ && distance(*q, pivot) > rp + r_ && s.point_free(*q);
}

// A slide x → y of the contact between a and b: the segment it moves along, both swept triangles
// (tolerance: a's apex ball, a band along x→y) and the resulting segments (only small end balls:
// without this, repeated slides could each clip an obstacle inside the band left at their start
// and ratchet a segment into it).
bool TetherModel::move_free(const CollisionSpace& s, const Vec3& a, const Vec3& x, const Vec3& y,
                            const Vec3& b, double rb) {
  ++stats_.queries;
  if (!s.segment_free(x, y)) return false;
  if (!sweep(s, a, x, y, r_, band_) || !sweep(s, b, x, y, rb, band_)) return false;
  return segment_clear(s, a, y, r_, band_) && segment_clear(s, y, b, band_, rb);
}

bool TetherModel::segment_clear(const CollisionSpace& s, const Vec3& p, const Vec3& q, double rp,
                                double rq) {
  const Vec3 d = q - p;
  const double l = d.norm();
  if (l <= rp + rq) return true;
  ++stats_.queries;
  return s.segment_free(p + (rp / l) * d, q - (rq / l) * d);
}

bool TetherModel::insert_contact(std::size_t at, const Vec3& p) {
  TAPE_DASSERT(at >= 1 && at <= size_);
  if (size_ == max_contacts_) {
    ++stats_.contact_overflows;
    return false;
  }
  for (std::size_t k = size_; k > at; --k) contacts_[k] = contacts_[k - 1];
  contacts_[at] = Contact{p, 0.0, 0.0, 0};
  ++size_;
  return true;
}

void TetherModel::stand_off(const CollisionSpace& s, std::size_t i, const Vec3& next) {
  if (standoff_ <= 0.0 || i < 1 || i >= size_) return;
  const Vec3 a = contacts_[i - 1].p;
  const Vec3 x = contacts_[i].p;
  // Away from every face within the standoff along the axes (the faces of voxels and of
  // axis-aligned boxes); a contact at least that clear is left alone, so this is idempotent.
  Vec3 push = Vec3::Zero();
  for (int k = 0; k < 3; ++k) {
    Vec3 e = Vec3::Zero();
    e[k] = standoff_;
    stats_.queries += 2;
    if (!s.point_free(x + e)) push[k] -= standoff_;
    if (!s.point_free(x - e)) push[k] += standoff_;
  }
  if (push.isZero()) return;
  const Vec3 y = x + push;
  stats_.queries += 1;
  if (!s.point_free(y)) return;
  const bool top = i + 1 == size_;
  if (!segment_clear(s, a, y, r_, band_) || !segment_clear(s, y, next, band_, top ? 0.0 : r_))
    return;
  contacts_[i].p = y;
}

void TetherModel::push_contact(const Vec3& p) {
  if (size_ < max_contacts_) {
    const Contact& t = contacts_[size_ - 1];
    contacts_[size_] = Contact{p, t.cost + distance(t.p, p), 0.0, 0};
    ++size_;
    return;
  }
  // Full: the new contact replaces CP(n); CP(n)'s share of the length is folded into it so that
  // L through the forgotten point stays right.
  Contact& t = contacts_[size_ - 1];
  const Contact& prev = contacts_[size_ - 2];
  t.absorbed += distance(prev.p, t.p) + distance(t.p, p) - distance(prev.p, p);
  t.cost += distance(t.p, p);
  t.p = p;
  t.stuck = 0;
  ++stats_.contact_overflows;
}

// A dropped contact's folded length (non-zero only after an overflow) stays in the tether: it
// moves to the next contact, or down to the previous one when the top is popped, so L stays
// conservative in degraded mode.
void TetherModel::pop_contact() {
  TAPE_DASSERT(size_ > 1);
  const double absorbed = contacts_[size_ - 1].absorbed;
  --size_;
  if (absorbed != 0.0) {
    contacts_[size_ - 1].absorbed += absorbed;
    contacts_[size_ - 1].cost += absorbed;
  }
}

void TetherModel::erase_contact(std::size_t i) {
  TAPE_DASSERT(i >= 1 && i < size_);
  if (i + 1 == size_) {
    pop_contact();
    return;
  }
  const double absorbed = contacts_[i].absorbed;
  for (std::size_t k = i; k + 1 < size_; ++k) contacts_[k] = contacts_[k + 1];
  --size_;
  contacts_[i].absorbed += absorbed;
}

void TetherModel::recompute_costs(std::size_t from) {
  contacts_[0].cost = contacts_[0].absorbed;
  for (std::size_t i = std::max<std::size_t>(from, 1); i < size_; ++i)
    contacts_[i].cost = contacts_[i - 1].cost + distance(contacts_[i - 1].p, contacts_[i].p) +
                        contacts_[i].absorbed;
}

// ---- kStringPull ------------------------------------------------------------------------------
// The string is the polyline home = vertex(0), …, vertex(size_ − 1), drone = vertex(size_). Each
// sub-step appends the new drone position (the old one becomes a vertex: a free point the string
// really passed), then removes vertices whose triangle with their neighbours is free (the string
// sweeps exactly that area when it straightens) and slides the vertex next to the drone, and one
// more by round robin, towards its neighbours' chord and along its two segments as far as both
// swept triangles stay free (bisection). Every change sweeps only free area, so the string keeps
// the homotopy of the flown path; vertices stay in free space, so a string can always come off
// an obstacle it no longer bends on. Each slide shortens it; over sub-steps the vertices settle on
// the corners and edges the string wraps.

bool TetherModel::pull_tri(const CollisionSpace& s, const Vec3& a, const Vec3& b, const Vec3& c,
                           int* budget) {
  --*budget;
  ++stats_.queries;
  return s.triangle_free(a, b, c);
}

void TetherModel::pull_unrest(std::size_t i) {
  for (std::size_t k = i > 1 ? i - 1 : 1; k <= i + 1 && k < size_; ++k) contacts_[k].rest = false;
}

void TetherModel::pull_check_space(const CollisionSpace& s) {
  if (&s == rest_space_ && s.revision() == rest_revision_) return;
  for (std::size_t k = 0; k < size_; ++k) contacts_[k].rest = false;
  rest_space_ = &s;
  rest_revision_ = s.revision();
}

void TetherModel::pull_drop(std::size_t i, StepCounts& c) {
  pull_unrest(i);
  erase_contact(i);
  dirty_from_ = std::min(dirty_from_, i);
  ++c.popped;
}

std::size_t TetherModel::pull_relax_back(const CollisionSpace& s, std::size_t i, int* budget,
                                         StepCounts& c) {
  while (i >= 1 && i < size_ && *budget > 0) {
    if (!pull_tri(s, vertex(i - 1), vertex(i), vertex(i + 1), budget)) return i;
    pull_drop(i, c);
    ++stats_.relaxations;
    --i;
  }
  return 0;
}

bool TetherModel::pull_release_span(const CollisionSpace& s, std::size_t i, int* budget, StepCounts& c) {
  // Runs among contacts 1 … size_ − 1 (never home, never the drone).
  std::size_t lo = 0;
  const std::size_t len = find_fold_run(
      i, size_ - 1, res_, [&](std::size_t k) -> const Vec3& { return vertex(k); }, [&] { return *budget <= 1; },
      [&](const Vec3& q) { return s.point_free(q); },
      [&](const Vec3& x, const Vec3& y, const Vec3& z) { return *budget > 0 && pull_tri(s, x, y, z, budget); }, &lo);
  if (len == 0) return false;
  for (std::size_t k = 0; k < len; ++k) pull_drop(lo, c);
  stats_.removals += len;
  ++stats_.folds_released;
  return true;
}

bool TetherModel::pull_slide(const CollisionSpace& s, std::size_t i, int* budget, StepCounts& c,
                             bool drop_blocked) {
  if (i < 1 || i >= size_) return false;
  // Nothing has changed since a slide of this vertex found nothing to do: it would find nothing
  // again (the drone, never resting, is always the last vertex's neighbour).
  if (contacts_[i].rest && i + 1 < size_) return false;
  const Vec3 a = vertex(i - 1), b = vertex(i + 1);
  const double eps = 1e-3 * res_;
  // A fold that holds nothing: sliding towards the chord cannot free it (the chord runs back
  // along a leg, and the move grazes the corner the string came round).
  Vec3 q;
  const bool fold = config_.pull_release_folds && fold_probe(a, contacts_[i].p, b, 0.5 * res_, &q);
  const bool fold_untried = fold && *budget <= 1;
  if (fold && !fold_untried && s.point_free(q) && pull_tri(s, a, q, b, budget)) {
    pull_drop(i, c);
    ++stats_.removals;
    ++stats_.folds_released;
    return true;
  }
  if (config_.pull_release_folds && !fold_untried && pull_release_span(s, i, budget, c)) return true;
  const Vec3 targets[3] = {closest_on_segment(contacts_[i].p, a, b), a, b};
  const std::uint32_t slid_before = c.slid;
  for (int k = 0; k < 3 && *budget > 0; ++k) {
    const Vec3& t = targets[k];
    const Vec3 x = contacts_[i].p;
    if ((t - x).norm() < eps) continue;
    // Moving along a segment towards its far end sweeps nothing of that segment's triangle (it
    // is a piece of the segment, free already): not checked again, where rounding alone could
    // decide on a grazed corner.
    auto ok = [&](const Vec3& y) {
      return (k == 1 || pull_tri(s, a, x, y, budget)) && (k == 2 || pull_tri(s, x, b, y, budget));
    };
    // Halvings until the move is known to pull_precision (at most pull_bisections).
    const double span = (t - x).norm() / (config_.pull_precision * res_);
    const int halvings = span > 1.0 ? std::min(static_cast<int>(config_.pull_bisections),
                                               static_cast<int>(std::ceil(std::log2(span))))
                                    : 0;
    // The smallest move first: the triangle to a shorter move lies inside the one to a longer
    // move (same apex and base point), so if the smallest is blocked the whole move and every
    // bisection would be, and a vertex resting on its corner costs one check, not halvings + 2.
    double lo = 0.0;
    const bool resting = halvings > 0 && !ok(x + std::ldexp(1.0, -halvings) * (t - x));
    if (!resting && ok(t)) {
      lo = 1.0;
    } else if (!resting && halvings > 0) {
      double hi = 1.0;
      for (int n = 0; n < halvings && *budget > 0; ++n) {
        const double mid = 0.5 * (lo + hi);
        (ok(x + mid * (t - x)) ? lo : hi) = mid;
      }
    }
    if (lo > 0.0) {
      contacts_[i].p = x + lo * (t - x);
      pull_unrest(i);
      dirty_from_ = std::min(dirty_from_, i);
      ++stats_.slides;
      ++c.slid;
    }
  }
  // Off the faces, as the true tether does (hil/src/sim/true_tether.cpp): bisection leaves a
  // vertex slid onto an edge on a face's plane, or a rounding error beside it, where whether a
  // ray of its triangles along that face is free is decided by rounding. It steps pull_push_off
  // voxels away along each axis where one side is blocked and the other is not, checked as any
  // move is (hall-cluttered seed 16: a vertex on a rack's face plane let go of the rack).
  if (config_.pull_push_off > 0.0 && *budget > 2) {
    const double d = config_.pull_push_off * res_;
    const Vec3 x = contacts_[i].p;
    Vec3 y = x;
    for (int k = 0; k < 3; ++k) {
      const Vec3 e = d * Vec3::Unit(k);
      const bool up = s.point_free(y + e), down = s.point_free(y - e);
      if (up != down) y += up ? e : -e;
    }
    if ((y - x).squaredNorm() > 0.0 && s.point_free(y) && pull_tri(s, a, x, y, budget) &&
        pull_tri(s, x, b, y, budget)) {
      contacts_[i].p = y;
      pull_unrest(i);
      dirty_from_ = std::min(dirty_from_, i);
      ++c.slid;
      ++stats_.pushes;
    }
  }
  // Collapsed onto a neighbour or straightened: drop it if its chord triangle is free (not asked
  // again when nothing moved and the caller has just found it blocked).
  if (drop_blocked && c.slid == slid_before) return false;
  if (*budget > 0) {
    if (pull_tri(s, a, contacts_[i].p, b, budget)) {
      pull_drop(i, c);
      ++stats_.removals;
      return true;
    }
    // The whole slide ran and moved nothing: at rest until something near it changes.
    if (c.slid == slid_before && !fold_untried && i + 1 < size_) contacts_[i].rest = true;
  }
  return false;
}

void TetherModel::pull_step(const CollisionSpace& s, const Vec3& target, StepCounts& c) {
  ++stats_.steps;
  if ((target - drone_).squaredNorm() <= 0.0) return;
  int budget = static_cast<int>(std::max<std::uint32_t>(config_.pull_checks_per_step, 4));
  pull_check_space(s);
  dirty_from_ = size_;
  std::size_t blocked = 0;  // the vertex whose drop the relaxation found blocked (0: none)
  if (size_ == 1 && (drone_ - contacts_[0].p).squaredNorm() <= 0.0) {
    drone_ = target;  // leaving home: nothing to keep
  } else {
    const std::size_t before = size_;
    push_contact(drone_);
    pull_unrest(size_ - 1);
    dirty_from_ = std::min(dirty_from_, size_ - 1);
    drone_ = target;
    blocked = pull_relax_back(s, size_ - 1, &budget, c);
    if (size_ > before) {
      ++stats_.wraps;
      ++c.pushed;
    }
  }
  // The vertex next to the drone moves most: slid every sub-step; one more by round robin.
  if (size_ > 1 && budget > 0) {
    const std::size_t last = size_ - 1;
    if (pull_slide(s, last, &budget, c, blocked == last) && last >= 2)
      pull_relax_back(s, last - 1, &budget, c);
  }
  if (config_.slide && size_ > 2 && budget > 0) {
    if (cursor_ < 1 || cursor_ + 1 >= size_) cursor_ = 1;  // all but the last vertex
    const std::size_t i = cursor_++;
    if (pull_slide(s, i, &budget, c) && i >= 2) pull_relax_back(s, i - 1, &budget, c);
  }
  if (budget <= 0) ++stats_.pull_budget_hits;
  recompute_costs(dirty_from_);
}

void TetherModel::pull_settle(const CollisionSpace& s, std::uint32_t passes) {
  StepCounts c;
  pull_check_space(s);
  const double per_slide = 3.0 * (2.0 + 2.0 * config_.pull_bisections) + 4.0;
  for (std::uint32_t pass = 0; pass < passes && size_ > 1; ++pass) {
    const double before = length();
    int budget = static_cast<int>(std::min(1e9, per_slide * static_cast<double>(size_)));
    dirty_from_ = size_;
    for (std::size_t i = size_ - 1; i >= 1 && budget > 0; --i) pull_slide(s, i, &budget, c);
    recompute_costs(dirty_from_);
    if (before - length() < 1e-6) break;
  }
}

void TetherModel::settle(const CollisionSpace& obstacles, std::uint32_t passes) {
  if (config_.method == TetherMethod::kStringPull) {
    const double res = obstacles.resolution();
    res_ = res > 0.0 ? res : 1.0;
    pull_settle(obstacles, passes);
    return;
  }
  StepCounts c;
  for (std::uint32_t k = 0; k < passes && size_ > 1; ++k)
    if (!slide_pass(obstacles, c)) break;
}

TetherPrediction TetherModel::predict(const CollisionSpace& obstacles, std::span<const Vec3> path,
                                      TetherModel& scratch) const {
  TetherPrediction p;
  if (!scratch.copy_state_from(*this)) return p;
  double mx = scratch.length();
  for (const Vec3& w : path) mx = std::max(mx, scratch.update(obstacles, w).peak_length);
  if (!scratch.config_.slide) scratch.settle(obstacles, 4);
  p.max_length = mx;
  p.end_length = scratch.length();
  p.end_contacts = static_cast<std::uint32_t>(scratch.size_);
  p.degraded = scratch.stats_.contact_overflows > stats_.contact_overflows ||
               scratch.stats_.wrap_limit_hits > stats_.wrap_limit_hits;
  p.ok = true;
  return p;
}

}  // namespace tape::planner
