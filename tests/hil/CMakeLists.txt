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
function(tape_tsp_cli name args)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DTAPE=$<TARGET_FILE:tape> "-DEMULATOR=${tape_emulator}"
                                "-DARGS=${args}" ${ARGN} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_tape.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "unit" TIMEOUT 120)
endfunction()
tape_tsp_cli(tape_tsp_eil51 "tsp|${tsplib}/eil51.tsp|--json" -DN=51 -DMODE=closed -DMAX_GAP=2)
tape_tsp_cli(tape_tsp_kroA100_open "tsp|${tsplib}/kroA100.tsp|--open|1|100|--json|--seed|7" -DN=100 -DMODE=open -DSTART=1 -DEND=100)
tape_tsp_cli(tape_tsp_kroA200_repeat "tsp|${tsplib}/kroA200.tsp|--json|--repeat|3|--budget|300" -DN=200 -DMAX_GAP=2)
tape_tsp_cli(tape_tsp_a280_capacity "tsp|${tsplib}/a280.tsp|--max-nodes|280|--json" -DN=280 -DMAX_GAP=2)
tape_tsp_cli(tape_tsp_baseline "tsp|${tsplib}/st70.tsp|--baseline|--json|--open|5|9" -DN=70 -DMODE=open -DSTART=5 -DEND=9)
# Drone, one viewpoint, home (FUEL crashed on a one-viewpoint tour); and drone and home only.
tape_tsp_cli(tape_tsp_one_viewpoint "tsp|${own}/three.tsp|--json|--open|3|1" -DN=3 -DSTART=3 -DEND=1)
tape_tsp_cli(tape_tsp_no_viewpoint "tsp|${own}/two.tsp|--json|--open|2|1" -DN=2 -DSTART=2 -DEND=1)
tape_tsp_cli(tape_tsp_explicit "tsp|${own}/lower_diag6.tsp|--json|--open|2|6" -DN=6 -DSTART=2 -DEND=6)
tape_tsp_cli(tape_tsp_ceil "tsp|${own}/ceil5.tsp|--json" -DN=5)
tape_tsp_cli(tape_tsp_att "tsp|${own}/att5.tsp|--json|--open|1|2" -DN=5 -DSTART=1 -DEND=2)
# Bad input: one line naming the file, the line and the field; non-zero exit.
tape_tsp_cli(tape_tsp_missing_file "tsp|${own}/no_such_file.tsp" "-DERROR=.*/no_such_file.tsp:0: file: cannot open")
tape_tsp_cli(tape_tsp_bad_dimension "tsp|${own}/bad_dimension.tsp" "-DERROR=.*/bad_dimension.tsp:3: DIMENSION: '5x' is not a positive integer")
tape_tsp_cli(tape_tsp_malformed_header "tsp|${own}/malformed_header.tsp" "-DERROR=.*/malformed_header.tsp:3: DIMENSION: expected")
tape_tsp_cli(tape_tsp_bad_coordinate "tsp|${own}/bad_coordinate.tsp" "-DERROR=.*/bad_coordinate.tsp:9: NODE_COORD_SECTION: node 4: x coordinate 'abc' is not a number")
tape_tsp_cli(tape_tsp_short_section "tsp|${own}/short_section.tsp" "-DERROR=.*/short_section.tsp:10: NODE_COORD_SECTION: 4 of DIMENSION 5 nodes")
tape_tsp_cli(tape_tsp_long_section "tsp|${own}/long_section.tsp" "-DERROR=.*/long_section.tsp:9: NODE_COORD_SECTION: more than DIMENSION 3 nodes")
tape_tsp_cli(tape_tsp_unsupported_type "tsp|${own}/unsupported_type.tsp" "-DERROR=.*/unsupported_type.tsp:4: EDGE_WEIGHT_TYPE: 'GEO' is not supported")
tape_tsp_cli(tape_tsp_too_many_nodes "tsp|${own}/too_many_nodes.tsp" "-DERROR=.*/too_many_nodes.tsp:4: DIMENSION: 300 nodes, more than the solver's capacity of 256")
tape_tsp_cli(tape_tsp_a280_default_capacity "tsp|${tsplib}/a280.tsp" "-DERROR=.*/a280.tsp:4: DIMENSION: 280 nodes, more than")
tape_tsp_cli(tape_tsp_explicit_short "tsp|${own}/explicit_short.tsp" "-DERROR=.*/explicit_short.tsp:9: EDGE_WEIGHT_SECTION: 5 of the 6 weights")
tape_tsp_cli(tape_tsp_asymmetric "tsp|${own}/asymmetric.tsp" "-DERROR=.*/asymmetric.tsp:9: EDGE_WEIGHT_SECTION: not symmetric")
tape_tsp_cli(tape_tsp_start_out_of_range "tsp|${tsplib}/eil51.tsp|--open|0|51" "-DERROR=.*/eil51.tsp:4: --open: START 0 is not a node number")
tape_tsp_cli(tape_tsp_end_out_of_range "tsp|${tsplib}/eil51.tsp|--open|1|52" "-DERROR=.*/eil51.tsp:4: --open: END 52 is not a node number")
# The CAN rig: reactions on the simulated bus with the emulators; the 10-minute runs are "slow".
tape_test(test_hil_can_rig SOURCES test_can_rig.cpp LIBS tape::hil)
tape_test(test_hil_can_tool SOURCES test_can_tool.cpp LIBS tape::hil)

