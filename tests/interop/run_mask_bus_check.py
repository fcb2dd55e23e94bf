#!/usr/bin/env python3
"""End-to-end check of bus masks (CTest interop_mask_bus): an external segmenter's masks reach
splatmapd's tracking and mapping over Cyclone DDS on loopback.
  1. `splatmap record` writes the synthetic walking-person sequence (with its ground-truth
     person masks) to an LCM log;
  2. mask_publisher.py (the example segmenter client) publishes the log's masks on
     rt/splatmap/dynamic_mask, after 3 images that are not masks, paced just ahead of the
     daemon's poses;
  3. splatmapd replays the same log in real time with pipeline.masking.semantic: bus, so the
     log's own masks become the reference of the status's mask IoU and only the bus masks mask;
  4. the last status message in the daemon's file:// LCM log must show every published mask
     received, the 3 non-masks refused (and logged once), at most 20 % of the tracked frames
     without a mask, and a mask IoU against the ground truth of at least 0.5 (0.16 with no
     prior at all, README's masking table); the daemon exits 0 on SIGTERM.
Waits are bounded; every child is killed on failure."""

import argparse
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

from interop_common import LOOPBACK_XML, add_types_path, hold_test_domain
from run_daemon_check import Child, Failed, run_check

HERE = Path(__file__).resolve().parent
FRAMES = 90
BAD = 3
TIMEOUT_S = 180


def write_config(work: Path, log: Path, domain: int) -> Path:
    text = f"""source:
  spec: "lcmlog:{log}"
  pacing: {{real_time: true}}
on_source_end: idle
pipeline:
  processing: {{width: 160}}
  masking: {{semantic: bus}}
bus:
  dds: {{domain_id: {domain}, required: true, mask_wait_ms: 1000, mask_queue: 64}}
  lcm: {{url: "file://{work / 'bus.lcmlog'}?mode=w", required: true}}
snapshots: {{state_dir: "{work / 'state'}", period_s: 0}}
logging: {{sink: "console", status_period_s: 1.0}}
"""
    path = work / "splatmapd.yaml"
    path.write_text(text)
    return path


def last_status(log: Path):
    import lcm
    from splatmap_lcm import status_t

    last = None
    for event in lcm.EventLog(str(log), "r"):
        if event.channel == "SPLATMAP_STATUS":
            last = status_t.decode(event.data)
    if last is None:
        raise Failed(f"no status message in {log}")
    return last


def check(status, daemon: Child, published: int) -> None:
    tracked = status.frame_index + 1 - status.frames_dropped - status.frames_skipped
    print(f"status: frames read {status.frames_read}, dropped {status.frames_dropped}, bus masks "
          f"{status.masks_received}, refused {status.masks_rejected}, prior failures "
          f"{status.prior_failures}, mask IoU {status.mask_iou:.3f}, lost {status.lost_frames}")
    if status.masks_received != published:
        raise Failed(f"{status.masks_received} masks received, {published} published")
    if status.masks_rejected != BAD:
        raise Failed(f"{status.masks_rejected} messages refused, {BAD} non-masks sent")
    if status.prior_failures > 0.2 * max(tracked, 1):
        raise Failed(f"{status.prior_failures} of about {tracked} tracked frames had no mask")
    if not status.mask_iou >= 0.5:
        raise Failed(f"mask IoU {status.mask_iou} against the ground truth, expected >= 0.5")
    with daemon.cond:
        refused = [line for line in daemon.lines if line and "refused a message" in line]
    if len(refused) != 1 or "encoding must be mono8" not in refused[0]:
        raise Failed(f"expected one log line about the refused messages, got {refused}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--daemon", required=True, help="the built splatmapd")
    parser.add_argument("--splatmap", required=True, help="the built splatmap CLI")
    parser.add_argument("--types", required=True, help="generated types (build/tests/interop/py)")
    parser.add_argument("--work-dir", required=True, help="emptied, then filled")
    args = parser.parse_args()
    add_types_path(args.types)
    work = Path(args.work_dir)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    domain = hold_test_domain()
    env = dict(os.environ)
    env.setdefault("CYCLONEDDS_URI", LOOPBACK_XML.as_uri())
    children: list[Child] = []

    def body() -> None:
        log = work / "person.lcmlog"
        subprocess.run([args.splatmap, "record", "--source", "synthetic", "--moving-object",
                        "--frames", str(FRAMES), "--out", str(log)], check=True, timeout=TIMEOUT_S)
        publisher = Child("mask_publisher",
                          [sys.executable, str(HERE / "mask_publisher.py"), "--types", args.types,
                           "--log", str(log), "--domain", str(domain), "--bad", str(BAD),
                           "--timeout", str(TIMEOUT_S)], work / "publisher.log", env)
        children.append(publisher)
        publisher.wait_line("waiting for a reader", 60)
        daemon = Child("splatmapd", [args.daemon, "--config", str(write_config(work, log, domain))],
                       work / "daemon.log", env)
        children.append(daemon)
        publisher.expect_exit_0(TIMEOUT_S + 30)
        daemon.wait_line("serving the last map until stopped", TIMEOUT_S)
        daemon.proc.send_signal(signal.SIGTERM)
        daemon.expect_exit_0(60)
        check(last_status(work / "bus.lcmlog"), daemon, FRAMES)

    return run_check("interop mask bus check", work, domain, children, body)


if __name__ == "__main__":
    sys.exit(main())
