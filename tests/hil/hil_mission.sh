#!/bin/sh
# One HIL mission in an emulated guest, and the checks on the host:
#   hil_mission.sh ARCH BUILD_DIR WORKDIR HOST_TAPE [TIMEOUT_S]
# ARCH is arm64 (qemu-system-aarch64 -M virt -cpu cortex-a72) or amd64 (qemu-system-x86_64);
# BUILD_DIR holds that architecture's hil/tape and firmware_iface/tape-fc (build/aarch64 or
# build/release); HOST_TAPE is a tape that runs here (for `tape can decode`).
# The guest (hil/guest/make-guest.sh + mission.sh) flies a short mission with tape-fc on vcan0;
# back here: the mission completed, the CAN log decodes without one error line, NodeStatus came
# from every node, the spool was commanded at >= 15 Hz, the ESCs reported, tape-fc's latency
# histograms are there (and were written on SIGUSR1), and its resident memory did not grow.
set -eu
arch=$1 bdir=$2 work=$3 host_tape=$4
limit=${5:-150}
src=$(cd "$(dirname "$0")/../.." && pwd)
tape=$bdir/hil/tape
fc=$bdir/firmware_iface/tape-fc
fail() { echo "hil_mission $arch: $*" >&2; exit 1; }
[ -x "$tape" ] && [ -x "$fc" ] || fail "$tape or $fc is missing: build that architecture first"
now() { date +%s.%N; }
secs() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }
mkdir -p "$work"
res=$work/results
rm -rf "$res" && mkdir -p "$res"

t0=$(now)
sysroot=""
[ -d "$bdir/sysroot" ] && sysroot=$bdir/sysroot
SYSROOT=$sysroot sh "$src/hil/guest/make-guest.sh" "$arch" "$work" "$src/hil/guest/mission.sh" "$tape" "$fc" \
  > "$work/make-guest.log" 2>&1 || { cat "$work/make-guest.log" >&2; fail "cannot build the guest"; }
t1=$(now)
rc=0
sh "$src/hil/guest/run-guest.sh" "$arch" "$work" "$work/console.log" "$limit" || rc=$?
t2=$(now)
sed -n '/^HIL-RESULTS-BEGIN/,/^HIL-RESULTS-END/p' "$work/console.log" | tr -d '\r' | sed '1d;$d' \
  | base64 -d 2>/dev/null | tar xzf - -C "$res" 2>/dev/null || true
[ "$rc" -eq 0 ] || { tail -n 40 "$work/console.log" >&2; fail "the guest's scenario failed (exit $rc; $work/console.log)"; }
for f in can.log fc.log sim.json fc-histograms.json; do
  [ -s "$res/$f" ] || fail "no $f came out of the guest ($work/console.log)"
done

# The mission.
grep -q '"completed": true' "$res/sim.json" || { cat "$res/sim.log" >&2; fail "the mission did not complete"; }
requests=$(tr -d '\n' < "$res/sim.json" | sed -n 's/.*"device_requests": *\([0-9]*\).*/\1/p')
mission_s=$(sed -n 's/.*"mission_time_s": \([0-9.]*\).*/\1/p' "$res/sim.json" | awk '{ printf "%.1f", $1 }')
# The CAN log: every line decodes, no error objects.
"$host_tape" can decode "$res/can.log" --strict > "$res/decoded.jsonl" || {
  grep '"error"' "$res/decoded.jsonl" | head -n 5 >&2
  fail "tape can decode found $(grep -c '"error"' "$res/decoded.jsonl") error lines in the CAN log"
}
frames=$(wc -l < "$res/can.log")
for n in 10 20 30 31 32 33; do
  c=$(grep -c "\"type\":\"uavcan.protocol.NodeStatus\",\"source\":$n," "$res/decoded.jsonl" || true)
  [ "$c" -ge 2 ] || fail "NodeStatus from node $n: $c transfers"
