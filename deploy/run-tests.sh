#!/usr/bin/env bash
# README command 2: install dependencies, build everything with warnings as errors, run every test
# (labels unit, integration, bus, slow). Exit status is non-zero on any failure.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${BUILD:-$ROOT/build}"

"$ROOT/deploy/install-deps.sh"
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DSPLATMAP_WERROR=ON -DSPLATMAP_BUILD_TESTS=ON \
  -DSPLATMAP_PYTHON="$ROOT/.venv/bin/python3"
cmake --build "$BUILD"
ctest --test-dir "$BUILD" --output-on-failure -j "$(nproc)" "$@"
