#!/usr/bin/env python3
"""`cmake --install` into a fresh DESTDIR puts every expected file in place, consistently:
the unit's ExecStart and EnvironmentFile name installed files, the env file's CYCLONEDDS_URI
names the installed cyclonedds.xml (a copy of loopback.xml), and the installed unit, with its
ExecStart redirected into the DESTDIR, passes systemd-analyze verify (when it exists).
Standard library only. Exit 0 pass, 1 fail."""

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def staged(root: Path, path: str) -> Path:
    return root / path.lstrip("/")


def unit_value(unit_text: str, key: str) -> str:
    for line in unit_text.splitlines():
        if line.startswith(key + "="):
            return line[len(key) + 1:]
    raise KeyError(key)


def check(args: argparse.Namespace) -> list[str]:
    root = Path(args.work_dir)
    shutil.rmtree(root, ignore_errors=True)
    root.mkdir(parents=True)
    env = dict(os.environ, DESTDIR=str(root))
    proc = subprocess.run([args.cmake, "--install", args.build_dir], env=env,
                          capture_output=True, text=True)
    if proc.returncode != 0:
        return [f"cmake --install failed ({proc.returncode}):\n{proc.stdout}{proc.stderr}"]

    errors = [f"missing: {p}" for p in args.expect if not staged(root, p).is_file()]
    splatmapd = f"{args.bindir}/splatmapd"
    if not os.access(staged(root, splatmapd), os.X_OK):
        errors.append(f"not executable: {splatmapd}")
    if errors:
        return errors

    unit_text = staged(root, args.unit).read_text()
    exec_start = unit_value(unit_text, "ExecStart")
    want = f"{splatmapd} --config {args.config_dir}/splatmapd.yaml"
    if exec_start != want:
        errors.append(f"ExecStart is '{exec_start}', expected '{want}'")
    env_file = unit_value(unit_text, "EnvironmentFile")
    if env_file != f"-{args.config_dir}/splatmapd.env":
        errors.append(f"EnvironmentFile is '{env_file}'")
    env_text = staged(root, f"{args.config_dir}/splatmapd.env").read_text()
    want_uri = f"CYCLONEDDS_URI=file://{args.config_dir}/cyclonedds.xml"
    if want_uri not in env_text.splitlines():
        errors.append(f"splatmapd.env lacks '{want_uri}'")
    xml = staged(root, f"{args.config_dir}/cyclonedds.xml").read_bytes()
    if xml != Path(args.loopback).read_bytes():
        errors.append("installed cyclonedds.xml differs from deploy/cyclonedds/loopback.xml")

    # The installed unit with ExecStart inside the DESTDIR: verify it like the build-tree one.
    redirected = root.parent / "verify" / "splatmapd.service"
    redirected.parent.mkdir(exist_ok=True)
    redirected.write_text(unit_text.replace(f"ExecStart={splatmapd}",
                                            f"ExecStart={staged(root, splatmapd)}"))
    verify = subprocess.run(["sh", str(HERE / "verify_unit.sh"), str(redirected)],
                            capture_output=True, text=True)
    print(verify.stdout, end="")
    if verify.returncode not in (0, 77):  # 77: skipped (verify_unit.sh fails instead in CI)
        errors.append("installed unit fails systemd-analyze verify")
    return errors


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cmake", required=True)
    parser.add_argument("--build-dir", required=True)
    parser.add_argument("--work-dir", required=True, help="DESTDIR (emptied first)")
    parser.add_argument("--bindir", required=True, help="installed bin dir (absolute)")
    parser.add_argument("--config-dir", required=True, help="installed config dir (absolute)")
    parser.add_argument("--loopback", required=True, help="deploy/cyclonedds/loopback.xml")
    parser.add_argument("--unit", required=True, help="installed unit path (absolute)")
    parser.add_argument("--expect", nargs="+", required=True, help="absolute installed paths")
    args = parser.parse_args()
    errors = check(args)
    for e in errors:
        print("FAIL:", e)
    if not errors:
        print(f"install ok: {len(args.expect)} files in place under {args.work_dir}")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
