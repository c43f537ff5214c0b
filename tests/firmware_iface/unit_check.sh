#!/bin/sh
# tape-fc.service as systemd itself reads it, installed from the .deb that deb_check.sh unpacked
# into BUILD_DIR/deb-check/root (the fixture this test requires). No systemd runs here: both
# commands work offline on a file-system root.
#   unit_check.sh BUILD_DIR
# The root is the package on Debian 12's merged /usr (/bin -> usr/bin, /lib -> usr/lib), plus what
# the package's Depends put on the flight computer and the unit refers to, taken from this host's
# packages of the same names (Debian 12 on both): systemd's unit files (sysinit.target and the
# rest of the default dependencies, multi-user.target) and procps's /bin/kill (ExecReload). For
# the arm64 package ExecStart names an aarch64 binary: verify only checks that it exists and is
# executable, which it is.
#  - `systemd-analyze verify --root`: any output fails (unknown keys, values that do not parse,
#    executables that are missing, dependencies that do not resolve; verify exits 0 on most).
#  - `systemd-analyze security --offline --root`: the exposure score (logged; above 3.0 fails).
# Exit 77 (a ctest skip) only when systemd-analyze is not installed (toolchains/setup.sh installs
# the package `systemd`, which has it).
set -eu
bdir=$1
out=$bdir/deb-check
fail() { echo "unit_check: $*" >&2; exit 1; }
if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "unit_check: SKIPPED: systemd-analyze is not installed (Debian package systemd; toolchains/setup.sh)"
  exit 77
fi
pkg=$out/root
[ -f "$pkg/lib/systemd/system/tape-fc.service" ] || fail "no unpacked package in $pkg (deb_tape_fc makes it)"
dpkg-deb -f "$out"/tape-fc_*.deb Depends | grep -q "procps" || fail "Depends lacks procps (/bin/kill in ExecReload)"

root=$out/unit-root
rm -rf "$root" && mkdir -p "$root/usr/lib" "$root/etc"
ln -s usr/bin "$root/bin" && ln -s usr/lib "$root/lib" && ln -s usr/sbin "$root/sbin"
cp -a "$pkg/usr/." "$root/usr/"
cp -a "$pkg/lib/." "$root/usr/lib/"
cp -a "$pkg/etc/." "$root/etc/"
units=$(dpkg -L systemd 2>/dev/null | grep '^/lib/systemd/system/[^/]*$' || true)
[ -n "$units" ] || fail "cannot list the unit files of the package systemd (dpkg -L systemd)"
# The unit files and their symlinks, not the .wants/.d folders (nothing else is enabled).
printf "%s\n" "$units" | while read -r f; do if [ -L "$f" ] || [ -f "$f" ]; then printf "%s\n" "$f"; fi; done | tr "\n" "\0" | xargs -0 cp -P -t "$root/usr/lib/systemd/system/"
kill=$(dpkg -L procps 2>/dev/null | grep -x '/bin/kill' || true)
[ -n "$kill" ] || fail "no /bin/kill from the package procps on this host"
cp /bin/kill "$root/usr/bin/kill"

systemd-analyze verify --root="$root" tape-fc.service > "$out/verify.log" 2>&1 || { cat "$out/verify.log" >&2; fail "systemd-analyze verify failed"; }
[ ! -s "$out/verify.log" ] || { cat "$out/verify.log" >&2; fail "systemd-analyze verify reported the above"; }

rc=0
systemd-analyze security --offline=true --threshold=30 --root="$root" tape-fc.service > "$out/security.log" 2>&1 || rc=$?
score=$(grep "Overall exposure level" "$out/security.log" | sed 's/.*tape-fc.service: //') || true
[ -n "$score" ] || { cat "$out/security.log" >&2; fail "systemd-analyze security gave no exposure level"; }
[ "$rc" -eq 0 ] || { cat "$out/security.log" >&2; fail "exposure $score is above 3.0"; }
echo "unit_check: tape-fc.service: systemd-analyze verify clean ($(systemd-analyze --version | head -n1)), exposure $score"
