// Pictures (cairo): a mission's top (XY) and side (XZ) views like the paper's Fig. 1 and Fig. 4,
// and the study plots (box plots per world and planner like Fig. 3 and Fig. 5; a grouped bar or
// line chart for parameter sweeps like Fig. 6 and Fig. 7). Inputs are plain structs of vectors
// that the mission and study runners fill; outputs are PNG and/or SVG files, each written to a
// temporary file in the same folder and renamed into place, so a failure leaves nothing behind
// (a PNG already written by the same call is removed if its SVG then fails).
//
// Compiled with the desk tools only (TAPE_HAVE_DESK_TOOLS); without them every draw_* returns
// false with "built without cairo" and drawing_available() is false. The structs and the layer
// helpers exist in every build.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sim/world.h"
#include "tape/planner/map.h"

namespace tape::hil {

bool drawing_available();

struct Rgb {
  double r = 0, g = 0, b = 0;
};

// Voxel counts projected on the top (XY, along z) and side (XZ, along y) views, on cells of the
// map's resolution: how a map of millions of voxels reaches a picture without a list of points.
struct Projection {
  Vec3 origin = Vec3::Zero();
  double cell = 0.25;
  int nx = 0, ny = 0, nz = 0;
  std::vector<std::uint32_t> top_occupied, top_free;    // nx * ny
  std::vector<std::uint32_t> side_occupied, side_free;  // nx * nz

  void reset(const Aabb& bounds, double cell_size);
  bool empty() const { return nx == 0; }
  void add(const Vec3& p, bool occupied);
};

struct LabelledPath {
  std::string label;
  Rgb color;
  std::vector<Vec3> points;
  bool dashed = false;
};

struct MissionPicture {
  std::string title;
  std::vector<std::string> notes;  // text lines under the legend ("L_MAX 54.0 m", …)
  Aabb bounds;                     // the area drawn; if not valid(): the box of everything given
  Projection map;                  // the map (add_map_layers / add_world_layers fill it)
  std::vector<Vec3> occupied;      // extra occupied voxel centres (grey density, with `map`)
  std::vector<Vec3> free;          // extra known-free voxel centres (light tint)
  std::vector<Vec3> trajectory;    // brown
  std::vector<Vec3> tether;        // grey polyline, home → drone
  std::vector<Vec3> contacts;      // grey dots
  std::vector<Vec3> frontiers;     // dark blue points (frontier cluster voxels)
  std::vector<Vec3> viewpoints;    // cyan
  std::vector<Vec3> tour;          // dark blue polyline (the TSP tour)
  std::vector<LabelledPath> paths; // more polylines with a legend entry (path options, geodesic)
  std::optional<Vec3> goal;        // the next goal (cyan ring)
  std::optional<Vec3> home;        // base station
  std::optional<Vec3> drone;
};

// Fills pic.map from a planner map (occupied and free voxels of V); sets pic.bounds to V if unset.
void add_map_layers(MissionPicture& pic, const planner::PlannerMap& map);
// Fills pic.map from the truth: the walls (solid voxels with a free face neighbour) as occupied and
// the free space as free, inside pic.bounds (V if unset); also home.
void add_world_layers(MissionPicture& pic, const World& world);

// Writes the picture (top view above the side view, legend on the right). Either path may be empty
// to skip that format; not both. False with *error set (one line naming the file) on failure.
bool draw_mission(const MissionPicture& pic, const std::string& png_path, const std::string& svg_path,
                  std::string* error);

// One measured value: a panel (group: the world), a box or a series (category: the planner, or a
// path option), the value.
struct StudyRow {
  std::string group;
  std::string category;
  double value = 0;
};

// Box plots, one panel per group in a grid: Q1–Q3 box, median line, whiskers to the farthest
// values within 1.5 IQR, outliers as dots, the mean as a cross, and an optional dashed horizontal
// line per group (L_MAX). Orders default to first appearance.
struct BoxPlotChart {
  std::string title;
  std::string y_label;                                 // e.g. "distance (m)"
  std::vector<StudyRow> rows;
  std::vector<std::pair<std::string, double>> references;  // (group, value): dashed line
  std::string reference_label = "L_MAX";
  std::vector<std::string> group_order, category_order;
  int columns = 0;  // panels per row; 0: up to 4
};
bool draw_box_plots(const BoxPlotChart& chart, const std::string& png_path, const std::string& svg_path,
                    std::string* error);

// A sweep: the metric against a parameter value (the group, on the x axis in the given order), one
// series per category: grouped bars of the mean with ±1 standard deviation whiskers, or lines
// through the means.
struct SweepChart {
  enum class Style { kBars, kLines };
  std::string title;
  std::string x_label, y_label;
  std::vector<StudyRow> rows;
  Style style = Style::kBars;
  std::vector<std::string> group_order, category_order;
};
bool draw_sweep(const SweepChart& chart, const std::string& png_path, const std::string& svg_path,
                std::string* error);

// Box-plot statistics (exposed for tests): linear-interpolation quartiles.
struct BoxStats {
  double q1 = 0, median = 0, q3 = 0, lo_whisker = 0, hi_whisker = 0, mean = 0;
  std::vector<double> outliers;
  std::size_t n = 0;
};
BoxStats box_stats(std::vector<double> values);

}  // namespace tape::hil
