#!/usr/bin/env python3
"""SLAM benchmark: `splatmap run` on every TUM-layout sequence in the data dir and on the synthetic
scene, next to Open3D's CPU tensor dense RGB-D SLAM (frame-to-model TSDF) when open3d imports.

  bench_slam.py [--data DIR] [--build DIR] [--out DIR] [--config FILE] [--only NAME ...]
                [--synthetic-frames N] [--no-open3d] [--no-splatmap] [--timeout S]

Prints one table with the issue's targets and PASS/FAIL, and writes OUT/bench_slam.json (all rows).
ATE of both systems comes from `splatmap eval ate` (Umeyama SE(3), RMSE). Standard library only;
the Open3D peer needs open3d (deploy/install-open3d.sh). A failing run is reported (stderr tail) and
the next row goes on.
"""
import argparse
import json
import math
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SYNTHETIC = "synthetic"
O3D_REF_7SCENES_CM = 0.55  # /work/shared/data/README.md; used when Open3D did not run here
# Open3D dense_slam.py defaults (examples/python/t_reconstruction_system/default_config.yml).
O3D = dict(voxel_size=3.0 / 512, block_resolution=16, block_count=40000, depth_min=0.1,
           depth_max=3.0, depth_diff=0.07, trunc_voxel_multiplier=8.0)


def read_camera_yaml(path):  # flat `key: number` lines; lists and comments ignored
    cam = {}
    for line in Path(path).read_text().splitlines():
        key, _, value = line.split("#")[0].partition(":")
        try:
            cam[key.strip()] = float(value)
        except ValueError:
            pass
    return cam


def read_associations(folder):  # [(t_rgb, rgb_path, depth_path)]
    rows = []
    for line in (folder / "associations.txt").read_text().splitlines():
        f = line.split()
        if len(f) >= 4 and not f[0].startswith("#"):
            rows.append((f[0], folder / f[1], folder / f[3]))
    return rows


def quat_xyzw(R):  # 3x3 rotation (nested indexable) -> unit quaternion [x, y, z, w]
    d = (R[0][0], R[1][1], R[2][2])
    w = math.sqrt(max(0.0, 1 + d[0] + d[1] + d[2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + d[0] - d[1] - d[2])) / 2, R[2][1] - R[1][2])
    y = math.copysign(math.sqrt(max(0.0, 1 - d[0] + d[1] - d[2])) / 2, R[0][2] - R[2][0])
    z = math.copysign(math.sqrt(max(0.0, 1 - d[0] - d[1] + d[2])) / 2, R[1][0] - R[0][1])
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return [x / n, y / n, z / n, w / n]


def open3d_worker(folder, out_dir):
    """Runs in a child process (clean peak RSS, a crash costs one row). Writes trajectory.txt
    (TUM, camera-to-world) and summary.json into out_dir."""
    import open3d as o3d
    cam = read_camera_yaml(folder / "camera.yaml")
    frames = read_associations(folder)
    depth_scale = cam.get("depth_factor", 5000.0)
    device = o3d.core.Device("CPU:0")
    K = o3d.core.Tensor([[cam["fx"], 0, cam["cx"]], [0, cam["fy"], cam["cy"]], [0, 0, 1]],
                        o3d.core.Dtype.Float64)
    T_w_c = o3d.core.Tensor.eye(4, o3d.core.Dtype.Float64)
    model = o3d.t.pipelines.slam.Model(O3D["voxel_size"], O3D["block_resolution"],
                                       O3D["block_count"], T_w_c, device)
    h, w = int(cam["height"]), int(cam["width"])
    input_frame = o3d.t.pipelines.slam.Frame(h, w, K, device)
    raycast_frame = o3d.t.pipelines.slam.Frame(h, w, K, device)
    poses, lost = [], 0
    start = time.perf_counter()
    for i, (_, rgb_path, depth_path) in enumerate(frames):
        input_frame.set_data_from_image("depth", o3d.t.io.read_image(str(depth_path)).to(device))
        input_frame.set_data_from_image("color", o3d.t.io.read_image(str(rgb_path)).to(device))
        if i > 0:
            try:
                result = model.track_frame_to_model(input_frame, raycast_frame, depth_scale,
                                                    O3D["depth_max"], O3D["depth_diff"])
                T_w_c = T_w_c @ result.transformation
            except RuntimeError:  # too few correspondences: keep the last pose
                lost += 1
        poses.append(T_w_c.cpu().numpy())
        model.update_frame_pose(i, T_w_c)
        model.integrate(input_frame, depth_scale, O3D["depth_max"], O3D["trunc_voxel_multiplier"])
        model.synthesize_model_frame(raycast_frame, depth_scale, O3D["depth_min"],
                                     O3D["depth_max"], O3D["trunc_voxel_multiplier"], False)
    wall_s = time.perf_counter() - start
    with open(out_dir / "trajectory.txt", "w") as f:
        for (t, _, _), T in zip(frames, poses):
            p, q = T[:3, 3].tolist(), quat_xyzw(T[:3, :3].tolist())
            f.write(t + " " + " ".join(f"{v:.9f}" for v in (*p, *q)) + "\n")
    summary = {"source": f"open3d:{folder}", "frames": len(frames), "lost_frames": lost,
               "wall_s": wall_s, "fps": len(frames) / wall_s,
               "map_size": int(model.voxel_grid.hashmap().size()),  # voxel blocks of 16^3
               "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")


