#!/usr/bin/env python3
"""End-to-end check of the real splatmapd against the independent clients (CTest interop_daemon):
  1. cdds11_peer.py (Cyclone 11, when .venv-cdds11 exists) and dds_client.py (Python cyclonedds
     0.10.2) subscribe; then splatmapd starts (synthetic source in real time, on_source_end idle,
     LCM to a file:// log, snapshots in the work dir) and both receive poses and snapshots;
  2. once the daemon serves its last map, a second dds_client.py joins late and must get the
     latched final snapshot; the daemon must still be running after the Cyclone 11 peer left,
     and exit 0 on SIGTERM after writing its final snapshot;
  3. the late client's snapshot has the final manifest.json's map_version and arrays bit-equal
     to map.ply (read with plyfile); every pose of the first client equals the trajectory.txt
     line with its timestamp, frame id "map";
  4. lcm_log_client.py decodes the daemon's log: one pose per trajectory.txt line, each equal to
     it; the last complete map is the manifest's version with the map.ply arrays; the last status
     message (sent at shutdown) reports the manifest's map version and frame, source state idle
     or stopped, and no errors.
Waits are bounded and wait on conditions (a client's "listening" line, a daemon log line, a
process exit). Every child is killed on failure (and dies with this script, via setpriv)."""

import argparse
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from interop_common import LOOPBACK_XML, SNAPSHOT_ARRAYS, hold_test_domain

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
FIRST_CLIENT_POSES = 30
PEER_SECONDS = 10  # the peer listens this long; the daemon starts right after it listens
PEER_MIN_POSES = 10
START_TIMEOUT_S = 60  # Python imports and DDS start-up on a loaded machine
RUN_TIMEOUT_S = 120


class Failed(Exception):
    pass


class Child:
    """A child process whose merged output a thread copies to a log file and keeps for waits."""

    def __init__(self, name: str, cmd: list[str], log: Path, env: dict):
        self.name, self.lines, self.cond = name, [], threading.Condition()
        prefix = ["setpriv", "--pdeathsig", "KILL"] if shutil.which("setpriv") else []
        print(f"+ [{name}]", " ".join(cmd), flush=True)
        self.proc = subprocess.Popen(prefix + cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, env=env)
        self.thread = threading.Thread(target=self._copy, args=(log,), daemon=True)
        self.thread.start()

    def _copy(self, log: Path) -> None:
        with log.open("w") as f:
            for line in self.proc.stdout:
                f.write(line)
                f.flush()
                with self.cond:
                    self.lines.append(line.rstrip("\n"))
                    self.cond.notify_all()
        with self.cond:
            self.lines.append(None)  # end of output
            self.cond.notify_all()

    def wait_line(self, text: str, timeout: float) -> None:
        """Returns once a line contains `text`; fails at the deadline or when the output ends."""
        deadline = time.monotonic() + timeout
        with self.cond:
            while True:
                if any(line is not None and text in line for line in self.lines):
                    return
                left = deadline - time.monotonic()
                if None in self.lines or left <= 0:
                    how = f"exited ({self.proc.wait()})" if None in self.lines else f"{timeout} s"
                    raise Failed(f"{self.name}: no line with {text!r} ({how})")
                self.cond.wait(left)

    def wait(self, timeout: float) -> int:
        try:
            rc = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            raise Failed(f"{self.name} still running after {timeout} s") from None
        self.thread.join(timeout=10)
        return rc

    def expect_exit_0(self, timeout: float) -> None:
        if (rc := self.wait(timeout)) != 0:
            raise Failed(f"{self.name} exited {rc}")

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def tail(self, n: int = 25) -> str:
        with self.cond:
            lines = [line for line in self.lines if line is not None][-n:]
        return "\n".join(f"  [{self.name}] {line}" for line in lines)


def run_check(name: str, work: Path, domain: int, children: list, body) -> int:
    """Runs body(); on a failure kills `children`, prints their last lines and the reason.
    Every child is killed at the end either way. Returns the script's exit code."""
    try:
        body()
    except (Failed, OSError, KeyError, ValueError, subprocess.SubprocessError) as e:
        for child in children:
            child.kill()
            print(child.tail())
        print(f"FAIL: {e}")
        print(f"{name}: FAILED (work dir {work})")
        return 1
    finally:
        for child in children:
            child.kill()
    print(f"{name}: ok (domain {domain})")
    return 0


def write_config(work: Path, domain: int) -> Path:
    q = json.dumps  # a JSON string is a double-quoted YAML string
    text = f"""source:
  spec: "synthetic"
  pacing: {{real_time: true}}
  synthetic: {{num_frames: 90}}
on_source_end: idle
pipeline:
  processing: {{width: 160}}
bus:
  dds: {{domain_id: {domain}, required: true}}
  lcm: {{url: {q(f"file://{work / 'bus.lcmlog'}?mode=w")}, required: true}}
snapshots: {{state_dir: {q(str(work / 'state'))}, period_s: 0}}
publish: {{map_period_s: 0.2, pose_queue: 1024}}  # no pose may be dropped: the LCM log has all
logging: {{sink: "console", status_period_s: 1.0}}
"""
    path = work / "splatmapd.yaml"
    path.write_text(text)
    return path


