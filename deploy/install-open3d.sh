#!/usr/bin/env bash
# Optional: installs Open3D into .venv so tests/bench/bench_slam.py also runs the Open3D dense RGB-D
# SLAM peer (large download, ~400 MB; CI does not need it). Run deploy/install-deps.sh first.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/.venv/bin/pip" install -q --disable-pip-version-check open3d "$@"