# The desk tool's CAN commands, end to end (cross builds run the tool under the emulator).
set(tape_cmd "$<TARGET_FILE:tape>")
if(CMAKE_CROSSCOMPILING_EMULATOR)
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR "|" emu)
  set(tape_cmd "${emu}|$<TARGET_FILE:tape>")
endif()
function(tape_cli name)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} ${ARGN} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_check.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "unit" TIMEOUT 60)
endfunction()
# This machine's kernel has no SocketCAN: one clear line and a non-zero exit (a kernel with CAN
# but no vcan0 names the missing interface instead).
tape_cli(cli_emu_no_socketcan "-DCMD=${tape_cmd}|emu|--can|vcan0|--duration|1" -DRC=nonzero
         "-DERR_REGEX=^tape: error: can: vcan0: (this kernel has no SocketCAN support \\(socket: Address family not supported by protocol\\)|no such CAN interface)"
         -DERR_LINES=1)
tape_cli(cli_emu_bad_nodes "-DCMD=${tape_cmd}|emu|--can|vcan0|--esc-nodes|30,200" -DRC=nonzero
         "-DERR_REGEX=^tape: error: emu: --esc-nodes: '200' is not a node ID" -DERR_LINES=1)
tape_cli(cli_can_encode_golden "-DCMD=${tape_cmd}|can|encode|esc.RawCommand|--source|10|--priority|8|cmd=[0,0,0,0]"
         -DRC=0 "-DOUT_REGEX=^\\(0\\.000000\\) vcan0 0804060A#00000000000000C0.$")
tape_cli(cli_can_roundtrip_node_status
         "-DCMD=${tape_cmd}|can|encode|NodeStatus|--source|20|uptime_sec=77|health=1|mode=2|sub_mode=3|vendor_specific_status_code=999"
         "-DCMD2=${tape_cmd}|can|decode" -DRC=0
         "-DOUT_REGEX=\"type\":\"uavcan.protocol.NodeStatus\",\"source\":20,.*\"fields\":\\{\"uptime_sec\":77,\"health\":1,\"mode\":2,\"sub_mode\":3,\"vendor_specific_status_code\":999\\}")
tape_cli(cli_can_roundtrip_esc_status
         "-DCMD=${tape_cmd}|can|encode|uavcan.equipment.esc.Status|--source|31|--transfer-id|9|error_count=4|voltage=22.5|current=-3.25|temperature=310|rpm=-6000|power_rating_pct=20|esc_index=1"
         "-DCMD2=${tape_cmd}|can|decode|--strict" -DRC=0
         "-DOUT_REGEX=\"transfer_id\":9,.*\"fields\":\\{\"error_count\":4,\"voltage\":22.5,\"current\":-3.25,\"temperature\":310.0,\"rpm\":-6000,\"power_rating_pct\":20,\"esc_index\":1\\}")
tape_cli(cli_can_roundtrip_actuator_status
         "-DCMD=${tape_cmd}|can|encode|actuator.Status|--source|20|actuator_id=0|position=12.5|force=4.75|speed=-0.5"
         "-DCMD2=${tape_cmd}|can|decode|--strict" -DRC=0
         "-DOUT_REGEX=\"fields\":\\{\"actuator_id\":0,\"position\":12.5,\"force\":4.75,\"speed\":-0.5,\"power_rating_pct\":127\\}")
