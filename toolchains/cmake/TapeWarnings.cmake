# Compiler flags shared by every target of the project: strict warnings (errors with TAPE_WERROR;
# -Wnull-dereference is left out: GCC 12 raises it inside libstdc++'s stream buffers at -O3),
# no floating-point contraction so that x86-64 and aarch64 compute the same plans bit for bit,
# and the sanitizers for the debug-asan preset.
add_library(tape_flags INTERFACE)
target_compile_options(tape_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wcast-align -Wdouble-promotion -Wformat=2
  -Wimplicit-fallthrough -Wmisleading-indentation -Wundef
  # C++ only (the C ABI's test program is C).
  $<$<COMPILE_LANGUAGE:CXX>:-Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Wsuggest-override>
  $<$<CXX_COMPILER_ID:GNU>:-Wduplicated-cond -Wlogical-op>  # GCC only (clang: unknown options)
  # GCC 12 reports -Wrestrict inside libstdc++'s std::string at -O3 (GCC PR 105329, a false positive).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
  -ffp-contract=off)
if(TAPE_WERROR)
  target_compile_options(tape_flags INTERFACE -Werror)
endif()
if(TAPE_SANITIZE)
  target_compile_options(tape_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                              -fno-sanitize-recover=undefined)
  target_link_options(tape_flags INTERFACE -fsanitize=address,undefined)
endif()
if(TAPE_FUZZ)
  # Coverage for libFuzzer in every object; the fuzz targets add -fsanitize=fuzzer at link.
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "tape: TAPE_FUZZ needs clang (the fuzz preset)")
  endif()
  target_compile_options(tape_flags INTERFACE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                                              -fno-sanitize-recover=undefined)
  target_link_options(tape_flags INTERFACE -fsanitize=address,undefined)
endif()
if(TAPE_STATIC)
  target_link_options(tape_flags INTERFACE -static)
endif()

# Layers that run on the real-time cycle paths are compiled without exceptions: a throw there is a
# compile error, not a review finding.
add_library(tape_rt_flags INTERFACE)
target_link_libraries(tape_rt_flags INTERFACE tape_flags)
target_compile_options(tape_rt_flags INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions>)
