#!/bin/sh
# The same mission twice, the planner in process and in tape-fc over the lock-step vehicle link:
# the summaries must agree field by field. Also: tape-fc stops cleanly on SIGTERM, writes its
# histograms, and its resident memory does not grow over the mission.
#   sim_fc_check.sh TAPE TAPE_FC WORKDIR CMAKE [WORLD SEED [MAX_TIME]]
# With MAX_TIME (simulated seconds) the missions stop there, unfinished, and the in-process one
# must have reached a frontier capacity (stope-large does within a minute), so that the capacity
# counters are compared with something in them.
# EMULATOR (environment, optional): the command that runs the binaries (qemu in cross builds);
# RSS_CHECK=0: report the resident memory without checking it.
set -eu
tape=$1 fc=$2 work=$3 cmake=$4
world=${5:-room-small}
seed=${6:-3}
max_time=${7:-}
emu=${EMULATOR:-}
# Not the defaults: the reserve and the sorties must reach tape-fc through its configuration.
mission="--tether-reserve 0.02 --sorties 2"
[ -z "$max_time" ] || mission="$mission --max-time $max_time"
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$work"
rm -f "$work"/*.json "$work"/*.log
sock=/tmp/tape-simfc-$$.sock   # short: a sun_path holds 107 bytes
pid=
cleanup() { [ -n "$pid" ] && kill "$pid" 2>/dev/null; rm -f "$sock"; }
trap cleanup EXIT
fail() { echo "sim_fc_check: $*" >&2; [ -f "$work/fc.log" ] && sed 's/^/  fc: /' "$work/fc.log" >&2; exit 1; }

$emu "$tape" sim --world "$world" --seed "$seed" $mission --fc "unix:$sock" --write-fc-config "$work/fc.toml" \
  --fc-histograms "$work/fc-histograms.json" > /dev/null
$emu "$fc" --config "$work/fc.toml" 2> "$work/fc.log" &
pid=$!
i=0
while [ ! -S "$sock" ]; do
  i=$((i + 1))
  [ $i -le 200 ] || fail "tape-fc did not open $sock in 20 s"
  kill -0 "$pid" 2>/dev/null || fail "tape-fc exited at start"
  sleep 0.1
done
$emu "$tape" sim --world "$world" --seed "$seed" $mission --fc "unix:$sock" --no-progress --json "$work/fc.json" \
  > "$work/sim-fc.log" 2>&1 || { cat "$work/sim-fc.log" >&2; fail "tape sim --fc failed"; }
kill -TERM "$pid"
rc=0
wait "$pid" || rc=$?
pid=
[ "$rc" -eq 0 ] || fail "tape-fc exited with $rc after SIGTERM"
grep -q "tether_reserve = 0.02" "$work/fc.toml" && grep -q "sorties = 2" "$work/fc.toml" || fail "fc.toml lacks the mission's reserve or sorties"
if [ -z "$max_time" ]; then
  grep -q "stopped: mission done (explored)" "$work/fc.log" || fail "tape-fc did not log a completed mission at exit"
fi
[ -s "$work/fc-histograms.json" ] || fail "no histogram file"
grep -q '"name":"local","thread":"planner"' "$work/fc-histograms.json" || fail "no local-cycle histogram"

$emu "$tape" sim --world "$world" --seed "$seed" $mission --no-progress --json "$work/inproc.json" > "$work/sim.log" 2>&1 \
  || { cat "$work/sim.log" >&2; fail "tape sim (in process) failed"; }
"$cmake" -DA="$work/inproc.json" -DB="$work/fc.json" \
  "-DKEYS=completed;returned_home;timed_out;end_state;return_reason;distance_m;max_tether_m;final_tether_m;model_max_tether_m;model_final_tether_m;explored_fraction;mission_time_s;contact_points_max;options_chosen;replans;plan_failures;retrace_fallbacks;goals_set_aside;goals_not_cleared;goals_beyond_tether;goals_unreachable;way_home_overflows;tight_retraces;margin_starts;stand_ins;sorties;predictions;frontier_capacity;scans;heap_allocations_after_init" \
  -P "$here/json_fields_equal.cmake" || fail "the missions differ"
if [ -n "$max_time" ]; then
  grep -Eq '"capped_cycles": *[1-9]' "$work/inproc.json" || fail "no frontier capacity reached in $max_time s (frontier_capacity.capped_cycles 0)"
fi

# Resident memory: the start line and the stop line (kB); a few pages of slack for the kernel's own.
rss0=$(sed -n 's/.*started: .*VmRSS \([0-9]*\) kB.*/\1/p' "$work/fc.log")
rss1=$(sed -n 's/.*stopped: .*VmRSS \([0-9]*\) kB.*/\1/p' "$work/fc.log")
[ -n "$rss0" ] && [ -n "$rss1" ] || fail "no VmRSS in the log"
# (not under a sanitizer: its runtime's shadow memory and bookkeeping grow with use; RSS_CHECK=0)
if [ "${RSS_CHECK:-1}" = 1 ]; then
  [ "$rss1" -le $((rss0 + 256)) ] || fail "VmRSS grew from $rss0 kB to $rss1 kB"
fi
echo "sim_fc_check: $world seed $seed: the same mission in process and in tape-fc; VmRSS $rss0 kB at start, $rss1 kB after"
