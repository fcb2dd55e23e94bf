#!/usr/bin/env python3
"""Generates the Python bus types of the interop clients into one folder (build time):
  idlc -l py -f case-sensitive -x final   for every idl/dds/*.idl (Python cyclonedds 0.10.2)
  lcm-gen -p                               for every idl/lcm/*.lcm (PyPI lcm)
then imports every generated module, so a generator that failed quietly fails the build
(idlc exits 0 when it cannot load its Python back end). Run with the Python that has
cyclonedds 0.10.2: idlc finds the back end through `python3 -m cyclonedds.__idlc__` on PATH."""

import argparse
import os
import pkgutil
import shutil
import subprocess
import sys
from pathlib import Path


def run(cmd: list[str], env: dict[str, str], cwd: Path) -> None:
    proc = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    # idlc reports a missing back end on stderr and still exits 0.
    if proc.returncode != 0 or "cannot load generator" in proc.stderr:
        sys.exit(f"gen_types: {' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout}{proc.stderr}")


def import_all(out: Path) -> int:
    sys.path.insert(0, str(out))
    count = 0
    for info in pkgutil.walk_packages([str(out)]):
        __import__(info.name)
        count += 1
    return count


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--idlc", required=True)
    parser.add_argument("--lcm-gen", required=True)
    parser.add_argument("--out", required=True, help="emptied, then filled with the packages")
    parser.add_argument("--stamp", required=True, help="touched on success")
    parser.add_argument("--idl", nargs="*", default=[])
    parser.add_argument("--lcm", nargs="*", default=[])
    args = parser.parse_args()

    out = Path(args.out)
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    # This interpreter's bin folder first (not resolved: a venv's python3 is a symlink).
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    # One file at a time: idlc merges the modules' __init__.py through .idlpy_manifest files.
    # Its Python back end ignores -o and writes into the working directory.
    for idl in args.idl:
        idl = str(Path(idl).resolve())
        run([args.idlc, "-l", "py", "-f", "case-sensitive", "-x", "final",
             "-I", str(Path(idl).parent), idl], env, out)
        stem = Path(idl).stem
        if not list(out.rglob(f"_{stem}.py")):
            sys.exit(f"gen_types: idlc produced no _{stem}.py for {idl}")
    if args.lcm:
        run([args.lcm_gen, "-p", "--ppath", str(out)] + [str(Path(p).resolve()) for p in args.lcm],
            env, out)
    modules = import_all(out)
    Path(args.stamp).write_text(f"{modules} modules\n")
    print(f"gen_types: {len(args.idl)} idl, {len(args.lcm)} lcm files -> {modules} modules in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