tape_cli(cli_can_roundtrip_raw_command
         "-DCMD=${tape_cmd}|can|encode|esc.RawCommand|--source|10|cmd=[1,-1,8191,-8192,0]"
         "-DCMD2=${tape_cmd}|can|decode|--strict" -DRC=0 "-DOUT_REGEX=\"fields\":\\{\"cmd\":\\[1,-1,8191,-8192,0\\]\\}")
tape_cli(cli_can_decode_missing_file "-DCMD=${tape_cmd}|can|decode|/nonexistent/log.txt" -DRC=nonzero
         "-DERR_REGEX=^tape: error: can decode: /nonexistent/log.txt: cannot open.$" -DERR_LINES=1)
tape_cli(cli_can_encode_unknown_field "-DCMD=${tape_cmd}|can|encode|NodeStatus|--source|20|uptimes=5" -DRC=nonzero
         "-DERR_REGEX=^tape: error: can encode: uavcan.protocol.NodeStatus: unknown field 'uptimes'" -DERR_LINES=1)
tape_cli(cli_can_encode_out_of_range "-DCMD=${tape_cmd}|can|encode|NodeStatus|--source|20|health=4" -DRC=nonzero
         "-DERR_REGEX=^tape: error: can encode: uavcan.protocol.NodeStatus: field health: 4 is out of range 0..3.$" -DERR_LINES=1)
tape_cli(cli_can_encode_bad_source "-DCMD=${tape_cmd}|can|encode|NodeStatus|--source|0" -DRC=nonzero
         "-DERR_REGEX=^tape: error: can encode: --source 0: a node ID is 1..127.$" -DERR_LINES=1)
tape_cli(cli_can_rig_short "-DCMD=${tape_cmd}|can|rig|--duration|5|--can-faults|loss=0.1,seed=4" -DRC=0
         "-DOUT_REGEX=\"return_homes\":0,.*\"heap_allocations_in_steps\":0\\}")
tape_cli(cli_can_rig_bad_faults "-DCMD=${tape_cmd}|can|rig|--can-faults|loss=2" -DRC=nonzero
         "-DERR_REGEX=^tape: error: can rig: --can-faults: loss=2: must be in \\[0, 1\\]" -DERR_LINES=1)
# The simulator's ground truth, sensing, true tether and pictures (hil/src/sim).
tape_test(test_hil_world SOURCES test_world.cpp LIBS tape::hil tape_planner_testworld)
tape_test(test_hil_world_files SOURCES test_world_files.cpp LIBS tape::hil)
tape_test(test_hil_mapper SOURCES test_mapper.cpp LIBS tape::hil)
tape_test(test_hil_true_tether SOURCES test_true_tether.cpp LIBS tape::hil tape_planner_testworld)
tape_test(test_hil_draw SOURCES test_draw.cpp LIBS tape::hil)
# Whole missions (a few seconds each natively; minutes under ASan or qemu): release only.
tape_test(test_hil_mission SOURCES test_mission.cpp LIBS tape::hil LABELS slow)
# tape sim's bad input: one line naming the field, a non-zero exit, nothing written to --out.
set(sim_out "${CMAKE_CURRENT_BINARY_DIR}/sim_bad_out")
foreach(bad "unknown_world|--world|nowhere|unknown world 'nowhere'"
            "unknown_planner|--planner|foo|--planner: unknown planner 'foo'"
            "negative_speed|--speed|-1|--speed must be in"
            "k_count|--k|1,2,3|--k: '1,2,3' is not K1,K2,K3,K4"
            "k_range|--k|1,2,3,-4|--k: every k must be in"
            "home_malformed|--home|1,2|--home: '1,2' is not X,Y,Z"
            "home_outside|--home|100,0,0|home 100.00,0.00,0.00 is outside"
            "resolution|--resolution|0.001|--resolution must be in"
            "missing_file|--world|/nonexistent/cave.stl|/nonexistent/cave.stl")
  string(REPLACE "|" ";" parts "${bad}")
  list(GET parts 0 label)
  list(GET parts 1 opt)
  list(GET parts 2 val)
  list(GET parts 3 msg)
  string(REGEX REPLACE "([][.*+?()^$\\])" "\\\\\\1" msg_re "${msg}")
  tape_cli(cli_sim_bad_${label} "-DCMD=${tape_cmd}|sim|${opt}|${val}|--no-progress|--out|${sim_out}_${label}"
           -DRC=nonzero "-DERR_REGEX=^tape: error: sim: .*${msg_re}" -DERR_LINES=1 "-DNO_PATH=${sim_out}_${label}")
