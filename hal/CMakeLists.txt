# The hardware abstraction layer. Until the CAN bus lands (issue 6) it has no sources and is an
# INTERFACE target so that the layer's dependency edge (hal -> rt) already exists.
add_library(tape_hal INTERFACE)
add_library(tape::hal ALIAS tape_hal)
target_include_directories(tape_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tape_hal INTERFACE tape::rt)
