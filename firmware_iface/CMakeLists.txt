# firmware_iface: the planner as the flight computer sees it.
tape_layer(tape_fi ALIAS tape::fi DIR ${CMAKE_CURRENT_SOURCE_DIR}
           LINKS tape::planner tape::hal tape::rt tape::octomap tape::toml)

# tape-fc, the flight daemon. Not linked with the allocation hooks (tests run its core in-process
# under rt::AllocGuard instead).
add_executable(tape-fc src/fc/main.cpp)
target_link_libraries(tape-fc PRIVATE tape_fi tape_flags)
