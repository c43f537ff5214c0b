// Pictures with cairo (see draw.h). The layer helpers and the box statistics build everywhere; the
// drawing itself only with the desk tools.
#include "sim/draw.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <numeric>

#if defined(TAPE_HAVE_DESK_TOOLS)
#include <cairo-svg.h>
#include <cairo.h>
#include <unistd.h>
#endif

namespace tape::hil {

// ---------------------------------------------------------------------------------------------
// Everywhere

void Projection::reset(const Aabb& b, double c) {
  origin = b.lo;
  cell = c;
  nx = std::max(1, static_cast<int>(std::ceil(b.size().x() / c - 1e-9)));
  ny = std::max(1, static_cast<int>(std::ceil(b.size().y() / c - 1e-9)));
  nz = std::max(1, static_cast<int>(std::ceil(b.size().z() / c - 1e-9)));
  top_occupied.assign(static_cast<std::size_t>(nx) * ny, 0);
  top_free.assign(static_cast<std::size_t>(nx) * ny, 0);
  side_occupied.assign(static_cast<std::size_t>(nx) * nz, 0);
  side_free.assign(static_cast<std::size_t>(nx) * nz, 0);
}

void Projection::add(const Vec3& p, bool occupied) {
  const Vec3 q = (p - origin) / cell;
  const int x = static_cast<int>(std::floor(q.x())), y = static_cast<int>(std::floor(q.y())),
            z = static_cast<int>(std::floor(q.z()));
  if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) return;
  ++(occupied ? top_occupied : top_free)[static_cast<std::size_t>(x) + static_cast<std::size_t>(nx) * y];
  ++(occupied ? side_occupied : side_free)[static_cast<std::size_t>(x) + static_cast<std::size_t>(nx) * z];
}

void add_map_layers(MissionPicture& pic, const planner::PlannerMap& map) {
  const auto& g = map.grid();
  if (!pic.bounds.valid()) pic.bounds = map.limits().volume;
  pic.map.reset(pic.bounds, g.resolution);
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const planner::Occupancy s = map.state(g.index(x, y, z));
        if (s != planner::Occupancy::kUnknown) pic.map.add(g.center(x, y, z), s == planner::Occupancy::kOccupied);
      }
}

void add_world_layers(MissionPicture& pic, const World& world) {
  const auto& g = world.grid();
  if (!pic.bounds.valid()) pic.bounds = world.volume();
  pic.map.reset(pic.bounds, g.resolution);
  int lo[3], hi[3];
  g.voxel_of(pic.bounds.lo, &lo[0], &lo[1], &lo[2]);
  g.voxel_of(pic.bounds.hi, &hi[0], &hi[1], &hi[2]);
  for (int z = std::max(0, lo[2]); z <= std::min(g.nz - 1, hi[2]); ++z)
    for (int y = std::max(0, lo[1]); y <= std::min(g.ny - 1, hi[1]); ++y)
      for (int x = std::max(0, lo[0]); x <= std::min(g.nx - 1, hi[0]); ++x) {
        const std::uint8_t c = world.cell(g.index(x, y, z));
        if (c & World::kSurface) {
          pic.map.add(g.center(x, y, z), true);
        } else if (!(c & World::kSolid)) {
          pic.map.add(g.center(x, y, z), false);
        }
      }
  if (!pic.home) pic.home = world.home();
}

BoxStats box_stats(std::vector<double> v) {
  BoxStats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) {
    const double h = (static_cast<double>(v.size()) - 1) * p;
    const auto i = static_cast<std::size_t>(std::floor(h));
    const std::size_t j = std::min(i + 1, v.size() - 1);
    return v[i] + (h - static_cast<double>(i)) * (v[j] - v[i]);
  };
  s.q1 = q(0.25);
  s.median = q(0.5);
  s.q3 = q(0.75);
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  const double iqr = s.q3 - s.q1;
  const double lo = s.q1 - 1.5 * iqr, hi = s.q3 + 1.5 * iqr;
  s.lo_whisker = s.q1;
  s.hi_whisker = s.q3;
  for (double x : v) {
    if (x < lo || x > hi) {
      s.outliers.push_back(x);
    } else {
      s.lo_whisker = std::min(s.lo_whisker, x);
      s.hi_whisker = std::max(s.hi_whisker, x);
    }
  }
  return s;
}

#if !defined(TAPE_HAVE_DESK_TOOLS)

bool drawing_available() { return false; }
static bool no_cairo(std::string* error) {
  *error = "drawing: built without cairo (TAPE_DESK_TOOLS is off)";
  return false;
}
bool draw_mission(const MissionPicture&, const std::string&, const std::string&, std::string* error) {
  return no_cairo(error);
}
bool draw_box_plots(const BoxPlotChart&, const std::string&, const std::string&, std::string* error) {
  return no_cairo(error);
}
bool draw_sweep(const SweepChart&, const std::string&, const std::string&, std::string* error) {
  return no_cairo(error);
}

#else

