// The TSPLIB reader (every explicit format against the matrix it was written from, the distance
// functions, each error with its line) and the solver's quality on the 13 shared TSPLIB
// instances: the targets of DESIGN.md §9 as a test (deterministic: fixed seeds, no timing).
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "held_karp.h"
#include "shared_data.h"
#include "tape/planner/tsp.h"
#include "tape/rt/memory_plan.h"
#include "tape/rt/prng.h"
#include "tsplib.h"

using tape::hil::parse_tsplib;
using tape::hil::read_tsplib;
using tape::hil::TsplibInstance;

namespace {

bool parse(const std::string& text, TsplibInstance& out, std::string& err, int max_nodes = 256) {
  std::istringstream in(text);
  return parse_tsplib(in, "t.tsp", max_nodes, out, err);
}

// The error message of a text that must be refused.
std::string error_of(const std::string& text, int max_nodes = 256) {
  TsplibInstance t;
  std::string err;
  EXPECT_FALSE(parse(text, t, err, max_nodes)) << text;
  return err;
}

const char* kHead = "NAME : t\nTYPE : TSP\nDIMENSION : 4\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n";

}  // namespace

TEST(Tsplib, EveryExplicitFormatGivesTheMatrixItWasWrittenFrom) {
  const int n = 7;
  tape::rt::Rng rng(11);
  std::vector<int> m(n * n, 0);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) m[i * n + j] = m[j * n + i] = 1 + static_cast<int>(rng.below(999));
  struct Form {
    const char* name;
    bool (*take)(int i, int j);  // which (row, column) entries the format lists, row by row
    bool by_column;
  };
  const Form forms[] = {
      {"FULL_MATRIX", [](int, int) { return true; }, false},
      {"UPPER_ROW", [](int i, int j) { return j > i; }, false},
      {"LOWER_ROW", [](int i, int j) { return j < i; }, false},
      {"UPPER_DIAG_ROW", [](int i, int j) { return j >= i; }, false},
      {"LOWER_DIAG_ROW", [](int i, int j) { return j <= i; }, false},
      {"UPPER_COL", [](int i, int j) { return i < j; }, true},
      {"LOWER_COL", [](int i, int j) { return i > j; }, true},
      {"UPPER_DIAG_COL", [](int i, int j) { return i <= j; }, true},
      {"LOWER_DIAG_COL", [](int i, int j) { return i >= j; }, true},
  };
  for (const Form& f : forms) {
    std::ostringstream s;
    s << "NAME: x" << f.name << "\nTYPE: TSP\nCOMMENT: written by the test\nDIMENSION: " << n
      << "\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: " << f.name << "\nEDGE_WEIGHT_SECTION\n";
    int count = 0;
    for (int a = 0; a < n; ++a) {
      for (int b = 0; b < n; ++b) {
        // Row forms list (row a, column b); column forms list column a top to bottom.
        const int i = f.by_column ? b : a, j = f.by_column ? a : b;
        if (!f.take(i, j)) continue;
        s << (i == j ? 0 : m[i * n + j]) << ((++count % 5) ? " " : "\n");  // lines break anywhere
      }
    }
    s << "\nEOF\n";
    TsplibInstance t;
    std::string err;
    ASSERT_TRUE(parse(s.str(), t, err)) << f.name << ": " << err;
    EXPECT_EQ(t.n, n);
    EXPECT_EQ(t.name, std::string("x") + f.name);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        EXPECT_EQ(t.cost[i * n + j], i == j ? 0.0 : static_cast<double>(m[i * n + j])) << f.name << " " << i << "," << j;
  }
}

