add_executable(bench_rt bench_rt.cpp $<TARGET_OBJECTS:tape_alloc_hooks>)
target_link_libraries(bench_rt PRIVATE tape::rt benchmark::benchmark tape_flags)
