#!/bin/sh
# The HIL mission, inside the guest (busybox sh; make-guest.sh runs it as /opt/tape/scenario.sh once
# vcan0 and lo are up): the spool and ESC emulators on vcan0 (`tape emu`), `candump -L vcan0` to a
# log, tape-fc on vcan0 with the vehicle link on UDP, and `tape sim --fc` flying a short mission
# through it. Then SIGUSR1 and SIGTERM to tape-fc (histograms on demand, clean stop), and the
# results, a tar.gz in base64, between HIL-RESULTS-BEGIN and HIL-RESULTS-END on the console.
# Settings (optional) come from /opt/tape/hil.env: WORLD, SEED, PACE, TIMEOUT.
WORLD=room-small
SEED=3
PACE=1          # mission seconds per wall second at most: the spool follows the tether in real time
TIMEOUT=10      # s for each of tape-fc's answers (emulated machines pause)
[ -f /opt/tape/hil.env ] && . /opt/tape/hil.env
LINK=udp:127.0.0.1:14650
cd /tmp
stamp() { echo "HIL: $(cut -d' ' -f1 /proc/uptime) s: $*"; }

# A 4 MiB receive buffer: with the host loaded the emulated guest can starve candump for a while,
# and a full default buffer drops frames from the log (not from the bus: the emulators counted no
# tx drops), which the strict decode then reports as broken transfers.
echo 4194304 > /proc/sys/net/core/rmem_max 2>/dev/null
candump -L -r 4194304 vcan0 > can.log &
dump=$!
# The tether geometry the spool sees is 0 m: always slack, so the spool follows the planner's model.
tape emu --can vcan0 --geometric-length 0 > emu.log 2>&1 &
emu=$!
tape sim --world "$WORLD" --seed "$SEED" --fc "$LINK" --write-fc-config fc.toml --fc-can vcan0 \
  --fc-histograms /tmp/fc-histograms.json > /dev/null || { echo "HIL: cannot write the tape-fc configuration"; exit 2; }
tape-fc --config fc.toml 2> fc.log &
fc=$!
i=0
until grep -q "started:" fc.log; do
  i=$((i + 1))
  if [ $i -gt 300 ] || ! kill -0 $fc 2>/dev/null; then echo "HIL: tape-fc did not start"; cat fc.log; exit 3; fi
  sleep 0.1
done
stamp "devices and tape-fc up"
tape sim --world "$WORLD" --seed "$SEED" --fc "$LINK" --pace "$PACE" --fc-timeout "$TIMEOUT" --no-progress \
  --json sim.json > sim.log 2>&1
sim=$?
stamp "mission flown (tape sim exit $sim)"
kill -USR1 $fc
sleep 1
kill -TERM $fc
wait $fc
fcrc=$?
stamp "tape-fc stopped (exit $fcrc)"
# The devices stop between transfers; candump last, so the log ends with whole transfers.
kill $emu
wait $emu 2>/dev/null
sleep 0.3
kill $dump
wait $dump 2>/dev/null
cat sim.log
tail -n 5 fc.log
echo 1 > /proc/sys/kernel/printk  # no kernel lines inside the base64
echo "HIL-RESULTS-BEGIN"
tar czf - can.log fc.log fc.toml fc-histograms.json sim.json sim.log emu.log | base64
echo "HIL-RESULTS-END"
[ $sim -eq 0 ] && [ $fcrc -eq 0 ]
