tape_test(test_planner_map SOURCES test_map.cpp LIBS tape::planner)
