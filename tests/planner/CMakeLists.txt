tape_test(test_planner_map SOURCES test_map.cpp LIBS tape::planner)
tape_test(test_planner_frontier SOURCES test_frontier.cpp LIBS tape::planner)
tape_test(test_planner_roadmap SOURCES test_roadmap.cpp LIBS tape::planner)

# The open-path / closed-tour TSP (issue 3): exactness against Held–Karp (tests/support/held_karp.h), validity,
# determinism, no heap after init, warm start, budgets.
tape_test(test_planner_tsp SOURCES test_tsp.cpp LIBS tape::planner)
tape_test(test_planner_global SOURCES test_global.cpp LIBS tape::planner)
