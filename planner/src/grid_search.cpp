#include "tape/planner/grid_search.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace tape::planner {

const char* to_string(GridSearchStatus s) {
  switch (s) {
    case GridSearchStatus::kOk:
      return "ok";
    case GridSearchStatus::kNoPath:
      return "no path";
    case GridSearchStatus::kVisitLimit:
      return "visit limit";
    case GridSearchStatus::kBlocked:
      return "start or goal blocked";
    case GridSearchStatus::kPathOverflow:
      return "path overflow";
    case GridSearchStatus::kBadBounds:
      return "bad bounds";
  }
  return "?";
}

namespace {

std::size_t table_size(std::uint32_t max_visited) {
  std::size_t n = 2;
  while (n < 2 * static_cast<std::size_t>(std::max<std::uint32_t>(max_visited, 1))) n *= 2;
  return n;
}

}  // namespace

void GridSearch::plan(rt::MemoryPlan& plan, const GridSearchLimits& l) {
  plan.add<Entry>("grid_search.table", table_size(l.max_visited));
  plan.add<Open>("grid_search.heap", 2 * static_cast<std::size_t>(l.max_visited));
}

bool GridSearch::init(rt::Carver& carver, const GridSearchLimits& l) {
  limits_ = l;
  const std::size_t n = table_size(l.max_visited);
  table_ = carver.take<Entry>("grid_search.table", n);
  Open* heap = carver.take<Open>("grid_search.heap", 2 * static_cast<std::size_t>(l.max_visited));
  if (!table_ || !heap || l.max_visited < 1) {
    table_ = nullptr;
    return false;
  }
  for (std::size_t i = 0; i < n; ++i) table_[i] = Entry{0, kNone, 0, kNone};
  mask_ = static_cast<std::uint32_t>(n - 1);
  stamp_ = 0;
  open_.init(heap, 2 * static_cast<std::size_t>(l.max_visited));
  return true;
}

std::uint32_t GridSearch::probe(std::uint32_t key) const {
  std::uint32_t s = (key * 0x9E3779B1u) & mask_;
  while (table_[s].stamp == stamp_ && table_[s].key != key) s = (s + 1) & mask_;
  return s;  // the table is at most half full: a free slot is always found
}

GridSearchResult GridSearch::find(const CollisionSpace& space, const Vec3& start, const Vec3& goal, Path& out,
                                  double los_reach) {
  return run(space, start, goal, &out, los_reach, limits_.max_visited);
}

GridSearchResult GridSearch::reaches(const CollisionSpace& space, const Vec3& start, const Vec3& goal,
                                     std::uint32_t max_visited) {
  return run(space, start, goal, nullptr, 0.0, std::min(max_visited, limits_.max_visited));
}

