#!/usr/bin/env bash
# README command 1: install dependencies, build, and run the main job on the embedded default
# (the built-in synthetic scene: no camera, no files): the SLAM pipeline, `splatmap run`.
# Outputs go to ${OUT:-out/demo}: trajectory.txt, map.ply, summary.json, frames.csv.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${BUILD:-$ROOT/build}"
OUT="${OUT:-$ROOT/out/demo}"

"$ROOT/deploy/install-deps.sh"
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DSPLATMAP_BUILD_TESTS=OFF
cmake --build "$BUILD" --target splatmap
"$BUILD/service/splatmap" run --source synthetic --out "$OUT" "$@"
