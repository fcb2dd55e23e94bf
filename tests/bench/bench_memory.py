#!/usr/bin/env python3
"""Memory budget benchmark (issue 15): peak RSS of splatmapd on the synthetic source (640x480
input, live paced, looping) with a 100k-Gaussian cap, and the status line's breakdown.

  bench_memory.py [--build DIR] [--seconds S] [--case NAME ...] [--reps N] [--out DIR] [--keep]

Cases (each the daemon's defaults plus `map_budget.max_gaussians: 100000` and):
  defaults  nothing else (the synthetic room fills about 70k Gaussians)
  stride1   mapping.seed_pixel_stride: 1 (the map reaches the cap and is compacted)
  full      processing.width: 0 (processed at the 640x480 input size)

Each run: splatmapd --config FILE for S seconds, both buses on (DDS on loopback, LCM into a
file), snapshots in the work dir, then SIGINT. Peak RSS is the kernel's high-water mark of the
process (getrusage of the child, ru_maxrss); every 0.25 s the benchmark also reads VmRSS from
/proc, and the status line printed closest to the highest sample gives the map size and the
breakdown (map copies / optimiser / rasterizers / keyframes, MiB) and the heap in use there.
Standard library only.
"""
import argparse
import datetime
import json
import os
import re
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

from bench_daemon import ROOT, close_work_dir, hold_test_domain, log_time, open_work_dir

TARGET_MB = 300.0  # issue 15: peak RSS at 640x480 input with a 100k cap <= 300 MB
CASES = {
    "defaults": "",
    "stride1": "  mapping:\n    seed_pixel_stride: 1\n",
    "full": "  processing:\n    width: 0\n",
}
STATUS = re.compile(r"status: frame (-?\d+) .*\| map (\d+)/\S+ Gaussians .*compactions, (\d+) MiB "
                    r"\(copies (\d+), optimiser (\d+), rasterizers (\d+), keyframes (\d+)\) .*"
                    r"rss (\d+) MiB \(heap (\d+) in use\)")


def config_yaml(case, work, domain):
    return f"""source:
  spec: "synthetic"
on_source_end: loop
pipeline:
  map_budget:
    max_gaussians: 100000
{CASES[case]}bus:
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


def run_case(a, case, rep, work):
    cfg = work / f"{case}_{rep}.yaml"
    cfg.write_text(config_yaml(case, work / f"{case}_{rep}", hold_test_domain()))
    (work / f"{case}_{rep}").mkdir(exist_ok=True)
    env = {**os.environ,
           "CYCLONEDDS_URI": f"file://{ROOT / 'deploy' / 'cyclonedds' / 'loopback.xml'}"}
    log_path = work / f"{case}_{rep}.log"
    log = open(log_path, "w")
    proc = subprocess.Popen([str(a.build / "service" / "splatmapd"), "--config", str(cfg)],
                            env=env, stdout=log, stderr=subprocess.STDOUT)
    samples = []  # (s since start, wall clock, VmRSS MiB)
    start = time.monotonic()
    while time.monotonic() - start < a.seconds and proc.poll() is None:
        try:
            for line in Path(f"/proc/{proc.pid}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    samples.append((time.monotonic() - start, datetime.datetime.now(),
                                    int(line.split()[1]) / 1024.0))
        except OSError:
            break
        time.sleep(0.25)
    if proc.poll() is not None:
        sys.exit(f"splatmapd exited {proc.returncode} early:\n{log_path.read_text()[-2000:]}")
    proc.send_signal(signal.SIGINT)
    _, status, usage = os.wait4(proc.pid, 0)
    log.close()
    if not os.WIFEXITED(status) or os.WEXITSTATUS(status) != 0:
        sys.exit(f"splatmapd ended with status {status}:\n{log_path.read_text()[-2000:]}")
    peak_mib = usage.ru_maxrss / 1024.0
    t_peak, when_peak, _ = max(samples, key=lambda s: s[2])
    # Status lines (one a second) with their spdlog time stamps (local wall clock).
    lines = []
    for line in log_path.read_text().splitlines():
        if (m := STATUS.search(line)) and (t := log_time(line)):
            lines.append((t, m))
    if not lines:
        sys.exit(f"no status line in {log_path}")
    m = min(lines, key=lambda x: abs((x[0] - when_peak).total_seconds()))[1]
    lines = [x[1] for x in lines]
    return dict(case=case, rep=rep, peak_rss_mib=peak_mib, peak_rss_mb=peak_mib * 1.048576,
                peak_sample_s=t_peak, map=int(m.group(2)), map_bytes_mib=int(m.group(3)),
                copies=int(m.group(4)), optimiser=int(m.group(5)), rasterizers=int(m.group(6)),
                keyframes=int(m.group(7)), heap_at_peak_mib=int(m.group(9)),
                heap_max_mib=max(int(x.group(9)) for x in lines),
                map_max=max(int(x.group(2)) for x in lines), frames=int(lines[-1].group(1)) + 1)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--build", type=Path, default=ROOT / "build")
    p.add_argument("--seconds", type=float, default=90.0)
    p.add_argument("--case", action="append", choices=sorted(CASES))
    p.add_argument("--reps", type=int, default=1)
    p.add_argument("--out", type=Path)
    p.add_argument("--keep", action="store_true")
    a = p.parse_args()
    work, temp = open_work_dir(a.out, "memory")
    results = []
    for case in a.case or ["defaults", "stride1", "full"]:
        for rep in range(a.reps):
            r = run_case(a, case, rep, work)
            results.append(r)
            print(f"{case} #{rep}: peak RSS {r['peak_rss_mib']:.0f} MiB = {r['peak_rss_mb']:.0f} MB "
                  f"at {r['peak_sample_s']:.0f} s, map {r['map']} (max {r['map_max']}), "
                  f"map-growing {r['map_bytes_mib']} MiB (copies {r['copies']} / optimiser "
                  f"{r['optimiser']} / rasterizers {r['rasterizers']} / keyframes "
                  f"{r['keyframes']}), heap in use {r['heap_at_peak_mib']} MiB there "
                  f"(max {r['heap_max_mib']}), {r['frames']} frames", flush=True)
    summary = {}
    for case in dict.fromkeys(r["case"] for r in results):
        peaks = [r["peak_rss_mb"] for r in results if r["case"] == case]
        summary[case] = dict(median_peak_mb=statistics.median(peaks), peaks_mb=peaks,
                             within_target=statistics.median(peaks) <= TARGET_MB)
        print(f"{case}: median peak {summary[case]['median_peak_mb']:.0f} MB "
              f"(target {TARGET_MB:.0f} MB: {'met' if summary[case]['within_target'] else 'missed'})")
    (work / "memory.json").write_text(json.dumps(dict(results=results, summary=summary), indent=1))
    print(f"# {work / 'memory.json'}")
    close_work_dir(work, temp, a.keep)


if __name__ == "__main__":
    main()
