tape_test(test_rt_containers SOURCES test_containers.cpp LIBS tape::rt)
tape_test(test_rt_memory SOURCES test_memory_plan.cpp test_alloc_guard.cpp LIBS tape::rt)
tape_test(test_rt_time SOURCES test_histogram.cpp test_task.cpp test_prng_json.cpp LIBS tape::rt)
