#include "sim/lidar.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace tape::hil {

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
}

std::string Lidar::check(const LidarConfig& c) {
  auto bad = [](const char* field, const char* what) { return std::string("lidar.") + field + " " + what; };
  if (!(c.range > 0) || !std::isfinite(c.range)) return bad("range", "must be a positive number of metres");
  if (!(c.h_res_deg >= 0.05 && c.h_res_deg <= 90)) return bad("h_res_deg", "must be in [0.05, 90] degrees");
  if (!(c.v_res_deg >= 0.05 && c.v_res_deg <= 90)) return bad("v_res_deg", "must be in [0.05, 90] degrees");
  if (!(c.v_min_deg >= -90 && c.v_max_deg <= 90 && c.v_min_deg <= c.v_max_deg))
    return bad("v_min_deg", "and lidar.v_max_deg must satisfy -90 <= v_min <= v_max <= 90");
  return {};
}

Lidar::Lidar(const LidarConfig& c) : cfg_(c) {
  if (!check(c).empty()) cfg_ = LidarConfig{};
  const int na = std::max(1, static_cast<int>(std::lround(360.0 / cfg_.h_res_deg)));
  const int ne = static_cast<int>(std::floor((cfg_.v_max_deg - cfg_.v_min_deg) / cfg_.v_res_deg + 1e-9)) + 1;
  dirs_.reserve(static_cast<std::size_t>(na) * static_cast<std::size_t>(ne));
  for (int e = 0; e < ne; ++e) {
    const double el = cfg_.v_min_deg + e * cfg_.v_res_deg;
    const double ce = std::cos(el * kDeg), se = std::sin(el * kDeg);
    const bool pole = std::abs(std::abs(el) - 90.0) < 1e-9;
    for (int a = 0; a < (pole ? 1 : na); ++a) {
      const double az = a * 360.0 / na;
      dirs_.emplace_back(ce * std::cos(az * kDeg), ce * std::sin(az * kDeg), pole ? (el > 0 ? 1.0 : -1.0) : se);
    }
  }
  for (Vec3& d : dirs_) d.normalize();
}

void Lidar::points(const World& w, const Vec3& origin, std::vector<Vec3>* hits, std::vector<Vec3>* ends) const {
  const auto& g = w.grid();
  for (const Vec3& u : dirs_) {
    long last = -1;
    bool hit = false;
    dda::cast(g, w.cells(), World::kSolid, origin, u, cfg_.range, [&](long idx, bool solid) {
      last = idx;
      hit = solid;
    });
    if (hit) {
      // The entry point into the hit voxel: the ray's parameter at the voxel's boxes.
      const Vec3 c = g.center(static_cast<std::uint32_t>(last));
      const Vec3 lo = c - Vec3::Constant(0.5 * g.resolution);
      double t_enter = 0;
      for (int k = 0; k < 3; ++k) {
        if (u[k] == 0) continue;
        const double t0 = (lo[k] - origin[k]) / u[k], t1 = (lo[k] + g.resolution - origin[k]) / u[k];
        t_enter = std::max(t_enter, std::min(t0, t1));
      }
      // A hair inside the voxel so the point falls in it.
      if (hits) hits->push_back(origin + (t_enter + 1e-4 * g.resolution) * u);
    } else if (ends) {
      ends->push_back(origin + cfg_.range * u);
    }
  }
}

}  // namespace tape::hil
