#!/usr/bin/env bash
# Runs tests under a sanitizer with clang-14 (deploy/install-deps.sh installs it):
#   deploy/sanitize.sh thread    TSan: the threaded parts (worker pools, bounded queues, the
#                                SLAM runner's capture/tracking/mapping threads, the pipeline,
#                                the publisher, the daemon and its five threads, the DDS mask
#                                reader's listener); SANITIZE_QUICK=1 (CI) less the slowest
#   deploy/sanitize.sh address   ASan + UBSan: every unit and integration test
#   deploy/sanitize.sh unit      ASan + UBSan: the unit-labelled tests and the daemon run as a
#                                process (splatmap_test_splatmapd: its command line, signals,
#                                snapshots, resume), built in deploy/fuzz.sh's tree ($FUZZ_BUILD,
#                                default build-fuzz), whose libraries are already instrumented:
#                                what CI runs (deploy/run-tests.sh)
# Builds in $SANITIZE_BUILD (default build-tsan / build-asan), then runs ctest there (not the
# slow label) with the sanitizer set to fail the test on its first report. Extra arguments go
# to ctest (e.g. -R ThreadPool). Exit status non-zero if a test fails or a sanitizer reports.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
KIND="${1:-}"
[ $# -gt 0 ] && shift
# Per kind: TARGETS to build; SELECT / EXCLUDE the ctest selection (HeapRelease measures glibc's
# RSS, which the sanitizers' allocators replace; NOT_BUILT: executables a tree leaves out) and
# QUICK what SANITIZE_QUICK=1 also leaves out; SELECT2 / EXCLUDE2 / QUICK2 a second selection,
# run in its own ctest call (none when SELECT2 is empty).
SELECT2=()
EXCLUDE2='NOT_BUILT'
QUICK2=''
case "$KIND" in
  thread)
    BUILD="${SANITIZE_BUILD:-$ROOT/build-tsan}"
    SAN="thread"
    TARGETS=(splatmap_test_runner splatmap_test_pipeline splatmap_test_daemon splatmap_test_splatmapd
      splatmap_test_daemon_bus splatmap_test_dds_bus splatmap_interop_types splatmapd splatmap)
    SELECT=(-LE slow)
    EXCLUDE='NOT_BUILT|HeapRelease'
    # SANITIZE_QUICK=1 (CI): leaves out the 21 tests that take 20 s or more each under TSan on
    # this 2-core machine (whole SLAM runs, the daemon's end-to-end bus and snapshot runs, the
    # Python peers: 706 of the 986 s of test time); the 88 kept still run every thread of the
    # runner, the pools and queues, the publisher, the daemon (LCM and DDS) and its signals.
    QUICK='|^Pipeline\.(FastMotion|UnrelatedFrames|KeyframePosesAre|OraclePoses|FinalRefinementRuns'
    QUICK+='|ShortSynthetic|ResumesFromASaved)|^RunCli\.SyntheticWrites|^SlamRunner\.IdleMapping'
    QUICK+='|^DaemonSignals\.(ResumeContinues|WatchdogIsFed|KilledMidRun|SighupReloads)'
    QUICK+='|^DaemonCli\.(RequiredBusThatCannot|RunsWithNeitherBus)'
    QUICK+='|^DaemonBus\.(SeparateDdsSubscriber|RecordedLcmLog|LcmCarriesEvery)'
    QUICK+='|^interop_(mask_bus|daemon|hostile_peers)$'
    ;;
  address)
    BUILD="${SANITIZE_BUILD:-$ROOT/build-asan}"
    SAN="address;undefined"
    TARGETS=(all)
    SELECT=(-LE slow)
    EXCLUDE='NOT_BUILT|HeapRelease'
    QUICK=''
    ;;
  unit)
    BUILD="${SANITIZE_BUILD:-${FUZZ_BUILD:-$ROOT/build-fuzz}}"
    SAN="address;undefined"
    TARGETS=(test_core test_eval test_map test_raster test_raster_reference test_drivers
      test_synthetic splatmap_test_camera splatmap_test_config splatmap_test_tracking
      splatmap_test_mapping splatmap_test_compaction splatmap_test_masking splatmap_test_daemon
      splatmapd splatmap_test_splatmapd)
    SELECT=(-L unit)
    EXCLUDE='NOT_BUILT|HeapRelease|^deploy_'  # deploy_*: install checks (shell, nothing instrumented)
    # SANITIZE_QUICK=1 (CI): also leaves out the 19 tests that take 20 s or more each under ASan
    # on this 2-core machine (reference-renderer comparisons of whole rooms, fine-tracker
    # convergence, whole mapping runs: 20-295 s each, together three times the test time of the
    # other 321); the code they run is also run by the remaining tests, with smaller inputs.
    QUICK='|RasterForward\.MatchesReferenceOnRoomScene|SyntheticMovingObject\.MaskMarks'
    QUICK+='|RasterGradients\.(RandomScenesDefaultConfigTwoThreads|RandomScenesSmallAlphaMin|EarlyTermination)$'
    QUICK+='|FineTracker\.(RecoversPerturbedPose|ImprovesPoseOnNovelView|ExcludesFloaters|PixelStride|IterationCounts|Deterministic)'
    QUICK+='|MaskingStages\.(MaskedPersonStaysOut|TheMappingLossTakesMMap)'
    QUICK+='|SeedFidelity\.OptimisedMapKeepsItsDepth|MapEdit\.AdamStateOfUntouched'
    QUICK+='|Compaction\.(AFittedMapRenders|EveryMethodReachesItsTarget)|MapperBudget\.TheCapHolds'
    # The daemon as a process, in a second ctest call; quick (CI) leaves out the 4 that take more
    # than 35 s each under ASan here (218 of the 360 s): resume, the watchdog, the two bus checks.
    SELECT2=(-L integration -R '^Daemon(Cli|Signals)\.')
    QUICK2='|^DaemonSignals\.(ResumeContinues|WatchdogIsFed)|^DaemonCli\.(RequiredBusThatCannot|RunsWithNeitherBus)'
    ;;
  *)
    echo "usage: deploy/sanitize.sh thread|address|unit [CTEST ARGS...]" >&2
    exit 2
    ;;
