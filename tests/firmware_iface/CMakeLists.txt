tape_test(test_fi_octomap_ingest SOURCES test_octomap_ingest.cpp LIBS tape::fi)
