# Benchmarks do not link the counting allocation hooks: the new/delete baselines must be the real
# allocator's.
add_executable(bench_rt bench_rt.cpp)
target_link_libraries(bench_rt PRIVATE tape::rt benchmark::benchmark tape_flags)

# The tether model and RRT-Rope on exact box worlds (the test support library, no hooks either).
add_executable(bench_planner bench_planner.cpp)
target_link_libraries(bench_planner PRIVATE tape_planner_testworld tape::planner benchmark::benchmark tape_flags)
