# Every dependency comes from a Debian package (toolchains/setup.sh installs them). Header-only and
# plain libraries are found with find_path/find_library so the same code finds them in the host's
# /usr and in a cross sysroot (toolchains/fetch-sysroot.sh); OctoMap's own cmake config hard-codes
# the host's multiarch paths, which is why it is not used.
find_package(Threads REQUIRED)

if(CMAKE_CROSSCOMPILING)
  if(NOT EXISTS ${TAPE_SYSROOT}/.complete)
    message(STATUS "tape: making the ${TAPE_DEB_ARCH} sysroot in ${TAPE_SYSROOT}")
    execute_process(COMMAND ${CMAKE_CURRENT_LIST_DIR}/../fetch-sysroot.sh ${TAPE_DEB_ARCH} ${TAPE_SYSROOT}
                    RESULT_VARIABLE rc)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "tape: could not make the ${TAPE_DEB_ARCH} sysroot (see above)")
    endif()
  endif()
endif()

function(tape_header_lib target header)
  cmake_parse_arguments(A "" "" "SUFFIXES" ${ARGN})
  string(MAKE_C_IDENTIFIER "${target}_INCLUDE_DIR" var)
  find_path(${var} ${header} PATH_SUFFIXES ${A_SUFFIXES})
  if(NOT ${var})
    message(FATAL_ERROR "tape: ${header} not found: run toolchains/setup.sh (cross: the sysroot)")
  endif()
  add_library(${target} INTERFACE IMPORTED GLOBAL)
  target_include_directories(${target} SYSTEM INTERFACE ${${var}})
endfunction()

tape_header_lib(tape::eigen Eigen/Core SUFFIXES eigen3)
target_compile_definitions(tape::eigen INTERFACE EIGEN_MPL2_ONLY EIGEN_NO_MALLOC_IF_FIXED)
tape_header_lib(tape::cli11 CLI/CLI.hpp)
tape_header_lib(tape::json nlohmann/json.hpp)
tape_header_lib(tape::toml toml++/toml.h)

# OctoMap: static archives so that the guest images need no shared libraries.
find_path(TAPE_OCTOMAP_INCLUDE_DIR octomap/octomap.h)
find_library(TAPE_OCTOMAP_LIB NAMES liboctomap.a octomap)
find_library(TAPE_OCTOMATH_LIB NAMES liboctomath.a octomath)
if(NOT TAPE_OCTOMAP_INCLUDE_DIR OR NOT TAPE_OCTOMAP_LIB OR NOT TAPE_OCTOMATH_LIB)
  message(FATAL_ERROR "tape: OctoMap not found: run toolchains/setup.sh (cross: the sysroot)")
endif()
add_library(tape::octomap INTERFACE IMPORTED GLOBAL)
target_include_directories(tape::octomap SYSTEM INTERFACE ${TAPE_OCTOMAP_INCLUDE_DIR})
target_link_libraries(tape::octomap INTERFACE ${TAPE_OCTOMAP_LIB} ${TAPE_OCTOMATH_LIB})

if(TAPE_DESK_TOOLS)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
  find_package(assimp REQUIRED)
endif()

if(TAPE_BUILD_TESTS)
  # GoogleTest from Debian's source package (/usr/src/googletest): one build recipe for the host and
  # the cross build, with the project's own compiler and flags.
  set(TAPE_GTEST_SRC /usr/src/googletest CACHE PATH "GoogleTest sources")
  if(NOT EXISTS ${TAPE_GTEST_SRC}/CMakeLists.txt)
    message(FATAL_ERROR "tape: GoogleTest sources not found at ${TAPE_GTEST_SRC}: run toolchains/setup.sh")
  endif()
  set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
  set(BUILD_GMOCK ON CACHE BOOL "" FORCE)
  add_subdirectory(${TAPE_GTEST_SRC} ${CMAKE_BINARY_DIR}/_deps/googletest EXCLUDE_FROM_ALL SYSTEM)
endif()

if(TAPE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
