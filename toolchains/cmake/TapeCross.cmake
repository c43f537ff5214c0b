# Shared body of the cross toolchain files. Inputs: TAPE_TRIPLE, TAPE_DEB_ARCH.
set(CMAKE_C_COMPILER ${TAPE_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${TAPE_TRIPLE}-g++)
# The sysroot of unpacked .debs lives in the build tree. CMAKE_BINARY_DIR is not yet set when a
# toolchain file first runs, so the preset passes TAPE_SYSROOT; the default suits a plain -B build.
if(NOT TAPE_SYSROOT)
  set(TAPE_SYSROOT ${CMAKE_BINARY_DIR}/sysroot)
endif()
set(TAPE_SYSROOT ${TAPE_SYSROOT} CACHE PATH "Sysroot of unpacked ${TAPE_DEB_ARCH} .debs")
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES TAPE_SYSROOT TAPE_TRIPLE TAPE_DEB_ARCH)
set(CMAKE_FIND_ROOT_PATH ${TAPE_SYSROOT} /usr/${TAPE_TRIPLE})
set(CMAKE_LIBRARY_ARCHITECTURE ${TAPE_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# qemu's -L prefix supplies the target's dynamic loader and libc; the project links its own
# libraries statically.
find_program(TAPE_QEMU NAMES qemu-${CMAKE_SYSTEM_PROCESSOR}-static qemu-${CMAKE_SYSTEM_PROCESSOR})
if(TAPE_QEMU)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${TAPE_QEMU} -L /usr/${TAPE_TRIPLE})
endif()
set(TAPE_BUILD_BENCH OFF CACHE BOOL "Google Benchmark is not in the sysroot")
set(TAPE_DESK_TOOLS OFF CACHE BOOL "cairo and assimp are not in the sysroot")