TEST(Tsplib, DistanceFunctions) {
  // EUC_2D rounds to nearest (TSPLIB's nint = (int)(x + 0.5)), CEIL_2D rounds up, ATT is the
  // pseudo-Euclidean distance rounded up when nint falls short.
  EXPECT_EQ(tape::hil::tsplib_euc_2d(3, 4), 5.0);
  EXPECT_EQ(tape::hil::tsplib_euc_2d(1, 1), 1.0);   // 1.414
  EXPECT_EQ(tape::hil::tsplib_euc_2d(1.5, 1), 2.0); // 1.803
  EXPECT_EQ(tape::hil::tsplib_ceil_2d(1, 1), 2.0);
  EXPECT_EQ(tape::hil::tsplib_ceil_2d(3, 4), 5.0);
  EXPECT_EQ(tape::hil::tsplib_att(10, 0), 4.0);     // sqrt(10) = 3.16: nint 3 < 3.16, so 4
  EXPECT_EQ(tape::hil::tsplib_att(0, 30), 10.0);    // sqrt(90) = 9.49: nint 9 < 9.49, so 10
  EXPECT_EQ(tape::hil::tsplib_att(0, 20), 7.0);     // sqrt(40) = 6.32: nint 6 < 6.32, so 7
  EXPECT_EQ(tape::hil::tsplib_att(0, 0), 0.0);

  TsplibInstance t;
  std::string err;
  ASSERT_TRUE(parse("NAME: c\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: CEIL_2D\nNODE_COORD_SECTION\n"
                    "1 0 0\n3 1 1\n2 3.0 4.0\nEOF\n", t, err)) << err;
  EXPECT_EQ(t.cost[0 * 3 + 1], 5.0);
  EXPECT_EQ(t.cost[0 * 3 + 2], 2.0);
  EXPECT_EQ(t.cost[2 * 3 + 1], 4.0);  // (1,1)-(3,4): sqrt(13) = 3.6 up to 4
}

