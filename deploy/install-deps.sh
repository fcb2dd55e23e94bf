#!/usr/bin/env bash
# Installs every package splatmap builds, tests and runs with (Debian 12). Idempotent: a second run
# only checks. Also creates the Python environments of the interop tests (tests/interop):
#   .venv         plyfile, numpy, onnx, lcm 1.5.3, and cyclonedds 0.10.2 built against Debian's libddsc
#   .venv-cdds11  the cyclonedds 11 wheel (it bundles Cyclone DDS 11: the XTypes peer)
# Usage: deploy/install-deps.sh            (as root, or with sudo available)
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build pkg-config git ca-certificates
  # core
  libeigen3-dev libopencv-dev libnanoflann-dev
  # bus
  cyclonedds-dev cyclonedds-tools liblcm-dev liblcm-bin libglib2.0-dev
  # service
  libspdlog-dev libfmt-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libsystemd-dev systemd
  # camera drivers
  libv4l-dev v4l-utils linux-libc-dev libcamera-dev libopenni2-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev python3 python3-venv python3-pip clang-format
  # fuzzing (deploy/fuzz.sh: libFuzzer, ASan, UBSan)
  clang-14 libclang-rt-14-dev
  # building the cyclonedds 0.10.2 Python package from source (C extension)
  python3-dev gcc
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all ${#PACKAGES[@]} Debian packages present"
fi

# Python interop tools in a project-local venv (Debian's system Python is externally managed).
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
PY_PACKAGES=(plyfile==1.0.3 numpy onnx==1.23.2)  # onnx: the tests build a tiny segmentation model
if ! "$VENV/bin/python3" -c "import plyfile, numpy, onnx" 2>/dev/null; then
  echo "install-deps: creating $VENV with ${PY_PACKAGES[*]}"
  /usr/bin/python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q --disable-pip-version-check "${PY_PACKAGES[@]}"
else
  echo "install-deps: $VENV ready"
fi

# has_version PYTHON DIST VERSION [MODULE]: DIST is installed at VERSION in PYTHON's environment
# and MODULE (default DIST) imports.
has_version() {
  "$1" -c "import importlib, importlib.metadata as m, sys
sys.exit(0 if m.version('$2') == '$3' and importlib.import_module('${4:-$2}') else 1)" 2>/dev/null
}

# LCM: reads the daemon's file:// logs with lcm-gen Python types (same log format as 1.3.1).
LCM_PY=1.5.3
if ! has_version "$VENV/bin/python3" lcm "$LCM_PY"; then
  echo "install-deps: installing lcm==$LCM_PY into $VENV"
  "$VENV/bin/pip" install -q --disable-pip-version-check "lcm==$LCM_PY"
else
  echo "install-deps: lcm $LCM_PY ready"
fi

# Cyclone DDS 0.10.2 for Python: PyPI has only its source; it builds against Debian's library
# through a CYCLONEDDS_HOME shim of symlinks, kept in the venv: the built package loads libddsc
# from that path. No wheel cache, so a venv elsewhere never gets a wheel naming another shim.
CDDS_PY=0.10.2
if ! has_version "$VENV/bin/python3" cyclonedds "$CDDS_PY" cyclonedds.domain; then
  echo "install-deps: building cyclonedds==$CDDS_PY into $VENV (against Debian's libddsc)"
  CDDS_HOME="$VENV/cyclonedds-home"
  mkdir -p "$CDDS_HOME"
  ln -sfn /usr/include "$CDDS_HOME/include"
  ln -sfn /usr/bin "$CDDS_HOME/bin"
  ln -sfn "/usr/lib/$(gcc -print-multiarch)" "$CDDS_HOME/lib"
  "$VENV/bin/pip" uninstall -q -y cyclonedds 2>/dev/null || true  # another version, or broken
  CYCLONEDDS_HOME="$CDDS_HOME" "$VENV/bin/pip" install -q --disable-pip-version-check \
    --no-cache-dir "cyclonedds==$CDDS_PY"
else
  echo "install-deps: cyclonedds $CDDS_PY ready"
fi

# Cyclone DDS 11 peer: the wheel bundles its own Cyclone 11 library, so it lives in its own venv.
VENV11="$ROOT/.venv-cdds11"
CDDS11_PY=11.0.1
if ! has_version "$VENV11/bin/python3" cyclonedds "$CDDS11_PY" cyclonedds.domain; then
  echo "install-deps: creating $VENV11 with cyclonedds==$CDDS11_PY"
  /usr/bin/python3 -m venv "$VENV11"
  "$VENV11/bin/pip" install -q --disable-pip-version-check "cyclonedds==$CDDS11_PY"
else
  echo "install-deps: $VENV11 ready (cyclonedds $CDDS11_PY)"
fi
