"""Decodes a splatmap LCM log with PyPI lcm (lcm.EventLog) and lcm-gen Python types, and checks
every value against the expected JSON the C++ test wrote.

usage: decode_log.py TYPES_DIR LOG EXPECTED_JSON    (exit 0: all values match)
"""
import json
import sys


def fail(what):
    print("MISMATCH: " + what)
    sys.exit(1)


def check_equal(name, got, expected):
    if isinstance(expected, list):
        got = list(got)
        if len(got) != len(expected):
            fail("%s: %d values, expected %d" % (name, len(got), len(expected)))
        for i, (g, e) in enumerate(zip(got, expected)):
            if g != e:
                fail("%s[%d]: %r, expected %r" % (name, i, g, e))
    elif got != expected:
        fail("%s: %r, expected %r" % (name, got, expected))


def main():
    types_dir, log_path, expected_path = sys.argv[1:4]
    sys.path.insert(0, types_dir)
    import lcm
    from splatmap_lcm import map_chunk_t, pose_t, status_t

    with open(expected_path) as f:
        expected = json.load(f)
    poses, statuses, chunks = [], [], []
    for event in lcm.EventLog(log_path, "r"):
        if event.channel == "SPLATMAP_POSE":
            poses.append(pose_t.decode(event.data))
        elif event.channel == "SPLATMAP_STATUS":
            statuses.append(status_t.decode(event.data))
        elif event.channel == "SPLATMAP_MAP":
            chunks.append(map_chunk_t.decode(event.data))
    check_equal("pose count", len(poses), 1)
    check_equal("status count", len(statuses), 1)
    for key, value in expected["pose"].items():
        check_equal("pose." + key, getattr(poses[0], key), value)
    for key in ("vel", "rotation_rate", "accel"):
        check_equal("pose." + key, poses[0].__getattribute__(key), [0.0, 0.0, 0.0])
    for key, value in expected["status"].items():
        check_equal("status." + key, getattr(statuses[0], key), value)

    m = expected["map"]
    check_equal("chunk count", len(chunks), m["chunk_count"])
    chunks.sort(key=lambda c: c.chunk_index)
    for i, c in enumerate(chunks):
        for key in ("version", "utime", "chunk_count", "total_gaussians", "sh_degree"):
            check_equal("chunk %d %s" % (i, key), getattr(c, key), m[key])
        check_equal("chunk %d index" % i, c.chunk_index, i)
    first = 0
    for c in chunks:
        check_equal("chunk %d first_gaussian" % c.chunk_index, c.first_gaussian, first)
        first += c.count
    check_equal("Gaussians", first, m["total_gaussians"])
    for key in ("means", "log_scales", "quats", "opacity_logits", "sh_dc", "sh_rest"):
        check_equal("map." + key, [v for c in chunks for v in getattr(c, key)], m[key])
    print("decoded and matched: 1 pose, 1 status, %d map chunks, %d Gaussians"
          % (len(chunks), first))


if __name__ == "__main__":
    main()
