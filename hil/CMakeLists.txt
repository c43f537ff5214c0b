# Desk tools and the HIL rig. `tape` is the desk tool (its subcommands: one file each in src/).
add_library(tape_hil STATIC src/selfcheck.cpp)
add_library(tape::hil ALIAS tape_hil)
target_include_directories(tape_hil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(tape_hil PUBLIC tape::fi tape::planner tape::hal tape::rt tape::cli11 tape::json
                      PRIVATE tape_flags)

# The desk tool counts its own heap allocations (heap_allocations_after_init), so it links the hooks.
add_executable(tape src/main.cpp $<TARGET_OBJECTS:tape_alloc_hooks>)
target_link_libraries(tape PRIVATE tape_hil tape_flags)
