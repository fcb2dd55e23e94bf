#!/usr/bin/env python3
"""A Cyclone DDS 11 peer (run it with .venv-cdds11/bin/python3: the cyclonedds 11 wheel bundles
its own Cyclone 11 library). It joins the domain with the loopback configuration and subscribes
to the pose and snapshot topics with types written here in Python to match idl/dds (same type
names, final, same fields), for --seconds, printing what it gets.

Its purpose is the XTypes check of ECOSYSTEM.md: a Cyclone 11 reader announces type information
and may ask the remote writer's types by type lookup; a 0.10.2 publisher generated with type
information crashed on that. splatmapd (NO_TYPE_INFO) must survive it and keep publishing.
Exit 0 when it received at least --min-poses poses (0: always, once the time is up), else 1."""

import argparse
import sys
import time
from dataclasses import dataclass

from interop_common import use_loopback_unless_set


def define_types():
    """The IDL's types in Python (cyclonedds 11 dataclasses); typename uses '.' for '::'."""
    import cyclonedds.idl as idl
    import cyclonedds.idl.annotations as annotate
    import cyclonedds.idl.types as types

    @dataclass
    @annotate.final
    class Time_(idl.IdlStruct, typename="builtin_interfaces.msg.dds_.Time_"):
        sec: types.int32
        nanosec: types.uint32

    @dataclass
    @annotate.final
    class Header_(idl.IdlStruct, typename="std_msgs.msg.dds_.Header_"):
        stamp: Time_
        frame_id: str

    @dataclass
    @annotate.final
    class Point_(idl.IdlStruct, typename="geometry_msgs.msg.dds_.Point_"):
        x: types.float64
        y: types.float64
        z: types.float64

    @dataclass
    @annotate.final
    class Quaternion_(idl.IdlStruct, typename="geometry_msgs.msg.dds_.Quaternion_"):
        x: types.float64
        y: types.float64
        z: types.float64
        w: types.float64

    @dataclass
    @annotate.final
    class Pose_(idl.IdlStruct, typename="geometry_msgs.msg.dds_.Pose_"):
        position: Point_
        orientation: Quaternion_

    @dataclass
    @annotate.final
    class PoseStamped_(idl.IdlStruct, typename="geometry_msgs.msg.dds_.PoseStamped_"):
        header: Header_
        pose: Pose_

    @dataclass
    @annotate.final
    class MapSnapshotChunk(idl.IdlStruct, typename="splatmap.msg.MapSnapshotChunk"):
        chunk_index: types.uint32
        annotate.key("chunk_index")
        version: types.int64
        stamp: Time_
        frame_id: str
        chunk_count: types.uint32
        total_gaussians: types.uint32
        first_gaussian: types.uint32
        sh_degree: types.uint8
        means: types.sequence[types.float32]
        log_scales: types.sequence[types.float32]
        quats: types.sequence[types.float32]
        opacity_logits: types.sequence[types.float32]
        sh_dc: types.sequence[types.float32]
        sh_rest: types.sequence[types.float32]

    return PoseStamped_, MapSnapshotChunk


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=10.0, help="how long to listen")
    parser.add_argument("--min-poses", type=int, default=0)
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument("--pose-topic", default="rt/splatmap/pose")
    parser.add_argument("--snapshot-topic", default="splatmap/map_snapshot")
    args = parser.parse_args()
    use_loopback_unless_set()

    from importlib.metadata import version

    from cyclonedds.core import Policy, Qos, ReadCondition, SampleState, ViewState, InstanceState
    from cyclonedds.core import WaitSet
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    PoseStamped_, MapSnapshotChunk = define_types()
    reliable = Policy.Reliability.Reliable(duration(seconds=1))
    dp = DomainParticipant(args.domain)
    pose_reader = DataReader(dp, Topic(dp, args.pose_topic, PoseStamped_),
                             qos=Qos(reliable, Policy.History.KeepLast(100)))
    snap_reader = DataReader(dp, Topic(dp, args.snapshot_topic, MapSnapshotChunk),
                             qos=Qos(reliable, Policy.Durability.TransientLocal,
                                     Policy.History.KeepLast(1)))
    waitset = WaitSet(dp)
    for reader in (pose_reader, snap_reader):
        waitset.attach(ReadCondition(reader, SampleState.Any | ViewState.Any | InstanceState.Any))
    print(f"cdds11_peer: cyclonedds {version('cyclonedds')}, listening {args.seconds} s", flush=True)

    poses = chunks = 0
    last_pose = None
    end = time.monotonic() + args.seconds
    while time.monotonic() < end:
        waitset.wait(duration(milliseconds=100))
        for s in pose_reader.take(N=256):
            if getattr(s, "header", None) is not None:
                poses += 1
                last_pose = s
        for s in snap_reader.take(N=64):
            if getattr(s, "means", None) is not None:
                chunks += 1
                print(f"cdds11_peer: snapshot version {s.version} chunk {s.chunk_index + 1}/"
                      f"{s.chunk_count}: {len(s.opacity_logits)} of {s.total_gaussians} Gaussians",
                      flush=True)
    if last_pose is not None:
        p, st = last_pose.pose.position, last_pose.header.stamp
        print(f"cdds11_peer: last pose t={st.sec}.{st.nanosec:09d} ({p.x:.4f}, {p.y:.4f}, {p.z:.4f})")
    print(f"cdds11_peer: {poses} poses, {chunks} snapshot chunks")
    return 0 if poses >= args.min_poses else 1


if __name__ == "__main__":
    sys.exit(main())
