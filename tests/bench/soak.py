#!/usr/bin/env python3
"""Soak test of splatmapd (issue 14): the daemon on the synthetic source in real time with
on_source_end loop (a fresh map every pass) under the shipped memory cap, for --minutes, while
  - this process subscribes over DDS the whole time (poses, status: Python cyclonedds 0.10.2,
    loopback) and samples the daemon every second: RSS, open fds, threads, map size, errors,
    publish drops, frame drops, latest snapshot;
  - a second DDS subscriber (dds_client.py) joins for 30 s and leaves for 30 s, every minute;
  - the daemon's LCM side writes poses and status to a file:// log (maps off: an hour of maps
    would be gigabytes), which this process tails and decodes the whole time (LCM has no
    cross-process transport here without multicast).
Writes soak.csv (one row per second) and soak.json (the summary) to --out and prints:
RSS slope after --warmup-min (target: flat within 5 % over the run), fds and threads (min/max
after warm-up), errors and drops, pose rate and the largest gap between poses at the
subscriber, snapshots written against those expected (one per snapshots.period_s).

  soak.py --minutes 60 [--build DIR] [--out DIR] [--warmup-min 5]
"""
import argparse
import csv
import json
import os
import signal
import statistics
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
INTEROP = ROOT / "tests" / "interop"
sys.path.insert(0, str(INTEROP))
from interop_common import hold_test_domain  # noqa: E402
SNAPSHOT_PERIOD_S = 60


def proc_sample(pid: int) -> dict:
    status = Path(f"/proc/{pid}/status").read_text().splitlines()
    fields = {line.split(":")[0]: line.split(":")[1].strip() for line in status if ":" in line}
    return {"rss_mb": int(fields["VmRSS"].split()[0]) / 1024,
            "fds": len(os.listdir(f"/proc/{pid}/fd")), "threads": int(fields["Threads"])}


class LcmTail(threading.Thread):
    """Decodes the LCM event log as the daemon writes it (the log's own framing: sync word,
    event number, timestamp, channel and data lengths)."""
    SYNC = 0xEDA1DA01

    def __init__(self, path: Path):
        super().__init__(daemon=True)
        self.path, self.poses, self.statuses, self.bad, self.stop = path, 0, 0, 0, False
        self.last_status = None

    def run(self) -> None:
        from splatmap_lcm import pose_t, status_t
        while not self.path.exists() and not self.stop:
            time.sleep(0.2)
        with self.path.open("rb") as f:
            buf = b""
            while not self.stop:
                chunk = f.read(1 << 16)
                if not chunk:
                    time.sleep(0.1)
                    continue
                buf += chunk
                while len(buf) >= 28:
                    sync, _n, _t, clen, dlen = struct.unpack(">IqqII", buf[:28])
                    if sync != self.SYNC:
                        self.bad += 1
                        buf = buf[1:]
                        continue
                    if len(buf) < 28 + clen + dlen:
                        break
                    channel = buf[28:28 + clen].decode()
                    data = buf[28 + clen:28 + clen + dlen]
                    buf = buf[28 + clen + dlen:]
                    if channel == "SPLATMAP_POSE":
                        pose_t.decode(data)
                        self.poses += 1
                    elif channel == "SPLATMAP_STATUS":
                        self.last_status = status_t.decode(data)
                        self.statuses += 1


class DdsWatch(threading.Thread):
    """Poses and status over DDS, the whole run: pose count, gaps between poses, last status."""

    def __init__(self, domain: int):
        super().__init__(daemon=True)
        self.domain, self.poses, self.max_gap_s, self.status, self.stop = domain, 0, 0.0, None, False
        self.gaps = []
        self.lock = threading.Lock()

    def run(self) -> None:
        from cyclonedds.core import Policy, Qos
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic
        from cyclonedds.util import duration
        from geometry_msgs.msg.dds_ import PoseStamped_
        from splatmap.msg import Status
        reliable = Policy.Reliability.Reliable(duration(seconds=1))
        dp = DomainParticipant(self.domain)
        poses = DataReader(dp, Topic(dp, "rt/splatmap/pose", PoseStamped_),
                           qos=Qos(reliable, Policy.History.KeepLast(1000)))
        status = DataReader(dp, Topic(dp, "splatmap/status", Status),
                            qos=Qos(reliable, Policy.History.KeepLast(1)))
        last = None
        while not self.stop:
            got = [p for p in poses.take(N=1000) if isinstance(p, PoseStamped_)]
            now = time.monotonic()
            with self.lock:
                if got:
                    if last is not None:
                        self.gaps.append(now - last)
                    self.poses += len(got)
                    last = now
                for s in status.take(N=10):
                    if isinstance(s, Status):
                        self.status = s
            time.sleep(0.01)

    def take_gaps(self) -> list:
        with self.lock:
            gaps, self.gaps = self.gaps, []
        return gaps


def write_config(work: Path, domain: int) -> Path:
    text = f"""source:
  spec: "synthetic"
  pacing: {{real_time: true}}
  synthetic: {{num_frames: 900}}
on_source_end: loop
bus:
  dds: {{domain_id: {domain}, required: true}}
  lcm: {{url: "file://{work / 'bus.lcmlog'}?mode=w", required: true, map_channel: ""}}
snapshots: {{state_dir: "{work / 'state'}", period_s: {SNAPSHOT_PERIOD_S}}}
logging: {{sink: "console", status_period_s: 10}}
"""
    path = work / "splatmapd.yaml"
    path.write_text(text)
    return path


