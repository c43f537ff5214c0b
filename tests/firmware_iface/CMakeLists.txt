tape_test(test_fi_octomap_ingest SOURCES test_octomap_ingest.cpp LIBS tape::fi)
# firmware_iface: the DroneCAN stack, the spool and ESC drivers and the health supervisor (issue 6).
tape_test(test_fi_dronecan SOURCES test_dronecan.cpp LIBS tape::fi)
tape_test(test_fi_drivers SOURCES test_drivers.cpp LIBS tape::fi)
# The vehicle link and tape-fc's configuration (issue 7).
tape_test(test_fi_link SOURCES test_link.cpp LIBS tape::fi)
tape_test(test_fi_fc_config SOURCES test_fc_config.cpp LIBS tape::fi)
target_compile_definitions(test_fi_fc_config PRIVATE TAPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
