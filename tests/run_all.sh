#!/bin/sh
# Installs what is needed, builds and runs every test: the host release build (unit tests and the
# HIL missions in emulated guests), the host build under ASan + UBSan, and the aarch64 cross build
# with its tests under qemu-aarch64. This is the README's test command and what CI (.ci/run) runs.
#   tests/run_all.sh
set -eu
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)
t0=$(date +%s)
step() { echo; echo "== $* ($(($(date +%s) - t0)) s)"; }

step "setup"
toolchains/setup.sh

step "host release: build and test"
cmake --preset release
cmake --build --preset release -j "$jobs"
ctest --preset release -j "$jobs"

step "host debug-asan: build and test"
cmake --preset debug-asan
cmake --build --preset debug-asan -j "$jobs"
ctest --preset debug-asan -j "$jobs"

step "aarch64 cross build: build and test under qemu"
cmake --preset aarch64
cmake --build --preset aarch64 -j "$jobs"
ctest --preset aarch64 -j "$jobs"

if ctest --preset hil -N 2>/dev/null | grep -q "Total Tests: [1-9]"; then
  step "hardware-in-the-loop missions in emulated guests"
  ctest --preset hil
fi

step "all tests passed"
