# planner: the TAPE algorithms. Pure: rt and Eigen only (no OctoMap, no I/O, no threads).
tape_layer(tape_planner ALIAS tape::planner DIR ${CMAKE_CURRENT_SOURCE_DIR} LINKS tape::rt tape::eigen RT)
