# rt: std + POSIX only.
tape_layer(tape_rt ALIAS tape::rt DIR ${CMAKE_CURRENT_SOURCE_DIR} LINKS Threads::Threads RT)

# The counting allocation hooks (hooks/, outside the library): linked into test binaries and the
# desk tool, never into the flight daemon. An OBJECT library so the replacement operators always
# reach the final link.
add_library(tape_alloc_hooks OBJECT hooks/alloc_hooks.cpp)
target_link_libraries(tape_alloc_hooks PRIVATE tape_flags)
target_include_directories(tape_alloc_hooks PRIVATE include)  # TAPE_HAS_ASAN from alloc_guard.h
