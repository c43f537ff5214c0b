#!/bin/sh
# Installs everything the project needs on Debian 12 (bookworm), with apt-get only: compilers and
# build tools, the libraries, the aarch64/armhf cross toolchains and qemu user emulation, what the
# emulated HIL guests are built from, and systemd (systemd-analyze) and procps for the offline check
# of the .deb's unit (nothing is started). Idempotent: when everything is present it does nothing.
#   toolchains/setup.sh          (as root, or through sudo)
set -eu

PACKAGES="
  build-essential cmake ninja-build pkg-config git ca-certificates
  libeigen3-dev liboctomap-dev googletest libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libcairo2-dev libassimp-dev
  g++-aarch64-linux-gnu g++-arm-linux-gnueabihf qemu-user-static
  qemu-system-arm qemu-system-x86 busybox-static can-utils cpio kmod
  clang libclang-rt-14-dev
  systemd procps
"
FOREIGN="arm64 armhf"

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null 2>&1 || { echo "setup: run as root (or install sudo)" >&2; exit 1; }
  SUDO=sudo
fi

missing=""
for p in $PACKAGES; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
need_update=""
for a in $FOREIGN; do
  if ! dpkg --print-foreign-architectures | grep -qx "$a"; then
    $SUDO dpkg --add-architecture "$a"
    need_update=1
  fi
done

if [ -z "$missing" ] && [ -z "$need_update" ]; then
  echo "setup: all packages present"
  exit 0
fi
echo "setup: installing:${missing:- (none; refreshing package lists for $FOREIGN)}"
$SUDO apt-get update -q
if [ -n "$missing" ]; then
  # shellcheck disable=SC2086
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends $missing
fi
echo "setup: done"
