#!/bin/sh
# The same missions on x86-64 and on aarch64 (the flight computer's architecture): the host's tape
# and the aarch64 build's tape under qemu-aarch64 fly each one, and the summaries must agree field
# by field (all but CPU and cycle times); the planner's determinism digest must be the same too.
# The built-in worlds, the LiDAR, the truth and the planner all take part.
#   cross_arch_check.sh HOST_TAPE ARM_BUILD_DIR WORKDIR CMAKE HOST_PATH_TEST
set -eu
host=$1 arm_dir=$2 work=$3 cmake=$4 host_test=$5
here=$(cd "$(dirname "$0")" && pwd)
fail() { echo "cross_arch_check: $*" >&2; exit 1; }
arm=$arm_dir/hil/tape
arm_test=$arm_dir/tests/planner/test_planner_path
[ -x "$arm" ] && [ -x "$arm_test" ] || fail "$arm or $arm_test is missing: build the aarch64 preset first"
qemu=$(command -v qemu-aarch64-static || command -v qemu-aarch64 || true)
[ -n "$qemu" ] || fail "no qemu-aarch64-static (Debian's qemu-user-static)"
run_arm() { "$qemu" -L /usr/aarch64-linux-gnu "$@"; }
mkdir -p "$work"
rm -f "$work"/*.json "$work"/*.log

keys="world;planner;seed;completed;returned_home;timed_out;end_state;return_reason;distance_m;max_tether_m;final_tether_m;l_max_m;resolution_m;within_l_max;model_max_tether_m;model_final_tether_m;explored_fraction;mission_time_s;contact_points_max;options_chosen;replans;plan_failures;retrace_fallbacks;goals_set_aside;goals_not_cleared;goals_beyond_tether;goals_unreachable;way_home_overflows;tight_retraces;margin_starts;stand_ins;sorties;predictions;frontier_capacity;scans;planner_memory_bytes;heap_allocations_after_init"
for m in "stope-incline 1" "room-small 3"; do
  set -- $m
  w=$1 s=$2
  "$host" sim --world "$w" --seed "$s" --no-progress --json "$work/$w-$s.x86_64.json" > "$work/$w-$s.x86_64.log" 2>&1 \
    || { cat "$work/$w-$s.x86_64.log" >&2; fail "$w seed $s: the host's tape sim failed"; }
  run_arm "$arm" sim --world "$w" --seed "$s" --no-progress --json "$work/$w-$s.aarch64.json" > "$work/$w-$s.aarch64.log" 2>&1 \
    || { cat "$work/$w-$s.aarch64.log" >&2; fail "$w seed $s: the aarch64 tape sim failed"; }
  "$cmake" -DA="$work/$w-$s.x86_64.json" -DB="$work/$w-$s.aarch64.json" "-DKEYS=$keys" \
    -P "$here/json_fields_equal.cmake" || fail "$w seed $s: the missions differ between x86-64 and aarch64"
  echo "cross_arch_check: $w seed $s: the same mission on x86-64 and aarch64"
done

digest() { sed -n 's/.*determinism digest (compare across architectures): \([0-9a-f]*\).*/\1/p'; }
dh=$("$host_test" --gtest_filter='Determinism.*' | digest)
da=$(run_arm "$arm_test" --gtest_filter='Determinism.*' | digest)
[ -n "$dh" ] && [ "$dh" = "$da" ] || fail "the planner's determinism digest: $dh (x86-64) against $da (aarch64)"
echo "cross_arch_check: the planner's determinism digest $dh on both"
