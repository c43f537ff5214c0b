# libFuzzer targets (the `fuzz` preset: clang, TAPE_FUZZ=ON). Each also has a short smoke run as a
# ctest (its seed corpus plus a bounded number of mutations); long runs by hand, e.g.
#   (fuzz_link: the vehicle link through tape-fc's link row, tests/fuzz/fuzz_link.cpp)
#   mkdir -p /tmp/c && build/fuzz/tests/fuzz/fuzz_candump -max_total_time=60 /tmp/c tests/fuzz/corpus/candump
foreach(target fuzz_candump fuzz_reassembly fuzz_link)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE tape::fi tape_flags)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  string(REPLACE "fuzz_" "" corpus ${target})
  # New inputs go to the first directory (in the build tree); the seeds in the source tree are
  # only read.
  set(out ${CMAKE_CURRENT_BINARY_DIR}/corpus_${corpus})
  file(MAKE_DIRECTORY ${out})
  # fuzz_link restarts a mission per input (~3 ms): fewer runs for the same smoke time.
  set(runs 20000)
  if(target STREQUAL "fuzz_link")
    set(runs 2000)
  endif()
  add_test(NAME ${target}_smoke
           COMMAND ${target} -runs=${runs} -seed=1 -max_len=512 ${out} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
  set_tests_properties(${target}_smoke PROPERTIES LABELS "unit;fuzz" TIMEOUT 300)
endforeach()
