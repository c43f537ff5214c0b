# The planner as the flight computer sees it. INTERFACE until its first sources land.
add_library(tape_fi INTERFACE)
add_library(tape::fi ALIAS tape_fi)
target_include_directories(tape_fi INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tape_fi INTERFACE tape::planner tape::hal tape::rt)
