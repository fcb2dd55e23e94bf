#!/usr/bin/env python3
"""Self-contained check of the interop clients (CTest interop_dds_client_fixture; no daemon):
  1. dds_client.py with nothing published times out with exit 1;
  2. publish_fixture.py latches a snapshot (version 2, after a version 1 with more chunks) and
     streams poses; cdds11_peer.py (Cyclone 11, when .venv-cdds11 exists) subscribes and gets
     poses, and the fixture, which like the daemon announces no type information, survives it;
  3. dds_client.py, joining after the snapshot was written, exits 0, and its snapshot.json and
     poses match what the fixture published, field for field.
Uses a domain id derived from the process id, so parallel runs do not see each other."""

import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from interop_common import LOOPBACK_XML, floats_per_gaussian, hold_test_domain

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]


def read_rows(path: Path) -> list[list[str]]:
    with path.open(newline="") as f:
        return list(csv.reader(f))[1:]


def is_subsequence(rows: list, of: list) -> bool:
    it = iter(of)
    return all(any(r == o for o in it) for r in rows)


def start(cmd: list[str], **kw) -> subprocess.Popen:
    print("+", " ".join(cmd), flush=True)
    return subprocess.Popen(cmd, text=True, **kw)


def check(args, work: Path, domain: int) -> list[str]:
    py = sys.executable
    common = ["--types", args.types, "--domain", str(domain)]
    errors = []

    silent = subprocess.run([py, str(HERE / "dds_client.py"), *common, "--out", str(work / "none"),
                             "--snapshot-topic", "splatmap/none", "--pose-topic", "rt/none",
                             "--timeout", "1.5"], capture_output=True, text=True)
    if silent.returncode != 1 or "timed out" not in silent.stdout:
        errors.append(f"client with no publisher: exit {silent.returncode}, {silent.stdout!r}")

    fixture = start([py, str(HERE / "publish_fixture.py"), *common, "--expect",
                     str(work / "expect"), "--seconds", "60"], stdout=subprocess.PIPE)
    try:
        line = fixture.stdout.readline()  # blocks until the snapshot is latched (or it died)
        if "ready" not in line:
            return errors + [f"fixture did not start: {line!r}, exit {fixture.wait()}"]
        peer = None
        if Path(args.cdds11_python).exists():
            peer = start([args.cdds11_python, str(HERE / "cdds11_peer.py"), "--domain", str(domain),
                          "--seconds", "3", "--min-poses", "10"])
        elif os.environ.get("CI") == "true":
            errors.append(f"CI=true and {args.cdds11_python} is missing: the Cyclone 11 peer "
                          "cannot run (deploy/install-deps.sh creates .venv-cdds11)")
        else:
            print(f"note: {args.cdds11_python} missing, Cyclone 11 peer not run "
                  "(deploy/install-deps.sh creates .venv-cdds11)")
        client = subprocess.run([py, str(HERE / "dds_client.py"), *common, "--out",
                                 str(work / "client"), "--poses", "20", "--timeout", "30",
                                 "--arrays"], capture_output=True, text=True)
        print(client.stdout, end="")
        if client.returncode != 0:
            errors.append(f"dds_client exit {client.returncode}: {client.stderr}")
        if peer is not None and peer.wait(timeout=30) != 0:
            errors.append(f"cdds11_peer exit {peer.returncode}")
        if fixture.poll() is not None:
            errors.append(f"fixture died while the peer and the client ran (exit {fixture.returncode})")
    finally:
        fixture.terminate()
        fixture.wait(timeout=30)
    if errors:
        return errors

    got = json.loads((work / "client" / "snapshot.json").read_text())
    want = json.loads((work / "expect" / "snapshot.json").read_text())
    if got != want:
        errors.append(f"snapshot differs:\n got  {got}\n want {want}")
    import numpy as np

    n, rest = want["total_gaussians"], floats_per_gaussian("sh_rest", want["sh_degree"])
    for name, shape in {"means": (n, 3), "quats": (n, 4), "opacity_logits": (n,),
                        "sh_rest": (n, rest)}.items():
        a = np.load(work / "client" / "snapshot" / f"{name}.npy")
        if a.shape != shape:
            errors.append(f"snapshot/{name}.npy shape {a.shape}, expected {shape}")
    poses, published = read_rows(work / "client" / "poses.csv"), read_rows(work / "expect" / "poses.csv")
    if len(poses) < 20 or not is_subsequence(poses, published):
        errors.append(f"{len(poses)} poses received; not all equal, in order, to published ones")
    return errors


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--types", required=True)
    parser.add_argument("--work-dir", required=True)
    parser.add_argument("--cdds11-python", default=str(REPO / ".venv-cdds11" / "bin" / "python3"))
    args = parser.parse_args()
    os.environ.setdefault("CYCLONEDDS_URI", LOOPBACK_XML.as_uri())
    work = Path(args.work_dir)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    domain = hold_test_domain()
    errors = check(args, work, domain)
    for e in errors:
        print("FAIL:", e)
    print("interop fixture check:", "FAILED" if errors else f"ok (domain {domain})")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