TEST(Tsplib, ErrorsNameTheLineAndTheField) {
  struct Case {
    std::string text;
    std::string expect;  // the message must start with this
  };
  const std::string h = kHead;
  const Case cases[] = {
      {"NAME : t\nTYPE : TSP\nDIMENSION : fifty\n", "t.tsp:3: DIMENSION: 'fifty' is not a positive integer"},
      {"NAME : t\nTYPE : TSP\nDIMENSION : 0\n", "t.tsp:3: DIMENSION: '0' is not a positive integer"},
      {"NAME : t\nTYPE : TSP\nDIMENSION : 300\n", "t.tsp:3: DIMENSION: 300 nodes, more than the solver's capacity of 256"},
      {"NAME : t\nTYPE : ATSP\n", "t.tsp:2: TYPE: 'ATSP' is not supported"},
      {"NAME : t\nTYPE : TSP\nEDGE_WEIGHT_TYPE : GEO\n", "t.tsp:3: EDGE_WEIGHT_TYPE: 'GEO' is not supported"},
      {"NAME : t\nFOO : bar\n", "t.tsp:2: header: unknown keyword 'FOO'"},
      {"NAME : t\nDIMENSION 5\n", "t.tsp:2: DIMENSION: expected 'DIMENSION : value'"},
      {"NAME : t\nTYPE : TSP\nNODE_COORD_SECTION\n1 2 3\n", "t.tsp:3: NODE_COORD_SECTION: before DIMENSION"},
      {h + "1 0 0\n2 1 1\n3 2 x\n", "t.tsp:8: NODE_COORD_SECTION: node 3: y coordinate 'x' is not a number"},
      {h + "1 0 0\n2 1e999 1\n", "t.tsp:7: NODE_COORD_SECTION: node 2: x coordinate '1e999' is not a number"},
      {h + "1 0 0\n2 1 nan\n", "t.tsp:7: NODE_COORD_SECTION: node 2: y coordinate 'nan' is not a number"},
      {h + "1 0 0\n2 1 1\n3 2 2\nEOF\n", "t.tsp:9: NODE_COORD_SECTION: 3 of DIMENSION 4 nodes before 'EOF'"},
      {h + "1 0 0\n2 1 1\n", "t.tsp:7: NODE_COORD_SECTION: the file ends after 2 of DIMENSION 4 nodes"},
      {h + "1 0 0\n2 1 1\n3 2 2\n4 3 3\n5 4 4\nEOF\n", "t.tsp:10: NODE_COORD_SECTION: more than DIMENSION 4 nodes"},
      {h + "1 0 0\n2 1 1\n2 2 2\n", "t.tsp:8: NODE_COORD_SECTION: node 2 given twice"},
      {h + "1 0 0\n9 1 1\n", "t.tsp:7: NODE_COORD_SECTION: node number 9 is outside 1..4"},
      {h + "1 0 0\n2 1\n", "t.tsp:7: NODE_COORD_SECTION: node 2: expected 'number x y', got 2 fields"},
      {"NAME : t\nTYPE : TSP\nDIMENSION : 4\nEDGE_WEIGHT_TYPE : EUC_2D\nEOF\n", "t.tsp:5: NODE_COORD_SECTION: missing"},
      {"NAME : t\nDIMENSION : 4\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 1 1\n3 2 2\n4 3 3\n",
       "t.tsp:8: TYPE: missing"},
      {"NAME : t\nTYPE : TSP\nDIMENSION : 4\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : UPPER_ROW\n"
       "EDGE_WEIGHT_SECTION\n1 2 3\n4 5\nEOF\n",
       "t.tsp:9: EDGE_WEIGHT_SECTION: 5 of the 6 weights of UPPER_ROW with DIMENSION 4 before 'EOF'"},
      {"NAME : t\nTYPE : TSP\nDIMENSION : 4\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : UPPER_ROW\n"
       "EDGE_WEIGHT_SECTION\n1 2 3\n4 5 6 7\nEOF\n",
       "t.tsp:8: EDGE_WEIGHT_SECTION: more than the 6 weights of UPPER_ROW with DIMENSION 4"},
      {"NAME : t\nTYPE : TSP\nDIMENSION : 4\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : UPPER_ROW\n"
       "EDGE_WEIGHT_SECTION\n1 2 3\n4 5 6\n7\nEOF\n",
       "t.tsp:9: EDGE_WEIGHT_SECTION: more than the 6 weights of UPPER_ROW with DIMENSION 4"},
      {"NAME : t\nTYPE : TSP\nDIMENSION : 4\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : UPPER_ROW\n"
       "EDGE_WEIGHT_SECTION\n1 2 3\n4 five 6\n",
       "t.tsp:8: EDGE_WEIGHT_SECTION: weight 'five' is not a number"},
      {"NAME : t\nTYPE : TSP\nDIMENSION : 2\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : FULL_MATRIX\n"
       "EDGE_WEIGHT_SECTION\n0 3\n4 0\nEOF\n",
       "t.tsp:8: EDGE_WEIGHT_SECTION: not symmetric: weight(1,2) = 3 but weight(2,1) = 4"},
      {"NAME : t\nTYPE : TSP\nDIMENSION : 2\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : DIAGONAL\n",
       "t.tsp:5: EDGE_WEIGHT_FORMAT: 'DIAGONAL' is not supported"},
      {"NAME : t\nTYPE : TSP\nDIMENSION : 2\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_SECTION\n1\n",
       "t.tsp:5: EDGE_WEIGHT_SECTION: before a supported EDGE_WEIGHT_FORMAT"},
      {"NAME : t\nTYPE : TSP\n12 3 4\n", "t.tsp:3: header: number '12' outside a section"},
      {"", "t.tsp:0: DIMENSION: missing"},
  };
  for (const Case& c : cases) {
    const std::string err = error_of(c.text);
    EXPECT_EQ(err.rfind(c.expect, 0), 0u) << "got:      " << err << "\nexpected: " << c.expect;
    EXPECT_EQ(err.find('\n'), std::string::npos) << "one line: " << err;
  }
  TsplibInstance t;
  std::string err;
  EXPECT_FALSE(read_tsplib("/nonexistent/x.tsp", 256, t, err));
  EXPECT_EQ(err.rfind("/nonexistent/x.tsp:0: file: cannot open", 0), 0u) << err;
}

TEST(Tsplib, SharedInstancesParse) {
  for (const char* name : {"eil51", "berlin52", "st70", "eil76", "pr76", "kroA100", "rd100", "eil101", "lin105",
                           "ch130", "ch150", "kroA200", "a280"}) {
    TsplibInstance t;
    std::string err;
    ASSERT_TRUE(read_tsplib(tape::test::shared_path(std::string("data/tsplib/") + name + ".tsp"), 1000, t, err)) << err;
    EXPECT_EQ(t.name, name);
    EXPECT_EQ(std::to_string(t.n), std::string(name).substr(std::string(name).find_first_of("0123456789")));
    EXPECT_GT(tape::hil::tsplib_known_optimum(name), 0.0);
    EXPECT_EQ(t.edge_weight_type, "EUC_2D");
  }
}

