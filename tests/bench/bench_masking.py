#!/usr/bin/env python3
"""DynaLite masking on this pipeline (issue 13): `splatmap run --source synthetic` (offline,
mapping in turn, shipped defaults otherwise) with the walking person (`--moving-object`, ground-
truth masks) against the same trajectory without the person. Reports ATE, lost frames, ghost
residue (the final map at the estimated poses against the person-free scene, inside the person's
ground-truth mask; summary.json masking.ghost), mask IoU of the prior and of the keyframes'
expansion masks, peak and cumulative Gaussians, and the paper's Table IV ablation (w/o dilation,
w/o visibility, w/o decoupling, w/o backtracking), each in one run; then the walk-up scene
(`--person-approach`: the person walks up to the camera and fills most of the view) with and
without the circuit breaker, semantic prior none (the geometric mask alone).

  bench_masking.py [--build DIR] [--out DIR] [--frames N] [--only NAME ...]

Standard library only; writes OUT/bench_masking.json and prints a Markdown table.
"""
import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# name, source flags, masking YAML
RUNS = [
    ("static (no person)", [], ""),
    ("person, masking on (recording prior)", ["--moving-object"], ""),
    ("person, masking off", ["--moving-object"], "masking: {enabled: false}"),
    ("person, prior none (geometric + visibility)", ["--moving-object"],
     "masking: {semantic: none}"),
    ("person, prior hog", ["--moving-object"], "masking: {semantic: hog}"),
    ("ablation: w/o dilation", ["--moving-object"], "masking: {dilation_px: 0}"),
    ("ablation: w/o visibility", ["--moving-object"], "masking: {visibility: false}"),
    ("ablation: w/o decoupling", ["--moving-object"], "masking: {decoupled: false}"),
    ("ablation: w/o backtracking", ["--moving-object"], "masking: {backtrack_keyframes: 0}"),
    ("walk-up, prior none, breaker on", ["--person-approach"], "masking: {semantic: none}"),
    ("walk-up, prior none, breaker off", ["--person-approach"],
     "masking: {semantic: none, tau_break: 1.0}"),
    ("walk-up, recording prior", ["--person-approach"], ""),
]


def run(cli, flags, yaml, out, frames):
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(yaml + "\n")
    cmd = [str(cli), "run", "--source", "synthetic", "--frames", str(frames), "--sync-mapping",
           "--progress-s", "0", "--config", str(out / "config.yaml"), "--out", str(out)] + flags
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        print(" ".join(cmd), p.stdout[-2000:], p.stderr[-2000:], file=sys.stderr)
        return None
    s = json.loads((out / "summary.json").read_text())
    s["bench_wall_s"] = time.time() - t0
    return s


def fmt(v, spec):
    return "-" if v is None else format(v, spec)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--out", default="/tmp/bench_masking")
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--only", nargs="*", help="substrings of run names")
    a = ap.parse_args()
    cli = Path(a.build) / "service" / "splatmap"
    rows = []
    for i, (name, flags, yaml) in enumerate(RUNS):
        if a.only and not any(o in name for o in a.only):
            continue
        s = run(cli, flags, yaml, Path(a.out) / f"run{i}", a.frames)
        if s is None:
            rows.append(dict(name=name, failed=True))
            continue
        m = s.get("masking", {})
        g = m.get("ghost") or {}
        rows.append(dict(
            name=name, ate_cm=100 * s["ate"]["rmse_m"] if s["ate"] else None,
            lost=s["lost_frames"], psnr=(s["psnr_db"] or {}).get("all"),
            ghost_pct=None if g.get("ghost_residue") is None else 100 * g["ghost_residue"],
            floor_pct=None if g.get("background_differs") is None
            else 100 * g["background_differs"],
            prior_iou=m.get("prior_iou"), mask_iou=m.get("mask_iou"),
            masked=m.get("mean_masked_fraction"), trips=m.get("breaker_trips"),
            peak=s["map"]["peak_gaussians"], cumulative=s["map"]["cumulative_gaussians"],
            iters=s["mapping_iterations_per_keyframe"]["mean"], fps=s["fps"]))
        print(f"{name}: done in {s['bench_wall_s']:.0f} s", file=sys.stderr)
    Path(a.out).mkdir(parents=True, exist_ok=True)
    (Path(a.out) / "bench_masking.json").write_text(json.dumps(rows, indent=2))
    print("| run | ATE cm | lost | PSNR dB | ghost % | elsewhere % | prior IoU | mask IoU | "
          "masked | breaker trips | peak G | cumulative G (M) | it/kf | fps |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if r.get("failed"):
            print(f"| {r['name']} | failed |")
            continue
        print(f"| {r['name']} | {fmt(r['ate_cm'], '.2f')} | {r['lost']} | {fmt(r['psnr'], '.2f')} "
              f"| {fmt(r['ghost_pct'], '.2f')} | {fmt(r['floor_pct'], '.2f')} "
              f"| {fmt(r['prior_iou'], '.2f')} | {fmt(r['mask_iou'], '.2f')} "
              f"| {fmt(r['masked'], '.3f')} | {r['trips']} | {r['peak']} "
              f"| {r['cumulative'] / 1e6:.2f} | {r['iters']:.1f} | {r['fps']:.1f} |")
    static = next((r for r in rows if r["name"].startswith("static") and not r.get("failed")), None)
    on = next((r for r in rows if "masking on" in r["name"] and not r.get("failed")), None)
    if static and on and static["ate_cm"] and on["ate_cm"]:
        print(f"\nATE with masking / without the person: {on['ate_cm'] / static['ate_cm']:.2f} "
              f"(target <= 1.2); ghost residue {fmt(on['ghost_pct'], '.2f')} % (target <= 1 %)")


if __name__ == "__main__":
    main()
