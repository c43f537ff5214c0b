# firmware_iface: the planner as the flight computer sees it.
tape_layer(tape_fi ALIAS tape::fi DIR ${CMAKE_CURRENT_SOURCE_DIR}
           LINKS tape::planner tape::hal tape::rt tape::octomap tape::toml)
