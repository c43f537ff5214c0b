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
  plan.add<Contact>("tether.snapshots",
                    static_cast<std::size_t>(limits.max_relax_depth) * limits.max_contacts);
}

bool TetherModel::init(rt::Carver& carver, const TetherLimits& limits, const TetherConfig& config) {
  Contact* c = carver.take<Contact>("tether.contacts", limits.max_contacts);
  Contact* s = carver.take<Contact>(
      "tether.snapshots", static_cast<std::size_t>(limits.max_relax_depth) * limits.max_contacts);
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
  contacts_[0] = Contact{home, 0.0, 0.0};
  size_ = 1;
  drone_ = home;
  max_length_ = 0.0;
  stats_ = TetherStats{};
}

double TetherModel::length() const {
  const Contact& t = contacts_[size_ - 1];
  return t.cost + distance(t.p, drone_);
}

bool TetherModel::copy_state_from(const TetherModel& other) {
  if (&other == this) return true;
  config_ = other.config_;
  if (other.size_ > max_contacts_) {
    reset(other.home());
    return false;
  }
  for (std::size_t i = 0; i < other.size_; ++i) contacts_[i] = other.contacts_[i];
  size_ = other.size_;
  drone_ = other.drone_;
  max_length_ = other.max_length_;
  stats_ = other.stats_;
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
        j == n ? wp : Vec3(start + (static_cast<double>(j) / static_cast<double>(n)) * (wp - start));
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
    if (lo == 0.0 && !sweep(s, pv, d0, d0, r_, 0.0)) {
      // The string's own last segment is blocked: nothing to bisect against.
      ++stats_.invalid_sweeps;
      break;
    }
    const Vec3 dlo = d0 + lo * dd;
    const Vec3 dhi = d0 + hi * dd;
    // Where the nearly-touching segment pv→dhi leaves the obstacle, seen from the drone's end,
    // carried over to the free segment pv→dlo (so the contact itself is free). At a corner the
    // blocked interval shrinks onto the corner with the bisection gap and its drone-side end is
    // the safe side for the next sweeps from the contact; when the string comes to lie along a
    // face (the pivot on the face's plane) the interval spans the face and the string first
    // touches its far end — the drone-side end again.
    const Vec3 u = dhi - pv;
    const double ul = u.norm();
    if (ul <= r_) {
      ++stats_.invalid_sweeps;
      break;
    }
    const Vec3 a = pv + (r_ / ul) * u;
    Vec3 fe1, bl1, fe2, bl2;
    stats_.queries += 1;
    if (!s.first_blocked(a, dhi, &fe1, &bl1)) {
      // The sweep is blocked at hi but that segment is not: the drone's own path touches an
      // obstacle. Nothing sensible to wrap.
      ++stats_.invalid_sweeps;
      break;
    }
    const double t1 = distance(fe1, pv) / ul;
    double tau = t1;
    stats_.queries += 1;
    if (s.first_blocked(dhi, a, &fe2, &bl2)) tau = std::max(t1, distance(fe2, pv) / ul);
    if (tau > t1) {
      // Two obstacles touched at once: wrap the nearer one first, at its own far end.
      const Vec3 mid = pv + (0.5 * (t1 + tau)) * u;
      stats_.queries += 2;
      Vec3 fe3, bl3;
      if (s.point_free(mid) && s.first_blocked(mid, a, &fe3, &bl3)) tau = distance(fe3, pv) / ul;
    }
    push_contact(pv + tau * (dlo - pv));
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

// Slides CP(n), then CP(n−1), … while each one moved, dropping those the string no longer bends on.
void TetherModel::slide_chain(const CollisionSpace& s, StepCounts& c) {
  std::size_t lowest = size_;
  std::size_t i = size_ - 1;
  for (std::uint32_t k = 0; i >= 1 && k < config_.max_slide_contacts; ++k, --i) {
    if (!slide_one(s, i)) break;
    ++c.slid;
    ++stats_.slides;
    lowest = i;
    const Vec3 b = i + 1 == size_ ? drone_ : contacts_[i + 1].p;
    if (sweep(s, contacts_[i - 1].p, contacts_[i].p, b, r_, band_)) {
      erase_contact(i);
      ++c.popped;
      ++stats_.removals;
    }
  }
  if (lowest < size_) recompute_costs(lowest);
}

// Moves contact i to shorten |CP(i−1) − CP(i)| + |CP(i) − next|: along each world axis to the
// one-dimensional optimum (closed form), halving the move until both swept triangles are free;
// once it moved, also towards its chord.
bool TetherModel::slide_one(const CollisionSpace& s, std::size_t i) {
  const Vec3 a = contacts_[i - 1].p;
  const bool is_top = i + 1 == size_;
  const Vec3 b = is_top ? drone_ : contacts_[i + 1].p;
  const double rb = is_top ? 0.0 : r_;
  Vec3 x = contacts_[i].p;
  if (distance(a, x) < 2.0 * r_ || distance(x, b) < 2.0 * r_) return false;
  const double min_gain = config_.slide_gain_fraction * res_;
  double f0 = bend(a, x, b);
  bool moved = false;
  for (int k = 0; k < 4; ++k) {
    Vec3 d = Vec3::Zero();
    if (k < 3) {
      d[k] = 1.0;
    } else {
      if (!moved) break;
      const Vec3 g = (x - a).normalized() + (x - b).normalized();
      const double gn = g.norm();
      if (gn < 1e-12) break;
      d = -g / gn;
    }
    double t = line_optimum(a, b, x, d);
    for (std::uint32_t h = 0; h <= config_.slide_halvings; ++h, t *= 0.5) {
      const Vec3 y = x + t * d;
      const double f1 = bend(a, y, b);
      if (f0 - f1 < min_gain) break;  // convex along the line: shorter moves gain less
      if (move_free(s, a, x, y, b, rb)) {
        x = y;
        f0 = f1;
        moved = true;
        break;
      }
    }
  }
  if (moved) contacts_[i].p = x;
  return moved;
}

bool TetherModel::move_free(const CollisionSpace& s, const Vec3& a, const Vec3& x, const Vec3& y,
                            const Vec3& b, double rb) {
  ++stats_.queries;
  if (!s.segment_free(x, y)) return false;
  return sweep(s, a, x, y, r_, band_) && sweep(s, b, x, y, rb, band_);
}

void TetherModel::push_contact(const Vec3& p) {
  if (size_ < max_contacts_) {
    const Contact& t = contacts_[size_ - 1];
    contacts_[size_] = Contact{p, t.cost + distance(t.p, p), 0.0};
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
    contacts_[i].cost =
        contacts_[i - 1].cost + distance(contacts_[i - 1].p, contacts_[i].p) + contacts_[i].absorbed;
}

TetherPrediction TetherModel::predict(const CollisionSpace& obstacles, std::span<const Vec3> path,
                                      TetherModel& scratch) const {
  TetherPrediction p;
  if (!scratch.copy_state_from(*this)) return p;
  double mx = scratch.length();
  for (const Vec3& w : path) mx = std::max(mx, scratch.update(obstacles, w).peak_length);
  p.max_length = mx;
  p.end_length = scratch.length();
  p.end_contacts = static_cast<std::uint32_t>(scratch.size_);
  p.degraded = scratch.stats_.contact_overflows > stats_.contact_overflows ||
               scratch.stats_.wrap_limit_hits > stats_.wrap_limit_hits;
  p.ok = true;
  return p;
}

}  // namespace tape::planner
