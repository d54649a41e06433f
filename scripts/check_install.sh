#!/usr/bin/env bash
# Installs the built tree into build/install and builds and runs the example
# consumer against it, as another project would (find_package(sigmad)); then
# runs the installed sigmactl outside the checkout on the installed data.
set -euo pipefail
cd "$(dirname "$0")/.."
prefix="$PWD/build/install"
rm -rf "$prefix" build/consumer
cmake --install build --prefix "$prefix" > /dev/null
cmake -S examples/consumer -B build/consumer -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build/consumer > /dev/null
build/consumer/consumer

# The installed sigmactl, run outside the checkout, reads the installed data
# (PREFIX/share/sigmad/data, with the READMEs naming sources and licences).
for f in README.md plaza/README.md plaza/plaza2_ground_truth.txt w100.graph; do
  [ -f "$prefix/share/sigmad/data/$f" ] ||
    { echo "check_install: $prefix/share/sigmad/data/$f is not installed" >&2; exit 1; }
done
outside=$(mktemp -d)
trap 'rm -rf "$outside"' EXIT
imported=$(cd "$outside" && env -u SIGMAD_ADDR "$prefix/bin/sigmactl" import plaza \
  --name plaza2 --window 1000 --json --out plaza2.json)
case $imported in
  *'"windows":4'*) echo "check_install: installed sigmactl read the installed data: $imported" ;;
  *) echo "check_install: import plaza outside the checkout printed: $imported" >&2; exit 1 ;;
esac
