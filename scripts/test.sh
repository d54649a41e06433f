#!/usr/bin/env bash
# The whole test suite from a fresh machine: install the Debian packages,
# build, check the installed package with an outside consumer, run every
# test with CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
bash scripts/check_install.sh
ctest --test-dir build --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" \
  --timeout 600
# A bounded fuzz run of frame -> parse -> dispatch (tests/fuzz/README.md).
bash scripts/fuzz.sh 60
# And of the parsers alone, which runs many more inputs per second.
SIGMAD_FUZZ_TARGET=fuzz_parse SIGMAD_FUZZ_MAX_LEN=512 bash scripts/fuzz.sh 30
