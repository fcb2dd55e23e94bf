#!/usr/bin/env python3
"""Daemon overhead benchmark (issue 5): frames/s of the bare pipeline (`splatmap run`) against
`splatmapd` with both buses on, on the same synthetic source and the same pipeline config.

  bench_daemon.py [--build DIR] [--frames N] [--reps N] [--out DIR] [--keep] [--timeout S]

Both use the default threading (capture thread, tracking, mapping on its own thread), offline
pacing (source.pacing.real_time false) and no frame dropping (runner.drop_frames false), and
the default pipeline config (no pipeline file for either). The daemon publishes on Cyclone DDS
(loopback only, deploy/cyclonedds/loopback.xml, a DDS domain held by flock as the interop checks do, no subscriber) and on LCM
to a file:// log, with its default publish/snapshot periods and snapshots in a temp dir. Runs
alternate: bare, daemon, bare, daemon, ...

frames/s:
  bare    summary.json "fps" = frames_tracked / wall_s, wall_s = SlamRunner::run from start to
          the last keyframe mapped (`splatmap run --eval-every 0 --progress-s 0`).
  daemon  frames tracked (last status line's frame index + 1) / time from its "ready" log line
          to its "source ended" log line (spdlog timestamps, ms); the same window as the
          runner's wall_s, plus the thread start and one signal wake-up.
Two more figures, informational: frames / whole-process wall time (coarser: it includes
start-up, output files and the daemon's shutdown snapshot), and CPU time per frame (user + system
of the whole process, from getrusage; it too varies with load, because tracking and mapping have
wall-time budgets). Each figure is also given as the median of the per-repetition ratios (a bare
run and the daemon run right after it see similar load). Standard library only.
"""
import argparse
import datetime
import json
import os
import re
import resource
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "interop"))
from interop_common import hold_test_domain  # noqa: E402  (tests/interop)

ROOT = Path(__file__).resolve().parents[2]
TARGET_OVERHEAD = 0.05  # issue 5: daemon overhead versus the bare pipeline run <= 5 % frames/s
LOG_TIME = re.compile(r"^\[(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d\.\d{3})\]")
STATUS = re.compile(r"status: frame (-?\d+) .*dropped (\d+) frames")


def daemon_yaml(frames, domain, work, live=False):
    """The benchmark daemon config: the synthetic source, both buses required (DDS on `domain`,
    LCM into WORK/bus.lcmlog), snapshots in WORK/state. Offline (no pacing, no frame dropping,
    async mapping) unless `live`, which keeps the daemon's live-like defaults."""
    offline = "" if live else """  pacing:
    real_time: false
"""
    runner = "" if live else """runner:
  async_mapping: true
  drop_frames: false
"""
    return f"""source:
  spec: "synthetic"
{offline}  synthetic:
    num_frames: {frames}
on_source_end: exit
{runner}bus:
  dds:
    enabled: true
    required: true
    domain_id: {domain}
  lcm:
    enabled: true
    required: true
    url: "file://{work / 'bus.lcmlog'}?mode=w"
snapshots:
  state_dir: "{work / 'state'}"
logging:
  sink: "console"
"""


def log_time(line):
    m = LOG_TIME.match(line)
    return datetime.datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S.%f") if m else None


def open_work_dir(out, name):
    """The benchmark's work dir: `out` (created) or a fresh temp dir; returns (dir, is_temp)."""
    if out is None:
        return Path(tempfile.mkdtemp(prefix=f"splatmap_{name}_")), True
    work = out.resolve()
    work.mkdir(parents=True, exist_ok=True)
    return work, False


def close_work_dir(work, temp, keep):
    """Removes a temp work dir unless `keep` (then says where it is); an --out dir stays."""
    if temp and keep:
        print(f"# kept {work}")
    elif temp:
        shutil.rmtree(work)


def cpu_children():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def timed(cmd, env, log_path, timeout):
    """Runs cmd; returns (wall s, CPU s: user + system of the process and its threads)."""
    start, cpu0 = time.monotonic(), cpu_children()
    with open(log_path, "w") as log:
        proc = subprocess.run(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, timeout=timeout)
    wall, cpu = time.monotonic() - start, cpu_children() - cpu0
    if proc.returncode != 0:
        tail = Path(log_path).read_text()[-2000:]
        sys.exit(f"{shlex.join(cmd)} exited {proc.returncode}:\n{tail}")
    return wall, cpu


def run_bare(a, rep, work):
    out = work / f"run_{rep}"
    cmd = [str(a.build / "service" / "splatmap"), "run", "--source", "synthetic", "--frames",
           str(a.frames), "--out", str(out), "--eval-every", "0", "--progress-s", "0"]
    wall, cpu = timed(cmd, os.environ.copy(), work / f"run_{rep}.log", a.timeout)
    s = json.loads((out / "summary.json").read_text())
    dropped = s["runner"]["frames_dropped"]
    return dict(kind="bare", fps=s["fps"], frames=s["frames"], window_s=s["wall_s"],
                process_s=wall, cpu_s=cpu, dropped=dropped, cmd=cmd, env={})


