# Desk tools and the HIL rig. The library holds every subcommand (one file each in src/); `tape`
# is the desk tool's main.
tape_layer(tape_hil ALIAS tape::hil DIR ${CMAKE_CURRENT_SOURCE_DIR}
           LINKS tape::fi tape::planner tape::hal tape::rt tape::cli11 tape::json)
target_include_directories(tape_hil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)

# The desk tool counts its own heap allocations (heap_allocations_after_init), so it links the hooks.
add_executable(tape src/main.cpp $<TARGET_OBJECTS:tape_alloc_hooks>)
target_link_libraries(tape PRIVATE tape_hil tape_flags)

# Drawing (cairo) and mesh worlds (assimp) are desk-only: the cross builds compile them out.
if(TAPE_DESK_TOOLS)
  target_link_libraries(tape_hil PUBLIC PkgConfig::CAIRO assimp::assimp)
  target_compile_definitions(tape_hil PUBLIC TAPE_HAVE_DESK_TOOLS=1)
endif()

# The simulator crunches tens of millions of voxels: Debug builds (the sanitizer preset) compile
# the library with -O1 too, or its tests would take minutes under ASan (still instrumented).
target_compile_options(tape_hil PRIVATE $<$<CONFIG:Debug>:-O1>)