bool drawing_available() { return true; }

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr const char* kFont = "DejaVu Sans";
const Rgb kBrown{0.55, 0.30, 0.10};
const Rgb kTether{0.30, 0.30, 0.30};
const Rgb kDarkBlue{0.08, 0.16, 0.45};
const Rgb kCyan{0.0, 0.74, 0.83};
const Rgb kInk{0.12, 0.12, 0.12};
const Rgb kPalette[] = {{0.12, 0.47, 0.71}, {0.84, 0.15, 0.16}, {0.93, 0.73, 0.10}, {0.58, 0.40, 0.74},
                        {0.17, 0.63, 0.17}, {0.09, 0.75, 0.81}, {0.55, 0.09, 0.20}, {0.50, 0.50, 0.50},
                        {0.55, 0.34, 0.29}, {0.89, 0.47, 0.76}};
Rgb palette(std::size_t k) { return kPalette[k % (sizeof kPalette / sizeof kPalette[0])]; }

void color(cairo_t* cr, const Rgb& c, double a = 1.0) { cairo_set_source_rgba(cr, c.r, c.g, c.b, a); }

void text(cairo_t* cr, double x, double y, const std::string& s, double size, bool bold = false,
          double align = 0.0, double rotate = 0.0) {
  cairo_save(cr);
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, rotate);
  cairo_new_path(cr);
  cairo_move_to(cr, -align * e.x_advance, 0);
  cairo_show_text(cr, s.c_str());
  cairo_new_path(cr);
  cairo_restore(cr);
}

double text_width(cairo_t* cr, const std::string& s, double size) {
  cairo_save(cr);
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_restore(cr);
  return e.x_advance;
}