def run(cmd, timeout):  # -> error text or None
    try:
        p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as err:
        return str(err)
    if p.returncode == 0:
        return None
    tail = "\n".join((p.stderr or p.stdout).strip().splitlines()[-15:])
    return f"exit {p.returncode}: {' '.join(map(str, cmd))}\n{tail}"


def eval_ate_cm(splatmap, gt, est):  # RMSE in cm via `splatmap eval ate --json`, or None
    p = subprocess.run([str(splatmap), "eval", "ate", "--json", str(gt), str(est)],
                       capture_output=True, text=True)
    if p.returncode != 0:
        print(f"  eval ate failed: {p.stderr.strip()}", file=sys.stderr)
        return None
    return 100.0 * json.loads(p.stdout)["rmse"]


def make_row(seq, system, out_dir, gt, splatmap, error):
    row = {"sequence": seq, "system": system, "out": str(out_dir), "error": error}
    summary_path = out_dir / "summary.json"
    if error is None and summary_path.exists():
        s = json.loads(summary_path.read_text())
        row.update({k: s.get(k) for k in ("frames", "keyframes", "lost_frames", "wall_s", "fps",
                                          "map_size", "peak_rss_mb", "timings_ms")})
        row["psnr_db"], row["ssim"] = s.get("psnr_db") or {}, s.get("ssim") or {}
        # The final refinement runs after the source ends (PSNR is of the refined map); fps is
        # the streaming rate, fps_with_refine counts the refinement's time too.
        refine = s.get("final_refine") or {}
        row["refine_s"] = refine.get("s", 0.0)
        if s.get("wall_s"):
            row["fps_with_refine"] = (s.get("frames") or 0) / (s["wall_s"] + row["refine_s"])
        ate = s.get("ate") or {}
        row["ate_rmse_cm"] = 100.0 * ate["rmse_m"] if ate.get("rmse_m") is not None else None
    elif error is None:
        row["error"] = f"{summary_path} missing"
    if row["error"] is None and row.get("ate_rmse_cm") is None and gt is not None \
            and (out_dir / "trajectory.txt").exists():
        row["ate_rmse_cm"] = eval_ate_cm(splatmap, gt, out_dir / "trajectory.txt")
    if row["error"]:
        print(f"  {system} on {seq} FAILED: {row['error']}", file=sys.stderr)
    return row


def targets(seq, o3d):  # {metric: (op, bound, label)} for splatmap rows; o3d: its row or None
    """Issue 11's targets. The frames/s target is a ratio to Open3D timed in the same run, so it
    is only checked when Open3D ran."""
    if seq == SYNTHETIC:
        return {"ate": ("<=", 0.3, "<=0.3"), "psnr": (">=", 32.0, ">=32")}
    t = {}
    if "fr1_rpy" in seq:
        t.update(ate=("<=", 1.5, "<=1.5"), psnr=(">=", 21.0, ">=21"))
        if o3d is not None and o3d.get("fps"):
            bound = 2.3 * o3d["fps"]
            t["fps"] = (">=", bound, f">={bound:.1f}(2.3x o3d)")
    if "7scenes" in seq:
        o3d_ate = o3d.get("ate_rmse_cm") if o3d is not None else None
        ref = o3d_ate if o3d_ate is not None else O3D_REF_7SCENES_CM
        t["ate"] = ("<=", ref, f"<={ref:.2f}(o3d{'' if o3d_ate is not None else ' ref'})")
        t["psnr"] = (">=", 21.0, ">=21")
    return t


def check(row, tgts):
    values = {"ate": row.get("ate_rmse_cm"), "fps": row.get("fps"),
              "psnr": (row.get("psnr_db") or {}).get("all")}
    row["checks"] = {}
    for metric, (op, bound, label) in tgts.items():
        v = values[metric]
        ok = isinstance(v, (int, float)) and {"<=": v <= bound, ">=": v >= bound,
                                                "<": v < bound}[op]
        row["checks"][metric] = {"target": label, "pass": ok}


