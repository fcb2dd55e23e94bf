#!/usr/bin/env bash
# Fuzzes every parser of outside data with libFuzzer (tests/fuzz/): PLY, TUM lists and
# groundtruth, camera.yaml and camera strings, both YAML config loaders, image decode (PNG/JPEG
# colour, 16-bit depth, masks), LCM messages and logs, the camera pixel conversions and the
# daemon's DDS mask messages. Builds with clang (ASan + UBSan + fuzzer instrumentation) in
# $FUZZ_BUILD (default build-fuzz), writes seed corpora, then runs each harness SECONDS
# (default 30) on its corpus, which grows in place between runs.
#   deploy/fuzz.sh [SECONDS] [HARNESS...]
# Exit status non-zero if any harness finds a crash, a leak or a sanitizer report; the input is
# left as $FUZZ_BUILD/findings/<harness>/crash-* (add it to tests/fuzz/regressions/<harness>/,
# which every run replays first).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${FUZZ_BUILD:-$ROOT/build-fuzz}"
SECONDS_EACH="${1:-30}"
[ $# -gt 0 ] && shift
ALL=(ply tum_text config pixels image lcm mask_image)
if [ $# -gt 0 ]; then HARNESSES=("$@"); else HARNESSES=("${ALL[@]}"); fi

command -v clang++-14 >/dev/null || { echo "fuzz.sh: clang++-14 missing (deploy/install-deps.sh)"; exit 1; }
if [ ! -f "$BUILD/build.ninja" ]; then
  CC=clang-14 CXX=clang++-14 cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSPLATMAP_BUILD_TESTS=OFF -DSPLATMAP_FUZZ=ON -DSPLATMAP_DEBUG_INFO=lines >/dev/null
fi
# One build at a time in a tree: two fuzz.sh runs started together (one harness each, on two
# cores) would otherwise run two ninjas in the same directory.
flock "$BUILD/.build.lock" ninja -C "$BUILD" fuzz_seeds "${HARNESSES[@]/#/fuzz_}" >/dev/null

CORPUS="$BUILD/corpus"
"$BUILD/tests/fuzz/fuzz_seeds" "$CORPUS"
# Text seeds from the repository and the shared data (when present).
mkdir -p "$CORPUS/config" "$CORPUS/tum_text"
cp "$ROOT"/deploy/config/*.yaml "$CORPUS/config/"
DATA="$ROOT/../shared/data"
if [ -d "$DATA" ]; then
  for d in "$DATA"/*/; do
    n=$(basename "$d")
    for f in rgb.txt depth.txt groundtruth.txt associations.txt camera.yaml; do
      [ -f "$d/$f" ] && head -c 2048 "$d/$f" > "$CORPUS/tum_text/$n-$f"
    done
  done
fi

failed=0
for h in "${HARNESSES[@]}"; do
  findings="$BUILD/findings/$h"
  mkdir -p "$findings" "$CORPUS/$h"
  bin="$BUILD/tests/fuzz/fuzz_$h"
  regressions="$ROOT/tests/fuzz/regressions/$h"
  if [ -d "$regressions" ] && [ -n "$(ls -A "$regressions")" ]; then
    if ! "$bin" "$regressions"/* >"$findings/regressions.log" 2>&1; then
      echo "fuzz $h: a regression input fails again ($findings/regressions.log)"
      failed=1
      continue
    fi
  fi
  start=$(date +%s)
  if "$bin" -max_total_time="$SECONDS_EACH" -max_len=65536 -rss_limit_mb=2048 -timeout=10 \
      -artifact_prefix="$findings/" -print_final_stats=1 "$CORPUS/$h" >"$findings/fuzz.log" 2>&1; then
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$findings/fuzz.log" | grep -o '[0-9]*$' || echo '?')
    echo "fuzz $h: ok, $runs runs in $(( $(date +%s) - start )) s, corpus $(ls "$CORPUS/$h" | wc -l) inputs"
  else
    echo "fuzz $h: FINDING (see $findings/fuzz.log and $findings/crash-*)"
    tail -30 "$findings/fuzz.log"
    failed=1
  fi
done
exit $failed