def latest_snapshot(work: Path) -> Path:
    snapshots = work / "state" / "snapshots"
    latest = snapshots / (snapshots / "latest").read_text().strip()
    print(f"snapshot {latest}")
    return latest


def run_processes(args, work: Path, domain: int, children: list) -> int:
    """Runs daemon and clients (steps 1 and 2); returns the map version served when idle."""
    env = dict(os.environ)
    env.setdefault("CYCLONEDDS_URI", LOOPBACK_XML.as_uri())
    py, client = sys.executable, str(HERE / "dds_client.py")
    common = ["--types", args.types, "--domain", str(domain), "--timeout", str(RUN_TIMEOUT_S)]

    def start(name, cmd):
        children.append(Child(name, cmd, work / f"{name}.log", env))
        return children[-1]

    peer = None
    if Path(args.cdds11_python).exists():
        peer = start("cdds11_peer", [args.cdds11_python, str(HERE / "cdds11_peer.py"),
                                     "--domain", str(domain), "--seconds", str(PEER_SECONDS),
                                     "--min-poses", str(PEER_MIN_POSES)])
    elif os.environ.get("CI") == "true":
        raise Failed(f"CI=true and {args.cdds11_python} is missing: the Cyclone 11 peer cannot "
                     "run (deploy/install-deps.sh creates .venv-cdds11)")
    else:
        print(f"note: {args.cdds11_python} missing, Cyclone 11 peer not run "
              "(deploy/install-deps.sh creates .venv-cdds11)")
    first = start("dds_client", [py, client, *common, "--out", str(work / "client"),
                                 "--poses", str(FIRST_CLIENT_POSES), "--arrays"])
    first.wait_line("dds_client: listening", START_TIMEOUT_S)
    if peer:
        peer.wait_line("listening", START_TIMEOUT_S)
    daemon = start("splatmapd", [args.daemon, "--config", str(write_config(work, domain))])
    daemon.wait_line("] ready: ", START_TIMEOUT_S)
    first.expect_exit_0(RUN_TIMEOUT_S + 30)
    daemon.wait_line("serving the last map until stopped", RUN_TIMEOUT_S)
    idle_version = json.loads((latest_snapshot(work) / "manifest.json").read_text())["map_version"]
    print(f"daemon idle with map version {idle_version}; late client joins")
    late = start("dds_client_late", [py, client, *common, "--out", str(work / "late"), "--poses",
                                     "0", "--min-version", str(idle_version), "--arrays"])
    late.expect_exit_0(RUN_TIMEOUT_S + 30)
    if peer:
        peer.expect_exit_0(PEER_SECONDS + RUN_TIMEOUT_S)  # exits 1 with fewer than min poses
        print(peer.tail(1))
    if daemon.proc.poll() is not None:
        raise Failed(f"splatmapd died (exit {daemon.proc.returncode}) while the clients ran")
    print("daemon alive after the clients" + (" and the Cyclone 11 peer" if peer else ""))
    daemon.proc.send_signal(signal.SIGTERM)
    daemon.expect_exit_0(RUN_TIMEOUT_S)
    print("daemon exited 0 on SIGTERM")
    return idle_version


def read_trajectory(path: Path) -> list[list[str]]:
    return [line.split() for line in path.read_text().splitlines() if not line.startswith("#")]


def find_line(trajectory: list[list[str]], t_s: float) -> list[str]:
    """The trajectory line with timestamp t_s (within 1e-6 s), else Failed."""
    best = min(trajectory, key=lambda row: abs(float(row[0]) - t_s))
    if abs(float(best[0]) - t_s) > 1e-6:
        raise Failed(f"no trajectory.txt line at t = {t_s:.9f} s")
    return best


def same_values(got: list[float], want: list[str]) -> bool:
    """trajectory.txt holds 9 significant digits: compare at that precision."""
    return all(float(f"{g:.9g}") == float(w) for g, w in zip(got, want, strict=True))


def ply_arrays(path: Path) -> dict:
    import numpy as np
    from plyfile import PlyData

    v = PlyData.read(str(path))["vertex"].data

    def cols(*names):
        return np.stack([v[n] for n in names], axis=1).astype("<f4")

    rest = sorted((n for n in v.dtype.names if n.startswith("f_rest_")), key=lambda n: int(n[7:]))
    return {"means": cols("x", "y", "z"), "log_scales": cols("scale_0", "scale_1", "scale_2"),
            "quats": cols("rot_0", "rot_1", "rot_2", "rot_3"),
            "opacity_logits": np.asarray(v["opacity"], "<f4"),
            "sh_dc": cols("f_dc_0", "f_dc_1", "f_dc_2"),
            "sh_rest": cols(*rest) if rest else np.zeros((len(v), 0), "<f4")}


