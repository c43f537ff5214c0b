# hal: the bus and device access. Depends on rt only.
tape_layer(tape_hal ALIAS tape::hal DIR ${CMAKE_CURRENT_SOURCE_DIR} LINKS tape::rt RT)
