#!/usr/bin/env bash
# Installs what the project needs on Debian 12, as root (or with sudo).
# Packages already present are left alone.
set -euo pipefail
packages=(
  build-essential cmake git python3 python3-matplotlib
  libeigen3-dev libsundials-dev nlohmann-json3-dev libgtest-dev libbenchmark-dev
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib binutils-arm-none-eabi
  qemu-system-arm openocd gdb-multiarch
  clang libclang-rt-14-dev  # the fuzz targets only (tools/run-fuzzers.sh): libFuzzer, ASan, UBSan
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install-dependencies: everything is installed"
  exit 0
fi
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
echo "install-dependencies: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