namespace {
struct Carved {
  tape::rt::MemoryPlan plan;
  tape::rt::MemoryBlock block;
  tape::planner::TspSolver tsp;
  tape::planner::TspBaseline base;
  explicit Carved(const tape::planner::TspLimits& l) {
    tape::planner::TspSolver::plan(plan, l);
    tape::planner::TspBaseline::plan(plan, l);
    block = tape::rt::MemoryBlock::allocate(plan.total_bytes());
    tape::rt::Carver c(plan, block);
    EXPECT_TRUE(tsp.init(c, l) && base.init(c, l) && c.complete());
  }
};
}  // namespace

// DESIGN.md §9 targets at the default budget: mean gap ≤ 1 %, every instance ≤ 2 %, and the
// baseline clearly behind. A length below the optimum would mean wrong distances.
TEST(Tsplib, SolverMeetsTheGapTargetsOnTheSharedInstances) {
  tape::planner::TspLimits limits;
  limits.max_nodes = 280;  // a280 is above the flight capacity
  Carved sv(limits);
  double gap_sum = 0.0, base_gap_sum = 0.0;
  int count = 0;
  for (const char* name : {"eil51", "berlin52", "st70", "eil76", "pr76", "kroA100", "rd100", "eil101", "lin105",
                           "ch130", "ch150", "kroA200", "a280"}) {
    TsplibInstance t;
    std::string err;
    ASSERT_TRUE(read_tsplib(tape::test::shared_path(std::string("data/tsplib/") + name + ".tsp"), 1000, t, err)) << err;
    const double opt = tape::hil::tsplib_known_optimum(name);
    std::vector<std::int32_t> order(t.n);
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      tape::planner::TspBudget b;
      b.seed = seed;
      const auto r = sv.tsp.solve_closed(t.cost.data(), t.n, {}, b, order.data());
      ASSERT_TRUE(r.ok());
      const double gap = 100.0 * (r.length - opt) / opt;
      EXPECT_GE(r.length, opt) << name;
      EXPECT_LE(gap, 2.0) << name << " seed " << seed;
      gap_sum += gap;
      ++count;
    }
    const auto rb = sv.base.solve_closed(t.cost.data(), t.n, {}, tape::planner::TspBudget{}, order.data());
    ASSERT_TRUE(rb.ok());
    EXPECT_GE(rb.length, opt) << name;
    base_gap_sum += 100.0 * (rb.length - opt) / opt;
  }
  const double mean_gap = gap_sum / count;
  EXPECT_LE(mean_gap, 1.0);
  EXPECT_LT(mean_gap * 5.0, base_gap_sum / 13.0) << "ours " << mean_gap << " %, NN + 2-opt " << base_gap_sum / 13.0 << " %";
  RecordProperty("mean_gap_pct", std::to_string(mean_gap));
}

// The open path on a TSPLIB instance made small enough for Held–Karp: the solver (through the
// reader's matrix) must hit the exact optimum for every start/end pair tried.
TEST(Tsplib, OpenPathOnTsplibSubsetsIsOptimal) {
  TsplibInstance t;
  std::string err;
  ASSERT_TRUE(read_tsplib(tape::test::shared_path("data/tsplib/berlin52.tsp"), 1000, t, err)) << err;
  Carved sv(tape::planner::TspLimits{});
  for (int first = 0; first + 12 <= t.n; first += 8) {
    const int m = 12;
    std::vector<double> c(m * m);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) c[i * m + j] = t.cost[(first + i) * t.n + first + j];
    std::vector<std::int32_t> order(m);
    const auto r = sv.tsp.solve_open(c.data(), m, 0, m - 1, {}, tape::planner::TspBudget{}, order.data());
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.length, tape::test::held_karp_open(c, m, 0, m - 1)) << "nodes " << first + 1 << "..";
  }
}
