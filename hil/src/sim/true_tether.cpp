#include "sim/true_tether.h"

#include <algorithm>
#include <cmath>

namespace tape::hil {

TrueTether::TrueTether(const planner::CollisionSpace& space, const Vec3& home, const TrueTetherConfig& c)
    : space_(space), cfg_(c) {
  cfg_.max_checks = std::max(cfg_.max_checks, 4);
  cfg_.bisection_steps = std::clamp(cfg_.bisection_steps, 1, 30);
  reset(home);
}

void TrueTether::reset(const Vec3& home) {
  p_.assign(1, home);
  p_.reserve(64);
  cursor_ = 1;
  detour_i_ = 1;
  detour_k_ = 0;
  length_ = max_length_ = 0;
  stats_ = TrueTetherStats{};
}

void TrueTether::assign(const std::vector<Vec3>& polyline) {
  if (polyline.empty()) return;
  reset(polyline.front());
  p_ = polyline;
  update_length();
}

std::vector<Vec3> TrueTether::contacts() const {
  if (p_.size() <= 2) return {};
  return {p_.begin() + 1, p_.end() - 1};
}

bool TrueTether::tri(const Vec3& a, const Vec3& b, const Vec3& c, int* budget) {
  --*budget;
  ++stats_.checks;
  return space_.triangle_free(a, b, c);
}

void TrueTether::relax_back(std::size_t i, int* budget) {
  while (i >= 1 && i + 1 < p_.size() && *budget > 0) {
    if (!tri(p_[i - 1], p_[i], p_[i + 1], budget)) return;
    p_.erase(p_.begin() + static_cast<long>(i));
    ++stats_.removed;
    --i;
  }
}

// A fold over a short run of vertices round i whose loop bounds a free disk (geometry.h:
// fold_run_holds_nothing) comes off whole; the shortest runs first. True if it did.
bool TrueTether::release_span(std::size_t i, int* budget) {
  std::size_t lo = 0;
  const std::size_t len = planner::find_fold_run(
      i, p_.size() - 2, space_.resolution(), [&](std::size_t k) -> const Vec3& { return p_[k]; },
      [&] { return *budget <= 1; }, [&](const Vec3& q) { return space_.point_free(q); },
      [&](const Vec3& x, const Vec3& y, const Vec3& z) { return *budget > 0 && tri(x, y, z, budget); }, &lo);
  if (len == 0) return false;
  p_.erase(p_.begin() + static_cast<long>(lo), p_.begin() + static_cast<long>(lo + len));
  stats_.removed += len;
  ++stats_.span_folds;
  return true;
}

// Slides interior vertex i; true if it was removed.
bool TrueTether::slide(std::size_t i, int* budget) {
  if (i < 1 || i + 1 >= p_.size()) return false;
  const Vec3 a = p_[i - 1], b = p_[i + 1];
  const double eps = 1e-3 * space_.resolution();
  // A fold that holds nothing (sliding towards the chord cannot free it: the chord runs back
  // along a leg, and the move grazes the corner the string came round).
  Vec3 q;
  if (planner::fold_probe(a, p_[i], b, 0.5 * space_.resolution(), &q) && *budget > 1 && space_.point_free(q) &&
      tri(a, q, b, budget)) {
    p_.erase(p_.begin() + static_cast<long>(i));
    ++stats_.removed;
    return true;
  }
  if (release_span(i, budget)) return true;
  const Vec3 targets[3] = {planner::closest_on_segment(p_[i], a, b), a, b};
  for (int k = 0; k < 3; ++k) {
    const Vec3& t = targets[k];
    if (*budget <= 0) break;
    const Vec3 x = p_[i];
    if ((t - x).norm() < eps) continue;
    // Moving along a segment towards its far end, that segment's swept triangle is degenerate:
    // a piece of the segment itself, free already. It is not checked again: its fan rays would
    // retrace a line that may graze a corner, where rounding alone can decide.
    auto ok = [&](const Vec3& y) {
      return (k == 1 || tri(a, x, y, budget)) && (k == 2 || tri(x, b, y, budget));
    };
    double lo = 0;
    if (ok(t)) {
      lo = 1;
    } else {
      double hi = 1;
      for (int s = 0; s < cfg_.bisection_steps && *budget > 0; ++s) {
        const double mid = 0.5 * (lo + hi);
        (ok(x + mid * (t - x)) ? lo : hi) = mid;
      }
    }
    if (lo > 0) {
      p_[i] = x + lo * (t - x);
      ++stats_.slides;
    }
  }
  // Off the faces: bisection leaves a vertex slid onto an edge on a face's plane or within 1/256
  // of its move of it, where whether a ray of its triangles along that face is free is decided by
  // rounding; a contact could then neither slide nor be released and stayed on a rock corner for
  // the rest of a mission. So it steps kPushOff voxels away along each axis where one side is
  // blocked and the other is not, checked as any move is. With it the true tether and the model
  // disagree at the end in 2 of 48 missions, not 6 (hil/STUDY_LOG.md).
  if (*budget > 1) {
    const double d = kPushOff * space_.resolution();
    Vec3 y = p_[i];
    for (int k = 0; k < 3; ++k) {
      const Vec3 e = d * Vec3::Unit(k);
      const bool up = space_.point_free(y + e), down = space_.point_free(y - e);
      if (up != down) y += up ? e : -e;
    }
    if ((y - p_[i]).squaredNorm() > 0 && space_.point_free(y) && tri(a, p_[i], y, budget) && tri(p_[i], b, y, budget)) {
      p_[i] = y;
      ++stats_.pushes;
    }
  }
  // Collapsed onto a neighbour, or straightened: drop it if its chord triangle is free.
  if (*budget > 0 && tri(a, p_[i], b, budget)) {
    p_.erase(p_.begin() + static_cast<long>(i));
    ++stats_.removed;
    return true;
  }
  return false;
}

bool TrueTether::detour_release(std::size_t i, int* k, int* budget) {
  if (i < 1 || i + 1 >= p_.size()) return false;
  const double res = space_.resolution();
  while (*k < kDetours && *budget > 0) {
    // Candidate k: a run of n vertices from i, moved to w = p[i] + (1, 2 or 4 voxels) along one of
    // the 26 grid directions (the centre, 13, of the 3×3×3 block skipped).
    constexpr int kDirs = 26, kPerRun = 3 * kDirs;
    static_assert(kDetours == 3 * kPerRun, "runs of 1–3 vertices");
    const std::size_t n = static_cast<std::size_t>(*k / kPerRun + 1);
    const int r = *k % kPerRun / kDirs, d = *k % kDirs, c = d < 13 ? d : d + 1;
    const std::size_t j = i + n - 1;  // the run's last vertex
    bool run = j + 1 < p_.size();
    for (std::size_t m = i + 1; m <= j && run; ++m) run = (p_[m] - p_[i]).norm() <= 4.0 * res;
    if (!run) {  // no such run here: the next run length
      *k = static_cast<int>(n) * kPerRun;
      continue;
    }
    ++*k;
    const Vec3 u = Vec3(c % 3 - 1, c / 3 % 3 - 1, c / 9 - 1).normalized();
    const Vec3 w = p_[i] + (static_cast<double>(1 << r) * res) * u;
    if (!space_.point_free(w)) continue;
    // The run drawn to w sweeps the fan from w over it (the short triangles first), and w then
    // comes off over the chord triangle.
    bool ok = true;
    for (std::size_t m = i; m < j && ok; ++m) ok = *budget > 0 && tri(p_[m], p_[m + 1], w, budget);
    ok = ok && *budget > 0 && tri(p_[j], p_[j + 1], w, budget) && *budget > 0 && tri(p_[i - 1], p_[i], w, budget) &&
         *budget > 0 && tri(p_[i - 1], w, p_[j + 1], budget);
    if (ok) {
      p_.erase(p_.begin() + static_cast<long>(i), p_.begin() + static_cast<long>(j + 1));
      stats_.removed += n;
      ++stats_.detours;
      *k = 0;
      return true;
    }
  }
  return false;
}

void TrueTether::update_length() {
  double l = 0;
  for (std::size_t k = 1; k < p_.size(); ++k) l += (p_[k] - p_[k - 1]).norm();
  length_ = l;
  max_length_ = std::max(max_length_, l);
}

void TrueTether::step(const Vec3& drone) {
  ++stats_.steps;
  if ((drone - p_.back()).norm() < 1e-9) return;
  int budget = cfg_.max_checks;
  if (p_.size() == 1) {
    p_.push_back(drone);
  } else {
    p_.push_back(drone);
    relax_back(p_.size() - 2, &budget);
  }
  // The contact next to the drone moves most: slide it every step; one more by round robin.
  if (p_.size() > 2 && budget > 0) {
    const std::size_t last = p_.size() - 2;
    if (slide(last, &budget) && last - 1 >= 1) relax_back(last - 1, &budget);
  }
  if (p_.size() > 3 && budget > 0) {
    if (cursor_ < 1 || cursor_ + 2 >= p_.size()) cursor_ = 1;  // all but the last contact
    const std::size_t i = cursor_++;
    if (slide(i, &budget)) relax_back(i - 1, &budget);
  }
  if (budget <= 0) ++stats_.out_of_budget;
  // Detours, on their own budget: one vertex at a time, its candidates over as many steps as they
  // take (a vertex that moved meanwhile is tried where it is now).
  if (cfg_.detour_checks > 0 && p_.size() > 2) {
    int dbudget = cfg_.detour_checks;
    if (detour_i_ < 1 || detour_i_ + 1 >= p_.size()) {
      detour_i_ = 1;
      detour_k_ = 0;
    }
    if (detour_release(detour_i_, &detour_k_, &dbudget)) {
      relax_back(detour_i_ - 1, &dbudget);
    } else if (detour_k_ >= kDetours) {
      ++detour_i_;
      detour_k_ = 0;
    }
  }
  update_length();
}

void TrueTether::settle(int checks) {
  int budget = checks;
  for (int pass = 0; pass < 64 && budget > 0 && p_.size() > 2; ++pass) {
    const double before = length_;
    for (std::size_t i = p_.size() - 2; i >= 1 && budget > 0; --i) {
      slide(i, &budget);  // a removal leaves i - 1 where it was
    }
    if (cfg_.detour_checks > 0)
      for (std::size_t i = p_.size() - 2; i >= 1 && budget > 0; --i) {
        int k = 0;
        detour_release(i, &k, &budget);
      }
    update_length();
    if (before - length_ < 1e-6) break;
  }
  update_length();
}

}  // namespace tape::hil
