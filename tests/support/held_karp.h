// Held–Karp dynamic programme: the exact reference for small TSPs (tests only; heap is fine here).
// dp[S][j] = cheapest path that leaves the start, visits exactly the set S of the free nodes and
// ends at j ∈ S. Time O(2^m · m²), memory O(2^m · m) for m free nodes (m ≤ 16 here).
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

namespace tape::test {

// Cheapest path start → … → end through every node once (start != end).
inline double held_karp_open(const std::vector<double>& cost, int n, int start, int end) {
  auto c = [&](int i, int j) { return cost[static_cast<std::size_t>(i) * n + j]; };
  std::vector<int> free_nodes;
  for (int i = 0; i < n; ++i)
    if (i != start && i != end) free_nodes.push_back(i);
  const int m = static_cast<int>(free_nodes.size());
  if (m == 0) return c(start, end);
  const double inf = std::numeric_limits<double>::infinity();
  const std::size_t full = (std::size_t{1} << m) - 1;
  std::vector<double> dp((full + 1) * m, inf);
  for (int j = 0; j < m; ++j) dp[(std::size_t{1} << j) * m + j] = c(start, free_nodes[j]);
  for (std::size_t set = 1; set <= full; ++set) {
    for (int j = 0; j < m; ++j) {
      if (!(set >> j & 1)) continue;
      const double here = dp[set * m + j];
      if (here == inf) continue;
      for (int t = 0; t < m; ++t) {
        if (set >> t & 1) continue;
        const std::size_t next = set | std::size_t{1} << t;
        const double v = here + c(free_nodes[j], free_nodes[t]);
        if (v < dp[next * m + t]) dp[next * m + t] = v;
      }
    }
  }
  double best = inf;
  for (int j = 0; j < m; ++j) {
    const double v = dp[full * m + j] + c(free_nodes[j], end);
    if (v < best) best = v;
  }
  return best;
}

// Cheapest closed tour (n ≥ 2): the cheapest path from node 0 back to node 0.
inline double held_karp_closed(const std::vector<double>& cost, int n) {
  auto c = [&](int i, int j) { return cost[static_cast<std::size_t>(i) * n + j]; };
  if (n <= 1) return 0.0;
  if (n == 2) return c(0, 1) + c(1, 0);
  const double inf = std::numeric_limits<double>::infinity();
  double best = inf;
  // Fix node 1 as the last node before returning to 0 for each choice: equivalent to an open path
  // 0 → … → j plus the edge j → 0; take the best j.
  for (int j = 1; j < n; ++j) {
    const double v = held_karp_open(cost, n, 0, j) + c(j, 0);
    if (v < best) best = v;
  }
  return best;
}

}  // namespace tape::test