// 1, 2 or 5 times a power of ten, about range / n.
double nice_step(double range, double n) {
  if (!(range > 0)) return 1.0;
  const double raw = range / n;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double m = raw / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

std::string fmt_num(double v, double step) {
  char b[32];
  const int dec = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(b, sizeof b, "%.*f", dec, std::abs(v) < 1e-12 ? 0.0 : v);
  return b;
}

// Renders one picture of w × h to PNG and/or SVG, each through a temporary file renamed into place.
bool render(double w, double h, const std::function<void(cairo_t*)>& draw, const std::string& png,
            const std::string& svg, std::string* error) {
  if (png.empty() && svg.empty()) {
    *error = "drawing: no output file given";
    return false;
  }
  const std::string suffix = ".tmp-" + std::to_string(static_cast<long>(getpid()));
  auto fail = [&](const std::string& path, const char* what) {
    *error = path + ": " + what;
    return false;
  };
  if (!png.empty()) {
    cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, static_cast<int>(std::ceil(w)),
                                                    static_cast<int>(std::ceil(h)));
    if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
      cairo_surface_destroy(s);
      return fail(png, "cannot make the image (too large?)");
    }
    cairo_t* cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    draw(cr);
    cairo_destroy(cr);
    const std::string tmp = png + suffix;
    const cairo_status_t st = cairo_surface_write_to_png(s, tmp.c_str());
    cairo_surface_destroy(s);
    if (st != CAIRO_STATUS_SUCCESS) {
      std::remove(tmp.c_str());
      return fail(png, st == CAIRO_STATUS_WRITE_ERROR ? "cannot write (folder missing or not writable?)"
                                                      : cairo_status_to_string(st));
    }
    if (std::rename(tmp.c_str(), png.c_str()) != 0) {
      std::remove(tmp.c_str());
      return fail(png, "cannot rename the temporary file into place");
    }
  }
  if (!svg.empty()) {
    const std::string tmp = svg + suffix;
    cairo_surface_t* s = cairo_svg_surface_create(tmp.c_str(), w, h);
    cairo_status_t st = cairo_surface_status(s);
    if (st == CAIRO_STATUS_SUCCESS) {
      cairo_t* cr = cairo_create(s);
      cairo_set_source_rgb(cr, 1, 1, 1);
      cairo_paint(cr);
      draw(cr);
      cairo_destroy(cr);
      cairo_surface_finish(s);
      st = cairo_surface_status(s);
    }
    cairo_surface_destroy(s);
    const bool ok = st == CAIRO_STATUS_SUCCESS && std::rename(tmp.c_str(), svg.c_str()) == 0;
    if (!ok) {
      std::remove(tmp.c_str());
      if (!png.empty()) std::remove(png.c_str());  // all or nothing for this call
      return fail(svg, st == CAIRO_STATUS_SUCCESS ? "cannot rename the temporary file into place"
                       : st == CAIRO_STATUS_WRITE_ERROR ? "cannot write (folder missing or not writable?)"
                                                        : cairo_status_to_string(st));
    }
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Mission views

struct View {
  bool top;        // XY (else XZ)
  double x0, y0;   // panel's top-left, px
  double w, h;     // panel size, px
  double s;        // px per metre
  Aabb b;
  double u(const Vec3& p) const { return x0 + s * (p.x() - b.lo.x()); }
  double v(const Vec3& p) const {
    const double c = top ? p.y() - b.lo.y() : p.z() - b.lo.z();
    return y0 + h - s * c;
  }
};

void polyline(cairo_t* cr, const View& vw, const std::vector<Vec3>& pts, const Rgb& c, double width,
              bool dashed = false) {
  if (pts.size() < 2) return;
  cairo_save(cr);
  color(cr, c);
  cairo_set_line_width(cr, width);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  if (dashed) {
    const double d[2] = {6, 4};
    cairo_set_dash(cr, d, 2, 0);
  }
  cairo_new_path(cr);
  cairo_move_to(cr, vw.u(pts[0]), vw.v(pts[0]));
  for (std::size_t k = 1; k < pts.size(); ++k) cairo_line_to(cr, vw.u(pts[k]), vw.v(pts[k]));
  // A light halo keeps the line readable over the grey map.
  cairo_set_source_rgba(cr, 1, 1, 1, 0.75);
  cairo_set_line_width(cr, width + 2.5);
  cairo_stroke_preserve(cr);
  color(cr, c);
  cairo_set_line_width(cr, width);
  cairo_stroke(cr);
  cairo_restore(cr);
}

void dots(cairo_t* cr, const View& vw, const std::vector<Vec3>& pts, const Rgb& c, double r,
          const Rgb* outline = nullptr) {
  cairo_save(cr);
  cairo_new_path(cr);
  for (const Vec3& p : pts) {
    cairo_new_sub_path(cr);
    cairo_arc(cr, vw.u(p), vw.v(p), r, 0, 2 * kPi);
  }
  color(cr, c);
  if (outline) {
    cairo_fill_preserve(cr);
    color(cr, *outline);
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
  } else {
    cairo_fill(cr);
  }
  cairo_restore(cr);
}

void marker_home(cairo_t* cr, double x, double y) {
  cairo_save(cr);
  cairo_new_path(cr);
  cairo_move_to(cr, x, y - 9);
  cairo_line_to(cr, x + 8, y + 6);
  cairo_line_to(cr, x - 8, y + 6);
  cairo_close_path(cr);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_fill_preserve(cr);
  color(cr, kInk);
  cairo_set_line_width(cr, 2);
  cairo_stroke(cr);
  cairo_restore(cr);
}

void marker_drone(cairo_t* cr, double x, double y) {
  cairo_save(cr);
  cairo_new_path(cr);
  cairo_arc(cr, x, y, 5.5, 0, 2 * kPi);
  cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
  cairo_fill_preserve(cr);
  color(cr, kInk);
  cairo_set_line_width(cr, 1.5);
  cairo_stroke(cr);
  cairo_restore(cr);
}

void marker_goal(cairo_t* cr, double x, double y) {
  cairo_save(cr);
  cairo_new_path(cr);
  cairo_arc(cr, x, y, 8, 0, 2 * kPi);
  color(cr, kCyan);
  cairo_set_line_width(cr, 3);
  cairo_stroke(cr);
  cairo_new_path(cr);
  cairo_arc(cr, x, y, 2.5, 0, 2 * kPi);
  cairo_fill(cr);
  cairo_restore(cr);
}

// The density raster of one view, as an image of cells (row 0 at the view's top).
void raster(cairo_t* cr, const View& vw, const Projection& p) {
  if (p.empty()) return;
  const int w = p.nx, h = vw.top ? p.ny : p.nz;
  const auto& occ = vw.top ? p.top_occupied : p.side_occupied;
  const auto& fre = vw.top ? p.top_free : p.side_free;
  std::uint32_t cmax = 1;
  for (std::uint32_t c : occ) cmax = std::max(cmax, c);
  // Scale against a high percentile so a few very deep columns do not wash the rest out.
  std::vector<std::uint32_t> nz;
  for (std::uint32_t c : occ)
    if (c) nz.push_back(c);
  if (!nz.empty()) {
    const std::size_t k = nz.size() * 95 / 100;
    std::nth_element(nz.begin(), nz.begin() + static_cast<long>(k), nz.end());
    cmax = std::max<std::uint32_t>(2, nz[k]);
  }
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h);
  if (cairo_surface_status(img) != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(img);
    return;
  }
  cairo_surface_flush(img);
  unsigned char* data = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  const double lref = std::log1p(static_cast<double>(cmax));
  for (int r = 0; r < h; ++r) {
    auto* row = reinterpret_cast<std::uint32_t*>(static_cast<void*>(data + static_cast<std::ptrdiff_t>(r) * stride));
    const int j = h - 1 - r;
    for (int i = 0; i < w; ++i) {
      const std::size_t k = static_cast<std::size_t>(i) + static_cast<std::size_t>(w) * j;
      std::uint32_t px = 0;  // transparent
      if (occ[k]) {
        const double t = std::min(1.0, std::log1p(static_cast<double>(occ[k])) / lref);
        const auto g = static_cast<std::uint32_t>(std::lround(255 * (0.80 - 0.62 * t)));
        px = 0xFF000000u | (g << 16) | (g << 8) | g;
      } else if (fre[k]) {
        px = 0xFF000000u | (0xE6u << 16) | (0xEFu << 8) | 0xF7u;  // light blue tint
      }
      row[i] = px;
    }
  }
  cairo_surface_mark_dirty(img);
  cairo_save(cr);
  cairo_rectangle(cr, vw.x0, vw.y0, vw.w, vw.h);
  cairo_clip(cr);
  const Vec3 top_left = p.origin + Vec3(0, vw.top ? p.ny * p.cell : 0, vw.top ? 0 : p.nz * p.cell);
  cairo_translate(cr, vw.u(top_left), vw.v(top_left));
  cairo_scale(cr, vw.s * p.cell, vw.s * p.cell);
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
}