done
# Spool commands (actuator.ArrayCommand from tape-fc, node 10): rate and longest gap.
spool=$(grep '"type":"uavcan.equipment.actuator.ArrayCommand","source":10,' "$res/decoded.jsonl" \
  | sed -n 's/.*"timestamp":\([0-9.e+-]*\),.*/\1/p' \
  | awk 'NR == 1 { a = $1 } { if (NR > 1 && $1 - p > g) g = $1 - p; p = $1; n++ }
         END { if (n < 2) print "0 0 0"; else printf "%d %.1f %.3f\n", n, (n - 1) / (p - a), g }')
set -- $spool
spool_n=$1 spool_hz=$2 spool_gap=$3
awk -v r="$spool_hz" 'BEGIN { exit !(r >= 15) }' || fail "spool commands at $spool_hz Hz (< 15 Hz; $spool_n commands)"
for n in 30 31 32 33; do
  c=$(grep -c "\"type\":\"uavcan.equipment.esc.Status\",\"source\":$n," "$res/decoded.jsonl" || true)
  [ "$c" -ge 10 ] || fail "esc.Status from node $n: $c transfers"
done
escs=$(grep -c '"type":"uavcan.equipment.esc.Status"' "$res/decoded.jsonl" || true)
# tape-fc: histograms at exit and on SIGUSR1, the clean stop, memory.
grep -q "histograms: /tmp/fc-histograms.json (on request)" "$res/fc.log" || fail "no histogram file on SIGUSR1"
grep -q "stopped: mission done (explored).*spool held (heard" "$res/fc.log" || { cat "$res/fc.log" >&2; fail "tape-fc did not stop cleanly after the mission"; }
row() {  # cycles p99_ns max_ns of a row's run time
  tr -d '\n' < "$res/fc-histograms.json" \
    | sed -n "s/.*\"name\":\"$1\",[^{]*\"lateness\":{[^}]*},\"runtime\":{\"count\":\([0-9]*\),[^}]*\"p99_ns\":\([0-9]*\),\"p999_ns\":[0-9]*,\"max_ns\":\([0-9]*\).*/\1 \2 \3/p"
}
set -- $(row local)
[ "${1:-0}" -gt 0 ] || fail "no local cycles in tape-fc's histograms"
local_fig=$(awk -v n="$1" -v p="$2" -v m="$3" 'BEGIN { printf "%d cycles, p99 %.2f ms, max %.2f ms", n, p / 1e6, m / 1e6 }')
set -- $(row global)
global_fig=$(awk -v n="$1" -v p="$2" -v m="$3" 'BEGIN { printf "%d cycles, p99 %.2f ms, max %.2f ms", n, p / 1e6, m / 1e6 }')
set -- $(row can)
can_fig=$(awk -v n="$1" -v p="$2" -v m="$3" 'BEGIN { printf "%d cycles, p99 %.3f ms, max %.2f ms", n, p / 1e6, m / 1e6 }')
rss0=$(sed -n 's/.*started: .*VmRSS \([0-9]*\) kB.*/\1/p' "$res/fc.log")
rss1=$(sed -n 's/.*stopped: .*VmRSS \([0-9]*\) kB.*/\1/p' "$res/fc.log")
[ -n "$rss0" ] && [ -n "$rss1" ] && [ "$rss1" -le $((rss0 + 256)) ] || fail "VmRSS $rss0 kB at start, $rss1 kB after"

echo "hil_mission $arch: guest built in $(secs "$t0" "$t1") s, booted and flown in $(secs "$t1" "$t2") s"
echo "  mission: completed in ${mission_s} s of mission time, ${requests:-?} cycles with a device request ($(sed -n 's/.*"distance_m": \([0-9.]*\).*/\1/p' "$res/sim.json" | awk '{ printf "%.1f", $1 }') m flown)"
echo "  CAN: $frames frames, all decoded; NodeStatus from 10 20 30 31 32 33; spool commands $spool_n at $spool_hz Hz (longest gap $spool_gap s); $escs esc.Status"
echo "  tape-fc local: $local_fig; global: $global_fig; can: $can_fig"
echo "  tape-fc VmRSS: $rss0 kB at start, $rss1 kB after the mission"
