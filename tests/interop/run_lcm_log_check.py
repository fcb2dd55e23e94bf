#!/usr/bin/env python3
"""Self-contained check of lcm_log_client.py (CTest interop_lcm_log_client; no daemon): writes an
LCM event log with PyPI lcm (lcm-gen Python types; the same log format as the daemon's LCM
1.3.1 file:// provider): 30 poses, 2 status messages and two map versions (the second complete,
chunks interleaved with a stale partial version), then runs the client on it and compares its
outputs with what was written; a log with no map must make it exit 1."""

import argparse
import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

from interop_common import add_types_path, snapshot_summary
from publish_fixture import make_map

HERE = Path(__file__).resolve().parent


def chunks(arrays: dict, version: int, sh_degree: int, per_chunk: int, utime: int):
    from splatmap_lcm import map_chunk_t

    n = len(arrays["opacity_logits"])
    starts = list(range(0, n, per_chunk)) or [0]
    for index, first in enumerate(starts):
        m = map_chunk_t()
        m.utime, m.version, m.chunk_index, m.chunk_count = utime, version, index, len(starts)
        m.total_gaussians, m.first_gaussian, m.sh_degree = n, first, sh_degree
        m.count = min(per_chunk, n - first)
        for name, a in arrays.items():
            values = a[first:first + per_chunk].reshape(-1).tolist()
            setattr(m, name, values)
            setattr(m, "n_" + name, len(values))
        yield m


def write_log(path: Path, with_map: bool) -> tuple[list, dict]:
    import lcm
    from splatmap_lcm import pose_t, status_t

    log = lcm.EventLog(str(path), "w", overwrite=True)
    rows = []
    for i in range(30):
        p = pose_t()
        p.utime, p.pos, p.orientation = 1_000_000 + i * 33_333, [0.1 * i, -0.2, 1.5], [1.0, 0.0, 0.0, 0.0]
        p.vel, p.rotation_rate, p.accel = [0.0] * 3, [0.0] * 3, [0.0] * 3
        log.write_event(p.utime, "SPLATMAP_POSE", p.encode())
        rows.append([str(p.utime), *map(repr, p.pos), *map(repr, p.orientation)])
    for k in range(2):
        s = status_t()
        s.frame_index, s.source, s.source_state = 10 * k, "synthetic", "streaming"
        log.write_event(2_000_000 + k, "SPLATMAP_STATUS", s.encode())
    expected = {}
    if with_map:
        v1 = list(chunks(make_map(700, 2, seed=1), 1, 2, 256, 1_500_000))
        arrays = make_map(400, 2, seed=2)
        v2 = list(chunks(arrays, 2, 2, 256, 1_900_000))
        for m in [v1[0], v2[0], v1[1], v2[1]]:  # version 1 never completes
            log.write_event(m.utime, "SPLATMAP_MAP", m.encode())
        expected = snapshot_summary(2, v2[0], arrays, utime=1_900_000)
    log.close()
    return rows, expected


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--types", required=True)
    parser.add_argument("--work-dir", required=True)
    args = parser.parse_args()
    add_types_path(args.types)
    work = Path(args.work_dir)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    errors = []

    rows, expected = write_log(work / "daemon.lcmlog", with_map=True)
    client = [sys.executable, str(HERE / "lcm_log_client.py"), "--types", args.types]
    run = subprocess.run(client + ["--log", str(work / "daemon.lcmlog"), "--out", str(work / "out"),
                                   "--poses", "30"], capture_output=True, text=True)
    print(run.stdout, end="")
    if run.returncode != 0:
        errors.append(f"client exit {run.returncode}: {run.stderr}")
    else:
        with (work / "out" / "poses.csv").open(newline="") as f:
            if list(csv.reader(f))[1:] != rows:
                errors.append("poses.csv differs from the poses written")
        if json.loads((work / "out" / "snapshot.json").read_text()) != expected:
            errors.append("snapshot.json differs from map version 2 as written")
        status = json.loads((work / "out" / "status.json").read_text())
        if status["count"] != 2 or status["last"]["frame_index"] != 10:
            errors.append(f"status.json: {status}")

    write_log(work / "nomap.lcmlog", with_map=False)
    run = subprocess.run(client + ["--log", str(work / "nomap.lcmlog"), "--out", str(work / "nomap")],
                         capture_output=True, text=True)
    if run.returncode != 1 or "no complete map" not in run.stdout:
        errors.append(f"log without a map: exit {run.returncode}, {run.stdout!r}")
    for e in errors:
        print("FAIL:", e)
    print("lcm log client check:", "FAILED" if errors else "ok")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
