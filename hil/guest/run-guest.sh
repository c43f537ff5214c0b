#!/bin/sh
# Boots a guest made by make-guest.sh and waits for it to power off:
#   hil/guest/run-guest.sh ARCH WORKDIR LOG [TIMEOUT_S]
# The console goes to LOG; the exit status is the scenario's (from its "HIL-EXIT n" line), or 124
# on timeout. Software emulation (no KVM): aarch64 boots in about 2 s here, x86-64 in about 7 s.
set -eu
arch=${1:?usage: run-guest.sh ARCH WORKDIR LOG [TIMEOUT_S]}
work=${2:?}
log=${3:?}
limit=${4:-240}
case "$arch" in
  arm64) set -- qemu-system-aarch64 -M virt -cpu cortex-a72 -smp 2 -m 1024 -append "console=ttyAMA0 quiet panic=-1" ;;
  amd64) set -- qemu-system-x86_64 -cpu max -smp 2 -m 1024 -append "console=ttyS0 quiet panic=-1" ;;
  *) echo "run-guest: ARCH must be arm64 or amd64" >&2; exit 2 ;;
esac
rc=0
timeout "$limit" "$@" -nographic -no-reboot -nic none -kernel "$work/vmlinuz" -initrd "$work/initrd.gz" > "$log" 2>&1 || rc=$?
[ "$rc" -eq 124 ] && { echo "run-guest: $arch guest did not finish in $limit s (see $log)" >&2; exit 124; }
code=$(sed -n 's/^HIL-EXIT \([0-9]*\).*/\1/p' "$log" | tail -n1)
[ -n "$code" ] || { echo "run-guest: $arch guest ended without a result (see $log)" >&2; exit 1; }
exit "$code"
