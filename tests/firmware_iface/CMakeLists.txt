tape_test(test_fi_octomap_ingest SOURCES test_octomap_ingest.cpp LIBS tape::fi)
# firmware_iface: the DroneCAN stack, the spool and ESC drivers and the health supervisor (issue 6).
tape_test(test_fi_dronecan SOURCES test_dronecan.cpp LIBS tape::fi)
tape_test(test_fi_drivers SOURCES test_drivers.cpp LIBS tape::fi)