void axes(cairo_t* cr, const View& vw) {
  cairo_save(cr);
  color(cr, kInk);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, vw.x0 + 0.5, vw.y0 + 0.5, vw.w, vw.h);
  cairo_stroke(cr);
  const double lo_u = vw.b.lo.x(), hi_u = vw.b.hi.x();
  const double lo_v = vw.top ? vw.b.lo.y() : vw.b.lo.z(), hi_v = vw.top ? vw.b.hi.y() : vw.b.hi.z();
  const double su = nice_step(hi_u - lo_u, 10), sv = nice_step(hi_v - lo_v, std::max(2.0, 10 * (hi_v - lo_v) / (hi_u - lo_u)));
  for (double t = std::ceil(lo_u / su) * su; t <= hi_u + 1e-9; t += su) {
    const double x = vw.x0 + vw.s * (t - lo_u);
    cairo_move_to(cr, x, vw.y0 + vw.h);
    cairo_line_to(cr, x, vw.y0 + vw.h + 5);
    cairo_stroke(cr);
    text(cr, x, vw.y0 + vw.h + 18, fmt_num(t, su), 12, false, 0.5);
  }
  for (double t = std::ceil(lo_v / sv) * sv; t <= hi_v + 1e-9; t += sv) {
    const double y = vw.y0 + vw.h - vw.s * (t - lo_v);
    cairo_move_to(cr, vw.x0, y);
    cairo_line_to(cr, vw.x0 - 5, y);
    cairo_stroke(cr);
    text(cr, vw.x0 - 8, y + 4, fmt_num(t, sv), 12, false, 1.0);
  }
  text(cr, vw.x0 + vw.w, vw.y0 + vw.h + 34, "x (m)", 13, false, 1.0);
  text(cr, vw.x0 - 44, vw.y0 + 0.5 * vw.h, vw.top ? "y (m)" : "z (m)", 13, false, 0.5, -kPi / 2);
  text(cr, vw.x0, vw.y0 - 8, vw.top ? "top view (XY)" : "side view (XZ)", 14, true);
  // Scale bar, bottom left inside the panel.
  const double len = nice_step(hi_u - lo_u, 6);
  const double bx = vw.x0 + 14, by = vw.y0 + vw.h - 14;
  const double bw = vw.s * len;
  cairo_set_source_rgba(cr, 1, 1, 1, 0.8);
  cairo_rectangle(cr, bx - 6, by - 22, bw + 12, 28);
  cairo_fill(cr);
  color(cr, kInk);
  cairo_set_line_width(cr, 3);
  cairo_move_to(cr, bx, by);
  cairo_line_to(cr, bx + bw, by);
  cairo_stroke(cr);
  cairo_set_line_width(cr, 1.5);
  for (double x : {bx, bx + bw}) {
    cairo_move_to(cr, x, by - 5);
    cairo_line_to(cr, x, by + 3);
  }
  cairo_stroke(cr);
  text(cr, bx + 0.5 * bw, by - 8, fmt_num(len, len) + " m", 12, true, 0.5);
  cairo_restore(cr);
}

void view_layers(cairo_t* cr, const View& vw, const MissionPicture& pic, const Projection& proj) {
  raster(cr, vw, proj);
  cairo_save(cr);
  cairo_rectangle(cr, vw.x0, vw.y0, vw.w, vw.h);
  cairo_clip(cr);
  for (const Vec3& p : pic.frontiers) {
    color(cr, kDarkBlue, 0.85);
    cairo_rectangle(cr, vw.u(p) - 1.2, vw.v(p) - 1.2, 2.4, 2.4);
  }
  cairo_fill(cr);
  polyline(cr, vw, pic.tour, kDarkBlue, 1.6);
  for (const LabelledPath& lp : pic.paths) polyline(cr, vw, lp.points, lp.color, 2.0, lp.dashed);
  polyline(cr, vw, pic.trajectory, kBrown, 1.8);
  polyline(cr, vw, pic.tether, kTether, 2.6);
  dots(cr, vw, pic.contacts, kTether, 4.0, &kInk);
  dots(cr, vw, pic.viewpoints, kCyan, 3.8, &kDarkBlue);
  if (pic.goal) marker_goal(cr, vw.u(*pic.goal), vw.v(*pic.goal));
  if (pic.home) marker_home(cr, vw.u(*pic.home), vw.v(*pic.home));
  if (pic.drone) marker_drone(cr, vw.u(*pic.drone), vw.v(*pic.drone));
  cairo_restore(cr);
  axes(cr, vw);
}

Aabb picture_bounds(const MissionPicture& pic) {
  if (pic.bounds.valid()) return pic.bounds;
  Aabb b{Vec3::Constant(std::numeric_limits<double>::infinity()), Vec3::Constant(-std::numeric_limits<double>::infinity())};
  auto eat = [&](const Vec3& p) {
    b.lo = b.lo.cwiseMin(p);
    b.hi = b.hi.cwiseMax(p);
  };
  if (!pic.map.empty()) {
    eat(pic.map.origin);
    eat(pic.map.origin + pic.map.cell * Vec3(pic.map.nx, pic.map.ny, pic.map.nz));
  }
  for (const auto* v : {&pic.occupied, &pic.free, &pic.trajectory, &pic.tether, &pic.contacts, &pic.frontiers,
                        &pic.viewpoints, &pic.tour})
    for (const Vec3& p : *v) eat(p);
  for (const auto& lp : pic.paths)
    for (const Vec3& p : lp.points) eat(p);
  for (const auto* o : {&pic.goal, &pic.home, &pic.drone})
    if (*o) eat(**o);
  if (!b.lo.allFinite()) return {Vec3::Zero(), Vec3::Ones()};
  b.lo -= Vec3::Constant(1.0);
  b.hi += Vec3::Constant(1.0);
  return b;
}

