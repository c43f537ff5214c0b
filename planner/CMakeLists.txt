# The TAPE algorithms. Pure: links rt and Eigen only (no OctoMap, no I/O). INTERFACE until the map
# and the TSP land (issue 3).
add_library(tape_planner INTERFACE)
add_library(tape::planner ALIAS tape_planner)
target_include_directories(tape_planner INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tape_planner INTERFACE tape::rt tape::eigen)
