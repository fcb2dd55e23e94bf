#!/usr/bin/env python3
"""A long `splatmap run` on the synthetic scene under a memory cap, with RSS sampled every 2 s:
map size and tracking time per 500 frames, RSS after warm-up (median, range, linear slope), the
cap's figures from summary.json. Evaluation sampling is off (--eval-every 0: the CLI otherwise
keeps one image per sampled frame for the PSNR at the end, which grows with the run).

  bench_long_run.py [--build DIR] [--frames N] [--cap N] [--out DIR] [--warmup-s S]
"""
import argparse
import csv
import json
import statistics
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def rss_mb(pid):
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS"):
            return int(line.split()[1]) / 1024
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--frames", type=int, default=3000)
    ap.add_argument("--cap", type=int, default=40000)
    ap.add_argument("--out", default="/tmp/bench_long_run")
    ap.add_argument("--warmup-s", type=float, default=40.0)
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(f"map_budget:\n  max_gaussians: {a.cap}\n")
    cmd = [str(Path(a.build) / "service" / "splatmap"), "run", "--source", "synthetic", "--frames",
           str(a.frames), "--sync-mapping", "--progress-s", "60", "--eval-every", "0", "--config",
           str(out / "config.yaml"), "--out", str(out)]
    with open(out / "log.txt", "w") as log:
        p = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
        t0, samples = time.time(), []
        while p.poll() is None:
            try:
                samples.append((time.time() - t0, rss_mb(p.pid)))
            except OSError:
                pass
            time.sleep(2)
    if p.returncode != 0:
        raise SystemExit(f"splatmap run failed ({p.returncode}); see {out / 'log.txt'}")
    rows = list(csv.DictReader(open(out / "frames.csv")))
    sizes = [int(r["map_size"]) for r in rows]
    track = [float(r["track_ms"]) for r in rows]
    print(f"{'frames':>11} {'map median':>10} {'map max':>8} {'track ms':>8}")
    for b in range(0, len(rows), 500):
        print(f"{b:>5}-{min(b + 500, len(rows)) - 1:<5} {statistics.median(sizes[b:b + 500]):>10.0f} "
              f"{max(sizes[b:b + 500]):>8} {statistics.median(track[b:b + 500]):>8.1f}")
    print(f"track ms median: first 100 {statistics.median(track[:100]):.1f}, "
          f"last 100 {statistics.median(track[-100:]):.1f}")
    kept = [(t, r) for t, r in samples if r is not None and t > a.warmup_s]
    if len(kept) >= 3:
        ts, rs = [t for t, _ in kept], [r for _, r in kept]
        tm, rm = statistics.mean(ts), statistics.mean(rs)
        slope = sum((t - tm) * (r - rm) for t, r in kept) / sum((t - tm) ** 2 for t in ts)
        span = ts[-1] - ts[0]
        med = statistics.median(rs)
        print(f"RSS after {a.warmup_s:.0f} s: median {med:.0f} MB, {min(rs):.0f}-{max(rs):.0f} MB, "
              f"slope {slope:.4f} MB/s = {100 * slope * span / med:.1f} % over {span:.0f} s")
    s = json.loads((out / "summary.json").read_text())
    print(f"cap {a.cap}: peak {s['map']['peak_gaussians']}, final {s['map']['final_gaussians']}, "
          f"{s['compaction']['runs']} compactions (median {s['compaction']['ms']['median']:.0f} ms), "
          f"lost {s['lost_frames']}, ATE {100 * s['ate']['rmse_m']:.2f} cm, fps {s['fps']:.1f}")


if __name__ == "__main__":
    main()