struct LegendItem {
  std::string label;
  std::function<void(cairo_t*, double, double)> mark;
};

}  // namespace

bool draw_mission(const MissionPicture& pic, const std::string& png, const std::string& svg, std::string* error) {
  const Aabb b = picture_bounds(pic);
  if (!b.valid() || !b.lo.allFinite() || !b.hi.allFinite()) {
    *error = (png.empty() ? svg : png) + ": the picture's bounds are degenerate";
    return false;
  }
  // The map raster: the projection plus any loose voxel centres.
  Projection proj = pic.map;
  if (!pic.occupied.empty() || !pic.free.empty()) {
    if (proj.empty()) proj.reset(b, std::max(0.05, b.size().maxCoeff() / 1500));
    for (const Vec3& p : pic.occupied) proj.add(p, true);
    for (const Vec3& p : pic.free) proj.add(p, false);
  }
  std::vector<LegendItem> legend;
  // (the legend is filled below; its column's width is measured first)
  double widest = 0;
  {
    cairo_surface_t* m = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 4, 4);
    cairo_t* cr = cairo_create(m);
    for (const std::string& n : pic.notes) widest = std::max(widest, text_width(cr, n, 12.5));
    for (const LabelledPath& lp : pic.paths) widest = std::max(widest, 36 + text_width(cr, lp.label, 13));
    widest = std::max(widest, 36 + text_width(cr, "map: occupied (grey density)", 13));
    cairo_destroy(cr);
    cairo_surface_destroy(m);
  }
  const double left = 80, right = std::max(300.0, widest + 60), top = 74, bottom = 56, gap = 74;
  double W = 1600;
  double s = (W - left - right) / b.size().x();
  const double max_plot_h = 1500 - top - bottom - gap;
  if (s * (b.size().y() + b.size().z()) > max_plot_h) s = max_plot_h / (b.size().y() + b.size().z());
  const double pw = s * b.size().x();
  W = left + pw + right;
  const double h_top = s * b.size().y(), h_side = s * b.size().z();
  const double H = std::max(top + h_top + gap + h_side + bottom, 520.0);
  const View vt{true, left, top, pw, h_top, s, b};
  const View vs{false, left, top + h_top + gap, pw, h_side, s, b};

  auto line_mark = [](Rgb c, double w, bool dashed = false) {
    return [c, w, dashed](cairo_t* cr, double x, double y) {
      cairo_save(cr);
      color(cr, c);
      cairo_set_line_width(cr, w);
      if (dashed) {
        const double d[2] = {6, 4};
        cairo_set_dash(cr, d, 2, 0);
      }
      cairo_new_path(cr);
      cairo_move_to(cr, x, y);
      cairo_line_to(cr, x + 26, y);
      cairo_stroke(cr);
      cairo_restore(cr);
    };
  };
  if (!proj.empty()) {
    legend.push_back({"map: occupied (grey density)", [](cairo_t* cr, double x, double y) {
                        cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
                        cairo_rectangle(cr, x + 5, y - 7, 16, 14);
                        cairo_fill(cr);
                      }});
    legend.push_back({"map: known free", [](cairo_t* cr, double x, double y) {
                        cairo_set_source_rgb(cr, 0.90, 0.937, 0.969);
                        cairo_rectangle(cr, x + 5, y - 7, 16, 14);
                        cairo_fill_preserve(cr);
                        cairo_set_source_rgb(cr, 0.7, 0.75, 0.8);
                        cairo_set_line_width(cr, 1);
                        cairo_stroke(cr);
                      }});
  }
  if (pic.trajectory.size() > 1) legend.push_back({"trajectory", line_mark(kBrown, 2)});
  if (pic.tether.size() > 1) legend.push_back({"tether", line_mark(kTether, 2.6)});
  if (!pic.contacts.empty())
    legend.push_back({"contact points", [](cairo_t* cr, double x, double y) {
                        cairo_new_path(cr);
                        cairo_arc(cr, x + 13, y, 4, 0, 2 * kPi);
                        color(cr, kTether);
                        cairo_fill_preserve(cr);
                        color(cr, kInk);
                        cairo_set_line_width(cr, 1);
                        cairo_stroke(cr);
                      }});
  if (!pic.frontiers.empty())
    legend.push_back({"frontier clusters", [](cairo_t* cr, double x, double y) {
                        color(cr, kDarkBlue);
                        for (int k = 0; k < 5; ++k) cairo_rectangle(cr, x + 3 + 5 * k, y - 1.2 + (k % 2 ? 3 : -3), 2.4, 2.4);
                        cairo_fill(cr);
                      }});
  if (!pic.viewpoints.empty())
    legend.push_back({"viewpoints", [](cairo_t* cr, double x, double y) {
                        cairo_new_path(cr);
                        cairo_arc(cr, x + 13, y, 3.8, 0, 2 * kPi);
                        color(cr, kCyan);
                        cairo_fill_preserve(cr);
                        color(cr, kDarkBlue);
                        cairo_set_line_width(cr, 1);
                        cairo_stroke(cr);
                      }});
  if (pic.goal) legend.push_back({"next goal", [](cairo_t* cr, double x, double y) { marker_goal(cr, x + 13, y); }});
  if (pic.tour.size() > 1) legend.push_back({"TSP tour", line_mark(kDarkBlue, 1.6)});
  for (const LabelledPath& lp : pic.paths) legend.push_back({lp.label, line_mark(lp.color, 2, lp.dashed)});
  if (pic.home) legend.push_back({"home (base station)", [](cairo_t* cr, double x, double y) { marker_home(cr, x + 13, y); }});
  if (pic.drone) legend.push_back({"drone", [](cairo_t* cr, double x, double y) { marker_drone(cr, x + 13, y); }});

  auto draw = [&](cairo_t* cr) {
    color(cr, kInk);
    text(cr, left, 34, pic.title, 20, true);
    view_layers(cr, vt, pic, proj);
    view_layers(cr, vs, pic, proj);
    double y = top + 6;
    const double lx = left + pw + 30;
    for (const LegendItem& it : legend) {
      it.mark(cr, lx, y);
      color(cr, kInk);
      text(cr, lx + 36, y + 4.5, it.label, 13);
      y += 24;
    }
    y += 10;
    for (const std::string& n : pic.notes) {
      color(cr, kInk);
      text(cr, lx, y + 4, n, 12.5);
      y += 19;
    }
  };
  return render(W, H, draw, png, svg, error);
}

