#!/usr/bin/env bash
# Cross-builds splatmap for Debian 12 arm64 and runs its tests under qemu-user.
#   deploy/cross-aarch64.sh [CTEST ARGS...]     (as root, or with sudo available)
# How: Debian's cross compiler (crossbuild-essential-arm64) against an arm64 sysroot that
# mmdebstrap extracts from Debian's arm64 packages (--variant=extract: no maintainer scripts run,
# so no emulation and no change to the host's package set, unlike multiarch, where every
# arm64 -dev package would be co-installed with the host's and has to match its version).
# The arm64 executables run through qemu-user: the ctest emulator, and binfmt_misc
# (qemu-user-binfmt) for executables tests start themselves (splatmapd, splatmap), with
# the sysroot as qemu's library prefix (QEMU_LD_PREFIX, and /etc/qemu-binfmt/aarch64 for
# executables started by hand). Then `cpack -G DEB` makes the arm64 package.
# Env: SPLATMAP_SYSROOT (default /var/cache/splatmap/sysroot-arm64), CROSS_BUILD (default
# build-aarch64).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SYSROOT="${SPLATMAP_SYSROOT:-/var/cache/splatmap/sysroot-arm64}"
BUILD="${CROSS_BUILD:-$ROOT/build-aarch64}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
start=$(date +%s)

HOST_PACKAGES=(crossbuild-essential-arm64 qemu-user qemu-user-binfmt mmdebstrap binfmt-support
  cmake ninja-build pkg-config cyclonedds-tools liblcm-bin)
missing=()
for p in "${HOST_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "cross-aarch64: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The arm64 packages splatmap builds against (deploy/install-deps.sh, the library part).
ARM64_PACKAGES=libc6-dev,libstdc++-12-dev,libeigen3-dev,libopencv-dev,libnanoflann-dev
ARM64_PACKAGES+=,cyclonedds-dev,liblcm-dev,libglib2.0-dev,libspdlog-dev,libfmt-dev
ARM64_PACKAGES+=,libyaml-cpp-dev,libcli11-dev,nlohmann-json3-dev,libsystemd-dev,libv4l-dev
ARM64_PACKAGES+=,linux-libc-dev,libcamera-dev,libopenni2-dev,libgtest-dev,libgmock-dev
ARM64_PACKAGES+=,libbenchmark-dev
if [ ! -f "$SYSROOT/.splatmap-packages" ] || [ "$(cat "$SYSROOT/.splatmap-packages")" != "$ARM64_PACKAGES" ]; then
  echo "cross-aarch64: extracting the arm64 sysroot into $SYSROOT"
  $SUDO rm -rf "$SYSROOT"
  $SUDO mkdir -p "$(dirname "$SYSROOT")"
  $SUDO mmdebstrap --quiet --variant=extract --architectures=arm64 --include="$ARM64_PACKAGES" \
    bookworm "$SYSROOT"
  # Absolute symlinks (libz.so -> /lib/...) would resolve on the host: make them relative.
  find "$SYSROOT" -type l -lname '/*' -print0 | while IFS= read -r -d '' link; do
    target="$SYSROOT$(readlink "$link")"
    $SUDO ln -sfn "$(realpath -m --relative-to="$(dirname "$link")" "$target")" "$link"
  done
  echo "$ARM64_PACKAGES" | $SUDO tee "$SYSROOT/.splatmap-packages" >/dev/null
fi
# What the maintainer scripts extract mode skips would have done: libblas3 and liblapack3 install
# their libraries through update-alternatives (OpenCV links them).
for lib in blas lapack; do
  if [ -e "$SYSROOT/usr/lib/aarch64-linux-gnu/$lib/lib$lib.so.3" ]; then
    $SUDO ln -sfn "$lib/lib$lib.so.3" "$SYSROOT/usr/lib/aarch64-linux-gnu/lib$lib.so.3"
  fi
done

# Executables the tests start themselves run through binfmt_misc.
if [ ! -e /proc/sys/fs/binfmt_misc/register ]; then
  $SUDO mount -t binfmt_misc binfmt_misc /proc/sys/fs/binfmt_misc
fi
if [ ! -e /proc/sys/fs/binfmt_misc/qemu-aarch64 ]; then
  $SUDO update-binfmts --enable qemu-aarch64 || $SUDO update-binfmts --import qemu-aarch64
fi
# qemu-aarch64 takes /etc/qemu-binfmt/aarch64 as its library prefix when QEMU_LD_PREFIX is unset,
# so the arm64 executables also run when started by hand (build-aarch64/service/splatmap ...).
$SUDO mkdir -p /etc/qemu-binfmt
$SUDO ln -sfn "$SYSROOT" /etc/qemu-binfmt/aarch64
export QEMU_LD_PREFIX="$SYSROOT"

PYTHON="${SPLATMAP_PYTHON:-$ROOT/.venv/bin/python3}"
if [ ! -f "$BUILD/build.ninja" ]; then
  cmake -S "$ROOT" -B "$BUILD" -G Ninja \
    -DCMAKE_TOOLCHAIN_FILE="$ROOT/cmake/aarch64-linux-gnu.cmake" -DSPLATMAP_SYSROOT="$SYSROOT" \
    -DSPLATMAP_BUILD_TESTS=ON -DSPLATMAP_WERROR=ON "-DSPLATMAP_PYTHON=$PYTHON"
fi
ninja -C "$BUILD"
built=$(date +%s)
echo "cross-aarch64: built in $((built - start)) s"
(cd "$BUILD" && cpack -G DEB)
# Under qemu-user, not on arm64 hardware (measured, README "Embedded fit"):
#  - Openni2Source.MissingRecording...: OpenNI2 changes into its driver folder and loads the
#    drivers by relative name; the emulated loader does not find them there, so OpenNI2 fails to
#    initialise before the test's missing-file case is reached.
#  - ReplayCli.InterruptStops...: SIGINT comes 2 s after the start, and the emulated CLI is still
#    loading its libraries then (killed, exit 130, before its handler is installed).
#  - interop_hostile_peers: checks that poses keep coming with gaps under 1 s; the emulated
#    daemon runs at 1-2 frames/s when another test shares the CPU, so its gaps exceed 1 s with
#    or without the hostile peers (1.26 s alone; it passed when it ran with the CPU to itself).
QEMU_EXCLUDE='Openni2Source.MissingRecordingIsGoneAndNamesThePath|ReplayCli.InterruptStopsTheReplayAndKeepsTheOutputs|interop_hostile_peers'
ctest --test-dir "$BUILD" -LE slow -E "$QEMU_EXCLUDE" -j2 --output-on-failure "$@"
echo "cross-aarch64: tests in $(($(date +%s) - built)) s, $(($(date +%s) - start)) s in all"
