# Benchmarks do not link the counting allocation hooks: the new/delete baselines must be the real
# allocator's.
add_executable(bench_rt bench_rt.cpp)
target_link_libraries(bench_rt PRIVATE tape::rt benchmark::benchmark tape_flags)

# The planner map against OctoMap on the same geometry (DESIGN.md §5, issue 3's frontier figure).
add_executable(bench_map bench_map.cpp)
target_link_libraries(bench_map PRIVATE tape_planner_testworld tape::fi tape::planner tape::octomap benchmark::benchmark tape_flags)
target_compile_definitions(bench_map PRIVATE TAPE_SHARED_DIR="${TAPE_SHARED_DIR}")

# The TSP solver vs the TSPLIB optima and NN + 2-opt (reads ../shared/data/tsplib in place; the
# TSPLIB reader comes from the desk-tool library).
add_executable(bench_tsp bench_tsp.cpp)
target_link_libraries(bench_tsp PRIVATE tape::hil tape::planner tape_flags)
target_compile_definitions(bench_tsp PRIVATE TAPE_SHARED_DIR="${TAPE_SHARED_DIR}")

# The global cycle's latency on a stope-sized volume (issue 3): p50/p99/max over many cycles.
add_executable(bench_global bench_global.cpp)
target_link_libraries(bench_global PRIVATE tape::planner tape_flags)
# CPU time per 1000 received CAN frames (transport, the whole flight node, a heap baseline).
add_executable(bench_can bench_can.cpp)
target_link_libraries(bench_can PRIVATE tape::fi benchmark::benchmark tape_flags)

# The tether model and RRT-Rope on exact box worlds (the test support library, no hooks either).
add_executable(bench_planner bench_planner.cpp)
target_link_libraries(bench_planner PRIVATE tape_planner_testworld tape::planner benchmark::benchmark tape_flags)

# The local cycle (Alg. 3) with >= 10 contacts on a stope-sized map (issue 4's figure).
add_executable(bench_local bench_local.cpp)
target_link_libraries(bench_local PRIVATE tape_planner_testworld tape::hil tape::planner tape_flags)
