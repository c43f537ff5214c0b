#include "tsplib.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <istream>
#include <sstream>

namespace tape::hil {

double tsplib_euc_2d(double dx, double dy) {
  return static_cast<double>(static_cast<long long>(std::sqrt(dx * dx + dy * dy) + 0.5));
}

double tsplib_ceil_2d(double dx, double dy) { return std::ceil(std::sqrt(dx * dx + dy * dy)); }

double tsplib_att(double dx, double dy) {
  const double r = std::sqrt((dx * dx + dy * dy) / 10.0);
  const double t = static_cast<double>(static_cast<long long>(r + 0.5));
  return t < r ? t + 1.0 : t;
}

double tsplib_known_optimum(const std::string& name) {
  static const struct {
    const char* name;
    double optimum;
  } known[] = {{"eil51", 426},     {"berlin52", 7542}, {"st70", 675},     {"eil76", 538},
               {"pr76", 108159},   {"kroA100", 21282}, {"rd100", 7910},   {"eil101", 629},
               {"lin105", 14379},  {"ch130", 6110},    {"ch150", 6528},   {"kroA200", 29368},
               {"a280", 2579}};
  for (const auto& k : known)
    if (name == k.name) return k.optimum;
  return 0.0;
}

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream is(s);
  std::string t;
  while (is >> t) out.push_back(t);
  return out;
}

bool to_number(const std::string& t, double& v) {
  if (t.empty()) return false;
  errno = 0;
  char* end = nullptr;
  v = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size() && errno != ERANGE && std::isfinite(v);
}

bool to_int(const std::string& t, long long& v) {
  if (t.empty()) return false;
  errno = 0;
  char* end = nullptr;
  v = std::strtoll(t.c_str(), &end, 10);
  return end == t.c_str() + t.size() && errno != ERANGE;
}

// A token that reads as a TSPLIB keyword (EOF, DISPLAY_DATA_SECTION, …): the end of a section.
bool is_word(const std::string& t) {
  if (t.empty() || !std::isupper(static_cast<unsigned char>(t[0]))) return false;
  for (char ch : t)
    if (!std::isupper(static_cast<unsigned char>(ch)) && !std::isdigit(static_cast<unsigned char>(ch)) && ch != '_')
      return false;
  return true;
}

bool is_header_keyword(const std::string& k) {
  static const char* const keys[] = {"NAME", "TYPE", "COMMENT", "DIMENSION", "EDGE_WEIGHT_TYPE",
                                     "EDGE_WEIGHT_FORMAT", "NODE_COORD_TYPE", "DISPLAY_DATA_TYPE"};
  for (const char* key : keys)
    if (k == key) return true;
  return false;
}

enum class Format { kNone, kFull, kUpperRow, kLowerRow, kUpperDiagRow, kLowerDiagRow };

bool format_of(const std::string& s, Format& f) {
  // For a symmetric matrix the column forms list the same numbers as the transposed row forms.
  if (s == "FULL_MATRIX") f = Format::kFull;
  else if (s == "UPPER_ROW" || s == "LOWER_COL") f = Format::kUpperRow;
  else if (s == "LOWER_ROW" || s == "UPPER_COL") f = Format::kLowerRow;
  else if (s == "UPPER_DIAG_ROW" || s == "LOWER_DIAG_COL") f = Format::kUpperDiagRow;
  else if (s == "LOWER_DIAG_ROW" || s == "UPPER_DIAG_COL") f = Format::kLowerDiagRow;
  else return false;
  return true;
}

long long weight_count(Format f, long long n) {
  switch (f) {
    case Format::kFull: return n * n;
    case Format::kUpperRow:
    case Format::kLowerRow: return n * (n - 1) / 2;
    case Format::kUpperDiagRow:
    case Format::kLowerDiagRow: return n * (n + 1) / 2;
    case Format::kNone: break;
  }
  return 0;
}

class Parser {
 public:
  Parser(std::istream& in, const std::string& file, int max_nodes, TsplibInstance& out)
      : in_(in), file_(file), max_nodes_(max_nodes), out_(out) {}

  bool run(std::string& error) {
    const bool ok = parse();
    if (!ok) error = error_;
    return ok;
  }