def fmt(v, spec=".2f"):
    if v is None:
        return "-"
    try:
        return format(int(v) if spec == "d" else float(v), spec)
    except (TypeError, ValueError):
        return str(v)


def print_table(rows):
    head = ["sequence", "system", "frames", "ATE cm", "fps", "refine s", "fps w/ refine",
            "PSNR dB all/kf/nkf", "SSIM",
            "map size", "RSS MB", "ATE target", "fps target", "PSNR target"]
    lines = [head]
    for r in rows:
        p, c = r.get("psnr_db") or {}, r.get("checks") or {}
        cells = [r["sequence"], r["system"] + (" (failed)" if r["error"] else ""),
                 fmt(r.get("frames"), "d"), fmt(r.get("ate_rmse_cm")), fmt(r.get("fps"), ".1f"),
                 fmt(r.get("refine_s"), ".1f"), fmt(r.get("fps_with_refine"), ".1f"),
                 "/".join(fmt(p.get(k), ".1f") for k in ("all", "keyframes", "non_keyframes")),
                 fmt((r.get("ssim") or {}).get("all"), ".3f"), fmt(r.get("map_size"), "d"),
                 fmt(r.get("peak_rss_mb"), ".0f")]
        for m in ("ate", "fps", "psnr"):
            cells.append(f"{c[m]['target']} {'PASS' if c[m]['pass'] else 'FAIL'}" if m in c else "")
        lines.append(cells)
    widths = [max(len(str(line[i])) for line in lines) for i in range(len(head))]
    for n, line in enumerate(lines):
        print(" | ".join(str(x).ljust(wd) for x, wd in zip(line, widths)).rstrip())
        if n == 0:
            print("-+-".join("-" * wd for wd in widths))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    ap.add_argument("--build", type=Path, default=ROOT / "build")
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "bench")
    ap.add_argument("--config", type=Path, help="passed to `splatmap run --config`")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="folder names or synthetic")
    ap.add_argument("--synthetic-frames", type=int, help="`--max-frames N` for the synthetic run")
    ap.add_argument("--no-open3d", action="store_true", help="skip the Open3D peer")
    ap.add_argument("--no-splatmap", action="store_true", help="run only the Open3D peer")
    ap.add_argument("--timeout", type=float, default=3600, help="per run, s")
    ap.add_argument("--o3d-worker", nargs=2, type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.o3d_worker:
        return open3d_worker(*args.o3d_worker)

    splatmap = args.build / "service" / "splatmap"
    seqs = [(d.name, d) for d in sorted(args.data.iterdir()) if d.name != "evo_tum_trajectories"
            and (d / "groundtruth.txt").exists() and (d / "associations.txt").exists()]
    seqs.append((SYNTHETIC, None))
    if args.only:
        seqs = [s for s in seqs if s[0] in args.only]
    has_o3d = False
    if not args.no_open3d:
        try:
            import open3d  # noqa: F401
            has_o3d = True
        except ImportError:
            print("open3d not importable: Open3D rows skipped (deploy/install-open3d.sh)")

    rows = []
    for name, folder in seqs:
        gt = folder / "groundtruth.txt" if folder else None
        if not args.no_splatmap:
            print(f"splatmap run on {name} ...", flush=True)
            out_dir = args.out / name
            cmd = [splatmap, "run", "--source", f"tum:{folder}" if folder else SYNTHETIC,
                   "--out", out_dir]
            if args.config:
                cmd += ["--config", args.config]
            if folder is None and args.synthetic_frames:
                cmd += ["--max-frames", args.synthetic_frames]
            out_dir.mkdir(parents=True, exist_ok=True)
            (out_dir / "summary.json").unlink(missing_ok=True)  # no stale figures
            rows.append(make_row(name, "splatmap", out_dir, gt, splatmap, run(cmd, args.timeout)))
        if has_o3d and folder is not None:
            print(f"open3d dense SLAM on {name} ...", flush=True)
            out_dir = args.out / "open3d" / name
            out_dir.mkdir(parents=True, exist_ok=True)
            (out_dir / "summary.json").unlink(missing_ok=True)
            err = run([sys.executable, __file__, "--o3d-worker", folder, out_dir], args.timeout)
            rows.append(make_row(name, "open3d", out_dir, gt, splatmap, err))

    for r in rows:
        if r["system"] == "splatmap":
            o3d = next((o for o in rows if o["system"] == "open3d"
                        and o["sequence"] == r["sequence"] and not o["error"]), None)
            check(r, targets(r["sequence"], o3d))
    print()
    print_table(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_slam.json").write_text(json.dumps({"rows": rows}, indent=1) + "\n")
    print(f"\nwrote {args.out / 'bench_slam.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
