#!/usr/bin/env bash
# README command 1: install dependencies, build, and run the main job on the embedded default:
# the daemon, splatmapd, on the built-in synthetic scene (no camera, no files), paced like a live
# 30 Hz camera for 10 s. It publishes on Cyclone DDS (loopback only: deploy/cyclonedds/
# loopback.xml) and on LCM (into a log file), writes snapshots (map.ply, trajectory.txt,
# manifest.json) to /tmp/splatmapd-demo/snapshots, and exits after the final snapshot.
# Extra arguments go to splatmapd (e.g. --log-level debug, --resume).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${BUILD:-$ROOT/build}"

"$ROOT/deploy/install-deps.sh"
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DSPLATMAP_BUILD_TESTS=OFF
cmake --build "$BUILD" --target splatmapd splatmap
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$ROOT/deploy/cyclonedds/loopback.xml}"
"$BUILD/service/splatmapd" --config "$ROOT/deploy/config/synthetic-demo.yaml" "$@"
echo "demo: snapshots in /tmp/splatmapd-demo/snapshots (latest: $(cat /tmp/splatmapd-demo/snapshots/latest)), LCM log /tmp/splatmapd-demo.lcmlog"
