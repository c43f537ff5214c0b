add_library(tape_rt STATIC
  src/assert.cpp
  src/alloc_guard.cpp
  src/histogram.cpp
  src/json_writer.cpp
  src/memory_plan.cpp
  src/task.cpp
  src/time.cpp)
add_library(tape::rt ALIAS tape_rt)
target_include_directories(tape_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tape_rt PUBLIC Threads::Threads PRIVATE tape_rt_flags)

# The counting allocation hooks: linked into test binaries and the desk tool, never into the
# flight daemon. An OBJECT library so the replacement operators always reach the final link.
add_library(tape_alloc_hooks OBJECT src/alloc_hooks.cpp)
target_link_libraries(tape_alloc_hooks PRIVATE tape_flags)
