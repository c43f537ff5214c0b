tape_test(test_fi_octomap_ingest SOURCES test_octomap_ingest.cpp LIBS tape::fi)
# firmware_iface: the DroneCAN stack, the spool and ESC drivers and the health supervisor (issue 6).
tape_test(test_fi_dronecan SOURCES test_dronecan.cpp LIBS tape::fi)
tape_test(test_fi_drivers SOURCES test_drivers.cpp LIBS tape::fi)
# The vehicle link and tape-fc's configuration (issue 7).
tape_test(test_fi_link SOURCES test_link.cpp LIBS tape::fi)
tape_test(test_fi_fc_config SOURCES test_fc_config.cpp LIBS tape::fi)
target_compile_definitions(test_fi_fc_config PRIVATE TAPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The C ABI from a C program (compiled as C11): refusals and a small exploration, no heap.
add_executable(test_fi_c_abi test_c_abi.c c_abi_alloc.cpp $<TARGET_OBJECTS:tape_alloc_hooks>)
target_link_libraries(test_fi_c_abi PRIVATE tape_fi tape_flags)
set_target_properties(test_fi_c_abi PROPERTIES LINKER_LANGUAGE CXX C_STANDARD 11 C_EXTENSIONS OFF)
add_test(NAME test_fi_c_abi COMMAND test_fi_c_abi)
set_tests_properties(test_fi_c_abi PROPERTIES LABELS "unit" TIMEOUT 300)
# The tape-fc .deb (cpack; the aarch64 build gives the flight computer's arm64 package).
if(NOT TAPE_SANITIZE AND NOT TAPE_FUZZ)
  get_filename_component(cmake_bin_dir ${CMAKE_COMMAND} DIRECTORY)
  if(CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
    set(elf_machine AArch64)
  elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
    set(elf_machine "Advanced Micro Devices X86-64")
  else()
    set(elf_machine ARM)
  endif()
  set(deb_arch ${CPACK_DEBIAN_PACKAGE_ARCHITECTURE})
  add_test(NAME deb_tape_fc COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/deb_check.sh ${CMAKE_BINARY_DIR}
                                       ${cmake_bin_dir}/cpack ${deb_arch} ${elf_machine})
  set_tests_properties(deb_tape_fc PROPERTIES LABELS "unit" TIMEOUT 120 FIXTURES_SETUP tape_fc_deb)
  # The unit of the unpacked package through systemd-analyze verify and security (offline, --root);
  # skipped (77) only without systemd-analyze.
  add_test(NAME deb_tape_fc_unit COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/unit_check.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(deb_tape_fc_unit PROPERTIES LABELS "unit" TIMEOUT 60 FIXTURES_REQUIRED tape_fc_deb
                                                   SKIP_RETURN_CODE 77)
endif()