def run_daemon(a, rep, work, config):
    env = {"CYCLONEDDS_URI": f"file://{ROOT / 'deploy' / 'cyclonedds' / 'loopback.xml'}"}
    cmd = [str(a.build / "service" / "splatmapd"), "--config", str(config)]
    log_path = work / f"daemon_{rep}.log"
    wall, cpu = timed(cmd, {**os.environ, **env}, log_path, a.timeout)
    ready = ended = None
    frames = dropped = None
    for line in log_path.read_text().splitlines():
        if "] ready: " in line:
            ready = log_time(line)
        elif "] source ended" in line and ended is None:  # the first: refinement follows
            ended = log_time(line)
        m = STATUS.search(line)
        if m:
            frames, dropped = int(m.group(1)) + 1, int(m.group(2))
    if ready is None or ended is None or frames is None:
        sys.exit(f"{log_path}: no ready / source ended / status line")
    window = (ended - ready).total_seconds()
    return dict(kind="daemon", fps=frames / window, frames=frames, window_s=window,
                process_s=wall, cpu_s=cpu, dropped=dropped, cmd=cmd, env=env)


def print_commands(rows, config):
    print("# commands:")
    for kind in ("bare", "daemon"):
        r = next(r for r in rows if r["kind"] == kind)
        env = " ".join(f"{k}={shlex.quote(v)}" for k, v in r["env"].items())
        print(f"#   {kind}: {(env + ' ') if env else ''}{shlex.join(r['cmd'])}")
    print(f"#   daemon config ({config}):")
    for line in config.read_text().splitlines():
        print(f"#     {line}")


def report(rows, config):
    print_commands(rows, config)
    print(f"{'rep':>3} {'kind':<7} {'frames':>6} {'dropped':>7} {'window_s':>9} {'fps':>7} "
          f"{'process_s':>9} {'frames/process_s':>16} {'cpu_s':>7} {'cpu_ms/frame':>12}")
    for i, r in enumerate(rows):
        print(f"{i // 2:>3} {r['kind']:<7} {r['frames']:>6} {r['dropped']:>7} "
              f"{r['window_s']:>9.2f} {r['fps']:>7.2f} {r['process_s']:>9.2f} "
              f"{r['frames'] / r['process_s']:>16.2f} {r['cpu_s']:>7.2f} "
              f"{1e3 * r['cpu_s'] / r['frames']:>12.1f}")
    figures = (  # key, label, value of a row, higher is better, judged against the target
        ("fps", "frames/s, processing window", lambda r: r["fps"], True, True),
        ("process", "frames/s, whole process (coarse)", lambda r: r["frames"] / r["process_s"],
         True, False),
        ("cpu", "CPU ms/frame, whole process", lambda r: 1e3 * r["cpu_s"] / r["frames"], False,
         False),
    )
    summary = {}
    for key, label, value, higher_better, judged in figures:
        med = {kind: statistics.median(value(r) for r in rows if r["kind"] == kind)
               for kind in ("bare", "daemon")}
        ratio = med["daemon"] / med["bare"]
        paired = statistics.median(value(d) / value(b) for b, d in zip(rows[::2], rows[1::2]))
        overhead = 1.0 - ratio if higher_better else ratio - 1.0
        verdict = ("PASS" if overhead <= TARGET_OVERHEAD else "FAIL") if judged else "info"
        print(f"median {label}: bare {med['bare']:.2f}, daemon {med['daemon']:.2f}, "
              f"daemon/bare {ratio:.3f} (median of per-rep ratios {paired:.3f}), daemon overhead "
              f"{100 * overhead:+.1f} % (target <= {100 * TARGET_OVERHEAD:.0f} %): {verdict}")
        summary[key] = dict(bare=med["bare"], daemon=med["daemon"], ratio=ratio,
                            paired_ratio=paired, overhead=overhead, verdict=verdict)
    return summary


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--build", type=Path, default=ROOT / "build", help="CMake build dir")
    p.add_argument("--frames", type=int, default=300, help="synthetic frames per run")
    p.add_argument("--reps", type=int, default=3, help="repetitions of each (alternating)")
    p.add_argument("--out", type=Path, help="work dir (default: a temp dir, removed)")
    p.add_argument("--keep", action="store_true", help="keep the work dir (logs, outputs)")
    p.add_argument("--timeout", type=float, default=900, help="seconds per process")
    a = p.parse_args()
    a.build = a.build.resolve()
    work, temp = open_work_dir(a.out, "bench_daemon")
    config = work / "splatmapd.yaml"
    config.write_text(daemon_yaml(a.frames, hold_test_domain(), work))
    load0 = os.getloadavg()
    rows = []
    for rep in range(a.reps):
        rows.append(run_bare(a, rep, work))
        rows.append(run_daemon(a, rep, work, config))
        print(f"# rep {rep}: bare {rows[-2]['fps']:.2f} fps, daemon {rows[-1]['fps']:.2f} fps",
              file=sys.stderr, flush=True)
    load1 = os.getloadavg()
    print(f"# bench_daemon: synthetic {a.frames} frames, {a.reps} reps each, {os.cpu_count()} "
          f"CPUs, load average {load0[0]:.2f} before, {load1[0]:.2f} after")
    summary = report(rows, config)
    (work / "bench_daemon.json").write_text(json.dumps(dict(rows=rows, summary=summary), indent=2))
    close_work_dir(work, temp, a.keep)


if __name__ == "__main__":
    main()