// ---------------------------------------------------------------------------------------------
// Study plots

namespace {

std::vector<std::string> ordered(const std::vector<std::string>& given, const std::vector<StudyRow>& rows,
                                 bool group) {
  std::vector<std::string> out = given;
  for (const StudyRow& r : rows) {
    const std::string& k = group ? r.group : r.category;
    if (std::find(out.begin(), out.end(), k) == out.end()) out.push_back(k);
  }
  return out;
}

struct Scale {
  double lo, hi, step;
};
Scale y_scale(double lo, double hi, bool from_zero) {
  if (from_zero) lo = std::min(lo, 0.0);
  if (!(hi > lo)) {
    hi = lo + 1;
    lo -= 1;
  }
  const double pad = 0.06 * (hi - lo);
  hi += pad;
  if (!from_zero || lo < 0) lo -= pad;
  const double st = nice_step(hi - lo, 6);
  return {std::floor(lo / st) * st, std::ceil(hi / st) * st, st};
}

void y_axis(cairo_t* cr, double x0, double y0, double h, const Scale& sc, double w, const std::string& label) {
  cairo_save(cr);
  cairo_set_line_width(cr, 1);
  for (double t = sc.lo; t <= sc.hi + 1e-9 * sc.step; t += sc.step) {
    const double y = y0 + h - h * (t - sc.lo) / (sc.hi - sc.lo);
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, x0, y);
    cairo_line_to(cr, x0 + w, y);
    cairo_stroke(cr);
    color(cr, kInk);
    cairo_move_to(cr, x0 - 5, y);
    cairo_line_to(cr, x0, y);
    cairo_stroke(cr);
    text(cr, x0 - 8, y + 4, fmt_num(t, sc.step), 12, false, 1.0);
  }
  color(cr, kInk);
  cairo_rectangle(cr, x0 + 0.5, y0 + 0.5, w, h);
  cairo_stroke(cr);
  if (!label.empty()) text(cr, x0 - 48, y0 + 0.5 * h, label, 13, false, 0.5, -kPi / 2);
  cairo_restore(cr);
}

void legend_row(cairo_t* cr, double x, double y, const std::vector<std::string>& cats, double max_w) {
  double cx = x;
  for (std::size_t k = 0; k < cats.size(); ++k) {
    const double tw = text_width(cr, cats[k], 13);
    if (cx + 26 + tw > x + max_w && cx > x) {
      cx = x;
      y += 22;
    }
    color(cr, palette(k));
    cairo_rectangle(cr, cx, y - 10, 16, 12);
    cairo_fill(cr);
    color(cr, kInk);
    text(cr, cx + 22, y, cats[k], 13);
    cx += 22 + tw + 22;
  }
}

}  // namespace

