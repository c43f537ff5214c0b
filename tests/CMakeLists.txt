# Tests mirror the layers. Every test binary links the counting allocation hooks, so any test can
# put an rt::AllocGuard around a whole mission.
include(TapeTests.cmake)

add_subdirectory(rt)
add_subdirectory(hal)
add_subdirectory(planner)
add_subdirectory(firmware_iface)
add_subdirectory(hil)
if(TAPE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TAPE_FUZZ)
  add_subdirectory(fuzz)
endif()

# The layering rules of DESIGN.md §2, checked on the sources (the target links enforce them at
# build time; this makes a violation a named test failure).
add_test(NAME layering_check
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layering_check.cmake)
set_tests_properties(layering_check PROPERTIES LABELS "unit")
