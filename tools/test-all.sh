#!/usr/bin/env bash
# Builds everything (the firmware for QEMU, the host tools and tests, the
# STM32 firmware) and runs every test: the host suites (with the firmware-in-
# the-loop tests, which run the QEMU images in lockstep), the unit tests on
# the emulated target, and the STM32 image checks. It is what CI runs.
# HMCL_HOST_BUILD_DIR builds the host side elsewhere than build/host.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-dependencies.sh
started=$(date +%s)

# The QEMU images first: the host's lockstep tests run them.
cmake --preset qemu >/dev/null
cmake --build --preset qemu

host_build=${HMCL_HOST_BUILD_DIR:-build/host}
if [ "$host_build" = build/host ]; then
  cmake --preset host >/dev/null
  cmake --build --preset host
  ctest --preset host --no-tests=error
else
  cmake -S . -B "$host_build" -DCMAKE_BUILD_TYPE=Release -DHMCL_BUILD_TESTS=ON -DHMCL_BUILD_BENCHMARKS=ON >/dev/null
  cmake --build "$host_build" -j2
  ctest --test-dir "$host_build" -j2 --timeout 600 --output-on-failure --no-tests=error
fi

ctest --preset qemu --no-tests=error

cmake --preset firmware >/dev/null
cmake --build --preset firmware
ctest --test-dir build/firmware --output-on-failure --no-tests=error
# The fuzz targets under ASan/UBSan, a bounded run from the seed corpus.
tools/run-fuzzers.sh

echo "test-all: everything passed in $(( $(date +%s) - started )) s"
