#!/usr/bin/env python3
"""MASC's Table 4 on this pipeline: `splatmap run` (offline, mapping in turn, shipped defaults)
uncapped, then with map_budget.max_gaussians at RATIO (default 0.4) of the uncapped peak for each
compaction method (masc, kmeans, opacity, random); on the synthetic scene and the TUM and 7-Scenes
slices. Reports PSNR, SSIM, ATE, peak Gaussians, peak bytes, compaction runs and time, the loss
after / before each compaction, and checks the issue's targets (MASC <= 0.5 dB below uncapped and
better than every baseline, ATE within 5 %, peak <= cap). Then the cost of one compaction against
N (`splatmap compact` to 0.7 of maps subsampled from the largest uncapped map).

  bench_compaction.py [--build DIR] [--data DIR] [--out DIR] [--ratio R] [--only NAME ...]
                      [--synthetic-frames N] [--methods M ...]

Standard library only; writes OUT/bench_compaction.json.
"""
import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def run(cli, source, out, yaml, frames=None):
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(yaml)
    cmd = [str(cli), "run", "--source", source, "--sync-mapping", "--progress-s", "0",
           "--config", str(out / "config.yaml"), "--out", str(out)]
    if frames:
        cmd += ["--frames", str(frames)]
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        print(p.stdout[-2000:], p.stderr[-2000:], file=sys.stderr)
        return None
    s = json.loads((out / "summary.json").read_text())
    s["bench_wall_s"] = time.time() - t0
    return s


def row(name, method, s, cap):
    m, c = s["map"], s["compaction"]
    ms = c["ms"] or {}
    ratio = c["loss_after_over_before"] or {}
    return dict(sequence=name, method=method, cap=cap,
                psnr=(s["psnr_db"] or {}).get("all"), ssim=(s["ssim"] or {}).get("all"),
                ate_cm=100 * s["ate"]["rmse_m"] if s["ate"] else None,
                lost=s["lost_frames"], peak=m["peak_gaussians"], final=m["final_gaussians"],
                peak_mb=m["peak_bytes"] / 2**20, runs=c["runs"], ms_median=ms.get("median"),
                ms_max=ms.get("max"), loss_ratio_max=ratio.get("max"), fps=s["fps"])


def fmt(v, spec):
    return "-" if v is None else format(v, spec)


