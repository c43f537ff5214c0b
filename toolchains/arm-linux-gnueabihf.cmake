# Cross build for 32-bit ARM (armhf) flight computers, same scheme as aarch64-linux-gnu.cmake.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(TAPE_TRIPLE arm-linux-gnueabihf)
set(TAPE_DEB_ARCH armhf)
include(${CMAKE_CURRENT_LIST_DIR}/cmake/TapeCross.cmake)
