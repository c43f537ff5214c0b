# Cross build for a 64-bit ARM flight computer (Debian's g++-aarch64-linux-gnu), tests run under
# qemu-aarch64 (Debian's qemu-user-static). Libraries that Debian cannot co-install for two
# architectures (OctoMap) come from a sysroot of unpacked arm64 .debs inside the build tree:
# toolchains/fetch-sysroot.sh makes it, and the top-level configure calls that script when needed.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(TAPE_TRIPLE aarch64-linux-gnu)
set(TAPE_DEB_ARCH arm64)
include(${CMAKE_CURRENT_LIST_DIR}/cmake/TapeCross.cmake)
