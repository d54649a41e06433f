#!/usr/bin/env bash
# The whole test suite from a fresh machine: install the Debian packages,
# build, check the installed package with an outside consumer, run every
# test with CTest, fuzz for a while, then build and run the container image
# (SIGMAD_IMAGE_TEST=0 leaves that out).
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
# The container image: built from git archive HEAD and from this built tree,
# then run the ways the README says (scripts/image_test.sh; root or sudo,
# its own dockerd if none runs; 6-18 min here). SIGMAD_IMAGE_TEST=0
# leaves it out (a machine without root or without Debian's mirror).
if [ "${SIGMAD_IMAGE_TEST:-1}" = 0 ]; then
  echo "test: image test left out (SIGMAD_IMAGE_TEST=0)"
else
  bash scripts/image_test.sh
fi
