# The desk tool's main job must run: a short self-check (its own assertions decide the exit code).
add_test(NAME tape_selfcheck COMMAND tape selfcheck --periods 15 --json -)
set_tests_properties(tape_selfcheck PROPERTIES LABELS "unit" TIMEOUT 120)

# The TSPLIB reader and the solver's quality on ../shared/data/tsplib.
tape_test(test_hil_tsplib SOURCES test_tsplib.cpp LIBS tape::hil)

# `tape tsp` end to end (run_tape.cmake checks exit code, the one error line, the JSON result).
set(tsplib ${TAPE_SHARED_DIR}/data/tsplib)
set(own ${CMAKE_CURRENT_SOURCE_DIR}/tsp)
# A cross build runs the tool under its emulator (qemu): execute_process does not add it itself.
string(REPLACE ";" "|" tape_emulator "${CMAKE_CROSSCOMPILING_EMULATOR}")
function(tape_cli name args)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DTAPE=$<TARGET_FILE:tape> "-DEMULATOR=${tape_emulator}"
                                "-DARGS=${args}" ${ARGN} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_tape.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "unit" TIMEOUT 120)
endfunction()
tape_cli(tape_tsp_eil51 "tsp|${tsplib}/eil51.tsp|--json" -DN=51 -DMODE=closed -DMAX_GAP=2)
tape_cli(tape_tsp_kroA100_open "tsp|${tsplib}/kroA100.tsp|--open|1|100|--json|--seed|7" -DN=100 -DMODE=open -DSTART=1 -DEND=100)
tape_cli(tape_tsp_kroA200_repeat "tsp|${tsplib}/kroA200.tsp|--json|--repeat|3|--budget|300" -DN=200 -DMAX_GAP=2)
tape_cli(tape_tsp_a280_capacity "tsp|${tsplib}/a280.tsp|--max-nodes|280|--json" -DN=280 -DMAX_GAP=2)
tape_cli(tape_tsp_baseline "tsp|${tsplib}/st70.tsp|--baseline|--json|--open|5|9" -DN=70 -DMODE=open -DSTART=5 -DEND=9)
# Drone, one viewpoint, home (FUEL crashed on a one-viewpoint tour); and drone and home only.
tape_cli(tape_tsp_one_viewpoint "tsp|${own}/three.tsp|--json|--open|3|1" -DN=3 -DSTART=3 -DEND=1)
tape_cli(tape_tsp_no_viewpoint "tsp|${own}/two.tsp|--json|--open|2|1" -DN=2 -DSTART=2 -DEND=1)
tape_cli(tape_tsp_explicit "tsp|${own}/lower_diag6.tsp|--json|--open|2|6" -DN=6 -DSTART=2 -DEND=6)
tape_cli(tape_tsp_ceil "tsp|${own}/ceil5.tsp|--json" -DN=5)
tape_cli(tape_tsp_att "tsp|${own}/att5.tsp|--json|--open|1|2" -DN=5 -DSTART=1 -DEND=2)
# Bad input: one line naming the file, the line and the field; non-zero exit.
tape_cli(tape_tsp_missing_file "tsp|${own}/no_such_file.tsp" "-DERROR=.*/no_such_file.tsp:0: file: cannot open")
tape_cli(tape_tsp_bad_dimension "tsp|${own}/bad_dimension.tsp" "-DERROR=.*/bad_dimension.tsp:3: DIMENSION: '5x' is not a positive integer")
tape_cli(tape_tsp_malformed_header "tsp|${own}/malformed_header.tsp" "-DERROR=.*/malformed_header.tsp:3: DIMENSION: expected")
tape_cli(tape_tsp_bad_coordinate "tsp|${own}/bad_coordinate.tsp" "-DERROR=.*/bad_coordinate.tsp:9: NODE_COORD_SECTION: node 4: x coordinate 'abc' is not a number")
tape_cli(tape_tsp_short_section "tsp|${own}/short_section.tsp" "-DERROR=.*/short_section.tsp:10: NODE_COORD_SECTION: 4 of DIMENSION 5 nodes")
tape_cli(tape_tsp_long_section "tsp|${own}/long_section.tsp" "-DERROR=.*/long_section.tsp:9: NODE_COORD_SECTION: more than DIMENSION 3 nodes")
tape_cli(tape_tsp_unsupported_type "tsp|${own}/unsupported_type.tsp" "-DERROR=.*/unsupported_type.tsp:4: EDGE_WEIGHT_TYPE: 'GEO' is not supported")
tape_cli(tape_tsp_too_many_nodes "tsp|${own}/too_many_nodes.tsp" "-DERROR=.*/too_many_nodes.tsp:4: DIMENSION: 300 nodes, more than the solver's capacity of 256")
tape_cli(tape_tsp_a280_default_capacity "tsp|${tsplib}/a280.tsp" "-DERROR=.*/a280.tsp:4: DIMENSION: 280 nodes, more than")
tape_cli(tape_tsp_explicit_short "tsp|${own}/explicit_short.tsp" "-DERROR=.*/explicit_short.tsp:9: EDGE_WEIGHT_SECTION: 5 of the 6 weights")
tape_cli(tape_tsp_asymmetric "tsp|${own}/asymmetric.tsp" "-DERROR=.*/asymmetric.tsp:9: EDGE_WEIGHT_SECTION: not symmetric")
tape_cli(tape_tsp_start_out_of_range "tsp|${tsplib}/eil51.tsp|--open|0|51" "-DERROR=.*/eil51.tsp:4: --open: START 0 is not a node number")
tape_cli(tape_tsp_end_out_of_range "tsp|${tsplib}/eil51.tsp|--open|1|52" "-DERROR=.*/eil51.tsp:4: --open: END 52 is not a node number")
