#!/usr/bin/env python3
"""One-core profile benchmark: `splatmap run --realtime` on the TUM slice and the synthetic scene,
with deploy/config/low-power.yaml pinned to one core (`taskset -c 0`), beside the shipped
defaults on two cores; reports the tracked fraction, dropped frames, ATE and PSNR.

  bench_low_power.py [--build DIR] [--data DIR] [--frames N] [--out DIR] [--keep]

Real-time mode: frames are released at their timestamps (30 Hz) and, when tracking falls
behind, the oldest waiting frame is dropped, as the daemon does with a live camera. The profile's
`pipeline:` block is passed as the pipeline config (the CLI takes the pipeline part of a daemon
file); its `runner:` keys are the daemon's and do not apply here. Render quality (PSNR) is
evaluated after the run (`--eval-every 5`: every 5th frame and every keyframe), so it takes no
CPU from tracking. The synthetic source renders each 640x480 frame on the CPU on the same core
(a camera driver costs far less), so the one-core synthetic figures are pessimistic.

Figures per run (summary.json):
  read, dropped, tracked, lost   runner counters
  tracked %                      (tracked - lost) / (read - dropped): of the frames it keeps
  ATE                            RMSE over the tracked frames (SE(3) Umeyama), cm
  PSNR                           dB over the evaluated frames, whole image
  fps                            tracked frames per second of wall time
Target (issue 15): one core tracks >= 95 % of the frames it keeps on the TUM slice, ATE <= 2.5 cm.
Standard library only.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from bench_daemon import close_work_dir, open_work_dir  # same directory

ROOT = Path(__file__).resolve().parents[2]
PROFILE = ROOT / "deploy" / "config" / "low-power.yaml"
TUM_SLICE = "tum_fr1_rpy_f200-299"


def pipeline_block(profile):
    """The `pipeline:` block of a daemon config, dedented into a pipeline config."""
    out, inside = [], False
    for line in profile.read_text().splitlines():
        if line and not line[0].isspace() and not line.startswith("#"):
            inside = line.startswith("pipeline:")
            continue
        if inside and line.strip() and not line.lstrip().startswith("#"):
            if not line.startswith("  "):
                sys.exit(f"{profile}: pipeline block not indented by 2: {line!r}")
            out.append(line[2:])
    if not out:
        sys.exit(f"{profile}: no pipeline: block")
    return "\n".join(out) + "\n"


def run(a, name, source, config, pin, work):
    out = work / name
    cmd = ["taskset", "-c", "0"] if pin else []
    cmd += [str(a.build / "service" / "splatmap"), "run", "--source", source, "--realtime",
            "--frames", str(a.frames), "--progress-s", "0", "--out", str(out)]
    if config:
        cmd += ["--config", str(config)]
    with open(work / f"{name}.log", "w") as log:
        proc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, timeout=a.timeout)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} exited {proc.returncode}:\n"
                 f"{(work / f'{name}.log').read_text()[-2000:]}")
    s = json.loads((out / "summary.json").read_text())
    r = s["runner"]
    kept = r["frames_read"] - r["frames_dropped"]
    return dict(name=name, read=r["frames_read"], dropped=r["frames_dropped"],
                tracked=r["frames_tracked"], lost=r["lost_frames"],
                tracked_fraction=(r["frames_tracked"] - r["lost_frames"]) / max(kept, 1),
                ate_cm=100 * s["ate"]["rmse_m"] if s.get("ate") else float("nan"),
                psnr_db=s["psnr_db"]["all"] if s.get("psnr_db") else float("nan"),
                fps=s["fps"], peak_rss_mb=s["peak_rss_mb"], width=s["processing"]["width"],
                map=s["map_size"])


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--build", type=Path, default=ROOT / "build", help="CMake build dir")
    p.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data",
                   help="folder with the TUM slice")
    p.add_argument("--frames", type=int, default=300, help="synthetic frames per run (30 Hz)")
    p.add_argument("--out", type=Path, help="work dir (default: a temp dir, removed)")
    p.add_argument("--keep", action="store_true", help="keep the work dir (logs, outputs)")
    p.add_argument("--timeout", type=float, default=900, help="seconds per run")
    a = p.parse_args()
    a.build = a.build.resolve()
    tum = a.data.resolve() / TUM_SLICE
    if not tum.is_dir():
        sys.exit(f"no TUM slice at {tum} (--data)")
    if shutil.which("taskset") is None:
        sys.exit("taskset missing (util-linux)")
    work, temp = open_work_dir(a.out, "bench_low_power")
    flat = work / "low-power-pipeline.yaml"
    flat.write_text(pipeline_block(PROFILE))
    load0 = os.getloadavg()
    rows = []
    for src_name, source in (("tum", f"tum:{tum}"), ("synthetic", "synthetic")):
        for prof, config, pin in (("default-2core", None, False), ("low-power-1core", flat, True)):
            rows.append(run(a, f"{src_name}_{prof}", source, config, pin, work))
            r = rows[-1]
            print(f"# {r['name']}: {100 * r['tracked_fraction']:.1f} % tracked, "
                  f"{r['dropped']} dropped, ATE {r['ate_cm']:.2f} cm", file=sys.stderr, flush=True)
    print(f"# bench_low_power: {PROFILE.name} pinned to CPU 0 vs the defaults on "
          f"{os.cpu_count()} CPUs, real time (30 Hz); load average {load0[0]:.2f} before")
    print(f"{'run':<26} {'width':>5} {'read':>5} {'dropped':>7} {'tracked':>7} {'lost':>5} "
          f"{'tracked_%':>9} {'ATE_cm':>7} {'PSNR_dB':>7} {'fps':>5} {'map':>6} {'RSS_MB':>6}")
    for r in rows:
        print(f"{r['name']:<26} {r['width']:>5} {r['read']:>5} {r['dropped']:>7} "
              f"{r['tracked']:>7} {r['lost']:>5} {100 * r['tracked_fraction']:>9.1f} "
              f"{r['ate_cm']:>7.2f} {r['psnr_db']:>7.2f} {r['fps']:>5.1f} {r['map']:>6} "
              f"{r['peak_rss_mb']:>6.0f}")
    one = next(r for r in rows if r["name"] == "tum_low-power-1core")
    ok = one["tracked_fraction"] >= 0.95 and one["ate_cm"] <= 2.5
    print(f"target: one core, TUM slice: >= 95 % of kept frames tracked and ATE <= 2.5 cm: "
          f"{100 * one['tracked_fraction']:.1f} %, {one['ate_cm']:.2f} cm: "
          f"{'PASS' if ok else 'FAIL'}")
    (work / "bench_low_power.json").write_text(json.dumps(rows, indent=2))
    close_work_dir(work, temp, a.keep)


if __name__ == "__main__":
    main()
