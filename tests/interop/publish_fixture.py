#!/usr/bin/env python3
"""A stand-in publisher for checking the interop clients without the daemon: Python cyclonedds
0.10.2 with the same idlc -l py types, QoS as splatmapd's DdsBus (service/bus/dds_bus.hpp).
  1. Publishes a map snapshot twice, latched (RELIABLE + TRANSIENT_LOCAL + KEEP_LAST 1 per chunk
     instance): version 1 with --gaussians, then version 2 with half as many Gaussians in fewer
     chunks, disposing the chunk instances version 2 no longer uses (as the daemon must).
  2. Writes --expect/snapshot.json for version 2 (the dds_client.py format), then prints
     "publish_fixture: ready" on stdout.
  3. Publishes PoseStamped on the pose topic (RELIABLE, KEEP_LAST 10) at --rate Hz for
     --seconds, appending each to --expect/poses.csv (the dds_client.py format, flushed).
Its topics carry no XTypes type information, like the daemon's (NO_TYPE_INFO); --with-type-info
announces it, as the Python binding does by default (and then a Cyclone 11 peer crashes it).
Deterministic: the same arguments publish the same values. Loopback DDS unless CYCLONEDDS_URI
is set."""

import argparse
import csv
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

from interop_common import (SNAPSHOT_ARRAYS, add_types_path, array_summary, floats_per_gaussian,
                            use_loopback_unless_set)


def make_map(n: int, sh_degree: int, seed: int) -> dict:
    """Random Gaussians in the PLY conventions, float32 ([n, k] arrays, opacity [n])."""
    import numpy as np

    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4)).astype(np.float32)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    arrays = {"means": rng.uniform(-2, 2, (n, 3)), "log_scales": rng.uniform(-5, -2, (n, 3)),
              "quats": q, "opacity_logits": rng.normal(size=n), "sh_dc": rng.normal(size=(n, 3)),
              "sh_rest": rng.normal(scale=0.1, size=(n, floats_per_gaussian("sh_rest", sh_degree)))}
    return {k: np.asarray(v, dtype=np.float32) for k, v in arrays.items()}


def chunk_messages(arrays: dict, version: int, sh_degree: int, per_chunk: int):
    from builtin_interfaces.msg.dds_ import Time_
    from splatmap.msg import MapSnapshotChunk

    n = len(arrays["opacity_logits"])
    starts = list(range(0, n, per_chunk)) or [0]
    for index, first in enumerate(starts):
        part = {k: a[first:first + per_chunk].reshape(-1).tolist() for k, a in arrays.items()}
        yield MapSnapshotChunk(chunk_index=index, version=version, stamp=Time_(sec=version, nanosec=0),
                               frame_id="map", chunk_count=len(starts), total_gaussians=n,
                               first_gaussian=first, sh_degree=sh_degree, **part)


def pose_message(i: int, rate_hz: float):
    """Pose i: a slow arc, rotating about z (values exactly reproducible)."""
    from builtin_interfaces.msg.dds_ import Time_
    from geometry_msgs.msg.dds_ import Point_, Pose_, PoseStamped_, Quaternion_
    from std_msgs.msg.dds_ import Header_

    t_ns = 1_000_000_000_000 + round(i * 1e9 / rate_hz)
    yaw = 0.01 * i
    return PoseStamped_(
        header=Header_(stamp=Time_(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000),
                       frame_id="map"),
        pose=Pose_(position=Point_(x=math.cos(yaw), y=math.sin(yaw), z=0.001 * i),
                   orientation=Quaternion_(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))))


def without_type_info(*data_types) -> None:
    """What idlc's NO_TYPE_INFO does for the daemon's C types: the topic announces no XTypes type
    information (the Python binding builds it in fill_type_data; left empty, its C layer attaches
    none), so a Cyclone 11 peer's type lookup cannot crash this 0.10.2 publisher."""
    for t in data_types:
        t.__idl__.fill_type_data = lambda: None


