# libFuzzer targets (the `fuzz` preset: clang, TAPE_FUZZ=ON). Each also has a short smoke run as a
# ctest (its seed corpus plus a bounded number of mutations); long runs by hand, e.g.
#   build/fuzz/tests/fuzz/fuzz_candump -max_total_time=60 tests/fuzz/corpus/candump
foreach(target fuzz_candump fuzz_reassembly)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE tape::fi tape_flags)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  string(REPLACE "fuzz_" "" corpus ${target})
  add_test(NAME ${target}_smoke
           COMMAND ${target} -runs=20000 -seed=1 -max_len=512 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
  set_tests_properties(${target}_smoke PROPERTIES LABELS "unit;fuzz" TIMEOUT 300)
endforeach()
