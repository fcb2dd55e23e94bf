#!/usr/bin/env python3
"""Startup and footprint: time from starting `splatmapd` to its first published pose, the
binaries' sizes, and the Debian package's installed size.

  bench_startup.py [--build DIR] [--runs N] [--deb FILE]

Each run starts the daemon on the synthetic source (live-paced, the shipped pipeline defaults),
DDS on loopback (deploy/cyclonedds/loopback.xml), LCM into a file:// log, and stops it with
SIGINT once the log holds a pose. The LCM log stamps every event with the time it was written
(microseconds since the epoch), so:
  first pose   first SPLATMAP_POSE event - the time just before the process was started
  ready        the daemon's "ready:" log line (config read, buses and source open)
Medians over the runs. Sizes: the executables as built (with debug info: RelWithDebInfo) and
stripped (`strip -o`, what the package installs); the package's Installed-Size field
(`dpkg-deb -f`) when --deb names one or the build dir holds one. Standard library only.
"""
import argparse
import os
import signal
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_daemon import hold_test_domain, log_time  # same directory

ROOT = Path(__file__).resolve().parents[2]
LCM_SYNC = 0xEDA1DA01


def first_event(lcmlog, channel):
    """Write time (s since the epoch) of the first event on `channel`, or None."""
    data, pos = lcmlog.read_bytes() if lcmlog.exists() else b"", 0
    while pos + 28 <= len(data):
        sync, _, utime, clen, dlen = struct.unpack_from(">IqqiI", data, pos)
        if sync != LCM_SYNC:
            return None
        if data[pos + 28:pos + 28 + clen].decode() == channel:
            return utime / 1e6
        pos += 28 + clen + dlen
    return None


def one_run(a, rep, work):
    d = work / f"run{rep}"
    d.mkdir(parents=True)
    (d / "splatmapd.yaml").write_text(f"""source:
  spec: "synthetic"
bus:
  dds:
    domain_id: {hold_test_domain()}
  lcm:
    url: "file://{d / 'bus.lcmlog'}?mode=w"
snapshots:
  state_dir: "{d / 'state'}"
logging:
  sink: "console"
""")
    env = {**os.environ,
           "CYCLONEDDS_URI": f"file://{ROOT / 'deploy' / 'cyclonedds' / 'loopback.xml'}"}
    log = open(d / "daemon.log", "w")
    t0 = time.time()
    proc = subprocess.Popen([str(a.build / "service" / "splatmapd"), "--config",
                             str(d / "splatmapd.yaml")], stdout=log, stderr=subprocess.STDOUT,
                            env=env)
    pose = None
    while pose is None and time.time() - t0 < a.timeout and proc.poll() is None:
        time.sleep(0.02)
        pose = first_event(d / "bus.lcmlog", "SPLATMAP_POSE")
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=60)
    log.close()
    if pose is None:
        sys.exit(f"run {rep}: no pose within {a.timeout} s:\n{(d / 'daemon.log').read_text()[-2000:]}")
    ready = next((log_time(l) for l in (d / "daemon.log").read_text().splitlines()
                  if "] ready: " in l), None)
    return pose - t0, (ready.timestamp() - t0) if ready else float("nan")


def size_mb(path):
    return path.stat().st_size / 1e6


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--build", type=Path, default=ROOT / "build", help="CMake build dir")
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--deb", type=Path, help="package to report (default: the build dir's)")
    p.add_argument("--timeout", type=float, default=60, help="seconds to wait for a pose")
    a = p.parse_args()
    a.build = a.build.resolve()
    with tempfile.TemporaryDirectory(prefix="splatmap_bench_startup_") as tmp:
        runs = [one_run(a, rep, Path(tmp)) for rep in range(a.runs)]
        print(f"# bench_startup: {a.runs} runs, {os.cpu_count()} CPUs, load average "
              f"{os.getloadavg()[0]:.2f}")
        print(f"start -> ready:      median {statistics.median(r[1] for r in runs):.3f} s "
              f"(runs {', '.join(f'{r[1]:.3f}' for r in runs)})")
        print(f"start -> first pose: median {statistics.median(r[0] for r in runs):.3f} s "
              f"(runs {', '.join(f'{r[0]:.3f}' for r in runs)})")
        for name in ("splatmapd", "splatmap"):
            exe = a.build / "service" / name
            stripped = Path(tmp) / f"{name}.stripped"
            subprocess.run(["strip", "-o", str(stripped), str(exe)], check=True)
            needed = subprocess.run(["readelf", "-d", str(exe)], capture_output=True,
                                    text=True).stdout
            libs = [l.split("[")[1].rstrip("]") for l in needed.splitlines() if "NEEDED" in l]
            print(f"{name}: {size_mb(exe):.1f} MB built, {size_mb(stripped):.2f} MB stripped; "
                  f"needs {' '.join(libs)}")
    debs = [a.deb] if a.deb else sorted(a.build.glob("*.deb"))
    for deb in debs:
        f = subprocess.run(["dpkg-deb", "-f", str(deb), "Installed-Size", "Architecture"],
                           capture_output=True, text=True, check=True).stdout.split()
        print(f"{deb.name}: {size_mb(deb):.2f} MB file, Installed-Size {f[1]} KiB, {f[3]}")


if __name__ == "__main__":
    main()
