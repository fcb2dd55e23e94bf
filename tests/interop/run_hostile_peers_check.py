#!/usr/bin/env python3
"""Hostile and broken DDS peers against the real splatmapd (CTest interop_hostile_peers):
splatmapd on the synthetic source in real time (15 s) is run twice, once alone and once with
  - hostile_peer.py --stuck: reliable KEEP_ALL readers of every topic that never read;
  - hostile_peer.py --churn: a participant joining and leaving every 0.5 s;
while this script subscribes to the poses. With the hostile peers the daemon must keep
publishing poses at rate (at least 70 % of the poses of the run alone, no gap over 1 s), stay
within 40 MB of the RSS peak of the run alone, count no errors, and exit 0.
(The daemon subscribes to nothing on LCM, so garbage on LCM channels cannot reach it.)"""

import argparse
import os
import shutil
import signal
import sys
import threading
import time
from pathlib import Path

from interop_common import LOOPBACK_XML, add_types_path, hold_test_domain
from run_daemon_check import Child, Failed, run_check

HERE = Path(__file__).resolve().parent
FRAMES = 450
PEER_SECONDS = 180  # outlive the daemon run (deadline 120 s + 30 s); killed when it ends


def write_config(work: Path, name: str, domain: int) -> Path:
    text = f"""source:
  spec: "synthetic"
  pacing: {{real_time: true}}
  synthetic: {{num_frames: {FRAMES}}}
on_source_end: exit
pipeline:
  processing: {{width: 160}}
bus:
  dds: {{domain_id: {domain}, required: true}}
  lcm: {{enabled: false}}
snapshots: {{state_dir: "{work / name / 'state'}", period_s: 2}}
publish: {{map_period_s: 0.5}}
logging: {{sink: "console", status_period_s: 1.0}}
"""
    path = work / f"{name}.yaml"
    path.write_text(text)
    return path


class PoseWatch(threading.Thread):
    def __init__(self, domain: int):
        super().__init__(daemon=True)
        self.domain, self.poses, self.max_gap_s, self.stop, self.ready = domain, 0, 0.0, False, \
            threading.Event()

    def run(self) -> None:
        from cyclonedds.core import Policy, Qos
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic
        from cyclonedds.util import duration
        from geometry_msgs.msg.dds_ import PoseStamped_
        dp = DomainParticipant(self.domain)
        reader = DataReader(dp, Topic(dp, "rt/splatmap/pose", PoseStamped_),
                            qos=Qos(Policy.Reliability.Reliable(duration(seconds=1)),
                                    Policy.History.KeepLast(1000)))
        self.ready.set()
        last = None
        while not self.stop:
            n = sum(1 for p in reader.take(N=1000) if isinstance(p, PoseStamped_))
            now = time.monotonic()
            if n:
                if last is not None:
                    self.max_gap_s = max(self.max_gap_s, now - last)
                self.poses += n
                last = now
            time.sleep(0.005)


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS"):
            return int(line.split()[1]) / 1024
    return 0.0


def run_once(args, work: Path, name: str, domain: int, env: dict, children: list) -> dict:
    peers = []
    if name == "hostile":
        for mode in ("--stuck", "--churn"):
            peer = Child(f"peer{mode}", [sys.executable, str(HERE / "hostile_peer.py"), "--types",
                                         args.types, "--domain", str(domain), mode, "--seconds",
                                         str(PEER_SECONDS)], work / f"peer{mode}.log", env)
            children.append(peer)
            peer.wait_line("listening", 60)
            peers.append(peer)
    watch = PoseWatch(domain)
    watch.start()
    watch.ready.wait(30)
    daemon = Child(f"splatmapd-{name}", [args.daemon, "--config",
                                         str(write_config(work, name, domain))],
                   work / f"daemon-{name}.log", env)
    children.append(daemon)
    peak = 0.0
    deadline = time.monotonic() + 120
    while daemon.proc.poll() is None and time.monotonic() < deadline:
        try:
            peak = max(peak, rss_mb(daemon.proc.pid))
        except (FileNotFoundError, ProcessLookupError, ValueError):
            pass
        time.sleep(0.25)
    code = daemon.wait(30)
    time.sleep(0.5)
    watch.stop = True
    with daemon.cond:
        statuses = [line for line in daemon.lines if line and "status: frame" in line]
    errors = statuses[-1].split("errors ")[1].split()[0] if statuses else "?"
    for peer in peers:
        if peer.proc.poll() is not None:
            raise Failed(f"{peer.name} died (exit {peer.proc.returncode})")
        peer.kill()
    result = {"exit": code, "poses": watch.poses, "max_gap_s": watch.max_gap_s, "rss_peak_mb": peak,
              "errors": errors}
    print(f"{name}: {result}", flush=True)
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--daemon", required=True)
    parser.add_argument("--types", required=True)
    parser.add_argument("--work-dir", required=True)
    args = parser.parse_args()
    add_types_path(args.types)
    work = Path(args.work_dir)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    domain = hold_test_domain()
    env = dict(os.environ)
    env.setdefault("CYCLONEDDS_URI", LOOPBACK_XML.as_uri())
    os.environ.setdefault("CYCLONEDDS_URI", LOOPBACK_XML.as_uri())
    children: list = []

    def body() -> None:
        alone = run_once(args, work, "alone", domain, env, children)
        hostile = run_once(args, work, "hostile", domain, env, children)
        for name, r in (("alone", alone), ("hostile", hostile)):
            if r["exit"] != 0:
                raise Failed(f"splatmapd ({name}) exited {r['exit']}")
            if r["errors"] != "0":
                raise Failed(f"splatmapd ({name}) counted errors: {r['errors']}")
        if hostile["poses"] < 0.7 * alone["poses"]:
            raise Failed(f"{hostile['poses']} poses with hostile peers, {alone['poses']} alone")
        if hostile["max_gap_s"] > 1.0:
            raise Failed(f"a {hostile['max_gap_s']:.2f} s gap between poses with hostile peers")
        if hostile["rss_peak_mb"] > alone["rss_peak_mb"] + 40:
            raise Failed(f"RSS peak {hostile['rss_peak_mb']:.0f} MB with hostile peers, "
                         f"{alone['rss_peak_mb']:.0f} MB alone")

    return run_check("interop hostile peers check", work, domain, children, body)


if __name__ == "__main__":
    sys.exit(main())
