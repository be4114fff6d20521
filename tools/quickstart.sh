#!/usr/bin/env bash
# The main job on a fresh machine: install, build, run the pv scenario
# (Table 2 "PV") and write its summary, time series, link log and plot to
# out/. When QEMU and the ARM toolchain are there (install-dependencies.sh
# installs both), the controller is the firmware itself, on an emulated
# Cortex-M7 in lockstep with the plant (--target qemu); otherwise, or with
# `tools/quickstart.sh --target host`, it is the same core on the host; a
# QEMU run's link log is then replayed through the host's float core
# (hmcl-replay --check), which shows the firmware's commands bit for bit.
# HMCL_HOST_BUILD_DIR builds the host tools elsewhere than build/host.
set -euo pipefail
cd "$(dirname "$0")/.."
target=""
if [ "${1:-}" = "--target" ] && [ -n "${2:-}" ]; then target=$2; fi
tools/install-dependencies.sh
host_build=${HMCL_HOST_BUILD_DIR:-build/host}
if [ "$host_build" = build/host ]; then
  cmake --preset host >/dev/null
else
  cmake -S . -B "$host_build" -DCMAKE_BUILD_TYPE=Release -DHMCL_BUILD_TESTS=ON -DHMCL_BUILD_BENCHMARKS=ON >/dev/null
fi
cmake --build "$host_build" -j2 --target hmcl-sim hmcl-replay
if [ -z "$target" ]; then
  target=host
  if command -v qemu-system-arm >/dev/null && command -v arm-none-eabi-g++ >/dev/null; then target=qemu; fi
fi
if [ "$target" = qemu ]; then
  cmake --preset qemu >/dev/null
  cmake --build --preset qemu --target hmcl_firmware_qemu
  echo "running pv with the firmware in QEMU (mps2-an500, Cortex-M7) in lockstep with the plant (a few seconds)"
fi
mkdir -p out
"$host_build"/sim_host/hmcl-sim --scenario pv --duration 20 --target "$target" \
  --summary out/pv-summary.json --csv out/pv.csv --log out/pv.log --plot out/pv.png
echo "summary: out/pv-summary.json   time series: out/pv.csv   link log: out/pv.log   plot: out/pv.png"
if [ "$target" = qemu ]; then
  # The firmware's every valve command, replayed through the host's float core.
  "$host_build"/sim_host/hmcl-replay out/pv.log --check
  echo "(the same run on the host's core: tools/quickstart.sh --target host)"
fi
