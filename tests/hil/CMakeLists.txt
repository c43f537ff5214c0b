# The desk tool's main job must run: a short self-check (its own assertions decide the exit code).
add_test(NAME tape_selfcheck COMMAND tape selfcheck --periods 15 --json -)
set_tests_properties(tape_selfcheck PROPERTIES LABELS "unit" TIMEOUT 120)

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