bool draw_box_plots(const BoxPlotChart& c, const std::string& png, const std::string& svg, std::string* error) {
  if (c.rows.empty()) {
    *error = (png.empty() ? svg : png) + ": no rows to plot";
    return false;
  }
  const auto groups = ordered(c.group_order, c.rows, true);
  const auto cats = ordered(c.category_order, c.rows, false);
  const int ncols = c.columns > 0 ? c.columns : static_cast<int>(std::min<std::size_t>(4, groups.size()));
  const int nrows = static_cast<int>((groups.size() + static_cast<std::size_t>(ncols) - 1) / static_cast<std::size_t>(ncols));
  const double pw = std::max(280.0, 50.0 * static_cast<double>(cats.size()) + 40), ph = 300;
  const double left = 90, top = 100, colgap = 90, rowgap = 120;
  // At least wide enough for the key under the panels (one world: one panel).
  const double W = std::max(620.0, left + ncols * pw + (ncols - 1) * colgap + 40);
  const double H = top + nrows * ph + (nrows - 1) * rowgap + 110;
  // values[group][category]
  std::map<std::string, std::map<std::string, std::vector<double>>> vals;
  for (const StudyRow& r : c.rows)
    if (std::isfinite(r.value)) vals[r.group][r.category].push_back(r.value);
  auto draw = [&](cairo_t* cr) {
    color(cr, kInk);
    text(cr, left - 50, 34, c.title, 20, true);
    legend_row(cr, left - 50, 66, cats, W - left);
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const double x0 = left + static_cast<double>(g % static_cast<std::size_t>(ncols)) * (pw + colgap);
      const double y0 = top + static_cast<double>(g / static_cast<std::size_t>(ncols)) * (ph + rowgap);
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const auto& [cat, v] : vals[groups[g]])
        for (double x : v) {
          lo = std::min(lo, x);
          hi = std::max(hi, x);
        }
      std::optional<double> ref;
      for (const auto& [grp, v] : c.references)
        if (grp == groups[g]) ref = v;
      if (ref) {
        lo = std::min(lo, *ref);
        hi = std::max(hi, *ref);
      }
      if (!std::isfinite(lo)) {
        lo = 0;
        hi = 1;
      }
      const Scale sc = y_scale(lo, hi, false);
      auto Y = [&](double v) { return y0 + ph - ph * (v - sc.lo) / (sc.hi - sc.lo); };
      y_axis(cr, x0, y0, ph, sc, pw, g % static_cast<std::size_t>(ncols) == 0 ? c.y_label : "");
      text(cr, x0 + 0.5 * pw, y0 - 10, groups[g], 15, true, 0.5);
      const double slot = pw / static_cast<double>(cats.size());
      for (std::size_t k = 0; k < cats.size(); ++k) {
        const double cx = x0 + (static_cast<double>(k) + 0.5) * slot;
        const double bw = std::min(0.6 * slot, 34.0);
        // Category label under the axis.
        color(cr, kInk);
        text(cr, cx + 4, y0 + ph + 14, cats[k], 12, false, 1.0, -kPi / 5);
        auto it = vals[groups[g]].find(cats[k]);
        if (it == vals[groups[g]].end() || it->second.empty()) continue;
        const BoxStats st = box_stats(it->second);
        cairo_save(cr);
        cairo_set_line_width(cr, 1.3);
        color(cr, kInk);
        // Whiskers with caps.
        cairo_move_to(cr, cx, Y(st.q3));
        cairo_line_to(cr, cx, Y(st.hi_whisker));
        cairo_move_to(cr, cx, Y(st.q1));
        cairo_line_to(cr, cx, Y(st.lo_whisker));
        cairo_move_to(cr, cx - 0.3 * bw, Y(st.hi_whisker));
        cairo_line_to(cr, cx + 0.3 * bw, Y(st.hi_whisker));
        cairo_move_to(cr, cx - 0.3 * bw, Y(st.lo_whisker));
        cairo_line_to(cr, cx + 0.3 * bw, Y(st.lo_whisker));
        cairo_stroke(cr);
        // Box.
        const double by = Y(st.q3), bh = std::max(1.5, Y(st.q1) - Y(st.q3));
        cairo_rectangle(cr, cx - 0.5 * bw, by, bw, bh);
        color(cr, palette(k), 0.75);
        cairo_fill_preserve(cr);
        color(cr, kInk);
        cairo_stroke(cr);
        // Median.
        cairo_set_line_width(cr, 2.4);
        cairo_move_to(cr, cx - 0.5 * bw, Y(st.median));
        cairo_line_to(cr, cx + 0.5 * bw, Y(st.median));
        cairo_stroke(cr);
        // Mean: a cross.
        cairo_set_line_width(cr, 1.8);
        const double m = Y(st.mean);
        cairo_move_to(cr, cx - 5, m - 5);
        cairo_line_to(cr, cx + 5, m + 5);
        cairo_move_to(cr, cx - 5, m + 5);
        cairo_line_to(cr, cx + 5, m - 5);
        cairo_stroke(cr);
        // Outliers: dots.
        for (double o : st.outliers) {
          cairo_new_sub_path(cr);
          cairo_arc(cr, cx, Y(o), 3, 0, 2 * kPi);
        }
        cairo_fill(cr);
        cairo_restore(cr);
      }
      if (ref) {
        cairo_save(cr);
        const double d[2] = {7, 5};
        cairo_set_dash(cr, d, 2, 0);
        cairo_set_line_width(cr, 1.6);
        color(cr, kInk);
        cairo_move_to(cr, x0, Y(*ref));
        cairo_line_to(cr, x0 + pw, Y(*ref));
        cairo_stroke(cr);
        cairo_restore(cr);
        char b[64];
        std::snprintf(b, sizeof b, "%s %.1f", c.reference_label.c_str(), *ref);
        const double tw = text_width(cr, b, 12);
        cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
        cairo_rectangle(cr, x0 + pw - tw - 8, Y(*ref) - 19, tw + 6, 15);
        cairo_fill(cr);
        color(cr, kInk);
        text(cr, x0 + pw - 5, Y(*ref) - 7, b, 12, false, 1.0);
      }
    }
    // The key to the marks.
    const double ky = H - 24;
    color(cr, kInk);
    text(cr, left - 50, ky, "box: quartiles, bar: median, x: mean, whiskers: 1.5 IQR, dots: outliers", 12);
  };
  return render(W, H, draw, png, svg, error);
}