 private:
  bool fail(int line, const std::string& field, const std::string& what) {
    error_ = file_ + ":" + std::to_string(line) + ": " + field + ": " + what;
    return false;
  }
  bool next_line(std::string& line) {
    if (!std::getline(in_, line)) return false;
    ++line_no_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }

  bool parse() {
    std::string line;
    bool seen_eof = false;
    while (!seen_eof && next_line(line)) {
      const std::string t = trim(line);
      if (t.empty()) continue;
      std::string key, value;
      const auto colon = t.find(':');
      if (colon == std::string::npos) {
        key = t;
        const std::string first = split(t)[0];
        if (first != t && is_header_keyword(first))
          return fail(line_no_, first, "expected '" + first + " : value'");
      } else {
        key = trim(t.substr(0, colon));
        value = trim(t.substr(colon + 1));
      }
      if (key == "NAME") {
        out_.name = value;
      } else if (key == "COMMENT") {
      } else if (key == "TYPE") {
        if (value != "TSP") return fail(line_no_, "TYPE", "'" + value + "' is not supported (symmetric TSP only)");
        type_seen_ = true;
      } else if (key == "DIMENSION") {
        long long d = 0;
        if (!to_int(value, d) || d < 1) return fail(line_no_, "DIMENSION", "'" + value + "' is not a positive integer");
        if (d > max_nodes_)
          return fail(line_no_, "DIMENSION", std::to_string(d) + " nodes, more than the solver's capacity of " +
                                                 std::to_string(max_nodes_) + " (--max-nodes)");
        if (out_.n != 0) return fail(line_no_, "DIMENSION", "given twice");
        out_.n = static_cast<int>(d);
        out_.dimension_line = line_no_;
      } else if (key == "EDGE_WEIGHT_TYPE") {
        if (value != "EUC_2D" && value != "CEIL_2D" && value != "ATT" && value != "EXPLICIT")
          return fail(line_no_, "EDGE_WEIGHT_TYPE",
                      "'" + value + "' is not supported (EUC_2D, CEIL_2D, ATT, EXPLICIT)");
        out_.edge_weight_type = value;
      } else if (key == "EDGE_WEIGHT_FORMAT") {
        if (!format_of(value, format_) && value != "FUNCTION")
          return fail(line_no_, "EDGE_WEIGHT_FORMAT", "'" + value + "' is not supported");
        out_.edge_weight_format = value;
        format_line_ = line_no_;
      } else if (key == "NODE_COORD_TYPE") {
        if (value != "TWOD_COORDS") return fail(line_no_, "NODE_COORD_TYPE", "'" + value + "' is not supported (TWOD_COORDS)");
      } else if (key == "DISPLAY_DATA_TYPE") {
      } else if (key == "NODE_COORD_SECTION") {
        if (!value.empty()) return fail(line_no_, key, "unexpected '" + value + "' after the keyword");
        if (!read_coords()) return false;
      } else if (key == "EDGE_WEIGHT_SECTION") {
        if (!value.empty()) return fail(line_no_, key, "unexpected '" + value + "' after the keyword");
        if (!read_weights()) return false;
      } else if (key == "DISPLAY_DATA_SECTION") {
        if (!skip_display()) return false;
      } else if (key == "EOF") {
        seen_eof = true;
      } else {
        double v;
        const std::string first = split(t)[0];
        if (to_number(first, v) && last_section_ == "NODE_COORD_SECTION")
          return fail(line_no_, last_section_, "more than DIMENSION " + std::to_string(out_.n) + " nodes");
        if (to_number(first, v) && last_section_ == "EDGE_WEIGHT_SECTION")
          return fail(line_no_, last_section_, "more than the " + std::to_string(weight_count(format_, out_.n)) +
                                                   " weights of " + out_.edge_weight_format +
                                                   " with DIMENSION " + std::to_string(out_.n));
        if (to_number(first, v)) return fail(line_no_, "header", "number '" + first + "' outside a section");
        return fail(line_no_, "header", "unknown keyword '" + key + "'");
      }
    }
    return finish();
  }

  bool need_dimension(const std::string& section) {
    if (out_.n == 0) return fail(line_no_, section, "before DIMENSION");
    return true;
  }