def check_snapshot(who: str, out: Path, manifest: dict, ply: dict) -> dict:
    """A client's snapshot.json against the manifest, its snapshot/*.npy bit for bit to map.ply."""
    import numpy as np

    s = json.loads((out / "snapshot.json").read_text())
    if s["version"] != manifest["map_version"] or s["total_gaussians"] != manifest["map_size"]:
        raise Failed(f"{who}: snapshot version {s['version']} with {s['total_gaussians']} "
                     f"Gaussians, manifest map_version {manifest['map_version']}, map_size "
                     f"{manifest['map_size']}")
    for name in SNAPSHOT_ARRAYS:
        got, want = np.load(out / "snapshot" / f"{name}.npy"), ply[name]
        if got.shape != want.shape or got.tobytes() != want.tobytes():
            raise Failed(f"{who}: {name} {got.shape} differs from map.ply {want.shape}")
    print(f"{who}: snapshot version {s['version']} = manifest map_version, arrays bit-equal to "
          f"map.ply ({s['total_gaussians']} Gaussians)")
    return s


def check_dds(work: Path, snap: Path, manifest: dict, ply: dict) -> None:
    late = check_snapshot("late dds_client", work / "late", manifest, ply)
    if late["frame_id"] != "map":
        raise Failed(f"late dds_client: snapshot frame_id {late['frame_id']!r}")
    trajectory = read_trajectory(snap / "trajectory.txt")
    with (work / "client" / "poses.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        if r["frame_id"] != "map":
            raise Failed(f"dds_client: pose frame_id {r['frame_id']!r}, expected 'map'")
        t_s = int(r["sec"]) + int(r["nanosec"]) * 1e-9
        got = [float(r[k]) for k in ("x", "y", "z", "qx", "qy", "qz", "qw")]
        if not same_values(got, find_line(trajectory, t_s)[1:]):
            raise Failed(f"dds_client: pose at t = {t_s:.9f} s {got} differs from trajectory.txt")
    print(f"dds_client: {len(rows)} poses, frame_id 'map', each equal to its trajectory.txt line "
          f"(of {len(trajectory)})")


def check_lcm(args, work: Path, snap: Path, manifest: dict, ply: dict) -> None:
    trajectory = read_trajectory(snap / "trajectory.txt")
    out = work / "lcm"
    run = subprocess.run([sys.executable, str(HERE / "lcm_log_client.py"), "--types", args.types,
                          "--log", str(work / "bus.lcmlog"), "--out", str(out),
                          "--poses", str(len(trajectory)), "--arrays"],
                         capture_output=True, text=True, timeout=RUN_TIMEOUT_S)
    print(run.stdout, end="")
    if run.returncode != 0:
        raise Failed(f"lcm_log_client exit {run.returncode}: {run.stderr}")
    with (out / "poses.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    if len(rows) != len(trajectory):
        raise Failed(f"LCM log: {len(rows)} poses, trajectory.txt {len(trajectory)} lines")
    for r in rows:
        t_s = int(r["utime"]) * 1e-6
        got = [float(r[k]) for k in ("x", "y", "z", "qx", "qy", "qz", "qw")]
        if not same_values(got, find_line(trajectory, t_s)[1:]):
            raise Failed(f"LCM log: pose at utime {r['utime']} {got} differs from trajectory.txt")
    print(f"LCM log: {len(rows)} poses = trajectory.txt lines, each equal to its line")
    check_snapshot("LCM log", out, manifest, ply)
    status = json.loads((out / "status.json").read_text())
    last = status["last"] or {}
    print(f"LCM log: {status['count']} status messages; last: source_state "
          f"{last.get('source_state')!r}, map_version {last.get('map_version')}, frame_index "
          f"{last.get('frame_index')}, errors {last.get('errors')}")
    if (status["count"] < 2 or last["source_state"] not in ("idle", "stopped")
            or last["map_version"] != manifest["map_version"]
            or last["frame_index"] != manifest["frame_index"] or last["errors"] != 0):
        raise Failed("LCM log: expected >= 2 status messages, the last (sent at shutdown) with "
                     "source_state idle or stopped, the manifest's map_version and frame_index "
                     f"({manifest['map_version']}, {manifest['frame_index']}) and 0 errors")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--daemon", required=True, help="the built splatmapd")
    parser.add_argument("--types", required=True, help="generated types (build/tests/interop/py)")
    parser.add_argument("--work-dir", required=True, help="emptied, then filled")
    parser.add_argument("--cdds11-python", default=str(REPO / ".venv-cdds11" / "bin" / "python3"))
    args = parser.parse_args()
    if not os.access(args.daemon, os.X_OK):
        print(f"FAIL: no splatmapd at {args.daemon} (build target splatmapd)")
        return 1
    work = Path(args.work_dir)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    domain = hold_test_domain()
    children: list[Child] = []

    def body() -> None:
        idle_version = run_processes(args, work, domain, children)
        snap = latest_snapshot(work)
        manifest = json.loads((snap / "manifest.json").read_text())
        if manifest["map_version"] != idle_version:
            raise Failed(f"final map_version {manifest['map_version']}, idle {idle_version}")
        ply = ply_arrays(snap / "map.ply")
        check_dds(work, snap, manifest, ply)
        check_lcm(args, work, snap, manifest, ply)

    return run_check("interop daemon check", work, domain, children, body)


if __name__ == "__main__":
    sys.exit(main())
