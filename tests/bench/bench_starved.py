#!/usr/bin/env python3
"""CPU-starvation benchmark: `splatmapd` on the synthetic source, paced live at 30 Hz, with 0, 1
and 2 competing busy processes; reports the tracked fraction, ATE, drops and frames/s.

  bench_starved.py [--build DIR] [--frames N] [--busy N [N ...]] [--out DIR] [--keep]
                   [--timeout S]

Each run starts N busy processes (`python -c "while True: pass"`, default priority), then the
daemon with the shipped defaults except what makes it a benchmark: source.spec synthetic with
source.synthetic.num_frames frames, on_source_end exit, Cyclone DDS on loopback only
(deploy/cyclonedds/loopback.xml, a DDS domain held by flock), LCM to a file:// log, snapshots in a
temp state dir, console log. No pipeline, pacing or runner key is set, so it runs live-like:
paced at the source timestamps (30 Hz), the capture queue dropping the oldest frame when
tracking falls behind, mapping on its own thread. The busy processes are killed after the run.

Figures per run:
  read, dropped, lost  the final status message (sent at shutdown), decoded from the LCM log
                       (SPLATMAP_STATUS, status_t): frames_read, frames_dropped, lost_frames.
  tracked              poses in the final snapshot's trajectory.txt: one per frame the tracker
                       handled, lost ones included (pose = prediction); checked against
                       frames_read - frames_dropped - frames_skipped.
  new segments         "map segment N starts at frame" warnings in the log (new_segment).
  tracked %            (tracked - lost) / (read - dropped).
  ATE                  `splatmap eval ate --json` RMSE (SE(3) Umeyama) of that whole
                       trajectory.txt against the synthetic ground truth (written once by
                       `splatmap run --source synthetic --sync-mapping`, mapping off).
  fps                  tracked / time from the "ready" to the "source ended" log line.
  cpu_s                user + system of the daemon (getrusage; busy processes not yet reaped).
Standard library only.
"""
import argparse
import json
import os
import re
import struct
import subprocess
import sys
import time
from pathlib import Path

from bench_daemon import (close_work_dir, cpu_children, daemon_yaml, hold_test_domain,  # same dir
                          log_time, open_work_dir)

ROOT = Path(__file__).resolve().parents[2]
TARGET_FRACTION = 0.95
TARGET = ("daemon demo with one competing busy process: >= 95 % of the frames it does not drop "
          "are tracked")
SEGMENT = re.compile(r"map segment \d+ starts at frame")
LCM_SYNC = 0xEDA1DA01
# splatmap_lcm::status_t (idl/lcm/status_t.lcm) after the 8-byte fingerprint, up to the strings
# ... rss_mib, 7 memory-cap fields, 2 + 4 masking fields, 8 counters
STATUS_T = struct.Struct(">qdqb4d2i2dd2qd7q2d4q8q")


def run(cmd, log_path, timeout, env=None):
    with open(log_path, "w") as log:
        proc = subprocess.run(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, timeout=timeout)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} exited {proc.returncode}:\n{Path(log_path).read_text()[-2000:]}")


def last_status(lcmlog):
    """The last SPLATMAP_STATUS message of an LCM log, as a dict of the counters."""
    data, pos, last = lcmlog.read_bytes(), 0, None
    while pos + 28 <= len(data):
        sync, _, _, clen, dlen = struct.unpack_from(">IqqiI", data, pos)
        if sync != LCM_SYNC:
            sys.exit(f"{lcmlog}: bad sync word at byte {pos}")
        channel = data[pos + 28:pos + 28 + clen].decode()
        if channel == "SPLATMAP_STATUS":
            last = data[pos + 28 + clen:pos + 28 + clen + dlen]
        pos += 28 + clen + dlen
    if last is None:
        sys.exit(f"{lcmlog}: no SPLATMAP_STATUS message")
    f = STATUS_T.unpack_from(last, 8)
    names = "frames_read frames_skipped frames_dropped keyframes keyframes_dropped lost_frames " \
            "publish_dropped errors".split()
    cap = "map_cap compactions throttled map_bytes_copies map_bytes_optimizer " \
          "map_bytes_rasterizers map_bytes_keyframes".split()
    return dict(zip(names, f[-8:]), **dict(zip(cap, f[-21:-14])), frame_index=f[2], state=f[3])


def ground_truth(a, work):
    (work / "gt.yaml").write_text("mapping:\n  max_iterations: 0\n")
    out = work / "gt"
    run([str(a.build / "service" / "splatmap"), "run", "--source", "synthetic", "--frames",
         str(a.frames), "--sync-mapping", "--eval-every", "0", "--progress-s", "0", "--config",
         str(work / "gt.yaml"), "--out", str(out)], work / "gt.log", a.timeout)
    return out / "groundtruth.txt"


