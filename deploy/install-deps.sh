#!/usr/bin/env bash
# Installs every package splatmap builds, tests and runs with (Debian 12). Idempotent: a second run
# only checks. Also creates .venv (Python tools used by interop tests: plyfile, numpy).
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
PY_PACKAGES=(plyfile==1.0.3 numpy)
if ! "$VENV/bin/python3" -c "import plyfile, numpy" 2>/dev/null; then
  echo "install-deps: creating $VENV with ${PY_PACKAGES[*]}"
  /usr/bin/python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q --disable-pip-version-check "${PY_PACKAGES[@]}"
else
  echo "install-deps: $VENV ready"
fi