endforeach()
# A seed is checked before CLI11 converts it: it would wrap "-3" to 2^64 - 3 and fly that mission.
# CLI11's errors name the subcommand and exit 2, as the commands' own checks do.
foreach(bad "sim|sim|-3" "sim|sim|99999999999999999999" "world info|world|info|room-small|-1" "can rig|can|rig|-1"
        "tsp|tsp|${TAPE_SHARED_DIR}/data/tsplib/berlin52.tsp|1e3")
  string(REPLACE "|" ";" parts "${bad}")
  list(POP_BACK parts val)
  list(POP_FRONT parts where)
  list(GET parts 0 label)
  string(REPLACE ";" "|" cmd "${parts}")
  string(MAKE_C_IDENTIFIER "${val}" id)
  tape_cli(cli_seed_bad_${label}_${id} "-DCMD=${tape_cmd}|${cmd}|--seed|${val}" -DRC=2
           "-DERR_REGEX=^tape: error: ${where}: --seed: '${val}' is not a seed" -DERR_LINES=1)
endforeach()
tape_cli(cli_sim_bad_speed_text "-DCMD=${tape_cmd}|sim|--speed|fast" -DRC=2
         "-DERR_REGEX=^tape: error: sim: Could not convert: --speed = fast" -DERR_LINES=1)
tape_cli(cli_sim_unknown_option "-DCMD=${tape_cmd}|sim|--sped|2" -DRC=2
         "-DERR_REGEX=^tape: error: sim: The following argument" -DERR_LINES=1)
tape_cli(cli_no_subcommand "-DCMD=${tape_cmd}" -DRC=2 "-DERR_REGEX=^tape: error: A subcommand is required" -DERR_LINES=1)
tape_cli(cli_help_exit_0 "-DCMD=${tape_cmd}|sim|--help" -DRC=0 "-DOUT_REGEX=--planner")
# --resolution's default is the world's own: stope-large's 0.5 m, a tree's own (geb079.bt: 0.08 m).
tape_cli(cli_sim_own_resolution_large "-DCMD=${tape_cmd}|sim|--world|stope-large|--max-time|2|--no-progress|--json|-"
         -DRC=0 "-DOUT_REGEX=\"resolution_m\":0\\.5,")
tape_cli(cli_sim_own_resolution_tree
         "-DCMD=${tape_cmd}|sim|--world|${TAPE_SHARED_DIR}/worlds/geb079.bt|--home|-5.44,-0.64,1.2|--max-time|2|--no-progress|--json|-"
         -DRC=0 "-DOUT_REGEX=\"resolution_m\":0\\.08")
foreach(t test_hil_world test_hil_world_files test_hil_mapper test_hil_true_tether test_hil_draw)
  target_compile_options(${t} PRIVATE $<$<CONFIG:Debug>:-O1>)  # voxel loops: as the library