def open_writers(args):
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration
    from geometry_msgs.msg.dds_ import PoseStamped_
    from splatmap.msg import MapSnapshotChunk

    if not args.with_type_info:
        without_type_info(PoseStamped_, MapSnapshotChunk)
    reliable = Policy.Reliability.Reliable(duration(seconds=1))
    latched = Qos(reliable, Policy.Durability.TransientLocal, Policy.History.KeepLast(1),
                  Policy.DurabilityService(cleanup_delay=0, history=Policy.History.KeepLast(1),
                                           max_samples=-1, max_instances=-1,
                                           max_samples_per_instance=-1))
    dp = DomainParticipant(args.domain)
    pose_writer = DataWriter(dp, Topic(dp, args.pose_topic, PoseStamped_),
                             qos=Qos(reliable, Policy.History.KeepLast(10)))
    snap_writer = DataWriter(dp, Topic(dp, args.snapshot_topic, MapSnapshotChunk), qos=latched)
    return dp, pose_writer, snap_writer


def publish_snapshots(args, snap_writer, expect: Path) -> None:
    sizes = [args.gaussians, args.gaussians // 2]
    previous = 0
    for version, n in enumerate(sizes, start=1):
        arrays = make_map(n, args.sh_degree, seed=version)
        chunks = list(chunk_messages(arrays, version, args.sh_degree, args.chunk))
        for c in chunks:
            snap_writer.write(c)
        for stale in range(len(chunks), previous):  # dispose needs only the key
            snap_writer.dispose(dataclasses.replace(chunks[0], chunk_index=stale))
        previous = len(chunks)
    summary = {"version": len(sizes), "chunk_count": previous, "total_gaussians": sizes[-1],
               "sh_degree": args.sh_degree, "frame_id": "map",
               "stamp": {"sec": len(sizes), "nanosec": 0},
               "arrays": {k: dict(shape=list(a.shape), **array_summary(a))
                          for k, a in arrays.items()}}
    assert list(summary["arrays"]) == list(SNAPSHOT_ARRAYS)
    (expect / "snapshot.json").write_text(json.dumps(summary, indent=1) + "\n")


def publish_poses(args, pose_writer, expect: Path) -> int:
    period = 1.0 / args.rate
    end = time.monotonic() + args.seconds
    count = 0
    with (expect / "poses.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["sec", "nanosec", "frame_id", "x", "y", "z", "qx", "qy", "qz", "qw"])
        next_t = time.monotonic()
        while time.monotonic() < end:
            p = pose_message(count, args.rate)
            pose_writer.write(p)
            pos, q = p.pose.position, p.pose.orientation
            w.writerow([p.header.stamp.sec, p.header.stamp.nanosec, p.header.frame_id,
                        repr(pos.x), repr(pos.y), repr(pos.z),
                        repr(q.x), repr(q.y), repr(q.z), repr(q.w)])
            f.flush()
            count += 1
            next_t += period
            time.sleep(max(0.0, next_t - time.monotonic()))  # pacing, not synchronisation
    return count


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--types", required=True)
    parser.add_argument("--expect", required=True, help="folder for the expected outputs")
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument("--gaussians", type=int, default=1000, help="version 1 (version 2: half)")
    parser.add_argument("--sh-degree", type=int, default=1)
    parser.add_argument("--chunk", type=int, default=300, help="Gaussians per chunk")
    parser.add_argument("--rate", type=float, default=50.0, help="poses per second")
    parser.add_argument("--seconds", type=float, default=20.0, help="how long to publish poses")
    parser.add_argument("--pose-topic", default="rt/splatmap/pose")
    parser.add_argument("--snapshot-topic", default="splatmap/map_snapshot")
    parser.add_argument("--with-type-info", action="store_true",
                        help="announce XTypes type information (a Cyclone 11 peer crashes it)")
    args = parser.parse_args()
    use_loopback_unless_set()
    add_types_path(args.types)
    expect = Path(args.expect)
    expect.mkdir(parents=True, exist_ok=True)

    _dp, pose_writer, snap_writer = open_writers(args)
    publish_snapshots(args, snap_writer, expect)
    print("publish_fixture: ready", flush=True)
    count = publish_poses(args, pose_writer, expect)
    print(f"publish_fixture: {count} poses, snapshot version 2 of {args.gaussians // 2} Gaussians")
    return 0


if __name__ == "__main__":
    sys.exit(main())
