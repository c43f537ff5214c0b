#!/bin/sh
# The tape-fc .deb of a build tree: `cpack` makes it; its control fields, files, conffiles,
# maintainer scripts, the binary's architecture and the systemd unit's hardening are checked.
#   deb_check.sh BUILD_DIR CPACK DEB_ARCH ELF_MACHINE
set -eu
bdir=$1 cpack=$2 arch=$3 machine=$4
out=$bdir/deb-check
rm -rf "$out" && mkdir -p "$out"
fail() { echo "deb_check: $*" >&2; exit 1; }
(cd "$bdir" && "$cpack" -G DEB -B "$out" > "$out/cpack.log" 2>&1) || { cat "$out/cpack.log" >&2; fail "cpack failed"; }
deb=$(ls "$out"/tape-fc_*_"$arch".deb 2>/dev/null | head -n1)
[ -n "$deb" ] || fail "no tape-fc_*_$arch.deb in $out"
[ "$(dpkg-deb -f "$deb" Package)" = tape-fc ] || fail "Package is not tape-fc"
[ "$(dpkg-deb -f "$deb" Architecture)" = "$arch" ] || fail "Architecture is not $arch"
dpkg-deb -f "$deb" Depends | grep -q "libstdc++6" || fail "Depends lacks libstdc++6"
dpkg-deb -f "$deb" Depends | grep -q "procps" || fail "Depends lacks procps (the unit's /bin/kill)"
dpkg-deb -c "$deb" > "$out/contents"
for f in ./usr/bin/tape-fc ./etc/tape/fc.toml ./lib/systemd/system/tape-fc.service \
         ./usr/share/doc/tape-fc/README.md ./usr/share/doc/tape-fc/VEHICLE_LINK.md; do
  grep -q " $f\$" "$out/contents" || fail "$f is not in the package"
done
grep -q "rwxr-xr-x root/root .* ./usr/bin/tape-fc$" "$out/contents" || fail "tape-fc is not an executable owned by root"
dpkg-deb -e "$deb" "$out/control"
grep -qx /etc/tape/fc.toml "$out/control/conffiles" || fail "/etc/tape/fc.toml is not a conffile"
for s in postinst prerm postrm; do [ -x "$out/control/$s" ] || fail "no executable $s"; done
grep -q "adduser --system" "$out/control/postinst" || fail "postinst does not add the system user"
dpkg-deb -x "$deb" "$out/root"
readelf -h "$out/root/usr/bin/tape-fc" | grep -q "Machine: *$machine" || fail "tape-fc is not a $machine binary"
unit=$out/root/lib/systemd/system/tape-fc.service
for k in "User=tape" "AmbientCapabilities=CAP_SYS_NICE CAP_IPC_LOCK" "LimitMEMLOCK=infinity" "LimitRTPRIO=" \
         "CPUSchedulingPolicy=fifo" "NoNewPrivileges=yes" "ProtectSystem=strict" "ProtectHome=yes" "PrivateTmp=yes" \
         "RestrictAddressFamilies=AF_CAN AF_UNIX AF_INET" "ExecStart=/usr/bin/tape-fc --config /etc/tape/fc.toml"; do
  grep -q "^$k" "$unit" || fail "the unit lacks $k"
done
# systemd's own reading of the unit (systemd-analyze verify and security): unit_check.sh.
echo "deb_check: $(basename "$deb"): $(wc -l < "$out/contents") entries, conffile, maintainer scripts, $machine tape-fc, hardened unit"