esac
command -v clang++-14 >/dev/null || { echo "sanitize.sh: clang++-14 missing (deploy/install-deps.sh)"; exit 1; }
PYTHON="${SPLATMAP_PYTHON:-$ROOT/.venv/bin/python3}"
if [ "$KIND" = unit ]; then
  # The fuzz tree (SPLATMAP_FUZZ adds ASan + UBSan to everything) with its tests switched on.
  CC=clang-14 CXX=clang++-14 cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSPLATMAP_FUZZ=ON -DSPLATMAP_BUILD_TESTS=ON -DSPLATMAP_DEBUG_INFO=lines "-DSPLATMAP_PYTHON=$PYTHON" >/dev/null
elif [ ! -f "$BUILD/build.ninja" ]; then
  CC=clang-14 CXX=clang++-14 cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSPLATMAP_BUILD_TESTS=ON -DSPLATMAP_DEBUG_INFO=lines "-DSPLATMAP_SANITIZE=$SAN" "-DSPLATMAP_PYTHON=$PYTHON" >/dev/null
fi
# Reports fail the test (exit code 66 from the sanitizer runtime, in children too). Set before
# the build: gtest discovery runs the test executables.
export TSAN_OPTIONS="halt_on_error=1 exitcode=66 second_deadlock_stack=1 suppressions=$ROOT/tests/support/tsan.supp ${TSAN_OPTIONS:-}"
export ASAN_OPTIONS="detect_leaks=0 exitcode=66 ${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1 print_stacktrace=1 exitcode=66 ${UBSAN_OPTIONS:-}"
ninja -C "$BUILD" "${TARGETS[@]}"
if [ "${SANITIZE_QUICK:-0}" = 1 ]; then
  EXCLUDE+="$QUICK"
  EXCLUDE2+="$QUICK2"
fi
ctest --test-dir "$BUILD" "${SELECT[@]}" -E "$EXCLUDE" -j2 --output-on-failure "$@"
if [ ${#SELECT2[@]} -gt 0 ]; then
  ctest --test-dir "$BUILD" "${SELECT2[@]}" -E "$EXCLUDE2" -j2 --output-on-failure "$@"
fi
