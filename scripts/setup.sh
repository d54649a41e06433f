#!/usr/bin/env bash
# Installs the Debian bookworm packages sigmad builds and tests with.
# Idempotent: packages already present are not reinstalled. Works as root or
# through sudo. Nothing is downloaded outside Debian's package registry.
set -euo pipefail

# --build-only: what building sigmad and sigmactl needs and no more (the
# container's build stage: no test, benchmark or fuzzing toolchain).
packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libsuitesparse-dev
  libboost-dev nlohmann-json3-dev libspdlog-dev libcli11-dev
  libssl-dev
)
case "${1:-}" in
  --build-only) ;;
  "") packages+=(googletest libgtest-dev libgmock-dev libbenchmark-dev
                 clang libclang-rt-14-dev python3-yaml libopenmpi-dev
                 openmpi-bin openssl) ;;
  *) echo "usage: setup.sh [--build-only]" >&2; exit 2 ;;
esac

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  sudo=()
elif command -v sudo >/dev/null 2>&1; then
  sudo=(sudo)
else
  echo "setup: need root or sudo to install: ${missing[*]}" >&2
  exit 1
fi

echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
