#!/usr/bin/env bash
# Installs the built tree into build/install and builds and runs the example
# consumer against it, as another project would (find_package(sigmad)).
set -euo pipefail
cd "$(dirname "$0")/.."
prefix="$PWD/build/install"
rm -rf "$prefix" build/consumer
cmake --install build --prefix "$prefix" > /dev/null
cmake -S examples/consumer -B build/consumer -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build/consumer > /dev/null
build/consumer/consumer
