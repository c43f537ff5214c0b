#!/bin/sh
# Make a cross sysroot of unpacked Debian packages: fetch-sysroot.sh DEB_ARCH DIR
# Needs the foreign architecture enabled (toolchains/setup.sh does it). Idempotent: a complete
# sysroot (DIR/.complete) is left as it is.
set -eu
arch=${1:?usage: fetch-sysroot.sh DEB_ARCH DIR}
dest=${2:?usage: fetch-sysroot.sh DEB_ARCH DIR}
[ -f "$dest/.complete" ] && exit 0
if ! dpkg --print-foreign-architectures | grep -qx "$arch"; then
  echo "fetch-sysroot: architecture $arch is not enabled: run toolchains/setup.sh first" >&2
  exit 1
fi
# Architecture-specific packages carry :$arch; the others are Architecture: all.
pkgs="liboctomap-dev:$arch libeigen3-dev nlohmann-json3-dev libcli11-dev libtomlplusplus-dev:$arch"
mkdir -p "$dest/debs"
cd "$dest/debs"
# shellcheck disable=SC2086
apt-get download -q $pkgs 2>&1 | grep -v 'unsandboxed' || true
for p in $pkgs; do
  n=${p%%:*}
  ls "${n}"_*.deb >/dev/null 2>&1 || { echo "fetch-sysroot: could not download $p" >&2; exit 1; }
done
for d in *.deb; do dpkg -x "$d" "$dest"; done
touch "$dest/.complete"
echo "fetch-sysroot: $arch sysroot ready in $dest"
