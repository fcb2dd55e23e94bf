#!/usr/bin/env python3
"""Deliberate-bug check (issues 11 and 13): applies each bug to the source, rebuilds, runs the test meant
to catch it, reports caught / NOT CAUGHT, and restores the source (also on Ctrl-C).

  tests/bench/check_mutants.py [--build DIR] [NAME ...]     (about 8 minutes on 2 cores)

Needs a configured build with tests (deploy/run-tests.sh). Do not edit the patched files while
it runs. Standard library only.
"""
import argparse
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# name, file, text, replacement, target, test binary (relative to the build dir), gtest filter
MUTANTS = [
    ("no-constant-velocity-prediction", "core/tracking/tracker.cpp",
     "  if (lost_ || dt_prev_s_ <= 0.0) return T_w_prev_;", "  return T_w_prev_;",
     "splatmap_test_pipeline", "tests/pipeline/splatmap_test_pipeline", "*FastMotion*"),
    ("doubled-predicted-velocity", "core/tracking/tracker.cpp",
     ".log() * ratio;", ".log() * (2.0 * ratio);",
     "splatmap_test_pipeline", "tests/pipeline/splatmap_test_pipeline", "*FastMotion*"),
    ("never-sampling-older-keyframes", "core/mapping/mapper.cpp",
     "  if (pick == Pick::kNewestFirst) {\n",
     "  if (pick == Pick::kNewestFirst) {\n    return window_.back();\n",
     "splatmap", "tests/pipeline/splatmap_test_defaults",
     "ShippedDefaults.SyntheticSceneFidelityWithItsIterations"),
    ("depth-blended-across-edges", "core/frame/processed_frame.cpp",
     "(hi - lo <= kBlockAgreeRel * lo) ? sum / static_cast<float>(n) : lo",
     "sum / static_cast<float>(n)", "test_core", "tests/core/test_core", "PrepareFrame*"),
    ("mapping-depth-loss-off", "core/mapping/mapper.cpp",
     "static_cast<float>(config_.depth_weight)}", "0.0f}",
     "splatmap_test_mapping", "tests/mapping/splatmap_test_mapping", "*OptimisedMapKeepsItsDepth*"),
    # Issue 13: each mask reaches its stage.
    ("mapping-loss-takes-the-tracking-mask", "core/mapping/mapper.cpp",
     "image_loss(render, kf.frame, kf.map_mask(),", "image_loss(render, kf.frame, kf.frame.weight,",
     "splatmap_test_masking", "tests/masking/splatmap_test_masking", "*TheMappingLossTakesMMap*"),
    ("expansion-without-the-geometric-mask", "core/masking/dynamic_masks.cpp",
     "    cv::multiply(sem, geo, out.expand);", "    sem.copyTo(out.expand);",
     "splatmap_test_masking", "tests/masking/splatmap_test_masking", "*ExpansionDoesNotSeed*"),
    ("semantic-mask-ignored", "core/pipeline/slam_pipeline.cpp",
     "  if (!m.enabled || !(prior_is_own || prior_)) {", "  if (true) {",
     "splatmap_test_masking", "tests/masking/splatmap_test_masking", "*MaskedPersonStaysOut*"),
    ("backtracking-views-not-stepped", "core/mapping/mapper.cpp",
     "    for (size_t k = 0; k < opt.active.size(); ++k) opt.active[k] |= render.visible[k];\n", "",
     "splatmap_test_masking", "tests/masking/splatmap_test_masking", "*BacktrackingViews*"),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("names", nargs="*")
    a = ap.parse_args()
    missed = 0
    for name, rel, old, new, target, binary, gfilter in MUTANTS:
        if a.names and name not in a.names:
            continue
        path = ROOT / rel
        src = path.read_text()
        if old not in src:
            sys.exit(f"{name}: the text to patch is no longer in {rel}; update this script")
        try:
            path.write_text(src.replace(old, new, 1))
            b = subprocess.run(["cmake", "--build", a.build, "--target", target],
                               capture_output=True, text=True)
            if b.returncode:
                print(f"{name}: build failed\n{b.stdout[-2000:]}")
                missed += 1
                continue
            r = subprocess.run([str(Path(a.build) / binary), f"--gtest_filter={gfilter}"],
                               capture_output=True, text=True)
            caught = r.returncode != 0
            missed += 0 if caught else 1
            print(f"{name:34s} {'caught' if caught else 'NOT CAUGHT'}  ({binary} {gfilter})",
                  flush=True)
        finally:
            path.write_text(src)
    subprocess.run(["cmake", "--build", a.build], capture_output=True)  # back to the real code
    sys.exit(1 if missed else 0)


if __name__ == "__main__":
    main()
