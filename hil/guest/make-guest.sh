#!/bin/sh
# Builds a small Linux guest for the hardware-in-the-loop rig from Debian packages only:
#   hil/guest/make-guest.sh ARCH WORKDIR SCENARIO [FILE...]
# ARCH is arm64 or amd64. The guest is Debian's kernel (linux-image-ARCH; only the can, can-raw,
# can-dev and vcan modules are kept), busybox, can-utils (candump, cansend, canplayer) with the
# C library it needs, the FILEs (the project's binaries, configuration) in /opt/tape, and
# SCENARIO (a busybox sh script) run as /opt/tape/scenario.sh once vcan0 and lo are up.
# A dynamically linked FILE brings the shared libraries it needs (readelf's NEEDED, recursively)
# into the guest's /lib: from the guest's own Debian packages first, then from SYSROOT (the
# environment; e.g. build/aarch64/sysroot), then the cross toolchain's /usr/TRIPLE/lib (arm64) or
# the host's /lib/TRIPLE (amd64).
# Output: WORKDIR/vmlinuz and WORKDIR/initrd.gz. Downloads are cached in WORKDIR/debs.
set -eu
arch=${1:?usage: make-guest.sh ARCH WORKDIR SCENARIO [FILE...]}
work=${2:?usage: make-guest.sh ARCH WORKDIR SCENARIO [FILE...]}
scenario=${3:?usage: make-guest.sh ARCH WORKDIR SCENARIO [FILE...]}
shift 3
case "$arch" in
  arm64) triple=aarch64-linux-gnu; ld=ld-linux-aarch64.so.1 ;;
  amd64) triple=x86_64-linux-gnu; ld=ld-linux-x86-64.so.2 ;;
  *) echo "make-guest: ARCH must be arm64 or amd64, not '$arch'" >&2; exit 2 ;;
esac
[ -f "$scenario" ] || { echo "make-guest: $scenario: no such scenario file" >&2; exit 2; }
if [ "$arch" != "$(dpkg --print-architecture)" ] && ! dpkg --print-foreign-architectures | grep -qx "$arch"; then
  echo "make-guest: architecture $arch is not enabled: run toolchains/setup.sh" >&2
  exit 2
fi

mkdir -p "$work/debs"
work=$(cd "$work" && pwd)
# The kernel package behind the linux-image-ARCH metapackage (e.g. linux-image-6.1.0-58-arm64).
kpkg=$(apt-cache depends "linux-image-$arch:$arch" 2>/dev/null | sed -n 's/^ *Depends: \(linux-image-[0-9][^:]*\).*/\1/p' | head -n1)
[ -n "$kpkg" ] || { echo "make-guest: cannot resolve linux-image-$arch (apt-get update?)" >&2; exit 1; }
kver=${kpkg#linux-image-}
(
  cd "$work/debs"
  for p in "$kpkg:$arch" "busybox-static:$arch" "can-utils:$arch" "libc6:$arch"; do
    n=${p%%:*}
    ls "${n}"_*"_$arch.deb" >/dev/null 2>&1 || apt-get download -q "$p" 2>&1 | grep -v unsandboxed || true
    ls "${n}"_*"_$arch.deb" >/dev/null 2>&1 || { echo "make-guest: could not download $p" >&2; exit 1; }
  done
)

# Unpacked once per package set (the kernel package alone is ~60 MB).
x="$work/extract"
stamp=$(ls "$work/debs"/*"_$arch.deb" | md5sum | cut -c1-12)
if [ ! -f "$x/.stamp-$stamp" ]; then
  rm -rf "$x"
  mkdir -p "$x"
  for d in "$work/debs"/*"_$arch.deb"; do dpkg -x "$d" "$x"; done
  touch "$x/.stamp-$stamp"
fi
rm -rf "$work/root"
cp "$x/boot/vmlinuz-$kver" "$work/vmlinuz"

r="$work/root"
mkdir -p "$r/bin" "$r/mod" "$r/proc" "$r/sys" "$r/dev" "$r/tmp" "$r/opt/tape" "$r/lib/$triple" "$r/usr/bin"
cp "$x/bin/busybox" "$r/bin/busybox"
m="$x/lib/modules/$kver/kernel"
for f in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do
  src="$m/$f"
  [ -f "$src" ] || { [ -f "$src.xz" ] && xz -dc "$src.xz" > "$r/mod/$(basename "$f")" && continue; echo "make-guest: $f missing in $kpkg" >&2; exit 1; }
  cp "$src" "$r/mod/"
done
for t in candump cansend canplayer cangen; do cp "$x/usr/bin/$t" "$r/usr/bin/"; done
cp -L "$x/lib/$triple/libc.so.6" "$r/lib/$triple/"
cp -L "$x/lib/$triple/$ld" "$r/lib/$triple/"
if [ "$arch" = amd64 ]; then mkdir -p "$r/lib64" && ln -sf "/lib/$triple/$ld" "$r/lib64/$ld"; else ln -sf "$triple/$ld" "$r/lib/$ld"; fi
case "$arch" in
  arm64) hostlibs="/usr/$triple/lib" ;;
  amd64) hostlibs="/lib/$triple /usr/lib/$triple" ;;
esac
libdirs="$x/lib/$triple $x/usr/lib/$triple ${SYSROOT:+$SYSROOT/lib/$triple $SYSROOT/usr/lib/$triple} $hostlibs"
# The libraries an ELF file needs that the guest does not have yet, and theirs.
copy_libs() {
  for lib in $(readelf -d "$1" 2>/dev/null | sed -n 's/.*(NEEDED).*\[\(.*\)\].*/\1/p'); do
    [ -e "$r/lib/$triple/$lib" ] && continue
    found=""
    for d in $libdirs; do
      if [ -e "$d/$lib" ]; then found="$d/$lib"; break; fi
    done
    [ -n "$found" ] || { echo "make-guest: $1 needs $lib, not found in: $libdirs" >&2; exit 1; }
    cp -L "$found" "$r/lib/$triple/"
    copy_libs "$found"
  done
}
for f in "$@"; do
  cp -L "$f" "$r/opt/tape/"
  if readelf -h "$f" >/dev/null 2>&1; then copy_libs "$f"; fi
done
cp "$scenario" "$r/opt/tape/scenario.sh"

cat > "$r/init" <<'INIT'
#!/bin/busybox sh
# The guest's whole life: bring up vcan0, run the scenario, report its exit status, power off.
/bin/busybox --install -s /bin
export PATH=/opt/tape:/usr/bin:/bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
for m in can can-raw can-dev vcan; do insmod /mod/$m.ko || echo "HIL: insmod $m failed"; done
ip link set lo up
if ip link add dev vcan0 type vcan && ip link set up vcan0; then echo "HIL: vcan0 up"; else echo "HIL: vcan0 failed"; fi
cd /tmp
sh /opt/tape/scenario.sh
echo "HIL-EXIT $?"
poweroff -f
INIT
chmod +x "$r/init"
(cd "$r" && find . | cpio -o -H newc 2>/dev/null | gzip -1 > "$work/initrd.gz")
rm -rf "$r"
echo "make-guest: $arch guest ($kpkg) in $work: vmlinuz, initrd.gz ($(du -k "$work/initrd.gz" | cut -f1) kB)"
