tape_test(test_planner_map SOURCES test_map.cpp LIBS tape::planner)
tape_test(test_planner_frontier SOURCES test_frontier.cpp LIBS tape::planner)
tape_test(test_planner_roadmap SOURCES test_roadmap.cpp LIBS tape::planner)
