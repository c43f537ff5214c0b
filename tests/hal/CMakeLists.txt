# hal: the CAN bus (issue 6): the simulated backend and the SocketCAN backend.
tape_test(test_hal_sim_bus SOURCES test_sim_bus.cpp LIBS tape::hal)
tape_test(test_hal_socketcan SOURCES test_socketcan.cpp LIBS tape::hal)
