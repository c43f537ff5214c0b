# TAPE: tether-aware exploration planner for a tethered drone in unknown 3D cavities.
# Layers (see DESIGN.md §2 and each folder's README): rt <- hal <- planner <- firmware_iface <- hil.
# Each layer is one library target; a layer sees only the include directories of the targets it
# links, so a lower layer cannot include a higher one (tests/layering_check.cmake proves it).
cmake_minimum_required(VERSION 3.25)
project(tape VERSION 0.1.0 DESCRIPTION "Tether-aware path planner for exploration" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 11)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(TAPE_WERROR "Treat warnings as errors (on in CI)" OFF)
option(TAPE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TAPE_BUILD_TESTS "Build the unit tests" ON)
option(TAPE_BUILD_BENCH "Build the benchmarks (needs Google Benchmark)" ON)
option(TAPE_DESK_TOOLS "Build the desk tools' drawing and mesh support (cairo, assimp)" ON)
option(TAPE_STATIC "Link executables statically (guest images)" OFF)
option(TAPE_FUZZ "Build the libFuzzer targets (clang; everything instrumented with ASan/UBSan)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/toolchains/cmake)
include(TapeWarnings)
include(TapeDependencies)
include(TapeLayers)

add_subdirectory(rt)
add_subdirectory(hal)
add_subdirectory(planner)
add_subdirectory(firmware_iface)
add_subdirectory(hil)
include(firmware_iface/deploy/Packaging.cmake)  # cpack: the tape-fc .deb

if(TAPE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
