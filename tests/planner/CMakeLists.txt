tape_test(test_planner_map SOURCES test_map.cpp LIBS tape_planner_testworld)
tape_test(test_planner_frontier SOURCES test_frontier.cpp LIBS tape::planner)
tape_test(test_planner_roadmap SOURCES test_roadmap.cpp LIBS tape::planner)

# The open-path / closed-tour TSP (issue 3): exactness against Held–Karp (tests/support/held_karp.h), validity,
# determinism, no heap after init, warm start, budgets.
tape_test(test_planner_tsp SOURCES test_tsp.cpp LIBS tape::planner)
tape_test(test_planner_global SOURCES test_global.cpp LIBS tape::planner)

# The tether model and path planning (RRT-Rope, rope and tether shortcuts), tested against an exact
# box world (support/box_world.h) and a slow string-pulling reference (support/string_pull.h).
# The support library is shared with the benchmarks, so it must not link the allocation hooks.
add_library(tape_planner_testworld STATIC support/box_world.cpp support/string_pull.cpp
                                          support/random_world.cpp)
target_link_libraries(tape_planner_testworld PUBLIC tape::planner tape::rt PRIVATE tape_flags)
target_include_directories(tape_planner_testworld PUBLIC support)

tape_test(test_planner_box_world SOURCES test_box_world.cpp LIBS tape_planner_testworld)
tape_test(test_planner_tether SOURCES test_tether.cpp LIBS tape_planner_testworld)
# The same cases for the string-pull method (the default): method-specific tolerances in the file.
tape_test(test_planner_tether_pull SOURCES test_tether.cpp LIBS tape_planner_testworld)
target_compile_definitions(test_planner_tether_pull PRIVATE TAPE_TETHER_METHOD=kStringPull)
# The unit sample asserts; the report (large sample, ablations) is a separate slow entry of the
# same binary.
tape_test(test_planner_tether_reference SOURCES test_tether_reference.cpp LIBS tape_planner_testworld)
set_tests_properties(test_planner_tether_reference PROPERTIES
                     ENVIRONMENT "GTEST_FILTER=-TetherReport.*")
add_test(NAME test_planner_tether_report COMMAND test_planner_tether_reference --gtest_filter=TetherReport.*)
set_tests_properties(test_planner_tether_report PROPERTIES LABELS slow TIMEOUT 900)
tape_test(test_planner_path SOURCES test_path.cpp LIBS tape_planner_testworld)
tape_test(test_planner_tether_map SOURCES test_tether_map.cpp LIBS tape::planner)
tape_test(test_planner_local SOURCES test_local.cpp LIBS tape::planner)
