# The desk tool's main job must run: a short self-check (its own assertions decide the exit code).
add_test(NAME tape_selfcheck COMMAND tape selfcheck --periods 15 --json -)
set_tests_properties(tape_selfcheck PROPERTIES LABELS "unit" TIMEOUT 120)
