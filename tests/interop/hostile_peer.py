#!/usr/bin/env python3
"""Hostile DDS peers of splatmapd for tests (run_hostile_peers_check.py), Python cyclonedds
0.10.2 on loopback:
  --stuck   one participant with RELIABLE readers of the pose, status, map points and snapshot
            topics that never read: KEEP_ALL with a 4-sample resource limit, so their caches
            fill and they stop acknowledging;
  --churn   a participant (with a pose and a snapshot reader) created and deleted every
            --period seconds, over and over.
Runs --seconds, prints "hostile_peer: <mode> listening" once started, then exits 0."""

import argparse
import sys
import time

from interop_common import add_types_path, use_loopback_unless_set


def readers(dp, keep_all: bool):
    from cyclonedds.core import Policy, Qos
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration
    from geometry_msgs.msg.dds_ import PoseStamped_
    from sensor_msgs.msg.dds_ import PointCloud2_
    from splatmap.msg import MapSnapshotChunk, Status

    reliable = Policy.Reliability.Reliable(duration(seconds=1))
    if keep_all:
        qos = Qos(reliable, Policy.History.KeepAll,
                  Policy.ResourceLimits(max_samples=4, max_instances=4,
                                        max_samples_per_instance=4))
    else:
        qos = Qos(reliable, Policy.History.KeepLast(1))
    latched = Qos(reliable, Policy.Durability.TransientLocal, Policy.History.KeepLast(1))
    topics = [("rt/splatmap/pose", PoseStamped_, qos), ("splatmap/status", Status, qos),
              ("rt/splatmap/map_points", PointCloud2_, latched),
              ("splatmap/map_snapshot", MapSnapshotChunk, latched)]
    return [DataReader(dp, Topic(dp, name, t), qos=q) for name, t, q in topics]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--types", required=True)
    ap.add_argument("--domain", type=int, default=0)
    ap.add_argument("--seconds", type=float, default=30.0)
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--stuck", action="store_true")
    mode.add_argument("--churn", action="store_true")
    ap.add_argument("--period", type=float, default=0.5)
    args = ap.parse_args()
    add_types_path(args.types)
    use_loopback_unless_set()
    from cyclonedds.domain import DomainParticipant

    end = time.monotonic() + args.seconds
    if args.stuck:
        dp = DomainParticipant(args.domain)
        kept = readers(dp, keep_all=True)
        print("hostile_peer: stuck listening", flush=True)
        while time.monotonic() < end:
            time.sleep(0.2)
        del kept
        return 0
    print("hostile_peer: churn listening", flush=True)
    cycles = 0
    while time.monotonic() < end:
        dp = DomainParticipant(args.domain)
        kept = readers(dp, keep_all=False)
        time.sleep(args.period)
        del kept
        dp.__del__()  # deletes the participant and its readers now (cyclonedds 0.10.2)
        cycles += 1
    print(f"hostile_peer: churn {cycles} cycles", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
