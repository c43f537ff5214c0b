# Benchmarks do not link the counting allocation hooks: the new/delete baselines must be the real
# allocator's.
add_executable(bench_rt bench_rt.cpp)
target_link_libraries(bench_rt PRIVATE tape::rt benchmark::benchmark tape_flags)
# CPU time per 1000 received CAN frames (transport, the whole flight node, a heap baseline).
add_executable(bench_can bench_can.cpp)
target_link_libraries(bench_can PRIVATE tape::fi benchmark::benchmark tape_flags)