bool draw_sweep(const SweepChart& c, const std::string& png, const std::string& svg, std::string* error) {
  if (c.rows.empty()) {
    *error = (png.empty() ? svg : png) + ": no rows to plot";
    return false;
  }
  const auto groups = ordered(c.group_order, c.rows, true);
  const auto cats = ordered(c.category_order, c.rows, false);
  std::map<std::string, std::map<std::string, std::vector<double>>> vals;
  for (const StudyRow& r : c.rows)
    if (std::isfinite(r.value)) vals[r.group][r.category].push_back(r.value);
  struct MS {
    double mean = std::numeric_limits<double>::quiet_NaN(), sd = 0;
  };
  auto ms = [&](const std::string& g, const std::string& k) {
    MS m;
    auto it = vals[g].find(k);
    if (it == vals[g].end() || it->second.empty()) return m;
    const auto& v = it->second;
    m.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
    if (v.size() > 1) {
      double ss = 0;
      for (double x : v) ss += (x - m.mean) * (x - m.mean);
      m.sd = std::sqrt(ss / static_cast<double>(v.size() - 1));
    }
    return m;
  };
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& g : groups)
    for (const auto& k : cats) {
      const MS m = ms(g, k);
      if (!std::isfinite(m.mean)) continue;
      lo = std::min(lo, m.mean - m.sd);
      hi = std::max(hi, m.mean + m.sd);
    }
  if (!std::isfinite(lo)) {
    lo = 0;
    hi = 1;
  }
  const bool bars = c.style == SweepChart::Style::kBars;
  const Scale sc = y_scale(lo, hi, bars || lo >= 0);
  const double left = 100, top = 100, pw = std::max(560.0, 90.0 * static_cast<double>(groups.size())), ph = 380;
  const double W = left + pw + 60, H = top + ph + 110;
  auto draw = [&](cairo_t* cr) {
    color(cr, kInk);
    text(cr, left - 60, 34, c.title, 20, true);
    legend_row(cr, left - 60, 66, cats, W - left);
    y_axis(cr, left, top, ph, sc, pw, c.y_label);
    auto Y = [&](double v) { return top + ph - ph * (v - sc.lo) / (sc.hi - sc.lo); };
    const double slot = pw / static_cast<double>(groups.size());
    for (std::size_t g = 0; g < groups.size(); ++g) {
      color(cr, kInk);
      text(cr, left + (static_cast<double>(g) + 0.5) * slot, top + ph + 20, groups[g], 13, false, 0.5);
    }
    text(cr, left + 0.5 * pw, top + ph + 48, c.x_label, 14, false, 0.5);
    for (std::size_t k = 0; k < cats.size(); ++k) {
      std::vector<std::pair<double, double>> pts;
      for (std::size_t g = 0; g < groups.size(); ++g) {
        const MS m = ms(groups[g], cats[k]);
        if (!std::isfinite(m.mean)) continue;
        double cx = left + (static_cast<double>(g) + 0.5) * slot;
        const double bw = 0.8 * slot / static_cast<double>(cats.size());
        if (bars) cx = left + static_cast<double>(g) * slot + 0.1 * slot + (static_cast<double>(k) + 0.5) * bw;
        cairo_save(cr);
        if (bars) {
          cairo_rectangle(cr, cx - 0.45 * bw, Y(m.mean), 0.9 * bw, Y(std::max(sc.lo, 0.0)) - Y(m.mean));
          color(cr, palette(k), 0.85);
          cairo_fill_preserve(cr);
          color(cr, kInk);
          cairo_set_line_width(cr, 1);
          cairo_stroke(cr);
        }
        if (m.sd > 0) {
          color(cr, kInk);
          cairo_set_line_width(cr, 1.2);
          cairo_move_to(cr, cx, Y(m.mean - m.sd));
          cairo_line_to(cr, cx, Y(m.mean + m.sd));
          cairo_move_to(cr, cx - 4, Y(m.mean - m.sd));
          cairo_line_to(cr, cx + 4, Y(m.mean - m.sd));
          cairo_move_to(cr, cx - 4, Y(m.mean + m.sd));
          cairo_line_to(cr, cx + 4, Y(m.mean + m.sd));
          cairo_stroke(cr);
        }
        cairo_restore(cr);
        pts.emplace_back(cx, Y(m.mean));
      }
      if (!bars && !pts.empty()) {
        cairo_save(cr);
        color(cr, palette(k));
        cairo_set_line_width(cr, 2.2);
        cairo_move_to(cr, pts[0].first, pts[0].second);
        for (const auto& p : pts) cairo_line_to(cr, p.first, p.second);
        cairo_stroke(cr);
        for (const auto& p : pts) {
          cairo_new_sub_path(cr);
          cairo_arc(cr, p.first, p.second, 4.5, 0, 2 * kPi);
        }
        cairo_fill(cr);
        cairo_restore(cr);
      }
    }
    color(cr, kInk);
    text(cr, left - 60, H - 22, bars ? "bars: mean, whiskers: ±1 standard deviation" : "points: mean, whiskers: ±1 standard deviation", 12);
  };
  return render(W, H, draw, png, svg, error);
}

#endif

}  // namespace tape::hil
