# The desk tool's main job must run: a short self-check (its own assertions decide the exit code).
add_test(NAME tape_selfcheck COMMAND tape selfcheck --periods 15 --json -)
set_tests_properties(tape_selfcheck PROPERTIES LABELS "unit" TIMEOUT 120)

# The CAN rig: reactions on the simulated bus with the emulators; the 10-minute runs are "slow".
tape_test(test_hil_can_rig SOURCES test_can_rig.cpp LIBS tape::hil)