GridSearchResult GridSearch::run(const CollisionSpace& space, const Vec3& start, const Vec3& goal, Path* path,
                                 double los_reach, std::uint32_t max_visited) {
  GridSearchResult res;
  Path scratch;  // reaches(): no path wanted (stays empty: no capacity)
  Path& out = path ? *path : scratch;
  out.clear();
  out.push_back(start);
  const Aabb b = space.bounds();
  const double r = space.resolution();
  if (!initialised() || !b.valid() || !(r > 0.0)) return res;
  std::int64_t dim[3];
  for (int k = 0; k < 3; ++k) dim[k] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil((b.hi[k] - b.lo[k]) / r - 1e-9)));
  if (dim[0] * dim[1] * dim[2] >= static_cast<std::int64_t>(kNone)) return res;
  const int nx = static_cast<int>(dim[0]), ny = static_cast<int>(dim[1]), nz = static_cast<int>(dim[2]);
  const auto cell = [&](const Vec3& p, int c[3]) {
    for (int k = 0; k < 3; ++k) c[k] = static_cast<int>(std::floor((p[k] - b.lo[k]) / r));
    return c[0] >= 0 && c[1] >= 0 && c[2] >= 0 && c[0] < nx && c[1] < ny && c[2] < nz;
  };
  const auto key_of = [&](int x, int y, int z) {
    return static_cast<std::uint32_t>(x + static_cast<std::int64_t>(nx) * (y + static_cast<std::int64_t>(ny) * z));
  };
  const auto coords = [&](std::uint32_t key, int c[3]) {
    const std::uint32_t yz = key / static_cast<std::uint32_t>(nx);
    c[0] = static_cast<int>(key % static_cast<std::uint32_t>(nx));
    c[1] = static_cast<int>(yz % static_cast<std::uint32_t>(ny));
    c[2] = static_cast<int>(yz / static_cast<std::uint32_t>(ny));
  };
  const auto centre = [&](std::uint32_t key) {
    int c[3];
    coords(key, c);
    return Vec3(b.lo.x() + r * (c[0] + 0.5), b.lo.y() + r * (c[1] + 0.5), b.lo.z() + r * (c[2] + 0.5));
  };
  int cs[3], cg[3];
  res.status = GridSearchStatus::kBlocked;
  if (!cell(start, cs) || !cell(goal, cg)) return res;
  const std::uint32_t ks = key_of(cs[0], cs[1], cs[2]), kg = key_of(cg[0], cg[1], cg[2]);
  if (!space.point_free(start) || !space.point_free(goal) || !space.point_free(centre(ks)) ||
      !space.point_free(centre(kg)))
    return res;

  if (++stamp_ == 0) {  // once in 2^32 queries: forget the old stamps
    for (std::uint32_t i = 0; i <= mask_; ++i) table_[i].stamp = 0;
    stamp_ = 1;
  }
  open_.clear();
  const auto h = [&](int x, int y, int z) {
    return static_cast<std::uint32_t>(std::abs(x - cg[0]) + std::abs(y - cg[1]) + std::abs(z - cg[2]));
  };
  const std::uint32_t s0 = probe(ks);
  table_[s0] = Entry{ks, kNone, stamp_, 0};
  used_ = 1;
  open_.push(Open{kWeight * h(cs[0], cs[1], cs[2]), 0, s0});
  std::uint32_t found = kNone;
  res.status = GridSearchStatus::kNoPath;
  while (!open_.empty()) {
    const Open o = open_.pop();
    Entry& e = table_[o.slot];
    if (e.g != o.g) continue;  // closed, or a stale entry of a cell reached cheaper since
    e.g |= kClosed;
    ++res.expanded;
    int c[3];
    coords(e.key, c);
    if (const std::uint32_t hc = h(c[0], c[1], c[2]); hc < res.closest_cells) {
      res.closest_cells = hc;
      res.closest = centre(e.key);
    }
    if (e.key == kg) {
      found = o.slot;
      break;
    }
    for (int d = 0; d < 6; ++d) {
      int n[3] = {c[0], c[1], c[2]};
      n[d >> 1] += (d & 1) ? 1 : -1;
      if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= nx || n[1] >= ny || n[2] >= nz) continue;
      const std::uint32_t nk = key_of(n[0], n[1], n[2]);
      const std::uint32_t g = o.g + 1;
      // Look first (a cell seen before costs no point_free), insert only free cells.
      const std::uint32_t s = probe(nk);
      if (table_[s].stamp == stamp_) {
        if ((table_[s].g & kClosed) || table_[s].g <= g) continue;
      } else {
        if (!space.point_free(centre(nk))) continue;
        if (used_ >= max_visited) {
          res.status = GridSearchStatus::kVisitLimit;
          break;
        }
        table_[s] = Entry{nk, kNone, stamp_, kNone};  // the free slot the look-up stopped at
        ++used_;
      }
      table_[s].g = g;
      table_[s].parent = o.slot;
      if (!open_.push(Open{g + kWeight * h(n[0], n[1], n[2]), g, s})) {
        res.status = GridSearchStatus::kVisitLimit;
        break;
      }
    }
    if (res.status == GridSearchStatus::kVisitLimit) break;
  }
  res.visited = used_;
  if (found == kNone) return res;
  if (!path) {
    res.status = GridSearchStatus::kOk;
    return res;
  }

  // Thin the chain goal → start by line of sight, emitting in reverse, then turn it round.
  const auto fail = [&](GridSearchStatus st) {
    res.status = st;
    out.clear();
    out.push_back(start);
    return res;
  };
  const auto check = [&](const Vec3& a, const Vec3& q) {
    ++res.segment_checks;
    return space.segment_free(a, q);
  };
  out.clear();
  if (!out.push_back(goal)) return fail(GridSearchStatus::kPathOverflow);
  Vec3 anchor = goal, last = goal;  // `last`: the latest point not emitted yet
  bool have_last = false, last_ok = false;  // last_ok: the chord anchor → last is free
  for (std::uint32_t slot = found;;) {
    const bool at_start = slot == kNone;
    const Vec3 p = at_start ? start : centre(table_[slot].key);
    if (!at_start) {
      slot = table_[slot].parent;
      ++res.chain;
    }
    if (have_last && (p - anchor).norm() <= los_reach && check(anchor, p)) {
      last = p;  // the chord skips the point before p
      last_ok = true;
    } else {
      if (have_last) {
        if (!last_ok) return fail(GridSearchStatus::kBlocked);
        if (!out.push_back(last)) return fail(GridSearchStatus::kPathOverflow);
        anchor = last;
      }
      last = p;
      last_ok = check(anchor, p);
      have_last = true;
    }
    if (at_start) break;
  }
  // A face step not free: the space is finer than its cells.
  if (!last_ok) return fail(GridSearchStatus::kBlocked);
  if (!out.push_back(last)) return fail(GridSearchStatus::kPathOverflow);
  std::reverse(out.begin(), out.end());
  res.status = GridSearchStatus::kOk;
  return res;
}

}  // namespace tape::planner