endforeach()
set_tests_properties(test_hil_draw PROPERTIES ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
# The large stope (25 M voxels) and the command's benchmark flight: host release only.
tape_test(test_hil_world_large SOURCES test_world_large.cpp LIBS tape::hil LABELS slow)
add_test(NAME tape_world_info COMMAND tape world info stope-narrow --compare-octomap --json -)
set_tests_properties(tape_world_info PROPERTIES LABELS "slow" TIMEOUT 300)
# tape-fc's loop in-process (issue 7): lock-step and free-running missions with the emulated
# devices and an in-memory link, under the allocation guard.
tape_test(test_hil_fc_core SOURCES test_fc_core.cpp LIBS tape::hil)

# tape-fc end to end (issue 7). The simulator drives it over the lock-step vehicle link: the same
# mission as in process, field by field; SIGTERM stops it cleanly; its memory does not grow.
list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " emu_words)
add_test(NAME sim_fc_equivalence
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sim_fc_check.sh $<TARGET_FILE:tape> $<TARGET_FILE:tape-fc>
                 ${CMAKE_CURRENT_BINARY_DIR}/sim_fc ${CMAKE_COMMAND})
if(TAPE_SANITIZE)
  set(rss_check 0)
else()
  set(rss_check 1)
endif()
set_tests_properties(sim_fc_equivalence PROPERTIES LABELS "unit" TIMEOUT 300
                     ENVIRONMENT "EMULATOR=${emu_words};RSS_CHECK=${rss_check}")
# The same for the first minute of stope-large seed 1, where the frontier has more clusters than
# the TSP holds: the capacity counters cross the link with something in them (host release only).
add_test(NAME sim_fc_equivalence_capacity
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sim_fc_check.sh $<TARGET_FILE:tape> $<TARGET_FILE:tape-fc>
                 ${CMAKE_CURRENT_BINARY_DIR}/sim_fc_capacity ${CMAKE_COMMAND} stope-large 1 60)
set_tests_properties(sim_fc_equivalence_capacity PROPERTIES LABELS "slow" TIMEOUT 300
                     ENVIRONMENT "EMULATOR=${emu_words};RSS_CHECK=${rss_check}")
# Its command line and configuration errors: one line naming the file and field, non-zero exit.
set(fc_cmd "$<TARGET_FILE:tape-fc>")
if(CMAKE_CROSSCOMPILING_EMULATOR)
  set(fc_cmd "${emu}|$<TARGET_FILE:tape-fc>")
endif()
set(fc_files ${PROJECT_SOURCE_DIR}/tests/firmware_iface/fc)
tape_cli(cli_fc_no_config "-DCMD=${fc_cmd}" -DRC=nonzero
         "-DERR_REGEX=^tape-fc: error: --config FILE is required \\(tape-fc --help\\)" -DERR_LINES=1)
tape_cli(cli_fc_missing_config "-DCMD=${fc_cmd}|--config|/nonexistent/fc.toml" -DRC=nonzero
         "-DERR_REGEX=^tape-fc: error: /nonexistent/fc.toml: cannot open \\(No such file or directory\\)" -DERR_LINES=1)
tape_cli(cli_fc_bad_field "-DCMD=${fc_cmd}|--config|${fc_files}/bad_resolution.toml" -DRC=nonzero
         "-DERR_REGEX=^tape-fc: error: [^\n]*/bad_resolution.toml: map.resolution: must be in \\[0.02, 2\\] m \\(got 5\\)" -DERR_LINES=1)
tape_cli(cli_fc_syntax "-DCMD=${fc_cmd}|--config|${fc_files}/syntax.toml" -DRC=nonzero
         "-DERR_REGEX=^tape-fc: error: [^\n]*/syntax.toml:[23]:[0-9]+: toml: " -DERR_LINES=1)
tape_cli(cli_fc_check_default "-DCMD=${fc_cmd}|--config|${PROJECT_SOURCE_DIR}/firmware_iface/deploy/fc.toml|--check"
         -DRC=0 "-DOUT_REGEX=fc.toml: ok \\(link udp:127.0.0.1:14650 free, can can0, planner memory [0-9.]+ MiB\\)")
tape_cli(cli_fc_no_socketcan "-DCMD=${fc_cmd}|--config|${fc_files}/vcan0.toml" -DRC=nonzero
         "-DERR_REGEX=^tape-fc: error: can: vcan0: (this kernel has no SocketCAN support|no such CAN interface)" -DERR_LINES=1)
tape_cli(cli_fc_bad_bind "-DCMD=${fc_cmd}|--config|${fc_files}/bad_bind.toml" -DRC=nonzero
         "-DERR_REGEX=^tape-fc: error: link: unix:/nonexistent-dir/tape-fc.sock: cannot bind \\(No such file or directory\\)" -DERR_LINES=1)
tape_cli(cli_sim_fc_nobody "-DCMD=${tape_cmd}|sim|--world|room-small|--fc|unix:/nonexistent-dir/fc.sock" -DRC=nonzero
         "-DERR_REGEX=^tape: error: sim: --fc: link: unix:/nonexistent-dir/fc.sock: no tape-fc there" -DERR_LINES=1)
tape_cli(cli_sim_fc_bad_address "-DCMD=${tape_cmd}|sim|--world|room-small|--fc|tcp:1.2.3.4:5" -DRC=nonzero
         "-DERR_REGEX=^tape: error: sim: --fc: 'tcp:1.2.3.4:5': expected udp:HOST:PORT or unix:PATH" -DERR_LINES=1)
tape_cli(cli_sim_fc_with_can "-DCMD=${tape_cmd}|sim|--world|room-small|--fc|udp:127.0.0.1:9|--can" -DRC=nonzero
         "-DERR_REGEX=^tape: error: sim: --fc: the spool and ESCs are tape-fc's" -DERR_LINES=1)
tape_cli(cli_sim_pace_without_fc "-DCMD=${tape_cmd}|sim|--world|room-small|--pace|1" -DRC=nonzero
         "-DERR_REGEX=^tape: error: sim: --pace needs --fc" -DERR_LINES=1)
# No tape-fc answering on UDP: the sim gives up after its tries, with one line.
tape_cli(cli_sim_fc_silent "-DCMD=${tape_cmd}|sim|--world|room-small|--fc|udp:127.0.0.1:9|--fc-timeout|0.05" -DRC=nonzero
         "-DERR_REGEX=^tape: error: sim: --fc udp:127.0.0.1:9: no answer from tape-fc \\(5 hellos, 50 ms each\\)" -DERR_LINES=1)

# Hardware-in-the-loop missions in emulated guests on a real vcan bus (label hil: `ctest --preset
# hil`, after the aarch64 preset's build, whose binaries the arm64 guest runs). Each boots a guest,
# flies room-small through tape-fc on vcan0 and checks the CAN log and tape-fc's figures on the
# host (tests/hil/hil_mission.sh); about a minute each here.
if(NOT CMAKE_CROSSCOMPILING)
  foreach(arch amd64 arm64)
    if(arch STREQUAL "amd64")
      set(bdir ${CMAKE_BINARY_DIR})
    else()
      set(bdir ${PROJECT_SOURCE_DIR}/build/aarch64)
    endif()
    add_test(NAME hil_mission_${arch}
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/hil_mission.sh ${arch} ${bdir} ${CMAKE_BINARY_DIR}/hil-guest/${arch}
                     $<TARGET_FILE:tape> 130)
    set_tests_properties(hil_mission_${arch} PROPERTIES LABELS "hil" TIMEOUT 150)
  endforeach()
  # The same missions on x86-64 and aarch64 (the aarch64 build's tape under qemu-aarch64), field
  # by field, and the planner's determinism digest; label hil, as it needs the aarch64 build too.
  add_test(NAME cross_arch_missions
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cross_arch_check.sh $<TARGET_FILE:tape> ${PROJECT_SOURCE_DIR}/build/aarch64
                   ${CMAKE_CURRENT_BINARY_DIR}/cross_arch ${CMAKE_COMMAND} $<TARGET_FILE:test_planner_path>)
  set_tests_properties(cross_arch_missions PROPERTIES LABELS "hil" TIMEOUT 300)
endif()

# `tape study`: the plan, shards, rows, CSV and summary everywhere; end to end (the real tool and
# its `tape sim` workers) on the host only. The tiny real study is "slow" (about 10 short missions).
tape_test(test_hil_study SOURCES test_study.cpp LIBS tape::hil)
if(NOT CMAKE_CROSSCOMPILING)
  tape_test(test_hil_study_run SOURCES test_study_run.cpp LIBS tape::hil)
  target_compile_definitions(test_hil_study_run PRIVATE TAPE_BIN="$<TARGET_FILE:tape>")
  add_dependencies(test_hil_study_run tape)
  # The tool draws the figures in-process: fontconfig's caches, as for test_hil_draw.
  set(lsan "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  set_tests_properties(test_hil_study_run PROPERTIES ENVIRONMENT "GTEST_FILTER=-*StudyTiny*;${lsan}")
  add_test(NAME test_hil_study_tiny COMMAND test_hil_study_run --gtest_filter=*StudyTiny*)
  set_tests_properties(test_hil_study_tiny PROPERTIES LABELS "slow" TIMEOUT 300 ENVIRONMENT "${lsan}")
endif()
# Bad input: one line naming the field, non-zero exit, --out not created. Each command line is
# otherwise a one-mission study ($one), so a check that wrongly passes costs seconds, not a study.
set(study_out ${CMAKE_CURRENT_BINARY_DIR}/study_bad_out)
set(one "--seeds|1|--max-time|1")
function(tape_study_bad name args regex)
  tape_cli(${name} "-DCMD=${tape_cmd}|study|--out|${study_out}_${name}|${args}" -DRC=nonzero
           "-DERR_REGEX=^tape: error: study: ${regex}" -DERR_LINES=1 "-DNO_PATH=${study_out}_${name}")
endfunction()
set(p1 "--planners|tape|${one}")
set(w1 "--worlds|stope-narrow")
tape_study_bad(cli_study_unknown_world "${p1}|--worlds|stope-nope" "--worlds: unknown world 'stope-nope' .built-in worlds: stope-incline")
tape_study_bad(cli_study_missing_world_file "${p1}|--worlds|/nonexistent/cave.bt" "--worlds: /nonexistent/cave.bt: cannot open")
tape_study_bad(cli_study_world_file_needs_home "${p1}|--worlds|${TAPE_SHARED_DIR}/worlds/geb079.bt" "--worlds: .*geb079.bt: a file world needs --home")
tape_study_bad(cli_study_unknown_planner "${w1}|${one}|--planners|tape,astar" "--planners: unknown planner 'astar'")
tape_study_bad(cli_study_empty_planner "${w1}|${one}|--planners|tape,,tsp" "--planners: an empty entry in 'tape,,tsp'")
tape_study_bad(cli_study_seeds_zero "${w1}|--planners|tape|--max-time|1|--seeds|0" "--seeds: '0' is not a number of seeds in 1..100000")
tape_study_bad(cli_study_seeds_word "${w1}|--planners|tape|--max-time|1|--seeds|eight" "--seeds: 'eight' is not a number of seeds")
tape_study_bad(cli_study_first_seed "${w1}|${p1}|--first-seed|1.5" "--first-seed: '1.5' is not a seed")
tape_study_bad(cli_study_shard_zero "${w1}|${p1}|--shard|0/0" "--shard: '0/0': N must be in 1..100000")
tape_study_bad(cli_study_shard_past_n "${w1}|${p1}|--shard|3/2" "--shard: '3/2': I must be in 1..N")
tape_study_bad(cli_study_shard_words "${w1}|${p1}|--shard|one/two" "--shard: 'one/two' is not I/N")
tape_study_bad(cli_study_bad_sweep "${w1}|${p1}|--sweep|k5" "--sweep: 'k5' is not k1, k2, k3 or k4")
tape_study_bad(cli_study_values_word "${w1}|${p1}|--sweep|k2|--values|1,ten" "--values: 'ten' is not a number")
tape_study_bad(cli_study_values_negative "${w1}|${p1}|--sweep|k2|--values|-1,2" "--values: -1 is outside a k's range .0, 10000.")
tape_study_bad(cli_study_values_without_sweep "${w1}|${p1}|--values|1,2" "--values: needs --sweep")
tape_study_bad(cli_study_jobs_zero "${w1}|${p1}|--jobs|0" "--jobs: '0' is not a number of workers")
tape_study_bad(cli_study_negative_speed "${w1}|${p1}|--speed|-1" "--speed must be in .0, 20. m/s")
tape_study_bad(cli_study_bad_k "${w1}|${p1}|--k|1,2,3" "--k: '1,2,3' is not K1,K2,K3,K4")
tape_study_bad(cli_study_bad_timeout "${w1}|${p1}|--worker-timeout|soon" "--worker-timeout: 'soon' is not a number of seconds")
tape_cli(cli_study_unwritable_out "-DCMD=${tape_cmd}|study|--planners|tape|--worlds|stope-narrow|--seeds|1|--out|${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt/out"
         -DRC=nonzero "-DERR_REGEX=^tape: error: study: --out: .*/CMakeLists.txt/out: cannot create" -DERR_LINES=1)
tape_cli(cli_study_merge_not_a_study "-DCMD=${tape_cmd}|study|merge|${CMAKE_CURRENT_SOURCE_DIR}|--out|${study_out}_merge"
         -DRC=nonzero "-DERR_REGEX=^tape: error: study merge: .*: not a study folder \\(no study.json\\)" -DERR_LINES=1
         "-DNO_PATH=${study_out}_merge")
tape_study_bad(cli_study_bad_can_faults "${w1}|${p1}|--can-faults|loss=2" "--can-faults: loss=2: must be in")