  bool read_coords() {
    if (!need_dimension("NODE_COORD_SECTION")) return false;
    if (!x_.empty()) return fail(line_no_, "NODE_COORD_SECTION", "given twice");
    const int n = out_.n;
    x_.assign(n, 0.0);
    y_.assign(n, 0.0);
    std::vector<char> seen(n, 0);
    int got = 0;
    std::string line;
    while (got < n) {
      if (!next_line(line))
        return fail(line_no_, "NODE_COORD_SECTION", "the file ends after " + std::to_string(got) +
                                                         " of DIMENSION " + std::to_string(n) + " nodes");
      const auto tok = split(line);
      if (tok.empty()) continue;
      if (is_word(tok[0]))
        return fail(line_no_, "NODE_COORD_SECTION", std::to_string(got) + " of DIMENSION " + std::to_string(n) +
                                                         " nodes before '" + tok[0] + "'");
      long long id = 0;
      if (!to_int(tok[0], id)) return fail(line_no_, "NODE_COORD_SECTION", "node number '" + tok[0] + "' is not an integer");
      if (tok.size() != 3)
        return fail(line_no_, "NODE_COORD_SECTION", "node " + tok[0] + ": expected 'number x y', got " +
                                                         std::to_string(tok.size()) + " fields");
      if (id < 1 || id > n)
        return fail(line_no_, "NODE_COORD_SECTION", "node number " + tok[0] + " is outside 1.." + std::to_string(n));
      if (seen[id - 1]) return fail(line_no_, "NODE_COORD_SECTION", "node " + tok[0] + " given twice");
      double vx, vy;
      if (!to_number(tok[1], vx))
        return fail(line_no_, "NODE_COORD_SECTION", "node " + tok[0] + ": x coordinate '" + tok[1] + "' is not a number");
      if (!to_number(tok[2], vy))
        return fail(line_no_, "NODE_COORD_SECTION", "node " + tok[0] + ": y coordinate '" + tok[2] + "' is not a number");
      seen[id - 1] = 1;
      x_[id - 1] = vx;
      y_[id - 1] = vy;
      ++got;
    }
    last_section_ = "NODE_COORD_SECTION";
    return true;
  }

  bool read_weights() {
    if (!need_dimension("EDGE_WEIGHT_SECTION")) return false;
    if (format_ == Format::kNone) return fail(line_no_, "EDGE_WEIGHT_SECTION", "before a supported EDGE_WEIGHT_FORMAT");
    if (!w_.empty()) return fail(line_no_, "EDGE_WEIGHT_SECTION", "given twice");
    const long long want = weight_count(format_, out_.n);
    const std::string what = " weights of " + out_.edge_weight_format + " with DIMENSION " + std::to_string(out_.n);
    w_.reserve(static_cast<std::size_t>(want));
    std::string line;
    while (static_cast<long long>(w_.size()) < want) {
      if (!next_line(line))
        return fail(line_no_, "EDGE_WEIGHT_SECTION", "the file ends after " + std::to_string(w_.size()) + " of the " +
                                                          std::to_string(want) + what);
      const auto tok = split(line);
      for (std::size_t i = 0; i < tok.size(); ++i) {
        if (static_cast<long long>(w_.size()) == want)
          return fail(line_no_, "EDGE_WEIGHT_SECTION", "more than the " + std::to_string(want) + what);
        if (is_word(tok[i]))
          return fail(line_no_, "EDGE_WEIGHT_SECTION", std::to_string(w_.size()) + " of the " + std::to_string(want) +
                                                            what + " before '" + tok[i] + "'");
        double v;
        if (!to_number(tok[i], v))
          return fail(line_no_, "EDGE_WEIGHT_SECTION", "weight '" + tok[i] + "' is not a number");
        w_.push_back(v);
      }
    }
    weights_line_ = line_no_;
    last_section_ = "EDGE_WEIGHT_SECTION";
    return true;
  }

  bool skip_display() {
    if (!need_dimension("DISPLAY_DATA_SECTION")) return false;
    std::string line;
    int got = 0;
    while (got < out_.n && next_line(line)) {
      const auto tok = split(line);
      if (tok.empty()) continue;
      if (is_word(tok[0]))
        return fail(line_no_, "DISPLAY_DATA_SECTION", std::to_string(got) + " of DIMENSION " +
                                                           std::to_string(out_.n) + " nodes before '" + tok[0] + "'");
      ++got;
    }
    last_section_ = "DISPLAY_DATA_SECTION";
    return true;
  }

