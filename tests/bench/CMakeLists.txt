# Benchmarks do not link the counting allocation hooks: the new/delete baselines must be the real
# allocator's.
add_executable(bench_rt bench_rt.cpp)
target_link_libraries(bench_rt PRIVATE tape::rt benchmark::benchmark tape_flags)