def slope_percent(rows: list, duration_s: float) -> float:
    """Least-squares RSS slope over the rows, as % of the mean RSS over `duration_s`."""
    t = [r["t_s"] for r in rows]
    y = [r["rss_mb"] for r in rows]
    mt, my = statistics.fmean(t), statistics.fmean(y)
    sxx = sum((a - mt) ** 2 for a in t)
    slope = sum((a - mt) * (b - my) for a, b in zip(t, y)) / sxx if sxx > 0 else 0.0
    return 100.0 * slope * duration_s / my


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--warmup-min", type=float, default=5.0)
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--out", default="/tmp/soak")
    a = ap.parse_args()
    types = Path(a.build) / "tests" / "interop" / "py"
    sys.path.insert(0, str(types))
    os.environ.setdefault("CYCLONEDDS_URI", (ROOT / "deploy/cyclonedds/loopback.xml").as_uri())
    work = Path(a.out)
    subprocess.run(["rm", "-rf", str(work)], check=True)
    work.mkdir(parents=True)
    domain = hold_test_domain()
    daemon_log = (work / "daemon.log").open("w")
    daemon = subprocess.Popen([str(Path(a.build) / "service" / "splatmapd"), "--config",
                               str(write_config(work, domain))], stdout=daemon_log,
                              stderr=subprocess.STDOUT)
    watch, tail = DdsWatch(domain), LcmTail(work / "bus.lcmlog")
    watch.start()
    tail.start()
    client, client_runs, client_failures = None, 0, 0
    rows, start = [], time.monotonic()
    end = start + 60.0 * a.minutes
    snapshots_seen, last_snapshot = 0, None
    try:
        with (work / "soak.csv").open("w", newline="") as f:
            out = csv.writer(f)
            out.writerow(["t_s", "rss_mb", "fds", "threads", "map_size", "errors",
                          "publish_dropped", "frames_dropped", "dds_poses", "lcm_poses",
                          "max_pose_gap_s", "snapshot"])
            while time.monotonic() < end:
                time.sleep(1.0)
                t = time.monotonic() - start
                if daemon.poll() is not None:
                    print(f"soak: splatmapd exited {daemon.returncode} at {t:.0f} s")
                    break
                minute_phase = int(t) % 60
                if client is None and minute_phase < 30:  # joins for 30 s of every minute
                    client = subprocess.Popen(
                        [sys.executable, str(INTEROP / "dds_client.py"), "--types", str(types),
                         "--out", str(work / "client"), "--poses", "1000000", "--no-snapshot",
                         "--timeout", "3600", "--domain", str(domain)],
                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                    client_runs += 1
                elif client is not None and minute_phase >= 30:
                    if client.poll() is not None:
                        client_failures += 1
                    client.send_signal(signal.SIGKILL)  # leaves without saying goodbye
                    client.wait()
                    client = None
                p = proc_sample(daemon.pid)
                s = watch.status
                latest = work / "state" / "snapshots" / "latest"
                name = latest.read_text().strip() if latest.exists() else None
                if name and name != last_snapshot:
                    snapshots_seen += 1
                    last_snapshot = name
                gaps = watch.take_gaps()
                row = {"t_s": t, **p, "map_size": s.map_size if s else 0,
                       "errors": s.errors if s else 0,
                       "publish_dropped": s.publish_dropped if s else 0,
                       "frames_dropped": s.frames_dropped if s else 0, "dds_poses": watch.poses,
                       "lcm_poses": tail.poses, "max_pose_gap_s": max(gaps, default=0.0),
                       "snapshot": name or ""}
                rows.append(row)
                out.writerow([f"{v:.3f}" if isinstance(v, float) else v for v in row.values()])
                f.flush()
    finally:
        if client is not None:
            client.kill()
        daemon.send_signal(signal.SIGTERM)
        code = daemon.wait(timeout=120)
        watch.stop = tail.stop = True
    warm = [r for r in rows if r["t_s"] >= 60.0 * a.warmup_min] or rows
    duration = rows[-1]["t_s"] - warm[0]["t_s"] if rows else 0.0
    # One per period after the daemon's start (allow the last one to be in flight).
    expected_snapshots = int((rows[-1]["t_s"] - 5.0) // SNAPSHOT_PERIOD_S) if rows else 0
    s = watch.status
    summary = {
        "minutes": rows[-1]["t_s"] / 60.0 if rows else 0.0,
        "exit_code": code,
        "rss_mb": {"after_warmup_min": min(r["rss_mb"] for r in warm),
                   "after_warmup_max": max(r["rss_mb"] for r in warm),
                   "slope_percent_over_run": slope_percent(warm, duration)},
        "fds": [min(r["fds"] for r in warm), max(r["fds"] for r in warm)],
        "threads": [min(r["threads"] for r in warm), max(r["threads"] for r in warm)],
        "map_size_max": max(r["map_size"] for r in rows),
        "errors": s.errors if s else None,
        "publish_dropped": s.publish_dropped if s else None,
        "frames_dropped": s.frames_dropped if s else None,
        "frames_read": s.frames_read if s else None,
        "dds_poses": watch.poses, "lcm_poses": tail.poses, "lcm_bad_bytes": tail.bad,
        "pose_rate_hz": watch.poses / rows[-1]["t_s"] if rows else 0.0,
        "max_pose_gap_s": max(r["max_pose_gap_s"] for r in warm),
        "joining_client_runs": client_runs, "joining_client_failures": client_failures,
        "snapshots_seen": snapshots_seen, "snapshots_expected": expected_snapshots,
    }
    (work / "soak.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))
    return 0 if code == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