  bool finish() {
    const int end = line_no_;
    if (out_.n == 0) return fail(end, "DIMENSION", "missing");
    if (out_.edge_weight_type.empty()) return fail(end, "EDGE_WEIGHT_TYPE", "missing");
    if (!type_seen_) return fail(end, "TYPE", "missing (TYPE : TSP)");
    const int n = out_.n;
    const auto nn = static_cast<std::size_t>(n);
    out_.cost.assign(nn * nn, 0.0);
    if (out_.edge_weight_type == "EXPLICIT") {
      if (format_ == Format::kNone)
        return fail(format_line_ ? format_line_ : end, "EDGE_WEIGHT_FORMAT",
                    format_line_ ? "'" + out_.edge_weight_format + "' with EDGE_WEIGHT_TYPE EXPLICIT" : "missing for EXPLICIT");
      if (w_.empty()) return fail(end, "EDGE_WEIGHT_SECTION", "missing");
      std::size_t k = 0;
      auto set = [&](int i, int j) {
        const double v = w_[k++];
        if (i != j) out_.cost[i * nn + j] = out_.cost[j * nn + i] = v;
      };
      switch (format_) {
        case Format::kFull:
          for (int i = 0; i < n; ++i) {
            for (int j = 0; j < n; ++j) {
              const double v = w_[k++];
              if (i != j) out_.cost[i * nn + j] = v;  // the diagonal is read and ignored
            }
          }
          for (int i = 0; i < n; ++i)
            for (int j = i + 1; j < n; ++j)
              if (out_.cost[i * nn + j] != out_.cost[j * nn + i]) {
                std::ostringstream m;
                m << "not symmetric: weight(" << i + 1 << "," << j + 1 << ") = " << out_.cost[i * nn + j]
                  << " but weight(" << j + 1 << "," << i + 1 << ") = " << out_.cost[j * nn + i];
                return fail(weights_line_, "EDGE_WEIGHT_SECTION", m.str());
              }
          break;
        case Format::kUpperRow:
          for (int i = 0; i < n; ++i)
            for (int j = i + 1; j < n; ++j) set(i, j);
          break;
        case Format::kLowerRow:
          for (int i = 0; i < n; ++i)
            for (int j = 0; j < i; ++j) set(i, j);
          break;
        case Format::kUpperDiagRow:
          for (int i = 0; i < n; ++i)
            for (int j = i; j < n; ++j) set(i, j);
          break;
        case Format::kLowerDiagRow:
          for (int i = 0; i < n; ++i)
            for (int j = 0; j <= i; ++j) set(i, j);
          break;
        case Format::kNone: break;
      }
    } else {
      if (x_.empty()) return fail(end, "NODE_COORD_SECTION", "missing for EDGE_WEIGHT_TYPE " + out_.edge_weight_type);
      double (*dist)(double, double) = out_.edge_weight_type == "EUC_2D"    ? tsplib_euc_2d
                                       : out_.edge_weight_type == "CEIL_2D" ? tsplib_ceil_2d
                                                                            : tsplib_att;
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j)
          out_.cost[i * nn + j] = out_.cost[j * nn + i] = dist(x_[i] - x_[j], y_[i] - y_[j]);
    }
    if (out_.name.empty()) {
      std::string base = file_.substr(file_.find_last_of('/') + 1);
      out_.name = base.substr(0, base.find_last_of('.'));
    }
    return true;
  }

  std::istream& in_;
  const std::string& file_;
  const int max_nodes_;
  TsplibInstance& out_;
  int line_no_ = 0;
  int format_line_ = 0;
  int weights_line_ = 0;
  bool type_seen_ = false;
  Format format_ = Format::kNone;
  std::string last_section_;
  std::vector<double> x_, y_, w_;
  std::string error_;
};

}  // namespace

bool parse_tsplib(std::istream& in, const std::string& file, int max_nodes, TsplibInstance& out,
                  std::string& error) {
  out = TsplibInstance{};
  return Parser(in, file, max_nodes, out).run(error);
}

bool read_tsplib(const std::string& path, int max_nodes, TsplibInstance& out, std::string& error) {
  std::ifstream f(path);
  if (!f) {
    error = path + ":0: file: cannot open (" + std::strerror(errno) + ")";
    return false;
  }
  return parse_tsplib(f, path, max_nodes, out, error);
}

}  // namespace tape::hil
