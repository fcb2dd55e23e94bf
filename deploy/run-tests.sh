#!/usr/bin/env bash
# README command 2: install dependencies, build everything with warnings as errors, run every test
# (labels unit, integration, bus, slow), then every fuzz harness for FUZZ_SECONDS (15) each on
# its corpus (deploy/fuzz.sh, clang build in $BUILD-fuzz; FUZZ_SECONDS=0 skips it), then the
# unit tests and the daemon's process tests under ASan + UBSan in that tree, less the slowest
# there (deploy/sanitize.sh unit, SANITIZE_QUICK=1; SANITIZE_UNIT=0 skips it), then the threaded
# tests under TSan in $BUILD-tsan, less the slowest there (deploy/sanitize.sh thread,
# SANITIZE_QUICK=1; SANITIZE_THREAD=0 skips it). Exit status is non-zero on any failure.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${BUILD:-$ROOT/build}"

"$ROOT/deploy/install-deps.sh"
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DSPLATMAP_WERROR=ON -DSPLATMAP_BUILD_TESTS=ON -DSPLATMAP_DEBUG_INFO=lines \
  -DSPLATMAP_PYTHON="$ROOT/.venv/bin/python3"
cmake --build "$BUILD"
ctest --test-dir "$BUILD" --output-on-failure -j "$(nproc)" "$@"
if [ "${FUZZ_SECONDS:-15}" != "0" ]; then
  FUZZ_BUILD="$BUILD-fuzz" "$ROOT/deploy/fuzz.sh" "${FUZZ_SECONDS:-15}"
fi
if [ "${SANITIZE_UNIT:-1}" != "0" ]; then
  FUZZ_BUILD="$BUILD-fuzz" SANITIZE_QUICK=1 "$ROOT/deploy/sanitize.sh" unit
fi
if [ "${SANITIZE_THREAD:-1}" != "0" ]; then
  SANITIZE_BUILD="$BUILD-tsan" SANITIZE_QUICK=1 "$ROOT/deploy/sanitize.sh" thread
fi
