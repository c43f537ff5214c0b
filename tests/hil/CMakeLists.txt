# The desk tool's main job must run: a short self-check (its own assertions decide the exit code).
add_test(NAME tape_selfcheck COMMAND tape selfcheck --periods 15 --json -)
set_tests_properties(tape_selfcheck PROPERTIES LABELS "unit" TIMEOUT 120)

# The simulator's ground truth, sensing, true tether and pictures (hil/src/sim).
tape_test(test_hil_world SOURCES test_world.cpp LIBS tape::hil)
tape_test(test_hil_world_files SOURCES test_world_files.cpp LIBS tape::hil)
tape_test(test_hil_mapper SOURCES test_mapper.cpp LIBS tape::hil)
tape_test(test_hil_true_tether SOURCES test_true_tether.cpp LIBS tape::hil)
tape_test(test_hil_draw SOURCES test_draw.cpp LIBS tape::hil)
foreach(t test_hil_world test_hil_world_files test_hil_mapper test_hil_true_tether test_hil_draw)
  target_compile_options(${t} PRIVATE $<$<CONFIG:Debug>:-O1>)  # voxel loops: as the library
endforeach()
set_tests_properties(test_hil_draw PROPERTIES ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
# The large stope (25 M voxels) and the command's benchmark flight: host release only.
tape_test(test_hil_world_large SOURCES test_world_large.cpp LIBS tape::hil LABELS slow)
add_test(NAME tape_world_info COMMAND tape world info stope-narrow --compare-octomap --json -)
set_tests_properties(tape_world_info PROPERTIES LABELS "slow" TIMEOUT 300)