def compaction_cost(cli, big_map, out):
    """Time of one `splatmap compact --ratio 0.7` against N (maps subsampled at random)."""
    rows = []
    n_big = None
    for frac in (0.125, 0.25, 0.5, 1.0):
        src = big_map
        if frac < 1.0:
            src = out / f"sub_{frac}.ply"
            subprocess.run([str(cli), "compact", str(big_map), str(src), "--ratio", str(frac),
                            "--method", "random"], check=True, capture_output=True)
        for method in ("masc", "kmeans"):
            p = subprocess.run([str(cli), "compact", str(src), str(out / "c.ply"), "--ratio", "0.7",
                                "--method", method], capture_output=True, text=True, check=True)
            m = re.search(r": (\d+) -> (\d+) Gaussians .* in (\d+) ms", p.stdout + p.stderr)
            rows.append(dict(method=method, n=int(m.group(1)), out=int(m.group(2)),
                             ms=float(m.group(3))))
            n_big = n_big or int(m.group(1))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    ap.add_argument("--out", default="/tmp/bench_compaction")
    ap.add_argument("--ratio", type=float, default=0.4)
    ap.add_argument("--synthetic-frames", type=int, default=300)
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--methods", nargs="*", default=["masc", "kmeans", "opacity", "random"])
    a = ap.parse_args()
    cli = Path(a.build) / "service" / "splatmap"
    out = Path(a.out)
    data = Path(a.data)
    sequences = [("synthetic", "synthetic", a.synthetic_frames)]
    for name in ("tum_fr1_rpy_f200-299", "7scenes_redkitchen_f150-199_png"):
        if (data / name).is_dir():
            sequences.append((name, "tum:" + str(data / name), None))
    if a.only:
        sequences = [s for s in sequences if s[0] in a.only]
    rows, checks = [], []
    biggest = None
    for name, source, frames in sequences:
        base = run(cli, source, out / name / "uncapped", "map_budget:\n  max_gaussians: 0\n", frames)
        if base is None:
            print(f"{name}: uncapped run failed", file=sys.stderr)
            continue
        peak = base["map"]["peak_gaussians"]
        if biggest is None or peak > biggest[0]:
            biggest = (peak, out / name / "uncapped" / "map.ply")
        cap = int(a.ratio * peak)
        rows.append(row(name, "uncapped", base, 0))
        by = {}
        for method in a.methods:
            yaml = f"map_budget:\n  max_gaussians: {cap}\ncompaction:\n  method: {method}\n"
            s = run(cli, source, out / name / method, yaml, frames)
            if s is None:
                print(f"{name} {method}: run failed", file=sys.stderr)
                continue
            r = row(name, method, s, cap)
            rows.append(r)
            by[method] = r
        if "masc" in by:
            m, b = by["masc"], rows[[r["sequence"] for r in rows].index(name)]
            checks.append((f"{name}: MASC PSNR >= uncapped - 0.5 dB",
                           m["psnr"] is not None and m["psnr"] >= b["psnr"] - 0.5,
                           f"{fmt(m['psnr'], '.2f')} vs {fmt(b['psnr'], '.2f')}"))
            others = [by[k]["psnr"] for k in by if k != "masc" and by[k]["psnr"] is not None]
            checks.append((f"{name}: MASC PSNR above every baseline",
                           bool(others) and m["psnr"] > max(others),
                           f"{fmt(m['psnr'], '.2f')} vs best baseline {fmt(max(others) if others else None, '.2f')}"))
            checks.append((f"{name}: MASC ATE within 5 % of uncapped",
                           m["ate_cm"] is not None and m["ate_cm"] <= 1.05 * b["ate_cm"],
                           f"{fmt(m['ate_cm'], '.2f')} vs {fmt(b['ate_cm'], '.2f')} cm"))
        for method, r in by.items():
            checks.append((f"{name} {method}: peak <= cap", r["peak"] <= cap, f"{r['peak']} <= {cap}"))
    print(f"\n{'sequence':32} {'method':9} {'cap':>7} {'PSNR':>6} {'SSIM':>6} {'ATE cm':>7} "
          f"{'lost':>4} {'peak':>7} {'final':>7} {'peak MB':>8} {'runs':>4} {'ms med':>7} "
          f"{'ms max':>7} {'loss a/b':>8} {'fps':>5}")
    for r in rows:
        print(f"{r['sequence']:32} {r['method']:9} {r['cap']:>7} {fmt(r['psnr'], '6.2f')} "
              f"{fmt(r['ssim'], '6.3f')} {fmt(r['ate_cm'], '7.2f')} {r['lost']:>4} {r['peak']:>7} "
              f"{r['final']:>7} {r['peak_mb']:8.1f} {r['runs']:>4} {fmt(r['ms_median'], '7.0f')} "
              f"{fmt(r['ms_max'], '7.0f')} {fmt(r['loss_ratio_max'], '8.3f')} {r['fps']:5.1f}")
    cost = compaction_cost(cli, biggest[1], out) if biggest else []
    if cost:
        print(f"\n{'compaction cost':16} {'N':>8} {'-> N':>8} {'ms':>7}")
        for c in cost:
            print(f"{c['method']:16} {c['n']:>8} {c['out']:>8} {c['ms']:7.0f}")
    print()
    for what, ok, detail in checks:
        print(f"{'PASS' if ok else 'FAIL'}  {what}: {detail}")
    (out / "bench_compaction.json").write_text(json.dumps(dict(rows=rows, cost=cost, checks=[
        dict(what=w, ok=o, detail=d) for w, o, d in checks]), indent=2))


if __name__ == "__main__":
    main()
