// TSPLIB 95 reader for symmetric TSP instances (desk side: heap and I/O are fine here).
//
// Supported: NAME, TYPE (TSP only), COMMENT, DIMENSION, EDGE_WEIGHT_TYPE EUC_2D / CEIL_2D / ATT
// (TSPLIB's integer distances: EUC_2D is nint(sqrt(dx² + dy²)) = (int)(d + 0.5)) and EXPLICIT
// with EDGE_WEIGHT_FORMAT FULL_MATRIX, UPPER_ROW, LOWER_ROW, UPPER_DIAG_ROW, LOWER_DIAG_ROW (and
// the *_COL forms, which for a symmetric matrix list the same numbers as the transposed *_ROW
// form), NODE_COORD_TYPE TWOD_COORDS, DISPLAY_DATA_TYPE, NODE_COORD_SECTION,
// EDGE_WEIGHT_SECTION, DISPLAY_DATA_SECTION (read and ignored), EOF.
//
// Every problem is reported as one line "FILE:LINE: FIELD: what" (LINE 0 when the file cannot
// be opened): malformed header lines, unknown keywords, unsupported types, DIMENSION not a
// positive integer or above the caller's capacity, too few or too many coordinates or weights,
// node numbers out of range or repeated, non-numeric or non-finite values, an asymmetric
// FULL_MATRIX, a missing section.
//
// Time: O(file size + n²). Memory: the n×n double matrix plus the coordinates.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace tape::hil {

struct TsplibInstance {
  std::string name;                // NAME, or the file name without folder and extension
  std::string edge_weight_type;    // EUC_2D, CEIL_2D, ATT or EXPLICIT
  std::string edge_weight_format;  // EXPLICIT only
  int n = 0;
  int dimension_line = 0;          // where DIMENSION was given, for messages about node numbers
  std::vector<double> cost;        // n×n row-major, symmetric, zero diagonal, integral values
};

// Reads `path`; false and `error` set on any problem. Files with more than max_nodes nodes are
// refused at their DIMENSION line.
bool read_tsplib(const std::string& path, int max_nodes, TsplibInstance& out, std::string& error);
// The same from a stream; `file` only names the source in messages.
bool parse_tsplib(std::istream& in, const std::string& file, int max_nodes, TsplibInstance& out,
                  std::string& error);

// TSPLIB's distance functions on one coordinate difference.
double tsplib_euc_2d(double dx, double dy);
double tsplib_ceil_2d(double dx, double dy);
double tsplib_att(double dx, double dy);

// Optimal closed-tour lengths of the instances in ../shared/data/tsplib (DESIGN.md §9) by NAME;
// 0 when unknown.
double tsplib_known_optimum(const std::string& name);

}  // namespace tape::hil
