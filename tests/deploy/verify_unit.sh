#!/bin/sh
# verify_unit.sh UNIT: `systemd-analyze verify` must accept UNIT and print nothing (it
# exits 0 on unknown or unparsable settings and only warns, so any output fails the test).
# Exit 77 (skipped) when systemd-analyze is missing; 1 under CI=true (no silent skips in CI).
set -u
unit="$1"
if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "SKIP: systemd-analyze not found (deploy/install-deps.sh installs package systemd)"
  if [ "${CI:-}" = "true" ]; then echo "FAIL: CI=true and a prerequisite is missing"; exit 1; fi
  exit 77
fi
out=$(systemd-analyze verify "$unit" 2>&1)
rc=$?
if [ $rc -ne 0 ] || [ -n "$out" ]; then
  echo "systemd-analyze verify $unit: exit $rc"
  echo "$out"
  exit 1
fi
echo "systemd-analyze verify $unit: ok"