def run_daemon(a, busy, work, gt):
    work.mkdir(parents=True, exist_ok=True)
    config = work / "splatmapd.yaml"
    config.write_text(daemon_yaml(a.frames, hold_test_domain(), work, live=True) +
                      (f"pipeline:\n  mapping:\n    idle_refine: false\n" if a.no_idle_refine else ""))
    env = {**os.environ,
           "CYCLONEDDS_URI": f"file://{ROOT / 'deploy' / 'cyclonedds' / 'loopback.xml'}"}
    log_path = work / "daemon.log"
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(busy)]
    try:
        time.sleep(0.5 if hogs else 0)
        cpu0 = cpu_children()
        run([str(a.build / "service" / "splatmapd"), "--config", str(config)], log_path,
            a.timeout, env)
        cpu = cpu_children() - cpu0
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    ready = ended = None
    segments, notes = 0, []
    for line in log_path.read_text().splitlines():
        if "] ready: " in line:
            ready = log_time(line)
        elif "] source ended" in line and ended is None:  # the first: refinement follows
            ended = log_time(line)
        segments += bool(SEGMENT.search(line))
        if "tracking " in line and " at frame " in line or "[warning]" in line or "[error]" in line:
            notes.append(line)
    if ready is None or ended is None:
        sys.exit(f"{log_path}: no ready / source ended line")
    st = last_status(work / "bus.lcmlog")
    snaps = work / "state" / "snapshots"
    snap = snaps / (snaps / "latest").read_text().strip()  # "latest" names the newest folder
    tracked = sum(1 for line in (snap / "trajectory.txt").read_text().splitlines()
                  if line.strip() and not line.startswith("#"))
    expected = st["frames_read"] - st["frames_dropped"] - st["frames_skipped"]
    ate = subprocess.run([str(a.build / "service" / "splatmap"), "eval", "ate", str(gt),
                          str(snap / "trajectory.txt"), "--json"], capture_output=True, text=True)
    if ate.returncode != 0:
        sys.exit(f"eval ate exited {ate.returncode}: {ate.stderr}")
    ate = json.loads(ate.stdout)
    window = (ended - ready).total_seconds()
    not_dropped = st["frames_read"] - st["frames_dropped"]
    return dict(busy=busy, **st, tracked=tracked, tracked_expected=expected, new_segments=segments,
                tracked_fraction=(tracked - st["lost_frames"]) / max(not_dropped, 1),
                ate_cm=100 * ate["rmse"], ate_count=ate["count"], window_s=window,
                fps=tracked / window, cpu_s=cpu, snapshot=str(snap), log_notes=notes)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--build", type=Path, default=ROOT / "build", help="CMake build dir")
    p.add_argument("--frames", type=int, default=300, help="synthetic frames per run (30 Hz)")
    p.add_argument("--busy", type=int, nargs="+", default=[0, 1, 2],
                   help="competing busy processes of each run")
    p.add_argument("--out", type=Path, help="work dir (default: a temp dir, removed)")
    p.add_argument("--keep", action="store_true", help="keep the work dir (logs, outputs)")
    p.add_argument("--no-idle-refine", action="store_true",
                   help="mapping.idle_refine: false (mapping waits while no keyframe is queued)")
    p.add_argument("--timeout", type=float, default=900, help="seconds per process")
    a = p.parse_args()
    a.build = a.build.resolve()
    work, temp = open_work_dir(a.out, "bench_starved")
    gt = ground_truth(a, work)
    load0 = os.getloadavg()
    rows = []
    for busy in a.busy:
        rows.append(run_daemon(a, busy, work / f"busy_{busy}", gt))
        r = rows[-1]
        print(f"# busy {busy}: {100 * r['tracked_fraction']:.1f} % tracked, {r['fps']:.1f} fps",
              file=sys.stderr, flush=True)
    print(f"# bench_starved: synthetic {a.frames} frames at 30 Hz, busy {a.busy}, "
          f"{os.cpu_count()} CPUs, load average {load0[0]:.2f} before")
    print(f"{'busy':>4} {'read':>5} {'dropped':>7} {'tracked':>7} {'lost':>5} {'new_seg':>7} "
          f"{'tracked_%':>9} {'ATE_cm':>7} {'fps':>6} {'cpu_s':>6}")
    for r in rows:
        print(f"{r['busy']:>4} {r['frames_read']:>5} {r['frames_dropped']:>7} {r['tracked']:>7} "
              f"{r['lost_frames']:>5} {r['new_segments']:>7} {100 * r['tracked_fraction']:>9.1f} "
              f"{r['ate_cm']:>7.2f} {r['fps']:>6.1f} {r['cpu_s']:>6.1f}")
    for r in rows:
        if r["tracked"] != r["tracked_expected"]:
            print(f"# busy {r['busy']}: trajectory has {r['tracked']} poses, read - dropped - "
                  f"skipped = {r['tracked_expected']}")
        for line in r["log_notes"][:8]:
            print(f"# busy {r['busy']} log: {line}")
    one = next((r for r in rows if r["busy"] == 1), None)
    verdict = "not measured" if one is None else \
        f"{100 * one['tracked_fraction']:.1f} %: " + \
        ("PASS" if one["tracked_fraction"] >= TARGET_FRACTION else "FAIL")
    print(f"target: {TARGET}: {verdict}")
    (work / "bench_starved.json").write_text(json.dumps(dict(rows=rows, verdict=verdict), indent=2))
    close_work_dir(work, temp, a.keep)


if __name__ == "__main__":
    main()
